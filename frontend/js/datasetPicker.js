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
      try { await api.request('PATCH', `/api/datasets/${encodeURIComponent(d.id)}`, { body: { name: input.value.trim() } }); say(`Renamed to “${input.value.trim()}”.`); } catch (err) { say(`Not renamed: ${err.detail || err.message}`, true); }
      await refresh();
    };
    input.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') ok(); if (ev.key === 'Escape') refresh(); });
    li.replaceChildren(input, h('button.btn.btn-small', { type: 'button', onclick: ok }, 'OK'));
    input.focus();
  }

  async function remove(d) {
    if (!globalThis.confirm(`Delete the dataset “${d.name}” and its data? Jobs that used it keep their results.`)) return;
    try { await api.deleteDataset(d.id); say(`Deleted “${d.name}”.`); } catch (err) { say(`Not deleted: ${err.detail || err.message}`, true); }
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
