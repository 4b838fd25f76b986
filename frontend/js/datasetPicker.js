// Measured datasets: upload with column mapping (which column is time, angle, torque, speed — read from the
// file's header before it is sent), the per-test picker (a file holding several tests in a "test"/"run"
// column), and the list of the user's datasets with rename and delete.

import { clear, h } from './dom.js';

export const ROLES = ['time', 'angle', 'torque', 'speed'];
export const KINDS = ['torsion_rig', 'dynamic_stiffness', 'order_tracks', 'time_series'];
/** Roles each kind needs: the server's rule (dmflab_api/datasets/readers.py REQUIRED_ROLES). */
export const REQUIRED = { torsion_rig: ['angle', 'torque'], order_tracks: ['speed'], time_series: [], dynamic_stiffness: [] };
// a preselection only, the same patterns as the server's guess; the engineer's choice is what is sent
const GUESS = { time: /^(t|time|zeit|timestamps?)$/i, angle: /(angle|twist|winkel|verdrehung)/i, torque: /(torque|moment)/i, speed: /(speed|drehzahl|rpm|n_)/i };
const TEST_COLUMN = /^(test|run|case|versuch|messung)(_?(id|no|nr|number))?$/i;

/** Column names of a CSV's first line (quotes removed; a unit in brackets stays part of the name). */
export function headerColumns(text, delimiter = ',') {
  const line = String(text).replace(/^\uFEFF/, '').split(/\r?\n/, 1)[0] || '';
  const out = [];
  let cur = '';
  let quoted = false;
  for (const ch of line) {
    if (ch === '"') quoted = !quoted;
    else if (ch === delimiter && !quoted) { out.push(cur.trim()); cur = ''; } else cur += ch;
  }
  out.push(cur.trim());
  return out.filter((c) => c !== '');
}

/** The name without a unit in brackets: "twist [deg]" -> "twist" (the server names columns so). */
export const bareName = (c) => c.replace(/\s*[[(][^\])]*[\])]\s*$/, '').trim();

/** role -> column guessed from the names (first match, one column per role). */
export function guessRoles(columns) {
  const out = {};
  const used = new Set();
  for (const role of ROLES) {
    const hit = columns.find((c) => !used.has(c) && GUESS[role].test(bareName(c)));
    if (hit) { out[role] = hit; used.add(hit); }
  }
  return out;
}

/** The rule a mapping breaks for a kind, or '' (a required role unmapped, or one column for two roles). */
export function mappingProblem(kind, mapping) {
  const missing = (REQUIRED[kind] || []).filter((r) => !mapping[r]);
  if (missing.length) return `a ${kind} dataset needs the ${missing.join(' and ')} column${missing.length > 1 ? 's' : ''}`;
  const cols = Object.values(mapping).filter(Boolean);
  if (new Set(cols).size !== cols.length) return 'each column can take one role only';
  return '';
}

/** The column that tells tests apart, or null. */
export function testColumn(columns) { return columns.find((c) => TEST_COLUMN.test(bareName(c))) || null; }

/** The tests of a dataset's data ({column: values}): distinct values of the test column, in order. */
export function testsOf(data, column) {
  if (!column || !data[column]) return [];
  const seen = [];
  for (const v of data[column]) if (v !== null && !seen.includes(v)) seen.push(v);
  return seen;
}

/** The rows of one test: every column restricted to the rows where the test column equals `test`. */
export function selectTest(data, column, test) {
  if (!column || test === null || test === undefined || test === '') return data;
  const idx = [];
  data[column].forEach((v, i) => { if (v === test) idx.push(i); });
  return Object.fromEntries(Object.entries(data).map(([k, vs]) => [k, idx.map((i) => vs[i])]));
}

