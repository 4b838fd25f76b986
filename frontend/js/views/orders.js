// Order tracks against engine speed (job kind `order-track`: several orders, signals and loads), the
// same orders of a simulated slow run-up analysed in the angle domain (job kind `run-up`, 003: 14 rpm/s)
// overlaid on them, and the Campbell diagram (POST /api/campbell, recomputed as the model changes).

import { isAbort } from '../api.js';
import { JobRunner, numberField, numberListField, optionField, PlotPanel, selectField, setFieldError } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { campbellFigure, normalizeCampbell, normalizeOrderTracks, orderTrackFigure } from '../figures/orders.js';
import { frequencyGrid } from '../figures/stiffness.js';
import { emptyFigure } from '../figures/common.js';
import { DatasetPicker, debouncedCompute, scaffold, speedsText } from './common.js';
import { engineeringUnit, measuredOrderTracks, roleColumn, runUpOrders } from '../datasetPicker.js';
import { campbellSteadyNote, FRICTION_CHOICES, FRICTION_HELP, frictionRequest } from './modes.js';

const emptyFigureFor = (x, y = 'order amplitude') => emptyFigure('', { x, y });

export const ORDER_OPTIONS = {
  nmin: { type: 'num', default: 800 },
  nmax: { type: 'num', default: 6000 },
  points: { type: 'num', default: 24 },
  orders: { type: 'nums', default: [1, 2, 4] },
  signals: { type: 'strs', default: ['secondary.speed'] },
  loads: { type: 'nums', default: [] },
  loadParam: { type: 'str', default: '' },
  logY: { type: 'str', default: 'auto' },
  upFrom: { type: 'num', default: 800 },
  upTo: { type: 'num', default: 6000 },
  upRate: { type: 'num', default: 14 },
  upRevs: { type: 'num', default: 8 },
  // the Campbell diagram's linearisation: sliding by default, so the arc-spring DMF mode is on it
  friction: { type: 'str', default: 'sliding' },
  amplitude: { type: 'num', default: 10 },
  dataset: { type: 'str', default: '' },
  test: { type: 'str', default: '' },
};

/** The server's bound of a run-up job: at most this much simulated time [s]. */
export const RUN_UP_MAX_S = 600;

/** The server's synchronous limit of POST /api/campbell (docs/api.md). */
export const CAMPBELL_MAX_SPEEDS = 60;

export function orderTrackRequest(model, o) {
  const body = { model, speeds_rpm: frequencyGrid(o.nmin, o.nmax, o.points, false), orders: o.orders, signals: o.signals };
  if (o.loads.length) {
    // one track set per value of the load parameter (its own unit); the server's default is the
    // preset's mean-torque parameter (e.g. T_mean)
    body.loads = o.loads;
    if (o.loadParam) body.load_parameter = o.loadParam;
  }
  return body;
}

/** Request body of a run-up job (the stepped tracks' orders and signals). */
export function runUpRequest(model, o) {
  return { model, from_rpm: o.upFrom, to_rpm: o.upTo, rate_rpm_per_s: o.upRate, window_revs: o.upRevs, orders: o.orders, signals: o.signals };
}

/** Client-side check of a run-up's options: {field: rule} of the fields in error (empty when fine). */
export function runUpErrors(o) {
  const out = {};
  if (!(o.upTo > o.upFrom)) out.to_rpm = 'must be above the start speed';
  else if (o.upRate > 0 && (o.upTo - o.upFrom) / o.upRate > RUN_UP_MAX_S) {
    out.rate_rpm_per_s = `the run-up would last ${Math.round((o.upTo - o.upFrom) / o.upRate)} s simulated; at most ${RUN_UP_MAX_S} s: raise the rate to ≥ ${Math.ceil((o.upTo - o.upFrom) / RUN_UP_MAX_S)} rpm/s`;
  }
  return out;
}

export function campbellRequest(model, o) {
  const n = Math.min(Math.max(o.points, 24), CAMPBELL_MAX_SPEEDS);
  return { model, speeds_rpm: frequencyGrid(o.nmin, o.nmax, n, false), orders: o.orders, ...frictionRequest(o) };
}

