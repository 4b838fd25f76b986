// Time simulation view: choose any inertia's speed or angle, relative angles between two inertias, element
// torques and twists; short runs answer synchronously, long ones run as a `simulate` job with progress.

import { isAbort } from '../api.js';
import { JobRunner, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import { relativeName, requiredSignals, signalChoices, timeFigure } from '../figures/timeseries.js';
import { canonicalUnit, displayUnit, signalLabel } from '../units.js';
import { DatasetPicker, debouncedCompute, reattachRunning, scaffold, speedsText } from './common.js';
import { columnIn, engineeringUnit, roleColumn } from '../datasetPicker.js';

export const TIME_OPTIONS = {
  signals: { type: 'strs', default: [] },
  duration: { type: 'num', default: 0.5 },
  step: { type: 'num', default: 0.0005 },
  method: { type: 'str', default: 'auto' },
  dataset: { type: 'str', default: '' },
  column: { type: 'str', default: '' },
  test: { type: 'str', default: '' },
};

const SYNC_MAX_DURATION = 5;
const SYNC_MAX_SAMPLES = 20000;

// the plot's panel of a measured column: by the role mapped at upload, else by its unit
function measuredGroup(dataset, column, unit) {
  const role = Object.entries(dataset.channels || {}).find(([, c]) => c === column)?.[0];
  if (role === 'speed' || role === 'torque' || role === 'angle') return role;
  let u;
  try { u = engineeringUnit(unit, null, column).unit; } catch { u = canonicalUnit(unit); }
  if (u === 'rpm' || u === 'rad/s') return 'speed';
  if (u === 'N·m') return 'torque';
  if (u === '°' || u === 'rad') return 'angle';
  return 'measured';
}

/**
 * A measured column against time for the time plot: the time role mapped at upload (s; ms converted), the
 * value in the unit the simulated signals of its quantity are drawn in (speeds rpm, angles °, torques N·m;
 * the units switch converts from there); another unit is drawn as given.
 */
export function measuredSignal(dataset, data, column, name) {
  const cols = Object.keys(data);
  const tcol = roleColumn(dataset, 'time', cols, /^(t|time|zeit)(_?s)?$/i);
  if (!tcol) throw new Error(`needs a time column (map the time role at upload); the dataset has ${cols.join(', ')}`);
  const unit = (dataset.units || {})[column] || '';
  const group = measuredGroup(dataset, column, unit);
  const expect = { speed: 'rpm', angle: '°', torque: 'N·m' }[group];
  let values;
  let du = unit;
  if (expect) { values = columnIn(dataset, data, column, expect); du = expect; } else {
    const d = displayUnit(unit);
    values = data[column].map((x) => (x === null ? null : x * d.factor)); du = d.unit;
  }
  engineeringUnit((dataset.units || {})[tcol], 's', tcol);
  return { name: `${name} ${column}`, time_s: columnIn(dataset, data, tcol, 's'), values, unit: du, group };
}

export function mountTimeView(root, ctx) {
  const v = scaffold(root, ctx, 'time', { title: 'Time simulation', help: 'Signals of the model in time. Speeds in rpm, angles in degrees (deviation from the mean rotation), torques in N·m.' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Time histories', exportName: () => exportName('time', ctx.presetName(), '').replace(/\.$/, ''), height: 470, cls: 'plot-time' });
  const job = new JobRunner(ctx.api, { label: 'simulation' });
  const stats = h('div.stats.muted', { 'aria-live': 'polite' });
  const picker = h('div.signal-picker', { role: 'group', 'aria-label': 'signals to plot' });
  const relA = h('select.input', { 'aria-label': 'relative angle: first inertia' });
  const relB = h('select.input', { 'aria-label': 'relative angle: second inertia' });
  const chips = h('div.chips');
  let info = null;
  let sim = null;
  let measured = [];
  let stale = true;
  let infoFor = null;

  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start(true) }, 'Run');
  const mode = h('span.muted.run-mode');
  v.controls.append(
    numberField({ label: 'duration', unit: 's', field: 'duration_s', value: o.duration, min: 0.001, onChange: (x) => { v.setOpt('duration', x); updateMode(); start(false); } }),
    numberField({ label: 'output step', unit: 's', field: 'output_step_s', value: o.step, min: 1e-6, onChange: (x) => { v.setOpt('step', x); updateMode(); start(false); } }),
    selectField({ label: 'integrator', field: 'method', value: o.method, choices: [['auto', 'auto'], ['dopri5', 'DOPRI5 (explicit)'], ['rodas4', 'RODAS4 (stiff)']], onChange: (x) => { v.setOpt('method', x); start(false); } }),
    h('div.field', {}, h('span.field-label', {}, ' '), h('div.btn-row', {}, runBtn, mode)),
  );
  const measuredPicker = new DatasetPicker(ctx, { kinds: ['time_series', 'torsion_rig', 'order_tracks'], defaultKind: 'time_series', label: 'measured signals (overlay)', selected: o.dataset, test: o.test,
    onSelect: (d) => v.setOpt('dataset', d ? d.id : ''), onTest: (t) => v.setOpt('test', t), onData: (c) => showMeasured(c) });
  const columnSel = h('select.input', { 'aria-label': 'measured column to overlay' });
  columnSel.addEventListener('change', () => { v.setOpt('column', columnSel.value); showMeasured(measuredPicker.chosen()); });
  const addRel = h('button.btn.btn-small', { type: 'button', onclick: () => {
    if (!relA.value || !relB.value || relA.value === relB.value) return;
    const n = relativeName(relA.value, relB.value);
    if (!o.signals.includes(n)) setSignals([...selection(), n]);
  } }, 'Add θ₁ − θ₂');
  const side = h('div.signal-side', {},
    h('h3.plot-title', { text: 'Signals' }), picker,
    h('div.rel-builder', {}, h('span.field-label', { text: 'relative angle' }), h('div.btn-row', {}, relA, h('span', { text: '−' }), relB, addRel)), chips,
    measuredPicker.el, h('div.field', {}, h('label.field-label', { text: 'measured column' }), columnSel));
  v.body.append(h('div.split', {}, h('div.split-main', {}, job.el, plot.el, stats), side));

  function selection() {
    if (o.signals.length) return o.signals;
    return (ctx.preset() && ctx.preset().signals) || [];
  }
  function setSignals(list) { v.setOpt('signals', list); renderPicker(); start(false); }

  function updateMode() {
    const n = Math.round(o.duration / o.step) + 1;
    const asJob = o.duration > SYNC_MAX_DURATION || n > SYNC_MAX_SAMPLES;
    mode.textContent = asJob ? 'long run: runs as a job (progress, cancel)' : 'recomputes on every change';
    return asJob;
  }

  function renderPicker() {
    clear(picker);
    const sel = selection();
    const groups = signalChoices(info || { signals: (ctx.preset() && ctx.preset().signals) || [] });
    for (const [q, names] of Object.entries(groups)) {
      const items = names.map((n) => {
        const cb = h('input', { type: 'checkbox', value: n, checked: sel.includes(n), dataset: { signal: n } });
        cb.addEventListener('change', () => setSignals(cb.checked ? [...selection(), n] : selection().filter((s) => s !== n)));
        return h('label.check', {}, cb, ` ${n}`);
      });
      picker.append(h('details.signal-group', { open: ['speed', 'torque'].includes(q) || names.some((n) => sel.includes(n)) }, h('summary', {}, q, h('span.muted', { text: ` (${names.length})` })), h('div.signal-list', {}, items)));
    }
    clear(chips);
    for (const s of sel.filter((x) => x.startsWith('rel:'))) {
      const [, a, b] = s.split(':');
      chips.append(h('span.chip', {}, `θ ${a} − θ ${b}`, h('button.btn-icon', { type: 'button', 'aria-label': `remove θ ${a} − θ ${b}`, onclick: () => setSignals(selection().filter((x) => x !== s)) }, '×')));
    }
    const nodes = (info && info.nodes) || [];
    for (const s of [relA, relB]) {
      const keep = s.value;
      clear(s);
      nodes.forEach((n, i) => s.append(h('option', { value: n, selected: keep ? keep === n : i === (s === relA ? nodes.length - 1 : 0) }, n)));
    }
  }

  async function loadInfo() {
    const name = ctx.presetName();
    if (infoFor === name) return;
    infoFor = name;
    try { info = await ctx.api.signals(name); } catch { info = null; }
    renderPicker();
  }

  function showMeasured(c) {
    clear(columnSel);
    measured = [];
    if (c) {
      try {
        const cols = Object.keys(c.data);
        const tcol = roleColumn(c.dataset, 'time', cols, /^(t|time|zeit)(_?s)?$/i);
        const choices = cols.filter((x) => x !== tcol && x !== c.testColumn && (c.dataset.units || {})[x] !== 'label');
        // the mapped signal roles first: what the engineer said the file holds
        const mapped = ['speed', 'torque', 'angle'].map((r) => (c.dataset.channels || {})[r]).filter((x) => choices.includes(x));
        for (const x of choices) columnSel.append(h('option', { value: x, selected: x === o.column }, x));
        const col = choices.includes(o.column) ? o.column : mapped[0] || choices[0];
        if (!col) throw new Error('needs a value column besides time');
        columnSel.value = col;
        measured = [measuredSignal(c.dataset, c.data, col, c.name)];
        v.box.clear();
      } catch (err) {
        v.box.show(`measured data ${c.dataset.name}: ${err.message}`);
      }
    }
    draw();
  }

  function draw() { plot.render(timeFigure(sim, selection(), { measured })); }

  // the simulation is the model as the panel sets it: its speed, torques and loads; nothing is replaced
  function operatingPoint() {
    const sp = ctx.value('speed');
    v.setOperatingPoint(`Simulation of the model as the panel sets it${Number.isFinite(sp) ? `, at the panel's speed ${speedsText([sp])}` : ''}, with its own torques and loads: every parameter is used.`);
  }

  function body() {
    return { model: ctx.model(), duration_s: o.duration, output_step_s: o.step, signals: requiredSignals(selection()), method: o.method };
  }

  async function compute() {
    operatingPoint();
    if (updateMode()) return; // long runs start from the Run button only
    plot.setBusy(true);
    try {
      const b = body();
      const onProgress = (p, m) => plot.showNote(`${Math.round((p || 0) * 100)} %${m ? ` — ${m}` : ''}`, 'info');
      const res = await v.slot.run((signal) => ctx.api.simulate(b, { signal, onProgress }));
      sim = res;
      stale = false;
      v.ok();
      await plot.render(timeFigure(sim, selection(), { measured }));
      showStats(res);
      plot.setBusy(false);
    } catch (err) {
      if (isAbort(err)) return;
      plot.setBusy(false);
      v.fail(err, 'Time simulation');
    }
  }
  const run = debouncedCompute(compute);

  function showStats(res) {
    const s = res.stats || {};
    stats.textContent = `${res.model || ''} · ${s.method || ''} · ${s.steps ?? '?'} steps, ${s.rejected ?? 0} rejected, ${s.impacts ?? 0} impacts · ${s.wall_time_s !== undefined ? `${(s.wall_time_s * 1000).toFixed(0)} ms` : ''} · ${(res.time_s || []).length} samples`;
  }

  async function start(explicit) {
    if (!updateMode()) { run(); if (explicit) run.flush(); return; }
    if (!explicit) { stale = true; return; }
    v.box.clear();
    try {
      const res = await job.run('simulate', body());
      if (res) { sim = res; stale = false; v.ok(); draw(); showStats(res); } else { v.box.show('simulation cancelled', 'info'); }
    } catch (err) {
      v.fail(err, 'Long simulations (job kind "simulate")');
    }
  }

  updateMode();
  renderPicker();
  draw();
  let reattachTried = false;
  return {
    activate() {
      operatingPoint();
      // after a reload: a long run of this case still running on the server is followed again
      if (!reattachTried && updateMode()) { reattachTried = true; reattachRunning(ctx, 'simulate', body(), () => start(true)); }
      loadInfo();
      measuredPicker.refresh().then(() => { if (o.dataset && !measuredPicker.chosen()) measuredPicker.load(); });
      if (stale) start(false);
      run.flush();
    },
    modelChanged(active, presetChanged) {
      stale = true;
      if (active) operatingPoint();
      if (presetChanged) { v.setOpt('signals', []); infoFor = null; sim = null; if (active) loadInfo(); }
      if (active) start(false);
    },
    labelOf: signalLabel,
  };
}
