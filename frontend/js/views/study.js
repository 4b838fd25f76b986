// Parameter study (job kind `parameter-study`): a design over the preset's parameters — 003 Table 2, a
// two-level factorial with optional generators, one-at-a-time or a grid — run as a job with progress
// and cancel; the response of every run (natural frequencies or rig-loop metrics) and the main effects.

import { DataTable, JobRunner, numberField, optionField, PlotPanel, selectField, setFieldError } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import {
  defaultLevels, levelSpec, MAX_STUDY_RUNS, mainEffectsFigure, normalizeStudy, parseLevels, parseLevelSpec, STUDY_DESIGNS,
  studyRequest, studyResponseFigure, studyRows, studyRuns, TABLE_2_FACTORS, TABLE_2_PRESET,
} from '../figures/study.js';
import { formatNumber } from '../units.js';
import { appliedLoadParameters, reattachRunning, scaffold, speedsText } from './common.js';

export const STUDY_OPTIONS = {
  design: { type: 'str', default: 'table-2' },
  params: { type: 'strs', default: [] },
  levels: { type: 'strs', default: [] },       // "name=v1:v2" per chosen parameter (the CLI's --factor syntax)
  gens: { type: 'strs', default: [] },         // "name=ABC"
  response: { type: 'str', default: 'modes' },
  speed: { type: 'str', default: '' },         // rpm; empty: the preset's
  nModes: { type: 'num', default: 4 },
  fMax: { type: 'num', default: 150 },
  amplitude: { type: 'num', default: 20 },
  frequency: { type: 'num', default: 1 },
  staticLoad: { type: 'num', default: 100 },
};

/** The view's options -> the plain values studyRequest takes. */
export function studyOptions(o) {
  const levels = {};
  for (const s of o.levels) { const p = parseLevelSpec(s); if (p) levels[p[0]] = p[1]; }
  const generators = {};
  for (const s of o.gens) { const i = s.indexOf('='); if (i > 0) generators[s.slice(0, i)] = s.slice(i + 1); }
  const speed = o.speed === '' ? null : Number(o.speed);
  return { ...o, levels, generators, speed: Number.isFinite(speed) ? speed : null };
}

/**
 * 003 Table 2's design sets these driveline-4cyl parameters over the model's values in every run
 * (calibration/driveline.py factorial_mode_study: speed, throttle for the static load, stiff_scale = 1,
 * and the factors — k_input and the driveshafts relative to the preset's nominal, not the panel's).
 */
export const TABLE_2_SETS = ['speed', 'throttle', 'stiff_scale', 'k1_arc', 'k2_arc', 'k_input', 'k_ds_left', 'k_ds_right', 'J_rig'];

/**
 * Parameters of the panel a study cannot depend on: the factors of a factorial or grid design (each run
 * sets them, {…model, …run}, operations.py run_parameter_study; one at a time has the model's values as
 * its nominal run, calibration/design.py one_at_a_time); with a speed given, the model's speed (modes: Model.with_speed);
 * for the rig-loop response the applied torques and speed (the torsion rig removes them); for Table 2
 * what the design sets, or every parameter when it runs on driveline-4cyl's preset values instead.
 * `names` are the preset's parameter names, `loadParams` those only feeding torques and speed.
 */
export function studyIgnores(o, presetName, names, loadParams) {
  if (o.design === 'table-2') return new Set(presetName === TABLE_2_PRESET ? TABLE_2_SETS.filter((n) => names.includes(n)) : names);
  // one at a time starts from the nominal run at the model's values: its factors are used there
  const out = new Set(o.design === 'one-at-a-time' ? [] : o.params.filter((n) => names.includes(n)));
  if (o.response === 'hysteresis') for (const n of loadParams) out.add(n);
  else if (o.speed !== '' && o.speed !== null && o.speed !== undefined && names.includes('speed')) out.add('speed');
  return out;
}

/** Parse "k_4a=AB, J_rig=ABC" -> {k_4a: 'AB', J_rig: 'ABC'}, or an Error with the rule. */
export function parseGenerators(text) {
  const out = {};
  for (const part of String(text).split(/[\s,;]+/).filter(Boolean)) {
    const m = /^([A-Za-z0-9_]{1,64})=([A-La-l]{1,12})$/.exec(part);
    if (!m) throw new Error(`"${part}": write factor=WORD with base-factor letters A, B, C, …`);
    out[m[1]] = m[2].toUpperCase();
  }
  return out;
}

/**
 * Where a study error's field belongs in this view: "body.factors.1.values" -> "body.factor-<name of
 * the 2nd factor>", "body.response.speed_rpm" -> "body.speed_rpm", "body.generators.x" -> "body.generators".
 */
