// Mode shapes (POST /api/modes): each mode's relative amplitude at every inertia, from the engine side
// to the gearbox side, with its frequencies in the legend. Each frequency says what it is: modal |λ|/2π
// (the undamped natural frequency of the damped mode), damped Im λ/2π (what its free decay rings at),
// undamped (eigenproblem of K and M alone).

import { axisTitle, formatNumber } from '../units.js';
import { baseLayout, color, emptyFigure } from './common.js';

const num = (x) => (typeof x === 'number' && Number.isFinite(x) ? x : null);

/**
 * Normalise to {nodes[], modes: [{index, modal_frequency_Hz, damped_frequency_Hz, undamped_frequency_Hz,
 * damping_ratio, shape[]}], friction, amplitudes_deg}; shapes scaled to max |x| = 1. A bare `frequency_Hz`
 * (older servers) was |λ|/2π: it is read as the modal frequency.
 */
export function normalizeModes(result) {
  if (!result) return { nodes: [], modes: [] };
  const nodes = result.nodes || result.node_names || result.free_nodes || [];
  let list = result.modes;
  const modal = result.modal_frequencies_Hz || result.frequencies_Hz;
  if (!Array.isArray(list) && Array.isArray(modal)) {
    // the core's ModalResult shape: parallel arrays, shapes [n_modes][n_nodes]
    const shapes = result.shapes_real || result.shapes || result.undamped_shapes || [];
    list = modal.map((f, i) => ({
      modal_frequency_Hz: f, damped_frequency_Hz: result.damped_frequencies_Hz ? result.damped_frequencies_Hz[i] : null,
      damping_ratio: result.damping_ratios ? result.damping_ratios[i] : null, shape: shapes[i] || [],
    }));
  }
  const modes = (list || []).map((m, i) => {
    let shape = m.shape || m.mode_shape || m.vector || [];
    if (!Array.isArray(shape) && typeof shape === 'object') shape = nodes.map((n) => shape[n]);
    const peak = Math.max(...shape.map((v) => Math.abs(v)), 0);
    // sign convention: the largest entry positive, so mode plots do not flip between requests
    const iPeak = shape.findIndex((v) => Math.abs(v) === peak);
    const sgn = peak > 0 && shape[iPeak] < 0 ? -1 : 1;
    return {
      index: m.index ?? i + 1,
      modal_frequency_Hz: num(m.modal_frequency_Hz ?? m.frequency_Hz ?? m.natural_frequency_Hz),
      damped_frequency_Hz: num(m.damped_frequency_Hz),
      undamped_frequency_Hz: num(m.undamped_frequency_Hz),
      damping_ratio: m.damping_ratio ?? null,
      shape: peak > 0 ? shape.map((v) => (sgn * v) / peak) : shape.slice(),
    };
  });
  return { nodes, modes, friction: result.friction ?? null, amplitudes_deg: result.amplitudes_deg ?? null, steady_state: result.steady_state ?? null };
}

/** Columns of the per-element amplitude table (friction: equivalent): what each describing function used. */
export const ELEMENT_COLUMNS = [
  { key: 'element', label: 'element', unit: '' },
  { key: 'amplitude_deg', label: 'amplitude used', unit: '°' },
  { key: 'half_range_deg', label: 'half peak-to-peak', unit: '°' },
  { key: 'first_harmonic_deg', label: 'largest harmonic', unit: '°' },
  { key: 'frequency_Hz', label: 'at', unit: 'Hz' },
  { key: 'twist_deg', label: 'mean twist used', unit: '°' },
  { key: 'state', label: 'state', unit: '' },
];

/**
 * One row per friction/clearance element: the amplitude the linearisation used and, for amplitudes
 * from the operating point's steady state, the half peak-to-peak twist, its largest harmonic, the mean
 * twist, and whether a Coulomb element was held stuck (it never left its Karnopp band). [] without
 * amplitudes (friction stuck or sliding).
 */
