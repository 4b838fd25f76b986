// Dynamic stiffness k_dyn and lag angle ψ against excitation frequency (job kind `dynamic-stiffness`),
// one curve per (amplitude, pretwist), two panels sharing the frequency axis.

import { axisTitle, formatNumber } from '../units.js';
import { autoAxisType, axis, baseLayout, color, emptyFigure, finiteOnly, MEASURED } from './common.js';

/**
 * Normalise a dynamic-stiffness result to curves [{amplitude_deg, pretwist_deg, speed_rpm, frequency_Hz[],
 * k_dyn_Nm_per_deg[], lag_deg[]}]. Accepts {curves: [...]}, {sweeps: [...]} or a flat {points: [...]}
 * of single frequencies (grouped here by amplitude, pretwist and speed).
 */
export function normalizeStiffness(result) {
  if (!result) return [];
  if (!result.curves && !result.sweeps && !result.points && Array.isArray(result.frequencies_Hz)) return fromGrid(result);
  const list = result.curves || result.sweeps;
  if (Array.isArray(list)) {
    return list.map((c) => ({
      amplitude_deg: c.amplitude_deg, pretwist_deg: c.pretwist_deg ?? 0, speed_rpm: c.speed_rpm ?? 0,
      frequency_Hz: c.frequency_Hz || c.frequencies_Hz || [],
      k_dyn_Nm_per_deg: c.k_dyn_Nm_per_deg || c.dynamic_stiffness_Nm_per_deg || [],
      lag_deg: c.lag_deg || [],
    }));
  }
  if (Array.isArray(result.points)) {
    const groups = new Map();
    for (const p of result.points) {
      const key = `${p.amplitude_deg}|${p.pretwist_deg ?? 0}|${p.speed_rpm ?? 0}`;
      if (!groups.has(key)) groups.set(key, { amplitude_deg: p.amplitude_deg, pretwist_deg: p.pretwist_deg ?? 0, speed_rpm: p.speed_rpm ?? 0, pts: [] });
      groups.get(key).pts.push(p);
    }
    return [...groups.values()].map((g) => {
      g.pts.sort((a, b) => a.frequency_Hz - b.frequency_Hz);
      return {
        amplitude_deg: g.amplitude_deg, pretwist_deg: g.pretwist_deg, speed_rpm: g.speed_rpm,
        frequency_Hz: g.pts.map((p) => p.frequency_Hz),
        k_dyn_Nm_per_deg: g.pts.map((p) => p.k_dyn_Nm_per_deg ?? p.dynamic_stiffness_Nm_per_deg),
        lag_deg: g.pts.map((p) => p.lag_deg),
      };
    });
  }
  return [];
}

const DEG = 180 / Math.PI;

/** The core's DynamicStiffnessSweep shape: arrays [pretwist][amplitude][frequency], SI or engineering units. */
function fromGrid(r) {
  const pick = (names) => { for (const [k, f] of names) if (r[k] !== undefined) return [r[k], f]; return [undefined, 1]; };
  const [amps, fa] = pick([['amplitudes_deg', 1], ['amplitudes_rad', DEG]]);
  const [pres, fp] = pick([['pretwists_deg', 1], ['pretwists_rad', DEG]]);
  const [kd, fk] = pick([['dynamic_stiffness_Nm_per_deg', 1], ['k_dyn_Nm_per_deg', 1], ['dynamic_stiffness_Nm_per_rad', 1 / DEG]]);
  const [lag, fl] = pick([['lag_deg', 1], ['lag_angle_deg', 1], ['lag_angle_rad', DEG]]);
  const speed = r.speed_rpm ?? (r.speed_rad_s !== undefined ? (r.speed_rad_s * 30) / Math.PI : 0);
  const out = [];
  (pres || [0]).forEach((pt, i) => (amps || []).forEach((a, j) => {
    const row = (m) => (m && m[i] && m[i][j]) || [];
    out.push({
      amplitude_deg: a * fa, pretwist_deg: pt * fp, speed_rpm: speed, frequency_Hz: r.frequencies_Hz,
      k_dyn_Nm_per_deg: row(kd).map((x) => (x === null ? null : x * fk)), lag_deg: row(lag).map((x) => (x === null ? null : x * fl)),
    });
  }));
  return out;
}

