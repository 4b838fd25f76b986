// Before/after comparisons: calibration (job kind `calibration`), diagnosis (job kind `diagnose`) and the
// torque observer (job kind `observer`). Measured in black, the model before in grey dashes, after in colour.

import { axisTitle, formatNumber } from '../units.js';
import { axis, baseLayout, color, decimateMinMax, emptyFigure, finiteOnly, MEASURED } from './common.js';

const KNOWN_XY = [
  ['twist_deg', 'torque_Nm', 'twist θ', '°', 'torque', 'N·m'],
  ['frequency_Hz', 'k_dyn_Nm_per_deg', 'frequency', 'Hz', 'dynamic stiffness', 'N·m/°'],
  ['speed_rpm', 'amplitude', 'engine speed', 'rpm', 'amplitude', ''],
  ['time_s', 'torque_Nm', 'time', 's', 'torque', 'N·m'],
  ['time_s', 'value', 'time', 's', 'value', ''],
  ['x', 'y', 'x', '', 'y', ''],
];

/** {x[], y[], xLabel, xUnit, yLabel, yUnit} of a curve object in one of the shapes the API uses. */
export function curveXY(obj) {
  if (!obj) return null;
  for (const [kx, ky, xl, xu, yl, yu] of KNOWN_XY) {
    if (Array.isArray(obj[kx]) && Array.isArray(obj[ky])) return { x: obj[kx], y: obj[ky], xLabel: xl, xUnit: xu, yLabel: yl, yUnit: yu };
  }
  const arrays = Object.keys(obj).filter((k) => Array.isArray(obj[k]));
  if (arrays.length >= 2) {
    const unit = (k) => { const m = /_(deg|Nm|Hz|rpm|s|J|Nm_per_deg)$/.exec(k); return m ? { deg: '°', Nm: 'N·m', Hz: 'Hz', rpm: 'rpm', s: 's', J: 'J', Nm_per_deg: 'N·m/°' }[m[1]] : ''; };
    const label = (k) => k.replace(/_(deg|Nm|Hz|rpm|s|J|Nm_per_deg)$/, '').replace(/_/g, ' ');
    return { x: obj[arrays[0]], y: obj[arrays[1]], xLabel: label(arrays[0]), xUnit: unit(arrays[0]), yLabel: label(arrays[1]), yUnit: unit(arrays[1]) };
  }
  return null;
}

/**
 * comparisonFigure({measured, before, after, simulated}, {title}) -> overlay of the measured curve with the
 * model before and after (calibration or the discrepancy workflow). Any of the curves may be missing.
 */
export function comparisonFigure(cmp, { uirevision = 'compare', title } = {}) {
  const parts = [['measured', cmp && cmp.measured], ['model before', cmp && (cmp.before || cmp.simulated)], ['model after', cmp && cmp.after]];
  const curves = parts.map(([n, c]) => [n, curveXY(c)]).filter(([, c]) => c);
  if (curves.length === 0) return emptyFigure('nothing to compare yet', { uirevision });
  const ref = curves[0][1];
  const style = {
    measured: { mode: 'markers', marker: { color: MEASURED, size: 4, opacity: 0.7 } },
    'model before': { mode: 'lines', line: { color: '#8a8f98', width: 2, dash: 'dash' } },
    'model after': { mode: 'lines', line: { color: color(0), width: 2.5 } },
  };
  const data = curves.map(([n, c]) => {
    const d = decimateMinMax(c.x, c.y, 5000);
    return { type: 'scatter', name: n, x: d.x, y: finiteOnly(d.y), ...style[n] };
  });
  const layout = baseLayout({ uirevision, title: title || cmp.name, x: axisTitle(ref.xLabel, ref.xUnit), y: axisTitle(ref.yLabel, ref.yUnit) });
  return { data, layout };
}

// ------------------------------------------------------------------------------------- calibration

