// Torque–twist loops of the torsion rig (POST /api/hysteresis), several speeds or amplitudes overlaid,
// with measured loops drawn on top in black.

import { axisTitle, formatNumber } from '../units.js';
import { baseLayout, color, emptyFigure, finiteOnly, MEASURED } from './common.js';

function distinct(values) { return [...new Set(values.map((v) => Number(v)))]; }

/** Legend text of a loop naming only what differs between the loops shown. */
export function loopLabel(loop, loops = [loop]) {
  const parts = [];
  const vary = (k) => distinct(loops.map((l) => l[k] ?? 0)).length > 1;
  if (vary('speed_rpm') || !vary('amplitude_deg')) parts.push(`${formatNumber(loop.speed_rpm ?? 0, 5)} rpm`);
  if (vary('amplitude_deg')) parts.push(`±${formatNumber(loop.amplitude_deg, 4)}°`);
  if (vary('pretwist_deg')) parts.push(`pretwist ${formatNumber(loop.pretwist_deg, 4)}°`);
  if (vary('frequency_Hz')) parts.push(`${formatNumber(loop.frequency_Hz, 4)} Hz`);
  return parts.join(' · ');
}

/**
 * hysteresisFigure(loops, {measured, uirevision}) -> {data, layout}
 * loops: the `loops` array of the /api/hysteresis answer; measured: [{name, twist_deg, torque_Nm}].
 */
export function hysteresisFigure(loops, { measured = [], uirevision = 'hysteresis', title } = {}) {
  const x = axisTitle('twist θ', '°');
  const y = axisTitle('torque at the held side', 'N·m');
  if ((!loops || loops.length === 0) && measured.length === 0) return emptyFigure('no loop computed yet', { x, y, uirevision });
  const data = (loops || []).map((loop, i) => ({
    type: 'scatter', mode: 'lines', name: loopLabel(loop, loops),
    x: finiteOnly(loop.twist_deg), y: finiteOnly(loop.torque_Nm),
    line: { color: color(i), width: 2 },
    hovertemplate: `θ %{x:.2f}°<br>T %{y:.1f} N·m<extra>${loopLabel(loop, loops)}</extra>`,
  }));
  measured.forEach((m, j) => {
    data.push({
      type: 'scatter', mode: 'markers', name: m.name ? `measured: ${m.name}` : 'measured',
      x: finiteOnly(m.twist_deg), y: finiteOnly(m.torque_Nm),
      marker: { color: MEASURED, size: 4, symbol: ['circle', 'x', 'diamond', 'square'][j % 4], opacity: 0.75 },
      hovertemplate: 'θ %{x:.2f}°<br>T %{y:.1f} N·m<extra>measured</extra>',
    });
  });
  const layout = baseLayout({ uirevision, title, x, y });
  layout.yaxis.zeroline = true;
  layout.xaxis.zeroline = true;
  return { data, layout };
}

export const METRIC_COLUMNS = [
  { key: 'speed_rpm', label: 'speed', unit: 'rpm' },
  { key: 'amplitude_deg', label: 'amplitude', unit: '°' },
  { key: 'pretwist_deg', label: 'pretwist', unit: '°' },
  { key: 'frequency_Hz', label: 'frequency', unit: 'Hz' },
  { key: 'drive_work_J', label: 'drive work ∮T_in dθ_in', unit: 'J' },
  { key: 'loop_area_J', label: 'loop area', unit: 'J' },
  { key: 'complex_stiffness_Nm_per_deg', label: '|k_T|', unit: 'N·m/°' },
  { key: 'dynamic_stiffness_Nm_per_deg', label: 'k_dyn', unit: 'N·m/°' },
  { key: 'lag_deg', label: 'lag ψ', unit: '°' },
  { key: 'secant_stiffness_Nm_per_deg', label: 'k_secant', unit: 'N·m/°' },
  { key: 'torque_at_zero_Nm', label: 'T at 0', unit: 'N·m' },
  { key: 'width_at_zero_Nm', label: 'width at 0', unit: 'N·m' },
  { key: 'steady', label: 'steady state', unit: '' },
];

