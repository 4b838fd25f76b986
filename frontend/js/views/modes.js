// Mode shapes (POST /api/modes): natural frequencies and shapes of the linearised model at a speed,
// recomputed as the sliders move. The friction state is a control: stuck, sliding (the default: with
// friction stuck the arc-spring DMF shows only its quasi-rigid mode, never the DMF resonance) or the
// equivalent linearisation (describing functions) at a twist amplitude given here or at each element's
// own amplitude in the periodic steady state of the operating point (the panel's preset, loads and speed).

import { isAbort } from '../api.js';
import { DataTable, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { ELEMENT_COLUMNS, elementAmplitudeRows, MODE_COLUMNS, modeRows, modeShapeFigure, normalizeModes, steadyStateNote } from '../figures/modes.js';
import { debouncedCompute, scaffold } from './common.js';
import { formatNumber, preferredUnit } from '../units.js';

export const MODE_OPTIONS = {
  speed: { type: 'num', default: 2000 },
  // the operating point's speed: the panel's `speed` parameter (when the preset has one) unless the
  // engineer sets this view's own — panel and view then say which one the modes are for
  follow: { type: 'bool', default: true },
  rigid: { type: 'bool', default: false },
  friction: { type: 'str', default: 'sliding' },
  amplitude: { type: 'num', default: 10 },
};

/** The friction states of POST /api/modes and /api/campbell, with what each means. */
export const FRICTION_CHOICES = [
  ['sliding', 'sliding (viscous part only)'],
  ['stuck', 'stuck (friction contacts locked)'],
  ['equivalent', 'equivalent at a twist amplitude'],
  ['steady-state', 'equivalent, amplitude from the operating point'],
];
export const FRICTION_HELP = "equivalent: each friction, contact, stop and backlash element by its describing function at the twist amplitude across it — one amplitude given here, or each element's own half peak-to-peak twist in the periodic steady state of the operating point (the preset's excitation and loads at this speed)";

/**
 * The friction part of a modes/Campbell request: friction, and amplitude_deg for 'equivalent';
 * 'steady-state' is friction 'equivalent' with amplitude_source 'steady-state' (the server takes
 * each element's amplitude from the operating point's periodic steady state).
 */
export function frictionRequest(o) {
  const friction = FRICTION_CHOICES.some(([v]) => v === o.friction) ? o.friction : 'sliding';
  if (friction === 'steady-state') return { friction: 'equivalent', amplitude_source: 'steady-state' };
  return friction === 'equivalent' ? { friction, amplitude_deg: o.amplitude } : { friction };
}

/**
 * The Campbell diagram's note for amplitudes from the operating point: the speeds whose steady state
 * was solved (the server interpolates the amplitudes between them) and each one's largest amplitude;
 * '' when the amplitudes were given.
 */
export function campbellSteadyNote(steadyStates) {
  if (!Array.isArray(steadyStates) || steadyStates.length === 0) return '';
  const parts = steadyStates.map((ss) => {
    const els = Object.entries(ss.elements || {});
    const top = els.reduce((a, b) => (b[1].amplitude_deg > a[1].amplitude_deg ? b : a), els[0] || ['', { amplitude_deg: null }]);
    const kind = ss.kind === 'periodic' ? '' : `, ${ss.kind}`;
    return `${formatNumber(ss.speed_rpm, 4)} rpm (${top[0] ? `${top[0]} ${formatNumber(top[1].amplitude_deg, 3)}°` : 'no element'}${kind})`;
  });
  return `Amplitudes from the operating point: steady states at ${parts.join(', ')}; each element's amplitude is interpolated linearly in speed between them.`;
}

export function modesRequest(model, o, speed = o.speed) {
  return { model, speed_rpm: speed, ...frictionRequest(o) };
}

export function mountModesView(root, ctx) {
  const v = scaffold(root, ctx, 'modes', { title: 'Mode shapes', help: 'Linearised torsional modes about the operating point, with the friction stuck, sliding, or replaced by its equivalent at a twist amplitude. Modal frequency |λ|/2π, damped frequency Im λ/2π (what a free decay rings at), undamped frequency from K and M alone.' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Mode shapes', exportName: () => exportName('modes', ctx.presetName(), '').replace(/\.$/, ''), height: 400 });
  const table = new DataTable({ caption: 'Natural frequencies: modal |λ|/2π, damped Im λ/2π (free decay), undamped (K, M alone); order-2 resonance speed from the modal frequency', exportName: () => exportName('modes-table', ctx.presetName(), '').replace(/\.$/, '') });
  const elements = new DataTable({ caption: 'Twist amplitude per friction/clearance element (friction: equivalent)', exportName: () => exportName('modes-amplitudes', ctx.presetName(), '').replace(/\.$/, '') });
  elements.el.classList.add('element-amplitudes');
  const ssNote = h('p.note.steady-state-note');
  let modes = { nodes: [], modes: [] };
  let stale = true;
  const amplitudeField = numberField({ label: 'twist amplitude', unit: '°', field: 'amplitude_deg', value: o.amplitude, min: 0.01, max: 180, help: 'across each friction/clearance element (friction: equivalent)', onChange: (x) => { v.setOpt('amplitude', x); if (o.friction === 'equivalent') { run(); run.flush(); } } });
  const syncAmplitude = () => { amplitudeField.hidden = o.friction !== 'equivalent'; };
  syncAmplitude();
  const panelSpeed = () => { const p = ctx.preset(); return p && p.parameters.some((q) => q.name === 'speed') ? ctx.value('speed') : null; };
  const usesPanel = () => o.follow && panelSpeed() !== null;
  const speed = () => (usesPanel() ? panelSpeed() : o.speed);
  const speedField = numberField({ label: 'speed', unit: 'rpm', field: 'speed_rpm', value: o.speed, min: 0, help: 'typing a speed here stops following the panel',
    onChange: (x) => { v.setOpt('speed', x); v.setOpt('follow', false); followBox.checked = false; syncSpeed(); run(); run.flush(); } });
  const followBox = h('input', { type: 'checkbox', checked: o.follow, dataset: { field: 'follow' } });
  followBox.addEventListener('change', () => { v.setOpt('follow', followBox.checked); syncSpeed(); run(); run.flush(); });
  const followField = h('div.field', {}, h('span.field-label', { text: 'operating speed' }), h('label.check', {}, followBox, " the panel's speed"));
  function syncSpeed() {
    const follow = usesPanel();
    if (follow) speedField.setValue(panelSpeed());
    const c = preferredUnit('rpm');
    const at = `${formatNumber(speed() * c.factor, 4)} ${c.unit}`;
    const ss = o.friction === 'steady-state' ? ' Friction and clearance elements at their own twist amplitudes in the periodic steady state of this operating point (the panel\'s excitation and loads).' : '';
    v.setOperatingPoint((follow ? `Modes at ${at}: the panel's speed (linearised about the static equilibrium under the mean loads).`
      : `Modes at ${at}: this view's speed${panelSpeed() !== null ? ` — the panel's speed (${formatNumber(panelSpeed() * c.factor, 4)} ${c.unit}) is not used` : ''}.`) + ss);
  }
  v.controls.append(
    followField,
    speedField,
    selectField({ label: 'friction', field: 'friction', value: o.friction, choices: FRICTION_CHOICES, help: FRICTION_HELP, onChange: (x) => { v.setOpt('friction', x); syncAmplitude(); syncSpeed(); run(); run.flush(); } }),
    amplitudeField,
    selectField({ label: 'rigid-body mode', field: 'rigid', value: o.rigid ? '1' : '0', choices: [['0', 'hidden'], ['1', 'shown']], onChange: (x) => { v.setOpt('rigid', x === '1'); draw(); } }),
  );
  v.body.append(h('div.plot-grid.two', {}, plot.el, h('div.modes-tables', {}, table.el, ssNote, elements.el)));

  function draw() {
    plot.render(modeShapeFigure(modes, { showRigid: o.rigid }));
    table.render(MODE_COLUMNS, modeRows(modes));
    const rows = elementAmplitudeRows(modes);
    elements.el.hidden = rows.length === 0;
    elements.render(ELEMENT_COLUMNS, rows);
    ssNote.textContent = steadyStateNote(modes.steady_state);
    ssNote.hidden = !modes.steady_state;
  }

  async function compute() {
    syncSpeed();
    plot.setBusy(true);
    try {
      const body = modesRequest(ctx.model(), o, speed());
      const res = await v.slot.run((signal) => ctx.api.modes(body, { signal }));
      modes = normalizeModes(res);
      stale = false;
      v.ok();
      draw();
      plot.setBusy(false);
    } catch (err) {
      if (isAbort(err)) return;
      plot.setBusy(false);
      if (/static equilibrium/i.test(`${err.detail || err.message || ''}`)) {
        // the operating point does not exist for this model at this speed: say so in its terms
        stale = false;
        v.box.show(`No modes for ${ctx.presetName()} at this speed: the modes are linearised about the static equilibrium under the mean loads, and the solver found none (${String(err.detail || err.message).replace(/^.*?residual/i, 'residual')}). Try another speed${/rig/.test(ctx.presetName() || '') ? ', or heavy-duty-sliding-shoe (the same DMF without the rig, whose free secondary rests on very stiff contacts)' : ', or check the mean loads and the end stops'}.`, 'warning');
        return;
      }
      if (v.fail(err, 'Mode shapes')) stale = false;
    }
  }
  const run = debouncedCompute(compute);
  draw();
  return {
    activate() { syncSpeed(); if (stale) { run(); run.flush(); } },
    modelChanged(active) { stale = true; syncSpeed(); if (active) run(); },
    ignores: () => (usesPanel() || panelSpeed() === null ? new Set() : new Set(['speed'])),
  };
}