/** An overlay trace of measured data: x and y from the mapped roles, labelled with column and unit. */
export function measuredTrace(dataset, data, { x, y, test = null } = {}) {
  const cols = dataset.channels || {};
  const xc = cols[x] || x;
  const yc = cols[y] || y;
  if (!(xc in data) || !(yc in data)) throw new Error(`the dataset has no ${!(xc in data) ? x : y} column (mapped: ${JSON.stringify(cols)})`);
  const tc = testColumn(dataset.columns || []);
  const d = test !== null ? selectTest(data, tc, test) : data;
  const unit = (c) => ((dataset.units || {})[c] ? ` [${dataset.units[c]}]` : '');
  return { type: 'scattergl', mode: 'markers', marker: { size: 3 }, x: d[xc], y: d[yc],
    name: `${dataset.name}${test !== null ? ` (${tc} ${test})` : ''}: ${yc}${unit(yc)} over ${xc}${unit(xc)}`, meta: { measured: true } };
}

/**
 * The datasets panel: upload with column mapping, and the list with rename and delete.
 * Returns {el, refresh}.
 */
export const DATASETS_CHANGED = 'dmf:datasets';
/** Tell the views' dataset pickers that the list changed (an upload, rename or delete in this panel). */
const changed = () => globalThis.document?.dispatchEvent(new CustomEvent(DATASETS_CHANGED));