/** Normalise a calibration result: {parameters: [{name, unit, before, after}], history, costBefore, costAfter, comparisons}. */
export function normalizeCalibration(result, paramMeta = []) {
  if (!result) return null;
  const unitOf = (n) => (paramMeta.find((p) => p.name === n) || {}).unit || '';
  let params = [];
  if (Array.isArray(result.parameters)) {
    params = result.parameters.map((p) => ({ name: p.name, unit: p.unit || unitOf(p.name), before: p.before ?? p.initial, after: p.after ?? p.value ?? p.final, low: p.low, high: p.high }));
  } else {
    const before = result.before && (result.before.parameters || result.before);
    const after = result.after && (result.after.parameters || result.after);
    const names = Object.keys(after || result.parameters || {});
    params = names.filter((n) => typeof (after || {})[n] === 'number').map((n) => ({ name: n, unit: unitOf(n), before: before ? before[n] : undefined, after: after[n] }));
  }
  const history = (result.history || []).map((h, i) => (typeof h === 'number' ? { iteration: i, cost: h } : { iteration: h.iteration ?? i, cost: h.cost }));
  const cost = (o, k) => result[k] ?? (o && (o.cost ?? o.objective));
  const comparisons = result.comparisons || result.comparison || result.fits || [];
  return { parameters: params, history, costBefore: cost(result.before, 'cost_before'), costAfter: cost(result.after, 'cost_after'), comparisons: Array.isArray(comparisons) ? comparisons : [comparisons] };
}

export function calibrationCostFigure(history, { uirevision = 'cost' } = {}) {
  const x = 'iteration';
  const y = axisTitle('objective', '–');
  if (!history || history.length === 0) return emptyFigure('no iterations yet', { x, y, uirevision });
  const layout = baseLayout({ uirevision, x, y });
  layout.yaxis.type = history.every((h) => h.cost > 0) ? 'log' : 'linear';
  return { data: [{ type: 'scatter', mode: 'lines+markers', name: 'objective', x: history.map((h) => h.iteration), y: history.map((h) => h.cost), line: { color: color(0) }, marker: { size: 5 } }], layout };
}

export function parameterChangeRows(params) {
  return params.map((p) => ({
    name: p.name, unit: p.unit, before: p.before, after: p.after,
    change_pct: typeof p.before === 'number' && p.before !== 0 && typeof p.after === 'number' ? ((p.after - p.before) / Math.abs(p.before)) * 100 : null,
  }));
}

// --------------------------------------------------------------------------------------- diagnosis

/**
 * Normalise a diagnosis report: tests [{name, gapBefore, gapAfter, unit, regions: [{name, gapBefore, gapAfter}]}],
 * effect {name, description, evidence: [text], parameters}, comparisons [{name, measured, before, after}], totals.
 */
export function normalizeDiagnosis(report) {
  if (!report) return null;
  const gap = (o, when) => o[`gap_${when}`] ?? o[`${when}_gap`] ?? (o[when] && typeof o[when] === 'object' ? o[when].gap : undefined) ?? o[`rms_${when}`];
  const tests = (report.tests || report.per_test || []).map((t, i) => ({
    name: t.name || t.test || `test ${i + 1}`, kind: t.kind || '', unit: t.unit || '',
    gapBefore: gap(t, 'before'), gapAfter: gap(t, 'after'),
    regions: (t.regions || t.per_region || []).map((r) => ({ name: r.name || r.region, gapBefore: gap(r, 'before'), gapAfter: gap(r, 'after') })),
  }));
  const e = report.effect || report.named_effect || (report.effects && report.effects[0]) || null;
  const effect = e ? {
    name: e.name || e.effect || 'effect',
    description: e.description || e.summary || '',
    evidence: (e.evidence || []).map((x) => (typeof x === 'string' ? x : x.text || x.description || JSON.stringify(x))),
    parameters: e.parameters || e.fitted || {},
    confidence: e.confidence ?? e.score ?? null,
  } : null;
  const alternatives = (report.effects || report.candidates || []).slice(e === (report.effects || [])[0] ? 1 : 0)
    .map((c) => ({ name: c.name || c.effect, score: c.score ?? c.gap_after ?? null }));
  const comparisons = report.comparisons || report.loops || [];
  return { tests, effect, alternatives, comparisons, gapBefore: gap(report, 'before'), gapAfter: gap(report, 'after') };
}

/** Bars of the gap per test (or per region of one test): before in grey, after in colour. */
export function gapBarsFigure(items, { title, unit = '', uirevision = 'gaps' } = {}) {
  const y = axisTitle('model – measurement gap', unit || 'rel.');
  if (!items || items.length === 0) return emptyFigure('no gaps reported', { y, uirevision });
  const names = items.map((t) => t.name);
  const data = [
    { type: 'bar', name: 'before', x: names, y: items.map((t) => t.gapBefore ?? null), marker: { color: '#b7bcc4' } },
    { type: 'bar', name: 'after', x: names, y: items.map((t) => t.gapAfter ?? null), marker: { color: color(0) } },
  ];
  const layout = baseLayout({ uirevision, title, y, extra: { barmode: 'group', bargap: 0.25 } });
  layout.xaxis = axis('', { type: 'category' });
  return { data, layout };
}