export function elementAmplitudeRows({ amplitudes_deg: amps, steady_state: ss }) {
  if (!amps) return [];
  const els = (ss && ss.elements) || {};
  return Object.keys(amps).map((name) => {
    const e = els[name];
    if (!e) return { element: name, amplitude_deg: num(amps[name]), half_range_deg: null, first_harmonic_deg: null, frequency_Hz: null, twist_deg: null, state: 'given' };
    return {
      element: name, amplitude_deg: num(e.amplitude_deg), half_range_deg: num(e.half_range_deg), first_harmonic_deg: num(e.first_harmonic_deg),
      frequency_Hz: num(e.frequency_Hz), twist_deg: num(e.twist_deg), state: e.stuck ? 'stuck (Karnopp band)' : 'describing function',
    };
  });
}

/** One sentence on where steady-state amplitudes came from; '' when they were given. */
export function steadyStateNote(ss) {
  if (!ss) return '';
  const how = ss.measure === 'first-harmonic' ? 'the largest harmonic of each element\'s twist' : 'half the peak-to-peak twist of each element';
  const kind = ss.kind === 'periodic' ? 'periodic' : `${ss.kind} (not one periodic cycle: the amplitudes are those of its last period)`;
  return `Amplitudes from the operating point: ${how} in the steady state at ${formatNumber(ss.speed_rpm, 4)} rpm — ${kind}, found in ${formatNumber(ss.periods_integrated, 3)} forcing periods of ${formatNumber(ss.period_s * 1000, 3)} ms.`;
}

/** Legend text of a mode: modal and damped frequency and damping ratio. */
export function modeLegend(m) {
  const parts = [`mode ${m.index} — ${formatNumber(m.modal_frequency_Hz, 4)} Hz modal`];
  if (m.damped_frequency_Hz !== null && m.damped_frequency_Hz !== undefined) parts.push(`${formatNumber(m.damped_frequency_Hz, 4)} Hz damped`);
  if (m.damping_ratio !== null && m.damping_ratio !== undefined) parts.push(`ζ ${formatNumber(m.damping_ratio * 100, 3)} %`);
  return parts.join(', ');
}

/** modeShapeFigure(modes, {include}) -> lines over the inertias; rigid-body modes (f ≈ 0) hidden by default. */
export function modeShapeFigure({ nodes, modes }, { showRigid = false, uirevision = 'modes' } = {}) {
  const x = 'inertia (engine side → gearbox side)';
  const y = axisTitle('relative amplitude', '–');
  const shown = (modes || []).filter((m) => showRigid || !(m.modal_frequency_Hz < 1e-3));
  if (shown.length === 0) return emptyFigure('no modes computed yet', { x, y, uirevision });
  const data = shown.map((m, i) => ({
    type: 'scatter', mode: 'lines+markers', name: modeLegend(m),
    x: nodes, y: m.shape, line: { color: color(i), width: 2 }, marker: { size: 7, color: color(i) },
  }));
  const layout = baseLayout({ uirevision, x, y });
  layout.xaxis.type = 'category';
  layout.yaxis.range = [-1.1, 1.1];
  layout.yaxis.zeroline = true;
  return { data, layout };
}

export const MODE_COLUMNS = [
  { key: 'index', label: 'mode', unit: '' },
  { key: 'modal_frequency_Hz', label: 'modal |λ|/2π', unit: 'Hz' },
  { key: 'damped_frequency_Hz', label: 'damped Im λ/2π', unit: 'Hz' },
  { key: 'undamped_frequency_Hz', label: 'undamped (K, M)', unit: 'Hz' },
  { key: 'frequency_rpm_order2', label: 'order-2 speed', unit: 'rpm' },
  { key: 'damping_pct', label: 'damping ratio', unit: '%' },
];

export function modeRows({ modes }) {
  return (modes || []).map((m) => ({
    index: m.index, modal_frequency_Hz: m.modal_frequency_Hz, damped_frequency_Hz: m.damped_frequency_Hz,
    undamped_frequency_Hz: m.undamped_frequency_Hz,
    frequency_rpm_order2: m.modal_frequency_Hz === null ? null : (m.modal_frequency_Hz * 60) / 2,
    damping_pct: m.damping_ratio === null ? null : m.damping_ratio * 100,
  }));
}