export function mountDatasetManager(el, api) {
  const msg = h('p.js-ds-msg.muted', { 'aria-live': 'polite' });
  const list = h('ul.js-ds-list.ws-list');
  const file = h('input.input.js-ds-file', { type: 'file', accept: '.csv,.txt,.tsv,.mf4', 'aria-label': 'measurement file' });
  const kind = h('select.input.js-ds-kind', { 'aria-label': 'dataset kind' }, KINDS.map((k) => h('option', { value: k }, k)));
  const delim = h('select.input.js-ds-delim', { 'aria-label': 'delimiter' }, [[',', 'comma ,'], [';', 'semicolon ;'], ['\t', 'tab']].map(([v, t]) => h('option', { value: v }, t)));
  const decimal = h('select.input', { 'aria-label': 'decimal separator' }, [['.', 'decimal point .'], [',', 'decimal comma ,']].map(([v, t]) => h('option', { value: v }, t)));
  const unitRow = h('input', { type: 'checkbox', 'aria-label': 'second line has units' });
  const roles = h('div.js-ds-roles.ds-roles');
  const uploadBtn = h('button.btn.btn-small.btn-primary.js-ds-upload', { type: 'button', onclick: () => upload() }, 'Upload');
  let columns = [];
  const selects = {};

  const say = (text, bad = false) => { msg.textContent = text; msg.classList.toggle('field-error', bad); };

  function drawRoles() {
    clear(roles);
    if (!columns.length) return;
    const guess = guessRoles(columns);
    for (const role of ROLES) {
      const need = (REQUIRED[kind.value] || []).includes(role);
      selects[role] = h('select.input', { 'aria-label': `${role} column`, dataset: { role } },
        h('option', { value: '' }, need ? '— choose —' : 'none'), columns.map((c) => h('option', { value: bareName(c), selected: guess[role] === c }, c)));
      roles.append(h('label.field', {}, h('span.field-label', {}, `${role}${need ? ' *' : ''}`), selects[role]));
    }
  }

  async function readHeader() {
    const f = file.files && file.files[0];
    columns = [];
    if (f && !/\.mf4$/i.test(f.name)) {
      const head = await f.slice(0, 64 * 1024).text();
      // the delimiter most frequent on the first line is the likely one
      const first = head.split(/\r?\n/, 1)[0] || '';
      const best = [',', ';', '\t'].sort((a, b) => first.split(b).length - first.split(a).length)[0];
      delim.value = best;
      if (best === ';' && /\d,\d/.test(head.split(/\r?\n/).slice(1, 3).join(' '))) decimal.value = ',';
      columns = headerColumns(head, best);
    }
    drawRoles();
  }
  file.addEventListener('change', readHeader);
  kind.addEventListener('change', drawRoles);
  delim.addEventListener('change', async () => { const f = file.files && file.files[0]; if (f) { columns = headerColumns(await f.slice(0, 65536).text(), delim.value); drawRoles(); } });

  async function upload() {
    const f = file.files && file.files[0];
    if (!f) { say('Choose a file first.', true); return; }
    const mapping = Object.fromEntries(ROLES.map((r) => [r, selects[r]?.value || '']).filter(([, c]) => c));
    const problem = columns.length ? mappingProblem(kind.value, mapping) : '';
    if (problem) { say(`Not uploaded: ${problem}.`, true); return; }
    uploadBtn.disabled = true;
    try {
      const d = await api.uploadDataset(f, { kind: kind.value, delimiter: delim.value, decimal: decimal.value, unit_row: unitRow.checked,
        name: f.name.replace(/\.[^.]+$/, ''), channels: Object.keys(mapping).length ? JSON.stringify(mapping) : '' });
      changed();
      say(`Uploaded “${d.name}”: ${d.rows} rows; ${Object.entries(d.channels).map(([r, c]) => `${r} = ${c}`).join(', ') || 'no roles'}.`);
      await refresh();
    } catch (err) {
      const rules = (err.errors || []).map((e) => e.rule).filter(Boolean);
      say(`Not uploaded: ${[err.detail || err.message, ...rules].filter((x, i, a) => a.indexOf(x) === i).join(' — ')}`, true);
    } finally { uploadBtn.disabled = false; }
  }

  async function rename(d, li) {
    const input = h('input.input', { type: 'text', value: d.name, maxlength: '200', 'aria-label': 'new dataset name' });
    const ok = async () => {
      try { await api.request('PATCH', `/api/datasets/${encodeURIComponent(d.id)}`, { body: { name: input.value.trim() } }); say(`Renamed to “${input.value.trim()}”.`); changed(); } catch (err) { say(`Not renamed: ${err.detail || err.message}`, true); }
      await refresh();
    };
    input.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') ok(); if (ev.key === 'Escape') refresh(); });
    li.replaceChildren(input, h('button.btn.btn-small', { type: 'button', onclick: ok }, 'OK'));
    input.focus();
  }

  async function remove(d) {
    if (!globalThis.confirm(`Delete the dataset “${d.name}” and its data? Jobs that used it keep their results.`)) return;
    try { await api.deleteDataset(d.id); say(`Deleted “${d.name}”.`); changed(); } catch (err) { say(`Not deleted: ${err.detail || err.message}`, true); }
    await refresh();
  }

  async function refresh() {
    let r;
    try { r = await api.datasets(); } catch (err) { say(`The datasets cannot be listed: ${err.message}`, true); return; }
    clear(list);
    for (const d of (r && r.datasets) || []) {
      const tc = testColumn(d.columns || []);
      const li = h('li', { dataset: { id: d.id, name: d.name } },
        h('span.ws-name', {}, d.name), ' ',
        h('span.muted', {}, `${d.kind} · ${d.rows} rows · ${Object.entries(d.channels || {}).map(([k, c]) => `${k}: ${c}`).join(', ') || 'no roles'}${tc ? ` · tests by ${tc}` : ''}`), ' ',
        h('button.btn.btn-small.js-ds-rename', { type: 'button', onclick: () => rename(d, li) }, 'Rename'),
        h('button.btn.btn-small.btn-danger.js-ds-delete', { type: 'button', onclick: () => remove(d) }, 'Delete'));
      list.append(li);
    }
    if (!list.firstChild) list.append(h('li.muted', {}, 'No datasets yet.'));
  }

  clear(el);
  el.append(h('h3', {}, 'Datasets'),
    h('div.ds-upload', {}, file, kind, delim, decimal, h('label.check', {}, unitRow, ' unit row'), uploadBtn),
    h('p.muted', {}, 'Choose the file: its columns appear below; say which is which (* required for the kind).'), roles, msg, list);
  refresh();
  return { el, refresh };
}