// ---------------------------------------------------------------------------------------- observer

/**
 * Normalise an observer result to {time_s, pairs: [{label, truth, estimate}], unit, rms, bySpeed}: accepts
 * estimate_Nm/truth_Nm, nested signals, or the core's ObserverRun (est_clutch/true_clutch, est_engine/true_engine).
 */
export function normalizeObserver(result) {
  if (!result) return null;
  const src = result.signals && typeof result.signals === 'object' ? { ...result, ...result.signals } : result;
  const arrays = Object.keys(src).filter((k) => Array.isArray(src[k]));
  const pairs = [];
  for (const k of arrays) {
    const m = /^est(?:imate)?_(.+)$/.exec(k);
    if (!m) continue;
    const tk = arrays.find((t) => t === `true_${m[1]}` || t === `truth_${m[1]}`);
    if (tk) pairs.push({ label: `${m[1].replace(/_Nm$/, '').replace(/_/g, ' ')} torque`, truth: src[tk], estimate: src[k] });
  }
  if (pairs.length === 0) {
    const ke = arrays.find((k) => /estimate/i.test(k));
    const kt = arrays.find((k) => /truth|true|reference|actual/i.test(k));
    if (ke && kt) pairs.push({ label: result.signal || result.quantity || 'torque', truth: src[kt], estimate: src[ke] });
  }
  const first = pairs[0] || { truth: [], estimate: [], label: 'torque' };
  const by = (result.error_by_speed || []).map((e) => (Array.isArray(e) ? { from_rpm: e[0], to_rpm: e[1], rms_Nm: e[2], relative: e[3] } : e));
  return {
    time_s: src.time_s || src.time || [], pairs, estimate: first.estimate, truth: first.truth, label: first.label,
    unit: 'N·m', rms: result.rms_error_Nm ?? result.rms_error_clutch_Nm ?? result.rms_error_clutch ?? null, bySpeed: by,
  };
}

export function observerFigure(obs, { uirevision = 'observer' } = {}) {
  const x = axisTitle('time', 's');
  if (!obs || obs.time_s.length === 0 || obs.pairs.length === 0) return emptyFigure('no observer run yet', { x, y: axisTitle('torque', 'N·m'), uirevision });
  const layout = baseLayout({ uirevision });
  layout.xaxis = axis(x, { anchor: 'y2' });
  layout.yaxis = axis(axisTitle('torque', obs.unit), { domain: [0.36, 1] });
  layout.yaxis2 = axis(axisTitle('estimate − truth', obs.unit), { domain: [0, 0.28], anchor: 'x' });
  const data = [];
  obs.pairs.forEach((p, i) => {
    const t = decimateMinMax(obs.time_s, p.truth, 4000);
    const e = decimateMinMax(obs.time_s, p.estimate, 4000);
    const d = decimateMinMax(obs.time_s, p.estimate.map((v, j) => v - p.truth[j]), 4000);
    const c = color(2 * i + 1);
    data.push({ type: 'scatter', mode: 'lines', name: `${p.label}: truth (simulated)`, x: t.x, y: t.y, line: { color: i === 0 ? MEASURED : '#6b7280', width: 1.5 } });
    data.push({ type: 'scatter', mode: 'lines', name: `${p.label}: observer estimate`, x: e.x, y: e.y, line: { color: c, width: 1.5, dash: 'dash' } });
    data.push({ type: 'scatter', mode: 'lines', name: `${p.label}: estimate − truth`, x: d.x, y: d.y, yaxis: 'y2', line: { color: c, width: 1 } });
  });
  return { data, layout };
}

export function rmsError(obs) {
  const n = Math.min(obs.estimate.length, obs.truth.length);
  if (n === 0) return null;
  let s = 0;
  for (let i = 0; i < n; i++) s += (obs.estimate[i] - obs.truth[i]) ** 2;
  return Math.sqrt(s / n);
}

export const fmt = formatNumber;
