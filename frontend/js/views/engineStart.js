// Engine start / stop through the DMF resonance (job kind `engine-start`): choose start or
// stop, the starter and fuel of the case, run; speeds and the DMF twist against time with the resonance
// crossing marked, and the load case's figures (peak twist, block impacts, crossing speed).

import { JobRunner, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import { engineStartFigure, engineStartRequest, engineStartSummary } from '../figures/engineStart.js';
import { scaffold } from './common.js';

export const START_PRESETS = ['arc-spring-5-mass', 'driveline-4cyl'];

export const START_OPTIONS = {
  case: { type: 'str', default: 'start' },
  starter: { type: 'num', default: 250 },
  fuel: { type: 'num', default: 0.35 },
  idle: { type: 'num', default: 800 },
  stop: { type: 'num', default: 60 },
  misfire: { type: 'str', default: 'none' },
};

export function mountEngineStartView(root, ctx) {
  const v = scaffold(root, ctx, 'start', { title: 'Engine start / stop', help: 'The classic DMF load case with the gearbox in neutral: the starter cranks the engine (compression of each cylinder, crank-slider kinematics), firing begins and an idle governor runs it up to idle; or the fuel is cut at idle and the engine coasts down against compression. The order-2 excitation crosses the DMF resonance on the way. Presets arc-spring-5-mass and driveline-4cyl.' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Speeds and DMF twist', exportName: () => exportName('engine-start', ctx.presetName(), o.case).replace(/\.$/, ''), height: 720, cls: 'plot-engine-start' });
  const job = new JobRunner(ctx.api, { label: 'engine start' });
  const summary = h('ul.stats.start-summary', { 'aria-live': 'polite' });
  const note = h('p.muted.start-note');
  const set = (k) => (x) => v.setOpt(k, x);
  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run');
  v.controls.append(
    selectField({ label: 'case', field: 'case', value: o.case, choices: [['start', 'start: cranking → idle'], ['stop', 'stop: fuel cut → rest']], onChange: set('case') }),
    numberField({ label: 'starter stall torque (crank)', unit: 'N·m', field: 'starter_stall_torque', value: o.starter, min: 0, help: 'plausible 150–400', onChange: set('starter') }),
    numberField({ label: 'start fuel limit', unit: '–', field: 'max_fuel', value: o.fuel, min: 0, max: 1, help: 'fraction of full-load fuel, plausible 0.2–0.6', onChange: set('fuel') }),
    numberField({ label: 'idle speed', unit: 'rpm', field: 'idle_rpm', value: o.idle, min: 200, help: 'plausible 700–850', onChange: set('idle') }),
    numberField({ label: 'block (end stop) angle', unit: '°', field: 'stop_angle_deg', value: o.stop, min: 1, help: 'plausible 40–75', onChange: set('stop') }),
    selectField({ label: 'misfiring cylinder', field: 'misfire', value: o.misfire, choices: [['none', 'none'], ['1', '1'], ['2', '2'], ['3', '3'], ['4', '4']], onChange: set('misfire') }),
    h('div.field', {}, h('span.field-label', {}, ' '), runBtn),
  );
  v.body.append(note, job.el, summary, plot.el);

  function supported() {
    const ok = START_PRESETS.includes(ctx.presetName());
    runBtn.disabled = !ok;
    note.textContent = ok ? '' : `The start/stop case is defined for ${START_PRESETS.join(' and ')}: choose one of them in the model panel.`;
    return ok;
  }

  async function start() {
    if (!supported()) return;
    v.box.clear();
    try {
      const res = await job.run('engine-start', engineStartRequest(ctx.model(), o));
      if (!res) { v.box.show('engine start cancelled', 'info'); return; }
      v.ok();
      await plot.render(engineStartFigure(res));
      clear(summary);
      for (const line of engineStartSummary(res)) summary.append(h('li', { text: line }));
    } catch (err) {
      v.fail(err, 'Engine start and stop (job kind "engine-start")');
    }
  }
  plot.render(engineStartFigure(null));
  const availability = () => { supported(); if (ctx.jobKindMissing('engine-start')) v.unavailable('Engine start and stop (job kind "engine-start")'); };
  return { availability, activate: availability, modelChanged: () => supported() };
}