// ----- measured overlays: the mapped columns of one test, in the dashboard's engineering units

/** The engineering unit each role is drawn in (the figures' axes; units.js's switch converts from there). */
export const ENGINEERING_UNIT = { time: 's', angle: '°', torque: 'N·m', speed: 'rpm' };

// unit spelling (lower case, spaces removed) -> [engineering unit, factor to it]
const TO_ENGINEERING = {
  's': ['s', 1], 'sec': ['s', 1], 'ms': ['s', 1e-3], 'min': ['s', 60],
  'deg': ['°', 1], '°': ['°', 1], 'degree': ['°', 1], 'degrees': ['°', 1], 'rad': ['°', 180 / Math.PI], 'mrad': ['°', 0.18 / Math.PI],
  'n·m': ['N·m', 1], 'nm': ['N·m', 1], 'n*m': ['N·m', 1], 'n.m': ['N·m', 1], 'knm': ['N·m', 1e3], 'kn·m': ['N·m', 1e3],
  'rpm': ['rpm', 1], '1/min': ['rpm', 1], 'min^-1': ['rpm', 1], 'min-1': ['rpm', 1], 'u/min': ['rpm', 1],
  // 1 rad/s = 30/π rev/min; a speed in Hz is revolutions per second here (the units switch's meaning)
  'rad/s': ['rpm', 30 / Math.PI], 'hz': ['Hz', 1], 'rev/s': ['rpm', 60],
  'n·m/°': ['N·m/°', 1], 'nm/deg': ['N·m/°', 1], 'n·m/deg': ['N·m/°', 1], 'nm/°': ['N·m/°', 1],
  'n·m/rad': ['N·m/°', Math.PI / 180], 'nm/rad': ['N·m/°', Math.PI / 180],
};

/**
 * {unit, factor} taking a column given in `unit` to the engineering unit of its quantity (° for angles,
 * rpm for speeds, s for time, N·m/° for stiffnesses). `expect` is the unit the overlay needs: a column
 * without a unit is taken to be in it; a unit of another quantity is an error naming the column.
 */
export function engineeringUnit(unit, expect, column = '') {
  const key = String(unit ?? '').trim().toLowerCase().replace(/\s+/g, '');
  if (key === '' || key === 'label') return { unit: expect, factor: 1 };
  let hit = TO_ENGINEERING[key];
  // a speed column in Hz: revolutions per second, 60 rpm each
  if (hit && hit[0] === 'Hz' && expect === 'rpm') hit = ['rpm', 60];
  if (!hit) throw new Error(`column ${column || '?'}: unit "${unit}" is not one the overlay can convert to ${expect}`);
  if (expect && hit[0] !== expect) throw new Error(`column ${column || '?'} is in ${unit}, the overlay needs a ${expect} quantity`);
  return { unit: hit[0], factor: hit[1] };
}

/** Values of `column` of `data` in the engineering unit `expect` (nulls stay null). */
export function columnIn(dataset, data, column, expect) {
  if (!column || !(column in data)) throw new Error(`the dataset has no column ${column || '(none mapped)'}; columns: ${Object.keys(data).join(', ')}`);
  const { factor } = engineeringUnit((dataset.units || {})[column], expect, column);
  return data[column].map((v) => (v === null || v === undefined ? null : v * factor));
}

/** The column mapped to `role` at upload (dataset.channels), or the first column matching `fallback`. */
export function roleColumn(dataset, role, columns, fallback = null) {
  const mapped = (dataset.channels || {})[role];
  if (mapped && columns.includes(mapped)) return mapped;
  return fallback ? columns.find((c) => fallback.test(c)) || null : null;
}

/**
 * Legend text of one test: "run 2". A text column is stored as codes 0, 1, … (readers.py); the server
 * keeps its texts in the summary (summary[column].labels, in code order): "case A". A dataset stored
 * before that has codes only: "case #1".
 */
