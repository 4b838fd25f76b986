// Mode shapes (POST /api/modes): each mode's relative amplitude at every inertia, from the engine side
// to the gearbox side, with its natural frequency in the legend.

import { axisTitle, formatNumber } from '../units.js';
import { baseLayout, color, emptyFigure } from './common.js';

/** Normalise to {nodes[], modes: [{index, frequency_Hz, damping_ratio, shape[]}]}; shapes scaled to max |x| = 1. */
export function normalizeModes(result) {
  if (!result) return { nodes: [], modes: [] };
  const nodes = result.nodes || result.node_names || result.free_nodes || [];
  let list = result.modes;
  if (!Array.isArray(list) && Array.isArray(result.frequencies_Hz)) {
    // the core's ModalResult shape: parallel arrays, shapes [n_modes][n_nodes]
    const shapes = result.shapes_real || result.shapes || result.undamped_shapes || [];
    list = result.frequencies_Hz.map((f, i) => ({ frequency_Hz: f, damping_ratio: result.damping_ratios ? result.damping_ratios[i] : null, shape: shapes[i] || [] }));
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
      frequency_Hz: m.frequency_Hz ?? m.natural_frequency_Hz,
      damping_ratio: m.damping_ratio ?? null,
      shape: peak > 0 ? shape.map((v) => (sgn * v) / peak) : shape.slice(),
    };
  });
  return { nodes, modes };
}

/** modeShapeFigure(modes, {include}) -> lines over the inertias; rigid-body modes (f ≈ 0) hidden by default. */
export function modeShapeFigure({ nodes, modes }, { showRigid = false, uirevision = 'modes' } = {}) {
  const x = 'inertia (engine side → gearbox side)';
  const y = axisTitle('relative amplitude', '–');
  const shown = (modes || []).filter((m) => showRigid || !(m.frequency_Hz < 1e-3));
  if (shown.length === 0) return emptyFigure('no modes computed yet', { x, y, uirevision });
  const data = shown.map((m, i) => ({
    type: 'scatter', mode: 'lines+markers', name: `mode ${m.index} — ${formatNumber(m.frequency_Hz, 4)} Hz${m.damping_ratio !== null ? `, ζ ${formatNumber(m.damping_ratio * 100, 3)} %` : ''}`,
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
  { key: 'frequency_Hz', label: 'natural frequency', unit: 'Hz' },
  { key: 'frequency_rpm_order2', label: 'resonance speed, order 2', unit: 'rpm' },
  { key: 'damping_pct', label: 'damping ratio', unit: '%' },
];

export function modeRows({ modes }) {
  return (modes || []).map((m) => ({
    index: m.index, frequency_Hz: m.frequency_Hz, frequency_rpm_order2: (m.frequency_Hz * 60) / 2,
    damping_pct: m.damping_ratio === null ? null : m.damping_ratio * 100,
  }));
}