export function curveLabel(c, curves) {
  const parts = [];
  const vary = (k) => new Set(curves.map((x) => x[k])).size > 1;
  parts.push(`±${formatNumber(c.amplitude_deg, 4)}°`);
  if (vary('pretwist_deg') || c.pretwist_deg) parts.push(`pretwist ${formatNumber(c.pretwist_deg, 4)}°`);
  if (vary('speed_rpm')) parts.push(`${formatNumber(c.speed_rpm, 5)} rpm`);
  return parts.join(' · ');
}

/**
 * stiffnessFigure(curves, {measured}) -> {data, layout}; measured: [{name, frequency_Hz, k_dyn_Nm_per_deg, lag_deg}].
 */
export function stiffnessFigure(curves, { measured = [], uirevision = 'stiffness', logFrequency = false } = {}) {
  const fx = axisTitle('excitation frequency', 'Hz');
  if ((!curves || curves.length === 0) && measured.length === 0) return emptyFigure('no sweep computed yet', { x: fx, y: axisTitle('k_dyn', 'N·m/°'), uirevision });
  const layout = baseLayout({ uirevision });
  layout.xaxis = axis(fx, { anchor: 'y2', type: logFrequency ? 'log' : 'linear' });
  // k_dyn rises by decades through a resonance or a stop: then a log axis (more than one decade)
  const kAll = [...(curves || []).flatMap((c) => c.k_dyn_Nm_per_deg || []), ...measured.flatMap((m) => m.k_dyn_Nm_per_deg || [])];
  layout.yaxis = axis(axisTitle('dynamic stiffness k_dyn', 'N·m/°'), { domain: [0.53, 1], type: autoAxisType(kAll, 1) });
  layout.yaxis2 = axis(axisTitle('lag angle ψ', '°'), { domain: [0, 0.45], anchor: 'x' });
  const data = [];
  (curves || []).forEach((c, i) => {
    const name = curveLabel(c, curves);
    const common = { type: 'scatter', mode: 'lines+markers', x: c.frequency_Hz, line: { color: color(i), width: 2 }, marker: { size: 5, color: color(i) }, legendgroup: name };
    data.push({ ...common, name, y: finiteOnly(c.k_dyn_Nm_per_deg), xaxis: 'x', yaxis: 'y' });
    data.push({ ...common, name: `${name} (lag)`, y: finiteOnly(c.lag_deg), xaxis: 'x', yaxis: 'y2', showlegend: false });
  });
  measured.forEach((m) => {
    const common = { type: 'scatter', mode: 'markers', x: m.frequency_Hz, marker: { color: MEASURED, size: 6, symbol: 'x' }, legendgroup: 'measured' };
    if (m.k_dyn_Nm_per_deg) data.push({ ...common, name: `measured: ${m.name}`, y: m.k_dyn_Nm_per_deg, yaxis: 'y' });
    if (m.lag_deg) data.push({ ...common, name: `measured: ${m.name} (lag)`, y: m.lag_deg, yaxis: 'y2', showlegend: false });
  });
  return { data, layout };
}

/** Frequencies from a (start, stop, points) choice, logarithmically spaced when asked. */
export function frequencyGrid(start, stop, points, log = false) {
  const n = Math.max(2, Math.round(points));
  const out = [];
  for (let i = 0; i < n; i++) {
    const t = i / (n - 1);
    const f = log ? start * (stop / start) ** t : start + (stop - start) * t;
    out.push(Number(f.toPrecision(6)));
  }
  return out;
}
