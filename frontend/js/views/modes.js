// Mode shapes (POST /api/modes): natural frequencies and shapes of the linearised model at a speed,
// recomputed as the sliders move. The friction state is a control: stuck, sliding (the default: with
// friction stuck the arc-spring DMF shows only its quasi-rigid mode, never the DMF resonance) or the
// equivalent linearisation at a twist amplitude (describing functions, issue 15).

import { isAbort } from '../api.js';
import { DataTable, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { MODE_COLUMNS, modeRows, modeShapeFigure, normalizeModes } from '../figures/modes.js';
import { debouncedCompute, scaffold } from './common.js';

export const MODE_OPTIONS = {
  speed: { type: 'num', default: 2000 },
  rigid: { type: 'bool', default: false },
  friction: { type: 'str', default: 'sliding' },
  amplitude: { type: 'num', default: 10 },
};

/** The friction states of POST /api/modes and /api/campbell, with what each means. */
export const FRICTION_CHOICES = [
  ['sliding', 'sliding (viscous part only)'],
  ['stuck', 'stuck (friction contacts locked)'],
  ['equivalent', 'equivalent at a twist amplitude'],
];
export const FRICTION_HELP = 'equivalent: each friction, contact, stop and backlash element by its describing function at the twist amplitude across it';

/** The friction part of a modes/Campbell request: friction, and amplitude_deg for 'equivalent'. */
export function frictionRequest(o) {
  const friction = FRICTION_CHOICES.some(([v]) => v === o.friction) ? o.friction : 'sliding';
  return friction === 'equivalent' ? { friction, amplitude_deg: o.amplitude } : { friction };
}

export function modesRequest(model, o) {
  return { model, speed_rpm: o.speed, ...frictionRequest(o) };
}

export function mountModesView(root, ctx) {
  const v = scaffold(root, ctx, 'modes', { title: 'Mode shapes', help: 'Linearised torsional modes about the operating point, with the friction stuck, sliding, or replaced by its equivalent at a twist amplitude. Modal frequency |λ|/2π, damped frequency Im λ/2π (what a free decay rings at), undamped frequency from K and M alone.' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Mode shapes', exportName: () => exportName('modes', ctx.presetName(), '').replace(/\.$/, ''), height: 400 });
  const table = new DataTable({ caption: 'Natural frequencies: modal |λ|/2π, damped Im λ/2π (free decay), undamped (K, M alone); order-2 resonance speed from the modal frequency', exportName: () => exportName('modes-table', ctx.presetName(), '').replace(/\.$/, '') });
  let modes = { nodes: [], modes: [] };
  let stale = true;
  const amplitudeField = numberField({ label: 'twist amplitude', unit: '°', field: 'amplitude_deg', value: o.amplitude, min: 0.01, max: 180, help: 'across each friction/clearance element (friction: equivalent)', onChange: (x) => { v.setOpt('amplitude', x); if (o.friction === 'equivalent') { run(); run.flush(); } } });
  const syncAmplitude = () => { amplitudeField.hidden = o.friction !== 'equivalent'; };
  syncAmplitude();
  v.controls.append(
    numberField({ label: 'speed', unit: 'rpm', field: 'speed_rpm', value: o.speed, min: 0, onChange: (x) => { v.setOpt('speed', x); run(); run.flush(); } }),
    selectField({ label: 'friction', field: 'friction', value: o.friction, choices: FRICTION_CHOICES, help: FRICTION_HELP, onChange: (x) => { v.setOpt('friction', x); syncAmplitude(); run(); run.flush(); } }),
    amplitudeField,
    selectField({ label: 'rigid-body mode', field: 'rigid', value: o.rigid ? '1' : '0', choices: [['0', 'hidden'], ['1', 'shown']], onChange: (x) => { v.setOpt('rigid', x === '1'); draw(); } }),
  );
  v.body.append(h('div.plot-grid.two', {}, plot.el, table.el));

  function draw() {
    plot.render(modeShapeFigure(modes, { showRigid: o.rigid }));
    table.render(MODE_COLUMNS, modeRows(modes));
  }

  async function compute() {
    plot.setBusy(true);
    try {
      const body = modesRequest(ctx.model(), o);
      const res = await v.slot.run((signal) => ctx.api.modes(body, { signal }));
      modes = normalizeModes(res);
      stale = false;
      v.ok();
      draw();
      plot.setBusy(false);
    } catch (err) {
      if (isAbort(err)) return;
      plot.setBusy(false);
      if (v.fail(err, 'Mode shapes (POST /api/modes)')) stale = false;
    }
  }
  const run = debouncedCompute(compute);
  draw();
  return {
    activate() { if (stale) { run(); run.flush(); } },
    modelChanged(active) { stale = true; if (active) run(); },
  };
}