export function mountOrdersView(root, ctx) {
  const v = scaffold(root, ctx, 'orders', { title: 'Order tracks & Campbell diagram', help: 'Engine orders of the chosen signals across a speed range, and the natural frequencies against speed with the order lines.' });
  const o = v.opts;
  const tracksPlot = new PlotPanel({ title: 'Order tracks', exportName: () => exportName('orders', ctx.presetName(), '').replace(/\.$/, ''), height: 400 });
  const campbellPlot = new PlotPanel({ title: 'Campbell diagram', exportName: () => exportName('campbell', ctx.presetName(), '').replace(/\.$/, ''), height: 400 });
  const job = new JobRunner(ctx.api, { label: 'order track' });
  const upJob = new JobRunner(ctx.api, { label: 'run-up' });
  upJob.el.classList.add('job-run-up');
  // two progress bars: each says which job it follows
  job.el.prepend(h('span.job-label', { text: 'stepped' }));
  upJob.el.prepend(h('span.job-label', { text: 'run-up' }));
  const campbellNote = h('div.slot-campbell');
  let tracks = [];
  let upTracks = [];
  let campbell = null;
  let stale = true;
  const set = (k, recompute = true) => (x) => { v.setOpt(k, x); operatingPoint(); if ((k === 'orders' || k === 'upRevs') && picker.chosen()) showMeasured(picker.chosen()); if (recompute) { runCampbell(); runCampbell.flush(); } };
  v.controls.append(
    numberField({ label: 'from', unit: 'rpm', field: 'nmin', value: o.nmin, min: 0, onChange: set('nmin') }),
    numberField({ label: 'to', unit: 'rpm', field: 'nmax', value: o.nmax, min: 1, onChange: set('nmax') }),
    numberField({ label: 'speed points', field: 'speeds_rpm', value: o.points, min: 2, max: 200, step: 1, onChange: set('points') }),
    numberListField({ label: 'orders', field: 'orders', value: o.orders, max: 12, onChange: set('orders') }),
    optionField({ label: 'signals', field: 'signals', value: o.signals.join(', '), help: 'e.g. secondary.speed, S6.torque', parse: (s) => s.split(/[\s,]+/).filter(Boolean), onChange: set('signals', false) }),
    numberListField({ label: 'loads', field: 'loads', value: o.loads, help: 'optional: values of the load parameter, in its unit', onChange: set('loads', false) }),
    selectField({ label: 'amplitude axis', field: 'logY', value: o.logY, choices: [['auto', 'auto (log when > 2 decades)'], ['log', 'logarithmic'], ['linear', 'linear']], onChange: (x) => { v.setOpt('logY', x); drawTracks(); } }),
    optionField({ label: 'load parameter', field: 'load_parameter', value: o.loadParam, help: 'default: the preset\'s mean torque (e.g. T_mean)', parse: (x) => x.trim(), onChange: set('loadParam', false) }),
    h('div.field', {}, h('span.field-label', {}, ' '), h('button.btn.btn-primary', { type: 'button', onclick: () => startTracks() }, 'Run order track')),
  );
  const upFields = {
    from_rpm: numberField({ label: 'run-up from', unit: 'rpm', field: 'from_rpm', value: o.upFrom, min: 10, max: 10000, onChange: set('upFrom', false) }),
    to_rpm: numberField({ label: 'to', unit: 'rpm', field: 'to_rpm', value: o.upTo, min: 10, max: 10000, onChange: set('upTo', false) }),
    rate_rpm_per_s: numberField({ label: 'ramp', unit: 'rpm/s', field: 'rate_rpm_per_s', value: o.upRate, min: 0.01, max: 10000, help: '003: 14 rpm/s', onChange: set('upRate', false) }),
    window_revs: numberField({ label: 'window', unit: 'rev', field: 'window_revs', value: o.upRevs, min: 2, max: 64, step: 1, help: 'revolutions per analysis window', onChange: set('upRevs', false) }),
  };
  v.controls.append(h('div.control-group.run-up-controls', { role: 'group', 'aria-label': 'simulated run-up' },
    h('span.group-label', { text: 'simulated run-up, angle domain' }),
    ...Object.values(upFields),
    h('div.field', {}, h('span.field-label', {}, ' '), h('button.btn.btn-primary', { type: 'button', onclick: () => startRunUp() }, 'Run run-up'))));
  const campAmplitude = numberField({ label: 'twist amplitude', unit: '°', field: 'amplitude_deg', value: o.amplitude, min: 0.01, max: 180, help: 'across each friction/clearance element', onChange: (x) => { v.setOpt('amplitude', x); if (o.friction === 'equivalent') { runCampbell(); runCampbell.flush(); } } });
  const syncCampAmplitude = () => { campAmplitude.hidden = o.friction !== 'equivalent'; };
  syncCampAmplitude();
  v.controls.append(h('div.control-group.campbell-controls', { role: 'group', 'aria-label': 'Campbell diagram' },
    h('span.group-label', { text: 'Campbell diagram: modal frequency |λ|/2π' }),
    selectField({ label: 'friction', field: 'friction', value: o.friction, choices: FRICTION_CHOICES, help: FRICTION_HELP, onChange: (x) => { v.setOpt('friction', x); syncCampAmplitude(); runCampbell(); runCampbell.flush(); } }),
    campAmplitude));
  // measured order amplitudes against speed, two kinds of dataset:
  // - amplitudes as given: the speed role (rpm) and the other numeric columns, one track each;
  // - a measured run-up (a time role mapped besides speed): its orders computed here by the server's
  //   run-up method (angle domain, this view's orders and window; datasetPicker.js runUpOrders).
  // Each is drawn in the panel of its unit (°, rpm, N·m), like the computed tracks.
  let measured = [];
  const measuredNote = h('p.muted.measured-note', { hidden: true, 'aria-live': 'polite' });
  const picker = new DatasetPicker(ctx, { kinds: ['order_tracks', 'time_series'], defaultKind: 'order_tracks', label: 'measured order tracks (overlay)', selected: o.dataset, test: o.test,
    maxRows: 400000, onSelect: (d) => v.setOpt('dataset', d ? d.id : ''), onTest: (t) => v.setOpt('test', t), onData: (c) => showMeasured(c) });
  v.controls.append(picker.el, measuredNote);
  function showMeasured(c) {
    measured = [];
    measuredNote.hidden = true;
    if (c) {
      try {
        const cols = Object.keys(c.data);
        const time = (c.dataset.channels || {}).time;
        if (time && cols.includes(time)) {
          const sc = roleColumn(c.dataset, 'speed', cols);
          if (!sc) throw new Error('a run-up needs its speed column mapped (the speed role)');
          const units = c.dataset.units || {};
          const conv = (col, expect) => { const k = engineeringUnit(units[col], expect, col); return c.data[col].map((x) => (x === null ? NaN : x * k.factor)); };
          const signals = {};
          for (const col of cols) {
            if (col === time || col === sc || col === c.testColumn || units[col] === 'label') continue;
            let u;
            try { u = engineeringUnit(units[col], null, col); } catch { u = { unit: units[col] || '', factor: 1 }; }
            signals[col] = { values: c.data[col].map((x) => (x === null ? NaN : x * u.factor)), unit: u.unit || units[col] || '' };
          }
          if (!Object.keys(signals).length) throw new Error('a run-up needs a signal column besides time and speed');
          const t0 = performance.now();
          measured = runUpOrders(conv(time, 's'), conv(sc, 'rpm'), signals, { orders: o.orders, windowRevs: o.upRevs }).map((t) => ({ ...t, name: `${c.name} ${t.column}` }));
          measuredNote.textContent = `measured: ${c.name} — orders ${o.orders.join(', ')} computed here from the measured run-up (angle domain, ${o.upRevs}-revolution windows, the run-up job's method) in ${Math.round(performance.now() - t0)} ms`;
        } else {
          measured = measuredOrderTracks(c.dataset, c.data).map((t) => ({ ...t, name: `${c.name} ${t.column}` }));
          measuredNote.textContent = `measured: ${c.name} — order amplitudes as given in the dataset's columns`;
        }
        measuredNote.hidden = false;
      } catch (err) { v.box.show(`measured data ${c.dataset.name}: ${err.message}`); }
    }
    drawTracks();
  }
  const outdated = h('div.message.message-info.tracks-outdated', { hidden: true }, 'The model changed since these tracks: run them again to update.');
  const resultFor = { stepped: null, runUp: null };
  const markOutdated = () => { const key = JSON.stringify(ctx.model()); outdated.hidden = !Object.values(resultFor).some((k) => k && k !== key); };
  v.body.append(job.el, upJob.el, outdated, h('div.plot-grid.two', {}, tracksPlot.el, h('div', {}, campbellNote, campbellPlot.el)));

  // the load parameter the tracks were computed for, named with its unit (throttle is a fraction, not N·m)
  const loadInfo = () => {
    const p = ctx.preset();
    const name = lastLoadParam || o.loadParam || (p && p.parameters.some((q) => q.name === 'T_mean') ? 'T_mean' : '');
    const q = p && p.parameters.find((x) => x.name === name);
    return name ? { name, unit: q ? q.unit : '' } : null;
  };
  let lastLoadParam = '';
  const drawTracks = () => tracksPlot.render(orderTrackFigure(tracks, { measured, runUp: upTracks, logY: o.logY || 'auto', load: loadInfo() }));

  async function startTracks() {
    v.box.clear();
    const key = JSON.stringify(ctx.model());
    try {
      const res = await job.run('order-track', orderTrackRequest(ctx.model(), o));
      if (res) lastLoadParam = res.load_parameter || o.loadParam || '';
      if (res) { tracks = normalizeOrderTracks(res); resultFor.stepped = key; markOutdated(); v.box.clear(); drawTracks(); } else v.box.show('order track cancelled', 'info');
    } catch (err) {
      if (err.notAvailable) { tracksPlot.render(emptyFigureFor('engine speed [rpm]')); tracksPlot.showNote('Order tracks are not available on this server (job kind "order-track").', 'warn'); } else v.fail(err);
    }
  }

  async function startRunUp() {
    v.box.clear();
    const bad = runUpErrors(o);
    for (const [k, w] of Object.entries(upFields)) setFieldError(w, bad[k] || '');
    if (Object.keys(bad).length) return;
    const key = JSON.stringify(ctx.model());
    try {
      const res = await upJob.run('run-up', runUpRequest(ctx.model(), o));
      if (res) { upTracks = normalizeOrderTracks(res); resultFor.runUp = key; markOutdated(); v.box.clear(); drawTracks(); } else v.box.show('run-up cancelled', 'info');
    } catch (err) {
      if (err.notAvailable) tracksPlot.showNote('Run-ups are not available on this server (job kind "run-up").', 'warn'); else v.fail(err);
    }
  }

  async function computeCampbell() {
    campbellPlot.setBusy(true);
    try {
      const body = campbellRequest(ctx.model(), o);
      const res = await v.slot.run((signal) => ctx.api.campbell(body, { signal }));
      campbell = normalizeCampbell(res, o.orders);
      stale = false;
      campbellPlot.showNote(campbellSteadyNote(res && res.steady_states));
      await campbellPlot.render(campbellFigure(campbell));
      campbellPlot.setBusy(false);
    } catch (err) {
      if (isAbort(err)) return;
      campbellPlot.setBusy(false);
      if (err.notAvailable) { stale = false; campbellPlot.render(emptyFigureFor('engine speed [rpm]', 'frequency [Hz]')); campbellPlot.showNote('The Campbell diagram is not available on this server.', 'warn'); } else campbellFailed(err);
    }
  }
  const runCampbell = debouncedCompute(computeCampbell);

  /** A Campbell failure that belongs to the preset, said in the engineer's terms with what to change. */
  function campbellFailed(err) {
    const text = `${err.detail || err.message || ''}`;
    if (/static equilibrium/i.test(text)) {
      stale = false;
      v.box.clear();
      campbellPlot.render(emptyFigureFor('engine speed [rpm]', 'frequency [Hz]'));
      // heavy-duty-rig: the equilibrium solver stalls at a few speeds of the grid (2400, 3333, 4267 rpm of 40
      // between 800 and 6000; residuals 0.004–1.5 N·m) — the free secondary on 3e9 N·m/rad contacts
      campbellPlot.showNote(`No Campbell diagram for ${ctx.presetName()}: every speed is linearised about the static equilibrium under the mean loads, and at one of these speeds the solver found none (${text.replace(/^.*?residual/i, 'residual')}). `
        + (/rig/.test(ctx.presetName() || '') ? 'On the rig model the secondary is free (the rig\'s zero-mean-torque tests) and rests on very stiff contacts: choose heavy-duty-sliding-shoe (the same DMF without the rig) for its Campbell diagram, or look at single speeds in the Modes view.'
          : 'Check the mean loads (T_mean, throttle) and the end stops, or change the speed range.'), 'warn');
      return;
    }
    if (err.status === 422 && /too-much-work/.test(err.type || '')) {
      v.box.clear();
      campbellPlot.showNote('The Campbell diagram asks for more than a quick answer allows on this server: lower "points" or narrow the speed range.', 'warn');
      return;
    }
    v.fail(err);
  }

  tracksPlot.render(orderTrackFigure([]));
  campbellPlot.render(campbellFigure(null));
  const availability = () => {
    if (ctx.jobKindMissing('order-track')) { tracksPlot.render(emptyFigureFor('engine speed [rpm]')); tracksPlot.showNote('Order tracks are not available on this server (job kind "order-track").', 'warn'); } else if (ctx.jobKindMissing('run-up')) tracksPlot.showNote('Run-ups are not available on this server (job kind "run-up").', 'warn');
  };
  const operatingPoint = () => v.setOperatingPoint(`Order tracks and Campbell diagram over ${speedsText([o.nmin, o.nmax]).replace(', ', ' … ')} (this view's speed range; the panel's speed is not used)${o.loads.length ? `, at ${o.loadParam || 'the load parameter'} = ${o.loads.join(', ')}` : ''}; every other parameter from the panel.`);
  return {
    availability,
    activate() {
      operatingPoint();
      picker.refresh().then(() => { if (o.dataset && !picker.chosen()) picker.load(); });
      availability();
      if (stale) { runCampbell(); runCampbell.flush(); }
    },
    modelChanged(active) { stale = true; markOutdated(); operatingPoint(); if (active) runCampbell(); },
    // tracks, run-up and Campbell each run over this view's own speeds: the panel's speed is not used
    ignores: () => new Set(['speed']),
  };
}