/** Rows of the metrics table, one per loop, raw numbers (the view formats them). */
export function loopMetricsRows(loops) {
  return (loops || []).map((l) => {
    const m = l.metrics || {};
    const s = l.steady || {};
    return {
      speed_rpm: l.speed_rpm, amplitude_deg: l.amplitude_deg, pretwist_deg: l.pretwist_deg, frequency_Hz: l.frequency_Hz,
      drive_work_J: l.drive_work_J, loop_area_J: m.loop_area_J, complex_stiffness_Nm_per_deg: m.complex_stiffness_Nm_per_deg,
      dynamic_stiffness_Nm_per_deg: m.dynamic_stiffness_Nm_per_deg, lag_deg: m.lag_deg,
      secant_stiffness_Nm_per_deg: m.secant_stiffness_Nm_per_deg, torque_at_zero_Nm: m.torque_at_zero_Nm,
      width_at_zero_Nm: m.width_at_zero_Nm,
      steady: s.kind ? `${s.kind}${s.converged === false ? ' (not converged)' : ''}${s.periods ? `, ${s.periods} periods` : ''}` : '',
    };
  });
}

/** Columns of the energy-balance table: where the drive work goes over one period, per element group. */
export const ENERGY_COLUMNS = [
  { key: 'speed_rpm', label: 'speed', unit: 'rpm' },
  { key: 'amplitude_deg', label: 'amplitude', unit: '°' },
  { key: 'drive_work_J', label: 'drive work', unit: 'J' },
  { key: 'other_input_work_J', label: 'other inputs', unit: 'J' },
  { key: 'friction_J', label: 'friction', unit: 'J' },
  { key: 'viscous_J', label: 'viscous', unit: 'J' },
  { key: 'contacts_J', label: 'contacts (incl. impacts)', unit: 'J' },
  { key: 'impact_loss_J', label: 'of which impacts', unit: 'J' },
  { key: 'fractional_J', label: 'fractional', unit: 'J' },
  { key: 'other_J', label: 'other elements', unit: 'J' },
  { key: 'conservative_J', label: 'springs (≈ 0)', unit: 'J' },
  { key: 'closure_pct', label: 'balance error', unit: '%' },
];

/** Rows of the energy-balance table, one per loop that carries a balance (raw numbers). */
export function energyBalanceRows(loops) {
  return (loops || []).filter((l) => l.energy_balance).map((l) => {
    const e = l.energy_balance;
    const g = e.groups || {};
    return {
      speed_rpm: l.speed_rpm, amplitude_deg: l.amplitude_deg, drive_work_J: e.drive_work_J,
      other_input_work_J: e.other_input_work_J, friction_J: g.friction_J, viscous_J: g.viscous_J,
      contacts_J: g.contacts_J, impact_loss_J: e.impact_loss_J, fractional_J: g.fractional_J, other_J: g.other_J,
      conservative_J: g.conservative_J,
      closure_pct: e.closure_error == null ? null : 100 * e.closure_error,
    };
  });
}

/** The hysteresis request for the current model and the view's options (all in engineering units). */
export function hysteresisRequest(model, opts) {
  const body = {
    model,
    amplitudes_deg: opts.amplitudes,
    frequency_Hz: opts.frequency,
    pretwist_deg: opts.pretwist,
    speeds_rpm: opts.speeds,
  };
  if (opts.samples) body.samples = opts.samples;
  // the per-group energy balance only when asked (the view asks while its table is shown); the
  // server's default is true
  if (opts.energy !== undefined) body.energy_balance = Boolean(opts.energy);
  return body;
}

/**
 * Measured torsion-rig data from a dataset's columns -> {twist_deg, torque_Nm}: picks the twist/angle and
 * torque columns by name unless given, converting radians to degrees by the dataset's units.
 */
export function measuredLoop(columns, units = {}, { twist, torque } = {}) {
  const names = Object.keys(columns || {});
  const pick = (given, re) => given && names.includes(given) ? given : names.find((n) => re.test(n));
  // a pretwist column is a test condition, not the twist signal
  const tw = pick(twist, /^(?!pre_?twist)(?=.*(twist|angle|theta|winkel))/i);
  const tq = pick(torque, /torque|moment|drehmoment|^t_|_nm$/i);
  if (!tw || !tq) throw new Error(`needs a twist column and a torque column; the dataset has ${names.join(', ') || 'no columns'}`);
  const unitOf = (n) => String(units[n] || (/_rad$/.test(n) ? 'rad' : /_deg$/.test(n) ? 'deg' : '')).toLowerCase();
  const k = unitOf(tw) === 'rad' ? 180 / Math.PI : 1;
  return { twist_deg: columns[tw].map((v) => v * k), torque_Nm: columns[tq].slice(), twistColumn: tw, torqueColumn: tq };
}
