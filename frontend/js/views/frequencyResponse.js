// Nonlinear frequency response (job kind `frequency-response`): periodic solutions of a smooth model by
// harmonic balance, continued through folds by pseudo-arclength in the excitation frequency, the speed
// of an order-excited model, or a preset parameter at a fixed frequency; stability of each point by
// Hill's method (docs/continuation.md). The plot draws the branch (stable solid, unstable dashed), the
// folds, the jumps of an up- and a down-sweep, and the coexisting solutions at a chosen abscissa.

import { DataTable, JobRunner, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { abscissaOf, amplitudeUnit, coexistingLoopsFigure, coexistingSolutions, foldRows, frequencyResponseFigure } from '../figures/frequencyResponse.js';
import { formatNumber, preferredUnit, signalLabel } from '../units.js';
import { scaffold } from './common.js';

export const FREQUENCY_RESPONSE_OPTIONS = {
  signal: { type: 'str', default: 'rotor.angle' },
  range: { type: 'str', default: 'frequency' },   // frequency | speed | parameter
  fmin: { type: 'num', default: 25 },
  fmax: { type: 'num', default: 45 },
  smin: { type: 'num', default: 300 },
  smax: { type: 'num', default: 700 },
  order: { type: 'num', default: 2 },
  parameter: { type: 'str', default: 'F' },
  pmin: { type: 'num', default: 0.1 },
  pmax: { type: 'num', default: 1 },
  pfreq: { type: 'num', default: 36 },
  harmonics: { type: 'num', default: 5 },
  points: { type: 'num', default: 200 },
  p2: { type: 'str', default: 'off' },            // period-2 branches at period doublings: off | on
  at: { type: 'num', default: 0 },                // abscissa of the coexisting solutions shown (0: none)
  la: { type: 'num', default: 5 },                // coexisting rig loops: twist amplitude [°]
  lf: { type: 'num', default: 20 },               // … rig frequency [Hz]
  ls: { type: 'num', default: 0 },                // … DMF speed [rpm]
};

/**
 * Request body of a frequency-response job. A speed range [rpm] of an order-excited model is sent as
 * the excitation-frequency range f = order · n / 60 [Hz] the job sweeps (the job continues in speed).
 */
export function frequencyResponseRequest(model, o) {
  const body = { model, signal: o.signal, continuation: true, n_harmonics: Math.round(o.harmonics), max_points: Math.round(o.points) };
  if (o.p2 === 'on') body.period_two = true;
  if (o.range === 'parameter') return { ...body, parameter: o.parameter, from_value: o.pmin, to_value: o.pmax, frequency_Hz: o.pfreq };
  if (o.range === 'speed') return { ...body, from_Hz: (o.order * o.smin) / 60, to_Hz: (o.order * o.smax) / 60 };
  return { ...body, from_Hz: o.fmin, to_Hz: o.fmax };
}

/** A server refusal in the engineer's words: which elements harmonic balance cannot follow, and what to use. */
export function refusalInWords(detail) {
  const text = String(detail || '');
  const m = /needs a smooth model; not supported:\s*([^—]*)/.exec(text);
  if (!m) return null;
  const parts = m[1].trim().replace(/[;,]\s*$/, '');
  const kinds = [];
  if (/Friction|LuGre|Jenkins/i.test(parts)) kinds.push('friction');
  if (/Contact|Stop|Backlash|Impact/i.test(parts)) kinds.push('impacts');
  if (/Pendulum/i.test(parts)) kinds.push('centrifugal pendulums');
  const what = kinds.length ? kinds.join('/') : 'nonsmooth elements';
  return `This preset has ${what} (${parts}): harmonic balance cannot follow it. Use "Find coexisting loops" below `
    + '(the torsion rig, many starts integrated to their steady loops), the Hysteresis or Dynamic stiffness view, or the command '
    + '`dmflab coexisting` for this preset; or choose a smooth preset such as duffing for the frequency response.';
}

export function mountFrequencyResponseView(root, ctx) {
  const v = scaffold(root, ctx, 'frequency-response', {
    title: 'Nonlinear frequency response',
    help: 'Harmonic balance continued through folds (pseudo-arclength); stability of every point by Hill\'s method. Stable solid, unstable dashed; the green arrows are the jumps of a slow up-sweep and down-sweep. Click the plot (or type an abscissa) for every solution there. Smooth models only (duffing).',
  });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Amplitude against frequency', exportName: () => exportName('frequency-response', ctx.presetName(), '').replace(/\.$/, ''), height: 480, cls: 'plot-frequency-response' });
  const job = new JobRunner(ctx.api, { label: 'frequency response' });
  const folds = new DataTable({ caption: 'Folds', exportName: () => exportName('frequency-response-folds', ctx.presetName(), '').replace(/\.$/, '') });
  const sols = new DataTable({ caption: 'Solutions at the chosen point', exportName: () => exportName('frequency-response-solutions', ctx.presetName(), '').replace(/\.$/, '') });
  const solNote = h('p.muted.fr-solutions-note', { 'aria-live': 'polite' });
  const outdated = h('div.message.message-info', { hidden: true }, 'The model changed since this response: run it again to update.');
  const notes = h('p.muted.fr-notes');
  let result = null;
  let resultFor = null;
  let running = false;
  const set = (k) => (x) => v.setOpt(k, x);

  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run continuation');
  const signalSel = selectField({ label: 'signal', field: 'signal', value: o.signal, choices: [[o.signal, o.signal]], onChange: set('signal') });
  const rangeSel = selectField({ label: 'continue in', field: 'range', value: o.range,
    choices: [['frequency', 'excitation frequency'], ['speed', 'speed (order-excited model)'], ['parameter', 'a model parameter at fixed frequency']],
    onChange: (x) => { v.setOpt('range', x); showRange(); } });
  const freqFields = [
    numberField({ label: 'from', unit: 'Hz', field: 'from_Hz', value: o.fmin, min: 0.001, onChange: set('fmin') }),
    numberField({ label: 'to', unit: 'Hz', field: 'to_Hz', value: o.fmax, min: 0.001, onChange: set('fmax') }),
  ];
  const speedFields = [
    numberField({ label: 'from', unit: 'rpm', field: 'from_rpm', value: o.smin, min: 1, onChange: set('smin') }),
    numberField({ label: 'to', unit: 'rpm', field: 'to_rpm', value: o.smax, min: 1, onChange: set('smax') }),
    numberField({ label: 'lowest excitation order', field: 'order', value: o.order, min: 0.5, help: 'frequency = order × speed (the model\'s own lowest order)', onChange: set('order') }),
  ];
  const paramSel = selectField({ label: 'parameter', field: 'parameter', value: o.parameter, choices: [[o.parameter, o.parameter]], onChange: (x) => { v.setOpt('parameter', x); paramUnits(); } });
  const pminField = numberField({ label: 'from', field: 'from_value', value: o.pmin, onChange: set('pmin') });
  const pmaxField = numberField({ label: 'to', field: 'to_value', value: o.pmax, onChange: set('pmax') });
  const paramFields = [paramSel, pminField, pmaxField,
    numberField({ label: 'at frequency', unit: 'Hz', field: 'frequency_Hz', value: o.pfreq, min: 0.001, onChange: set('pfreq') })];
  v.controls.append(
    signalSel, rangeSel, ...freqFields, ...speedFields, ...paramFields,
    numberField({ label: 'harmonics', field: 'n_harmonics', value: o.harmonics, min: 1, max: 15, step: 1, onChange: set('harmonics') }),
    numberField({ label: 'max points', field: 'max_points', value: o.points, min: 2, max: 1000, step: 1, onChange: set('points') }),
    selectField({ label: 'period-2 branches', field: 'period_two', value: o.p2,
      choices: [['off', 'no'], ['on', 'from period doublings']], onChange: set('p2'),
      help: 'at every period doubling on the branch, also follow the period-2 branch born there (its amplitude: the ω/2 component)' }),
    h('div.field', {}, h('span.field-label', {}, ' '), runBtn),
  );
  const atField = numberField({ label: 'solutions at', field: 'at', value: o.at || '', min: 0, help: 'or click the plot', onChange: (x) => { v.setOpt('at', x); draw(); } });
  v.body.append(job.el, outdated, plot.el, notes, h('div.view-controls.fr-at', {}, atField), solNote, sols.el, folds.el);

  // ----- coexisting loops on the torsion rig (friction DMF presets): the multi-start search of
  // docs/coexisting-solutions.md, integration + shooting from many starts, every distinct loop kept
  const loopJob = new JobRunner(ctx.api, { label: 'coexisting loops' });
  const loopPlot = new PlotPanel({ title: 'Coexisting rig loops', exportName: () => exportName('coexisting-loops', ctx.presetName(), '').replace(/\.$/, ''), height: 420, cls: 'plot-coexisting-loops' });
  const loopNote = h('p.muted.fr-loops-note', { 'aria-live': 'polite' });
  let loopsRunning = false;
  const loopBtn = h('button.btn', { type: 'button', onclick: () => startLoops() }, 'Find coexisting loops');
  const loopSection = h('section.fr-loops', { 'aria-label': 'coexisting rig loops' },
    h('h3.plot-title', { text: 'Coexisting loops on the torsion rig (multi-start search)' }),
    h('p.view-help', { text: 'For presets with friction, free angle or stops, where harmonic balance cannot follow: the rig drives one side at ±amplitude, holds the other; many starts (rest, linear, across the free angle, sliding) are integrated to their steady loops and every distinct loop is shown with its Floquet stability.' }),
    h('div.view-controls', {},
      numberField({ label: 'amplitude', unit: '°', field: 'loop_amplitude_deg', value: o.la, min: 0.01, max: 90, onChange: set('la') }),
      numberField({ label: 'frequency', unit: 'Hz', field: 'loop_frequency_Hz', value: o.lf, min: 0.05, max: 200, onChange: set('lf') }),
      numberField({ label: 'speed', unit: 'rpm', field: 'loop_speed_rpm', value: o.ls, min: 0, max: 10000, onChange: set('ls') }),
      h('div.field', {}, h('span.field-label', {}, ' '), loopBtn)),
    loopJob.el, loopNote, loopPlot.el);
  v.body.append(loopSection);

  function rigShown() {
    const p = ctx.preset();
    loopSection.hidden = !(p && p.rig);
  }

  async function startLoops() {
    if (loopsRunning) return;
    loopsRunning = true;
    loopBtn.disabled = true;
    v.box.clear();
    try {
      const res = await loopJob.run('coexisting-loops', { model: ctx.model(), amplitude_deg: o.la, frequency_Hz: o.lf, speed_rpm: o.ls });
      if (!res) { v.box.show('coexisting-loop search cancelled', 'info'); return; }
      const n = res.loops.length;
      const family = res.loops.some((lp) => lp.neutral > 0);
      loopNote.textContent = `${n} distinct steady loop${n === 1 ? '' : 's'} at ±${formatNumber(res.amplitude_deg, 4)}°, ${formatNumber(res.frequency_Hz, 4)} Hz`
        + (n > 1 ? ': the loop a single sweep or the Hysteresis view shows depends on where it starts.' : '.')
        + (family ? ' Loops with neutral multipliers belong to a continuous family (e.g. springs that stick anywhere in the free angle): the ones shown are the members the starts reached.' : '');
      await loopPlot.render(coexistingLoopsFigure(res));
    } catch (err) {
      v.fail(err, 'Coexisting loops (job kind "coexisting-loops")');
    } finally {
      loopsRunning = false;
      loopBtn.disabled = false;
    }
  }
  loopPlot.render(coexistingLoopsFigure(null));

  function showRange() {
    for (const f of freqFields) f.hidden = o.range !== 'frequency';
    for (const f of speedFields) f.hidden = o.range !== 'speed';
    for (const f of paramFields) f.hidden = o.range !== 'parameter';
  }

  function paramUnits() {
    const p = (ctx.preset()?.parameters || []).find((q) => q.name === o.parameter);
    for (const w of [pminField, pmaxField]) { const u = w.querySelector('.field-label .unit') || h('span.unit'); u.textContent = p && p.unit ? ` [${p.unit}]` : ''; w.querySelector('.field-label').append(u); }
  }

  function setChoices(wrap, choices, current, key) {
    const sel = wrap.input;
    sel.replaceChildren(...choices.map(([val, text]) => h('option', { value: val, selected: val === current }, text)));
    if (!choices.some(([val]) => val === current) && choices.length) { sel.value = choices[0][0]; v.setOpt(key, choices[0][0]); }
  }

  function presetChoices() {
    const p = ctx.preset();
    if (!p) return;
    setChoices(signalSel, (p.signals || []).map((s) => [s, `${s} (${signalLabel(s)})`]), o.signal, 'signal');
    // the excitation frequency is the continuation variable of the frequency range, not a parameter here
    const params = (p.parameters || []).filter((q) => q.name !== 'frequency');
    const before = o.parameter;
    setChoices(paramSel, params.map((q) => [q.name, `${q.name}${q.unit ? ` [${q.unit}]` : ''}${q.description ? ` — ${q.description}` : ''}`]), o.parameter, 'parameter');
    if (before !== o.parameter) {
      // a parameter of another preset: its default range around the preset's value
      const q = params.find((x) => x.name === o.parameter);
      if (q && Number.isFinite(q.value)) { v.setOpt('pmin', q.value * 0.5); v.setOpt('pmax', q.value * 1.5); pminField.setValue(o.pmin); pmaxField.setValue(o.pmax); }
    }
    paramUnits();
  }

  function ab() { return result ? abscissaOf(result) : abscissaOf({ parameter: o.range === 'parameter' ? o.parameter : o.range }); }

  function draw() {
    const at = Number.isFinite(o.at) && o.at > 0 ? o.at : null;
    const drawn = plot.render(frequencyResponseFigure(result, { selected: result ? at : null })).then(hookClick);
    const a = ab();
    const yUnit = amplitudeUnit(result ? result.signal : o.signal);
    const cols = [{ key: 'branch', label: 'branch' }, { key: 'x', label: a.label, unit: a.unit }, { key: 'amplitude', label: 'amplitude', unit: yUnit }];
    folds.render(cols, result ? foldRows(result) : []);
    if (result && at !== null) {
      const list = coexistingSolutions(result, at);
      sols.render([...cols, { key: 'stability', label: 'stability' }], list.map((s) => ({ ...s, stability: s.stable ? 'stable' : 'unstable' })));
      const c = preferredUnit(a.unit);
      solNote.textContent = `${list.length} solution${list.length === 1 ? '' : 's'} on the continued branch at ${formatNumber(at * c.factor, 5)} ${c.unit} `
        + `(${list.filter((s) => s.stable).length} stable). These are the branch's points there (interpolated between continuation points); `
        + 'a solution on a branch the continuation did not reach is not found this way — for friction or impacts use the multi-start search ("Find coexisting loops" on a rig preset, or `dmflab coexisting`).';
    } else {
      sols.render([...cols, { key: 'stability', label: 'stability' }], []);
      solNote.textContent = result ? 'Click the plot (or type an abscissa) to list every solution there.' : '';
    }
    notes.textContent = result && (result.notes || []).length ? result.notes.join(' · ') : '';
    return drawn;
  }

  function hookClick() {
    const gd = plot.plot;
    if (gd.__frClick || typeof gd.on !== 'function') return;
    gd.__frClick = true;
    gd.on('plotly_click', (ev) => {
      const pt = ev && ev.points && ev.points[0];
      if (!pt || !Number.isFinite(pt.x) || !result) return;
      // the plot shows the abscissa in the units switch's unit: back to the result's own
      const x = pt.x / preferredUnit(ab().unit).factor;
      v.setOpt('at', x);
      atField.setValue(x);
      draw();
    });
  }

  async function start() {
    // one job per click: a second click (a double click) while one runs starts nothing
    if (running) return;
    running = true;
    runBtn.disabled = true;
    v.box.clear();
    outdated.hidden = true;
    const key = JSON.stringify(ctx.model());
    try {
      const res = await job.run('frequency-response', frequencyResponseRequest(ctx.model(), o));
      if (res) {
        result = res;
        resultFor = key;
        v.ok();
        await draw();
      } else v.box.show('frequency response cancelled', 'info');
    } catch (err) {
      const words = refusalInWords(err && (err.detail || err.message));
      if (words) v.box.show(words, 'warning');
      else v.fail(err, 'Nonlinear frequency response (job kind "frequency-response")');
    } finally {
      running = false;
      runBtn.disabled = false;
    }
  }

  showRange();
  draw();
  const availability = () => { if (ctx.jobKindMissing('frequency-response')) v.unavailable('Nonlinear frequency response (job kind "frequency-response")'); };
  return {
    availability,
    activate() { presetChoices(); rigShown(); availability(); plot.refresh(); },
    modelChanged(_active, presetChanged) {
      if (presetChanged) { presetChoices(); rigShown(); }
      outdated.hidden = !(resultFor && resultFor !== JSON.stringify(ctx.model()));
    },
  };
}