export function testText(dataset, column, test) {
  if (!column || test === null || test === undefined || test === '') return '';
  if ((dataset.units || {})[column] !== 'label') return `${column} ${test}`;
  const labels = ((dataset.summary || {})[column] || {}).labels;
  const code = Number(test);
  return Array.isArray(labels) && Number.isInteger(code) && code >= 0 && code < labels.length ? `${column} ${labels[code]}` : `${column} #${code + 1}`;
}

/** "measured: <dataset> <test>" without the prefix: the figures add "measured: ". */
export function measuredName(dataset, column, test) {
  const t = testText(dataset, column, test);
  return t ? `${dataset.name} ${t}` : dataset.name;
}

/** A measured torsion-rig loop of one test: {twist_deg, torque_Nm} from the angle and torque roles. */
export function measuredLoopOf(dataset, data) {
  const cols = Object.keys(data);
  const a = roleColumn(dataset, 'angle', cols, /^(?!pre_?twist)(?=.*(twist|angle|theta|winkel))/i);
  const t = roleColumn(dataset, 'torque', cols, /torque|moment/i);
  if (!a || !t) throw new Error(`needs an angle (twist) and a torque column; the dataset has ${cols.join(', ')}`);
  return { twist_deg: columnIn(dataset, data, a, '°'), torque_Nm: columnIn(dataset, data, t, 'N·m'), twistColumn: a, torqueColumn: t };
}

/**
 * First harmonic of x(t) at angular frequency ω by least squares, x ≈ c + a cos ωt + b sin ωt
 * (the normal equations of the three basis functions; exact for a pure sinusoid, and it needs neither
 * whole periods nor uniform sampling). Returns the phasor a − i·b as {re, im}: x = Re(X e^{iωt}) + c.
 */
export function firstHarmonic(t, x, omega) {
  const M = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
  const r = [0, 0, 0];
  for (let i = 0; i < t.length; i++) {
    if (!Number.isFinite(t[i]) || !Number.isFinite(x[i])) continue;
    const f = [1, Math.cos(omega * t[i]), Math.sin(omega * t[i])];
    for (let j = 0; j < 3; j++) { r[j] += f[j] * x[i]; for (let k = 0; k < 3; k++) M[j][k] += f[j] * f[k]; }
  }
  // Gaussian elimination with partial pivoting on the 3 × 3 system
  for (let c = 0; c < 3; c++) {
    let p = c;
    for (let q = c + 1; q < 3; q++) if (Math.abs(M[q][c]) > Math.abs(M[p][c])) p = q;
    [M[c], M[p]] = [M[p], M[c]]; [r[c], r[p]] = [r[p], r[c]];
    if (Math.abs(M[c][c]) < 1e-300) throw new Error('too few samples for a first-harmonic fit');
    for (let q = c + 1; q < 3; q++) { const m = M[q][c] / M[c][c]; for (let k = c; k < 3; k++) M[q][k] -= m * M[c][k]; r[q] -= m * r[c]; }
  }
  const s = [0, 0, 0];
  for (let c = 2; c >= 0; c--) { let v = r[c]; for (let k = c + 1; k < 3; k++) v -= M[c][k] * s[k]; s[c] = v / M[c][c]; }
  return { re: s[1], im: -s[2] };
}

/**
 * Frequency [Hz] of a periodic signal from its crossings of the sample mean: over an even number m of
 * crossing intervals (whole periods, so a mean biased by a partial period cancels), f = (m/2)/(t_m − t_0).
 */
export function crossingFrequency(t, x) {
  const ok = t.map((_, i) => i).filter((i) => Number.isFinite(t[i]) && Number.isFinite(x[i]));
  if (ok.length < 4) throw new Error('too few samples to tell the loop\'s frequency');
  const mean = ok.reduce((s, i) => s + x[i], 0) / ok.length;
  const at = [];
  for (let j = 1; j < ok.length; j++) {
    const a = x[ok[j - 1]] - mean;
    const b = x[ok[j]] - mean;
    // the crossing time by linear interpolation between the two samples
    if ((a < 0 && b >= 0) || (a >= 0 && b < 0)) at.push(t[ok[j - 1]] + (t[ok[j]] - t[ok[j - 1]]) * (a / (a - b)));
  }
  const m = 2 * Math.floor((at.length - 1) / 2);
  if (m < 2 || !(at[m] > at[0])) throw new Error('the loop\'s twist does not cross its mean over a whole period: no frequency');
  return (m / 2) / (at[m] - at[0]);
}