export function studyErrorField(field, params) {
  const f = String(field || '');
  let m = /^(body\.)?factors\.(\d+)(\..*)?$/.exec(f);
  if (m && params[Number(m[2])] !== undefined) return `body.factor-${params[Number(m[2])]}`;
  m = /^(body\.)?response\.(\w+)$/.exec(f);
  if (m) return m[2] === 'analysis' ? 'body.response' : `body.${m[2]}`;
  if (/^(body\.)?generators(\.|$)/.test(f)) return 'body.generators';
  return f;
}

export function mountStudyView(root, ctx) {
  const v = scaffold(root, ctx, 'study', { title: 'Parameter study', help: 'Designed runs over the model\'s parameters: the response of every run and, for two-level designs, the main effect of each factor, mean(y | +) − mean(y | −) (003 Table 2).' });
  const o = v.opts;
  const job = new JobRunner(ctx.api, { label: 'parameter study' });
  const runsPlot = new PlotPanel({ title: 'Response per run', exportName: () => exportName('study-runs', ctx.presetName(), '').replace(/\.$/, ''), height: 380, cls: 'plot-study-runs' });
  const effectsPlot = new PlotPanel({ title: 'Main effects', exportName: () => exportName('study-effects', ctx.presetName(), '').replace(/\.$/, ''), height: 380, cls: 'plot-study-effects' });
  const table = new DataTable({ caption: 'Runs', exportName: () => exportName('study', ctx.presetName(), '').replace(/\.$/, '') });
  const summary = h('div.stats.study-summary');
  let study = null;

  const set = (k, after = () => {}) => (x) => { v.setOpt(k, x); after(); relevance(); };
  const ignores = () => studyIgnores(o, ctx.presetName(), (ctx.preset()?.parameters || []).map((q) => q.name), appliedLoadParameters(ctx));
  // the marks in the panel follow the design (factors chosen, response, speed)
  const relevance = () => {
    const t2 = o.design === 'table-2';
    const sp = o.speed === '' ? null : Number(o.speed);
    const at = t2 ? `at ${speedsText([sp ?? 1000])} and ${formatNumber(o.staticLoad, 4)} N·m static load (003 Table 2)`
      : o.response === 'hysteresis' ? `on the torsion rig at ${speedsText([sp ?? 0])}`
        : sp === null ? `at the panel's speed${ctx.value('speed') !== undefined ? ` (${speedsText([ctx.value('speed')])})` : ''}` : `at ${speedsText([sp])} (this view's speed)`;
    const n = ignores().size;
    v.setOperatingPoint(`Study ${at}; ${n ? `${n} parameter${n === 1 ? '' : 's'} of the panel set by the design, not used` : 'every parameter from the panel'}.`);
    ctx.refreshRelevance && ctx.refreshRelevance();
  };
  const design = selectField({ label: 'design', field: 'design', value: o.design, choices: STUDY_DESIGNS, onChange: (x) => { v.setOpt('design', x); resetLevels(); layoutFields(); relevance(); } });
  const designNote = h('div.field-help.design-note');
  design.append(designNote);
  const chooser = h('div.param-chooser.field', { dataset: { field: 'factors' } }, h('span.field-label', { text: 'factors (parameters varied)' }), h('div.chooser-list'), h('div.field-error'));
  const levelList = h('div.level-list.control-group', { role: 'group', 'aria-label': 'levels' });
  const table2 = h('div.table2-factors.field', {}, h('span.field-label', { text: '003 Table 2 factors (low / high)' }),
    h('ul.compact', {}, TABLE_2_FACTORS.map((f) => h('li', {}, h('strong', { text: `${f.letter} ` }), `${f.name}: ${formatNumber(f.low, 3)} / ${formatNumber(f.high, 3)} ${f.unit} (sets ${f.sets})`))));
  const gens = optionField({ label: 'generators', field: 'generators', value: o.gens.join(', '), help: 'optional: factor=WORD of base letters, e.g. k_4a=AB (fewer runs)', parse: parseGenerators,
    onChange: (g) => { v.setOpt('gens', Object.entries(g).map(([k, w]) => `${k}=${w}`)); layoutFields(); } });
  const response = selectField({ label: 'response', field: 'response', value: o.response, choices: [['modes', 'natural frequencies (linearised)'], ['hysteresis', 'rig loop: k_dyn, lag, energy']], onChange: (x) => { v.setOpt('response', x); layoutFields(); relevance(); } });
  const speed = optionField({ label: 'speed', unit: 'rpm', field: 'speed_rpm', value: o.speed, type: 'number', help: 'empty: the preset\'s (rig loop: 0)', attrs: { min: 0, step: 'any' },
    parse: (s) => { if (s.trim() === '') return ''; const x = Number(s); if (!Number.isFinite(x) || x < 0) throw new Error('needs a speed ≥ 0 or nothing'); return String(x); }, onChange: set('speed') });
  const nModes = numberField({ label: 'modes', field: 'n_modes', value: o.nModes, min: 1, max: 20, step: 1, onChange: set('nModes') });
  const fMax = numberField({ label: 'up to', unit: 'Hz', field: 'f_max_Hz', value: o.fMax, min: 0.1, max: 100000, onChange: set('fMax') });
  const amplitude = numberField({ label: 'amplitude', unit: '°', field: 'amplitude_deg', value: o.amplitude, min: 0.01, max: 90, onChange: set('amplitude') });
  const frequency = numberField({ label: 'rig frequency', unit: 'Hz', field: 'frequency_Hz', value: o.frequency, min: 0.05, max: 200, onChange: set('frequency') });
  const staticLoad = numberField({ label: 'static load', unit: 'N·m', field: 'static_load_Nm', value: o.staticLoad, min: 0, max: 5000, help: '003: 100 N·m', onChange: set('staticLoad') });
  const runCount = h('span.muted.run-count');
  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run study');
  v.controls.append(design, table2, chooser, levelList, gens, response, speed, nModes, fMax, amplitude, frequency, staticLoad,
    h('div.field', {}, h('span.field-label', {}, ' '), h('div.btn-row', {}, runBtn, runCount)));
  v.body.append(job.el, summary, h('div.plot-grid.two', {}, runsPlot.el, effectsPlot.el), table.el);

  const meta = (n) => (ctx.preset()?.parameters || []).find((p) => p.name === n);
  const isTable2 = () => o.design === 'table-2';
  const currentLevels = () => studyOptions(o).levels;

  function resetLevels() {
    // levels are per design kind: two for factorial/one-at-a-time, three for a grid
    v.setOpt('levels', o.params.filter(meta).map((n) => levelSpec(n, defaultLevels(meta(n), o.design))));
  }

  function layoutFields() {
    const t2 = isTable2();
    chooser.hidden = t2;
    levelList.hidden = t2 || o.params.length === 0;
    table2.hidden = !t2;
    gens.hidden = o.design !== 'fractional-factorial';
    response.hidden = t2;
    const loop = !t2 && o.response === 'hysteresis';
    nModes.hidden = loop || t2;
    fMax.hidden = loop;
    amplitude.hidden = !loop;
    frequency.hidden = !loop;
    staticLoad.hidden = !t2;
    const genNames = Object.keys(studyOptions(o).generators);
    const baseFactors = o.params.filter((n) => !genNames.includes(n));
    gens.querySelector('.field-help').textContent = `optional: factor=WORD of base letters (fewer runs)${baseFactors.length ? `: ${baseFactors.map((n, i) => `${String.fromCharCode(65 + i)} = ${n}`).join(', ')}` : ''}`;
    speed.querySelector('.field-help').textContent = t2 ? 'empty: 1000 rpm (003)' : loop ? 'empty: 0 (the rig loop\'s DMF speed)' : 'empty: the preset\'s speed';
    designNote.textContent = t2 && ctx.presetName() !== TABLE_2_PRESET
      ? `runs on ${TABLE_2_PRESET} at its preset values (003's driveline); choose ${TABLE_2_PRESET} in the model panel to vary its other parameters`
      : t2 ? 'the model panel\'s other values apply; the design sets speed, throttle and the factors' : '';
    renderLevels();
    showRuns();
  }

  function renderChooser() {
    const list = chooser.querySelector('.chooser-list');
    clear(list);
    for (const q of ctx.preset()?.parameters || []) {
      const cb = h('input', { type: 'checkbox', value: q.name, checked: o.params.includes(q.name), dataset: { param: q.name } });
      cb.addEventListener('change', () => {
        const params = cb.checked ? [...o.params, q.name] : o.params.filter((n) => n !== q.name);
        v.setOpt('params', params);
        const lv = currentLevels();
        v.setOpt('levels', params.map((n) => levelSpec(n, lv[n] || defaultLevels(meta(n), o.design))));
        setFieldError(chooser, '');
        layoutFields();
        relevance();
      });
      list.append(h('label.check', { title: q.description || '' }, cb, ` ${q.name} `, h('span.muted', { text: `${formatNumber(q.low, 3)}…${formatNumber(q.high, 3)} ${q.unit}` })));
    }
  }

  function renderLevels() {
    clear(levelList);
    if (isTable2() || !o.params.length) return;
    levelList.append(h('span.group-label', { text: o.design === 'fractional-factorial' ? 'levels: low, high' : o.design === 'grid' ? 'levels: every value of the grid' : 'levels: each moved alone from the model\'s value' }));
    const lv = currentLevels();
    for (const n of o.params) {
      const q = meta(n);
      if (!q) continue;
      levelList.append(optionField({ label: n, unit: q.unit, field: `factor-${n}`, value: (lv[n] || []).join(', '),
        help: `model ${formatNumber(ctx.value(n), 4)}; plausible ${formatNumber(q.low, 3)}…${formatNumber(q.high, 3)}`,
        parse: (s) => parseLevels(s, o.design),
        onChange: (vals) => { const cur = currentLevels(); cur[n] = vals; v.setOpt('levels', o.params.map((p) => levelSpec(p, cur[p] || []))); showRuns(); } }));
    }
  }

  function factorsOf() { const lv = currentLevels(); return o.params.map((n) => ({ name: n, values: lv[n] || [] })); }

  function showRuns() {
    const n = studyRuns(o.design, factorsOf(), studyOptions(o).generators);
    runCount.textContent = n ? `${n} run${n === 1 ? '' : 's'}` : '';
    return n;
  }

  function render() {
    const emptyUnit = !isTable2() && o.response === 'hysteresis' ? 'N·m/°' : 'Hz';
    runsPlot.render(studyResponseFigure(study, { emptyUnit }));
    effectsPlot.render(mainEffectsFigure(study, { emptyUnit }));
    const unitOf = (f) => (TABLE_2_FACTORS.find((t) => t.name === f) || meta(f) || {}).unit || '';
    const { columns, rows } = studyRows(study, unitOf);
    table.render(columns, rows);
    summary.textContent = study ? `${study.kind} design, ${study.runs.length} runs${Object.keys(study.generators || {}).length ? ` · generators ${Object.entries(study.generators).map(([k, w]) => `${k} = ${w}`).join(', ')}` : ''}` : '';
  }

  function check() {
    for (const w of root.querySelectorAll('.view-controls .field.has-error')) setFieldError(w, '');
    if (isTable2()) return true;
    if (!o.params.length) { setFieldError(chooser, 'choose at least one parameter'); return false; }
    let ok = true;
    const lv = currentLevels();
    for (const n of o.params) {
      const w = levelList.querySelector(`.field[data-field="factor-${n}"]`);
      try { parseLevels((lv[n] || []).join(' '), o.design); } catch (e) { if (w) setFieldError(w, e.message); ok = false; }
    }
    const runs = showRuns();
    if (runs > MAX_STUDY_RUNS) { setFieldError(chooser, `the design has ${runs} runs; at most ${MAX_STUDY_RUNS}`); ok = false; }
    return ok;
  }

  async function start() {
    v.box.clear();
    if (!check()) return;
    const model = isTable2() && ctx.presetName() !== TABLE_2_PRESET ? { preset: TABLE_2_PRESET, parameters: {} } : ctx.model();
    const params = [...o.params];
    try {
      const res = await job.run('parameter-study', studyRequest(model, studyOptions(o)));
      if (!res) { v.box.show('parameter study cancelled', 'info'); return; }
      study = normalizeStudy(res);
      v.ok();
      render();
    } catch (err) {
      if (err && Array.isArray(err.errors)) err.errors = err.errors.map((e) => ({ ...e, field: studyErrorField(e.field, params) }));
      v.fail(err, 'Parameter studies (job kind "parameter-study")');
    }
  }

  render();
  const availability = () => { if (ctx.jobKindMissing('parameter-study')) v.unavailable('Parameter studies (job kind "parameter-study")'); };
  let reattachTried = false;
  return {
    availability,
    activate() {
      renderChooser(); layoutFields(); availability(); relevance();
      if (!reattachTried && (isTable2() || o.params.length)) {
        reattachTried = true;
        const model = isTable2() && ctx.presetName() !== TABLE_2_PRESET ? { preset: TABLE_2_PRESET, parameters: {} } : ctx.model();
        reattachRunning(ctx, 'parameter-study', studyRequest(model, studyOptions(o)), start);
      }
    },
    modelChanged(active, presetChanged) {
      if (presetChanged) { v.setOpt('params', []); v.setOpt('levels', []); v.setOpt('gens', []); gens.input.value = ''; }
      if (active) { renderChooser(); layoutFields(); relevance(); }
    },
    ignores,
  };
}
