// Engine start / stop through the DMF resonance (job kind `engine-start`): choose start or
// stop, the starter and fuel of the case, run; speeds and the DMF twist against time with the resonance
// crossing marked, and the load case's figures (peak twist, block impacts, crossing speed).

import { JobRunner, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import { engineStartFigure, engineStartRequest, engineStartSummary } from '../figures/engineStart.js';
import { formatNumber } from '../units.js';
import { parametersIn, reattachRunning, scaffold, speedsText } from './common.js';

export const START_PRESETS = ['arc-spring-5-mass', 'driveline-4cyl'];

/**
 * driveline-4cyl parameters the start/stop model does not contain (analyses/engine_start.py start_model):
 * with the gearbox in neutral it keeps primary, secondary, absorber, clutch and input gear — the gear
 * mesh, final drive, driveshafts and rig (with their inertias, lashes and the brake's speed control) go;
 * the engine is rebuilt as a starting engine, so throttle, misfire and the IMEP factors of the preset
 * give way to the view's misfire and fuel settings (full_load_imep and engine_friction stay in).
 */
const DRIVELINE_NOT_IN_START = ['throttle', 'misfire', 'imep_factor_1', 'imep_factor_2', 'imep_factor_3', 'imep_factor_4',
  'ratio_gear', 'k_mesh', 'lash_gear', 'J_output', 'ratio_final', 'k_final', 'lash_final', 'sharpness', 'J_ring',
  'k_ds_left', 'k_ds_right', 'c_shaft', 'J_rig', 'kp_brake', 'ki_brake'];

/**
 * Parameters an engine start/stop of `preset` cannot depend on: the model runs from rest (speed 0) with
 * the starting engine as its only torque (start_model: speed=0.0, the preset's torques dropped), so the
 * 'excitation' group goes for every preset, and for driveline-4cyl the parts left out in neutral.
 */
export function startIgnores(preset) {
  if (!preset || !START_PRESETS.includes(preset.name)) return new Set();
  const names = new Set(preset.parameters.filter((q) => q.group === 'excitation').map((q) => q.name));
  if (preset.name === 'driveline-4cyl') for (const n of DRIVELINE_NOT_IN_START) if (preset.parameters.some((q) => q.name === n)) names.add(n);
  return names;
}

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
  const set = (k) => (x) => { v.setOpt(k, x); operatingPoint(); };
  const operatingPoint = () => v.setOperatingPoint(o.case === 'stop'
    ? `Engine stop: fuel cut at ${speedsText([o.idle])} idle, coasting to rest, gearbox in neutral (this view's case): the panel's speed and applied torques are not used.`
    : `Engine start from rest: starter ${formatNumber(o.starter, 4)} N·m, firing up to ${speedsText([o.idle])} idle, gearbox in neutral (this view's case): the panel's speed and applied torques are not used.`);
  operatingPoint();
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
  let reattachTried = false;
  return {
    availability,
    activate() {
      availability();
      operatingPoint();
      if (!reattachTried && supported()) { reattachTried = true; reattachRunning(ctx, 'engine-start', engineStartRequest(ctx.model(), o), start); }
    },
    modelChanged: () => supported(),
    ignores: () => startIgnores(ctx.preset()),
  };
}