/**
 * Dynamic stiffness of one measured loop: k_T = T̂/θ̂ from the first harmonics of torque and twist at the
 * loop's frequency, k_dyn = |k_T| cos ψ = Re k_T and lag ψ = arg k_T (002 eq 26; ψ > 0 when the torque
 * leads the twist, i.e. the loop dissipates). θ in °, T in N·m, t in s → k in N·m/°, ψ in °.
 * `frequency_Hz`: the rig's drive frequency if known, else estimated from the twist's mean-crossings.
 */
export function loopStiffness(t, twistDeg, torqueNm, frequency_Hz = null) {
  const f = frequency_Hz || crossingFrequency(t, twistDeg);
  const w = 2 * Math.PI * f;
  const th = firstHarmonic(t, twistDeg, w);
  const tq = firstHarmonic(t, torqueNm, w);
  const den = th.re * th.re + th.im * th.im;
  if (!(den > 0)) throw new Error('the twist has no first harmonic');
  const re = (tq.re * th.re + tq.im * th.im) / den;
  const im = (tq.im * th.re - tq.re * th.im) / den;
  return { frequency_Hz: f, k_dyn_Nm_per_deg: re, lag_deg: Math.atan2(im, re) * 180 / Math.PI, amplitude_deg: Math.sqrt(den) };
}

const FREQ = /^(f|freq|frequency|frequenz)(_?hz)?$|freq/i;
const KDYN = /k_?dyn|stiff|steifigkeit/i;
const LAG = /lag|phase|psi|verlust/i;

/**
 * Measured k_dyn and lag against frequency. A dynamic_stiffness dataset: its frequency, k_dyn and lag
 * columns (by name; k in N·m/° or N·m/rad, lag in ° or rad). A torsion_rig dataset with several tests (one
 * loop per frequency, a time column): each test's loop reduced by loopStiffness; the test's frequency
 * column (its mean) when there is one, else the twist's mean-crossings. Returns
 * {frequency_Hz[], k_dyn_Nm_per_deg[], lag_deg[] | null, source: 'columns' | 'loops'}.
 */
export function measuredStiffness(dataset, data) {
  const cols = Object.keys(data);
  const tc = testColumn(dataset.columns || cols);
  const f = cols.find((c) => c !== tc && FREQ.test(bareName(c)));
  const k = cols.find((c) => KDYN.test(bareName(c)));
  if (f && k) {
    const lag = cols.find((c) => LAG.test(bareName(c)));
    return { frequency_Hz: columnIn(dataset, data, f, 'Hz'), k_dyn_Nm_per_deg: columnIn(dataset, data, k, 'N·m/°'),
      lag_deg: lag ? columnIn(dataset, data, lag, '°') : null, source: 'columns' };
  }
  const time = roleColumn(dataset, 'time', cols, /^(t|time|zeit)(_?s)?$/i);
  let loop;
  try { loop = measuredLoopOf(dataset, data); } catch { loop = null; }
  if (!loop || !time) throw new Error(`needs frequency and k_dyn columns, or loops with time, angle and torque columns; the dataset has ${cols.join(', ')}`);
  const t = columnIn(dataset, data, time, 's');
  const tests = tc ? testsOf(data, tc) : [null];
  const out = { frequency_Hz: [], k_dyn_Nm_per_deg: [], lag_deg: [], source: 'loops' };
  for (const test of tests) {
    const idx = test === null ? t.map((_, i) => i) : data[tc].map((v, i) => (v === test ? i : -1)).filter((i) => i >= 0);
    const fk = f ? idx.map((i) => data[f][i]).filter(Number.isFinite) : [];
    const given = fk.length ? fk.reduce((s, v) => s + v, 0) / fk.length : null;
    const r = loopStiffness(idx.map((i) => t[i]), idx.map((i) => loop.twist_deg[i]), idx.map((i) => loop.torque_Nm[i]), given);
    out.frequency_Hz.push(r.frequency_Hz); out.k_dyn_Nm_per_deg.push(r.k_dyn_Nm_per_deg); out.lag_deg.push(r.lag_deg);
  }
  const order = out.frequency_Hz.map((_, i) => i).sort((a, b) => out.frequency_Hz[a] - out.frequency_Hz[b]);
  for (const key of ['frequency_Hz', 'k_dyn_Nm_per_deg', 'lag_deg']) out[key] = order.map((i) => out[key][i]);
  return out;
}

/**
 * Measured order amplitudes against speed (an order_tracks dataset): the speed role in rpm, and every
 * other numeric column (not time, not the test column) as one track, angles in °, speeds in rpm, torques
 * in N·m. Returns [{name, column, speed_rpm[], values[], unit}].
 */
export function measuredOrderTracks(dataset, data) {
  const cols = Object.keys(data);
  const sc = roleColumn(dataset, 'speed', cols, /speed|rpm|drehzahl/i);
  if (!sc) throw new Error(`needs a speed column; the dataset has ${cols.join(', ')}`);
  const speed = columnIn(dataset, data, sc, 'rpm');
  const tc = testColumn(dataset.columns || cols);
  const time = (dataset.channels || {}).time;
  const out = [];
  for (const c of cols) {
    if (c === sc || c === tc || c === time || (dataset.units || {})[c] === 'label') continue;
    const u = (dataset.units || {})[c] || '';
    let conv;
    try { conv = engineeringUnit(u, null, c); } catch { conv = { unit: u, factor: 1 }; }
    out.push({ column: c, speed_rpm: speed, values: data[c].map((v) => (v === null ? null : v * conv.factor)), unit: conv.unit || u });
  }
  if (!out.length) throw new Error(`needs order amplitude columns besides the speed column ${sc}`);
  return out;
}

/**
 * Amplitudes of `orders` in y over the rotation angle φ [rad] by least squares,
 * y ≈ c + Σ_q (a_q cos qφ + b_q sin qφ), amplitude √(a_q² + b_q²) — the real form of 003 eqs 9–12, as the
 * server's dmflab.analyses.order_tracking.least_squares_orders (normal equations solved here).
 */
export function leastSquaresOrders(phi, y, orders) {
  const m = 1 + 2 * orders.length;
  const M = Array.from({ length: m }, () => new Array(m).fill(0));
  const r = new Array(m).fill(0);
  const f = new Array(m);
  let used = 0;
  for (let i = 0; i < phi.length; i++) {
    if (!Number.isFinite(phi[i]) || !Number.isFinite(y[i])) continue;
    used++;
    f[0] = 1;
    orders.forEach((q, k) => { f[1 + 2 * k] = Math.cos(q * phi[i]); f[2 + 2 * k] = Math.sin(q * phi[i]); });
    for (let j = 0; j < m; j++) { r[j] += f[j] * y[i]; for (let k = 0; k < m; k++) M[j][k] += f[j] * f[k]; }
  }
  if (used < m) throw new Error(`need at least ${m} samples per window for ${orders.length} orders`);
  for (let c = 0; c < m; c++) {
    let p = c;
    for (let q = c + 1; q < m; q++) if (Math.abs(M[q][c]) > Math.abs(M[p][c])) p = q;
    [M[c], M[p]] = [M[p], M[c]]; [r[c], r[p]] = [r[p], r[c]];
    if (Math.abs(M[c][c]) < 1e-12 * used) throw new Error('the window does not resolve these orders (too short or too coarse)');
    for (let q = c + 1; q < m; q++) { const s = M[q][c] / M[c][c]; for (let k = c; k < m; k++) M[q][k] -= s * M[c][k]; r[q] -= s * r[c]; }
  }
  const x = new Array(m).fill(0);
  for (let c = m - 1; c >= 0; c--) { let v = r[c]; for (let k = c + 1; k < m; k++) v -= M[c][k] * x[k]; x[c] = v / M[c][c]; }
  return orders.map((_, k) => Math.hypot(x[1 + 2 * k], x[2 + 2 * k]));
}

/**
 * Order tracks of a measured run-up, the server's run-up analysis (order_tracking.run_up) on measured
 * data: the crank angle φ(t) = ∫ ω dt of the measured speed (trapezoids, ω from rpm), each signal
 * resampled at `samplesPerRev` constant angle steps, orders fitted by leastSquaresOrders in windows of
 * `windowRevs` revolutions half a window apart, each reported at its mean speed Δφ/Δt [rpm].
 * t [s], speed [rpm] (increasing angle), signals {name: {values, unit}} → [{column, speed_rpm, values, unit, order}].
 */
export function runUpOrders(t, speedRpm, signals, { orders, windowRevs = 8, samplesPerRev = 128 } = {}) {
  const idx = t.map((_, i) => i).filter((i) => Number.isFinite(t[i]) && Number.isFinite(speedRpm[i]));
  if (idx.length < 4) throw new Error('too few samples with time and speed');
  const tt = idx.map((i) => t[i]);
  const phi = [0];
  for (let j = 1; j < idx.length; j++) {
    if (!(tt[j] > tt[j - 1])) throw new Error(`time must increase (row ${idx[j] + 1})`);
    phi.push(phi[j - 1] + 0.5 * (speedRpm[idx[j]] + speedRpm[idx[j - 1]]) * (Math.PI / 30) * (tt[j] - tt[j - 1]));
    if (!(phi[j] > phi[j - 1])) throw new Error(`the speed must be positive to give a crank angle (row ${idx[j] + 1})`);
  }
  const revs = phi[phi.length - 1] / (2 * Math.PI);
  const n = Math.floor(revs * samplesPerRev);
  const win = windowRevs * samplesPerRev;
  if (n < win + 1) throw new Error(`the run-up covers ${revs.toFixed(1)} revolutions: fewer than one ${windowRevs}-revolution window`);
  // uniform angle grid and the time at each of its points (linear interpolation, φ increasing)
  const pu = new Float64Array(n);
  const tu = new Float64Array(n);
  const interp = (xs, ys) => { const out = new Float64Array(n); let j = 0; for (let k = 0; k < n; k++) { while (j < xs.length - 2 && xs[j + 1] < pu[k]) j++; const w = (pu[k] - xs[j]) / (xs[j + 1] - xs[j]); out[k] = ys[j] + w * (ys[j + 1] - ys[j]); } return out; };
  for (let k = 0; k < n; k++) pu[k] = (phi[phi.length - 1] * k) / (n - 1);
  tu.set(interp(phi, tt));
  const hop = Math.floor(win / 2);
  const starts = [];
  for (let k0 = 0; k0 < n - win; k0 += hop) starts.push(k0);
  const speeds = starts.map((k0) => ((pu[k0 + win - 1] - pu[k0]) / (tu[k0 + win - 1] - tu[k0])) * (30 / Math.PI));
  const out = [];
  for (const [name, s] of Object.entries(signals)) {
    const yu = interp(phi, idx.map((i) => s.values[i] ?? NaN));
    const amps = starts.map((k0) => leastSquaresOrders(pu.subarray(k0, k0 + win), yu.subarray(k0, k0 + win), orders));
    orders.forEach((q, k) => out.push({ column: `${name} order ${q}`, order: q, speed_rpm: speeds, values: amps.map((a) => a[k]), unit: s.unit }));
  }
  return out;
}
