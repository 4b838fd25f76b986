// Nonlinear frequency response (job kind `frequency-response`, the JSON of frequency_response_json):
// harmonic-balance branches continued through folds by pseudo-arclength, each point's stability by
// Hill's method (docs/continuation.md). Pure builders: branches split into stable (solid) and unstable
// (dashed) runs, folds and bifurcations marked, the jumps of an up- and a down-sweep derived from the
// continued branch, and the coexisting solutions at one abscissa.

import { axisTitle, formatNumber, signalLabel, signalQuantity } from '../units.js';
import { axis, baseLayout, color, emptyFigure } from './common.js';

const STABLE = '#1f5fa8';
const UNSTABLE = '#c0392b';
const FOLD = '#111111';
const JUMP = '#2e8b57';

/** SI unit of a signal's first-harmonic amplitude (the API answers SI) from the signal's quantity. */
export function amplitudeUnit(signal) {
  return { angle: 'rad', twist: 'rad', speed: 'rad/s', twist_rate: 'rad/s', acceleration: 'rad/s²', torque: 'N·m', capacity: 'N·m', state: '' }[signalQuantity(signal)] ?? '';
}

/**
 * The abscissa of a result: the excitation frequency [Hz] of a frequency continuation, the mean speed
 * [rpm] of an order-excited model's speed continuation (frequency = order × speed), or the continued
 * parameter in its own unit. Returns {key, label, unit} with key 'frequency_Hz' or 'value'.
 */
export function abscissaOf(res) {
  const p = (res && res.parameter) || 'frequency';
  if (p === 'frequency') return { key: 'frequency_Hz', label: 'excitation frequency', unit: 'Hz' };
  if (p === 'speed') return { key: 'value', label: 'mean speed', unit: 'rpm' };
  return { key: 'value', label: `parameter ${p}`, unit: res.unit || '' };
}

/**
 * Points of one branch as [{x, a, stable}] (points without a finite abscissa or amplitude dropped);
 * stable is null where the server computed no stability (a Jenkins friction element: Hill's method
 * does not apply to a history-dependent torque).
 */
export function branchPoints(branch, key = 'frequency_Hz') {
  return (branch.points || [])
    .map((p) => ({ x: p[key], a: p.amplitude, stable: p.stable == null ? null : Boolean(p.stable), f: p.frequency_Hz }))
    .filter((p) => Number.isFinite(p.x) && Number.isFinite(p.a));
}

/**
 * Runs of equal stability along a branch: [{stable, x[], a[]}]. Consecutive runs share their boundary
 * point so the drawn curve stays continuous where the stability changes (at a fold the Hill multiplier
 * crosses the unit circle between two continuation points).
 */
export function stabilityRuns(points) {
  const runs = [];
  let cur = null;
  points.forEach((p, i) => {
    if (!cur || cur.stable !== p.stable) {
      const next = { stable: p.stable, x: [], a: [] };
      if (cur && i > 0) { next.x.push(points[i - 1].x); next.a.push(points[i - 1].a); }
      runs.push(next);
      cur = next;
    }
    cur.x.push(p.x);
    cur.a.push(p.a);
  });
  return runs;
}

/**
 * Every solution of a branch at abscissa x: the branch segments that span x, amplitude interpolated
 * linearly between the continuation points, stable when both ends are (a segment across a stability
 * change takes the stability of its nearer end). Sorted by amplitude: [{x, amplitude, stable}].
 */
export function solutionsAt(points, x) {
  const out = [];
  for (let i = 0; i + 1 < points.length; i++) {
    const p = points[i];
    const q = points[i + 1];
    const lo = Math.min(p.x, q.x);
    const hi = Math.max(p.x, q.x);
    if (x < lo || x > hi) continue;
    // a point exactly at a vertex is found on both neighbouring segments: keep it once
    if (x === q.x && i + 2 < points.length) {
      const r = points[i + 2];
      if ((q.x - p.x) * (r.x - q.x) > 0) continue;
    }
    const t = hi > lo ? (x - p.x) / (q.x - p.x) : 0;
    const stable = p.stable === q.stable ? p.stable : (t < 0.5 ? p.stable : q.stable);
    out.push({ x, amplitude: p.a + t * (q.a - p.a), stable });
  }
  const uniq = [];
  for (const s of out.sort((u, w) => u.amplitude - w.amplitude)) {
    if (!uniq.some((u) => Math.abs(u.amplitude - s.amplitude) <= 1e-12 * Math.max(1, Math.abs(s.amplitude)))) uniq.push(s);
  }
  return uniq;
}

/** Solutions at x over every branch of a result: [{branch, x, amplitude, stable}], sorted by amplitude. */
export function coexistingSolutions(res, x) {
  const { key } = abscissaOf(res);
  return (res.branches || []).flatMap((b, i) => solutionsAt(branchPoints(b, key), x).map((s) => ({ branch: i + 1, ...s })))
    .sort((u, w) => u.amplitude - w.amplitude);
}

/** The JSON fold nearest to a turning vertex, when it lies within the vertex's neighbouring steps. */
function snapFold(points, i, folds, key) {
  // the located fold lies beyond the turning vertex (the vertex is the last continuation point before
  // it): accept a fold within the two neighbouring steps around the vertex
  const reach = Math.abs(points[i].x - points[i - 1].x) + Math.abs(points[i + 1].x - points[i].x);
  const lo = points[i].x - reach;
  const hi = points[i].x + reach;
  let best = null;
  for (const f of folds || []) {
    const fx = key === 'frequency_Hz' ? f.frequency_Hz : f.value;
    if (!Number.isFinite(fx) || fx < lo || fx > hi) continue;
    if (!best || Math.abs(fx - points[i].x) < Math.abs(best.x - points[i].x)) best = { x: fx, a: f.amplitude };
  }
  return best || { x: points[i].x, a: points[i].a };
}

/** The first segment from index `from` on (walking in `dir`) that spans x with a stable end: the landing point. */
function landing(points, x, from, dir) {
  for (let j = from; j >= 0 && j < points.length; j += dir) {
    const p = points[j];
    const q = points[j + dir];
    if (!q) break;
    const lo = Math.min(p.x, q.x);
    const hi = Math.max(p.x, q.x);
    if (x < lo || x > hi || !(p.stable || q.stable)) continue;
    const t = q.x !== p.x ? (x - p.x) / (q.x - p.x) : 0;
    return { x, a: p.a + t * (q.a - p.a), index: j };
  }
  return null;
}

/**
 * Jumps of a quasi-static up- and down-sweep over one continued branch [{direction, x, from, to}]:
 * the up-sweep follows the branch in increasing x until x turns back (a fold: the solution it followed
 * ends) and jumps vertically, at the fold's abscissa, to the stable solution further along the branch
 * where x passes that abscissa again; the down-sweep does the same walking the branch backwards in
 * decreasing x. For a hardening Duffing (S-curve leaning right) the up-sweep jumps down at the upper
 * fold and the down-sweep jumps up at the lower fold (Nayfeh & Mook, Nonlinear Oscillations, 1979,
 * §4.1.4). A jump's abscissa is the fold the JSON locates (`folds`) when one lies at the turning vertex.
 */
export function sweepJumps(points, folds = [], key = 'frequency_Hz') {
  const jumps = [];
  const n = points.length;
  if (n < 3) return jumps;
  // up-sweep: x increasing along the branch index
  let i = 0;
  while (i + 1 < n) {
    if (points[i + 1].x >= points[i].x || i === 0) { i++; continue; }
    // points[i] is a turning vertex where x starts to decrease
    const f = snapFold(points, i, folds, key);
    const hit = landing(points, f.x, i + 1, 1);
    if (!hit) break;
    jumps.push({ direction: 'up-sweep', x: f.x, from: f.a, to: hit.a });
    i = hit.index + 1;
  }
  // down-sweep: walk from the last point backwards, x decreasing
  i = n - 1;
  while (i - 1 >= 0) {
    if (points[i - 1].x <= points[i].x || i === n - 1) { i--; continue; }
    const f = snapFold(points, i, folds, key);
    const hit = landing(points, f.x, i - 1, -1);
    if (!hit) break;
    jumps.push({ direction: 'down-sweep', x: f.x, from: f.a, to: hit.a });
    i = hit.index - 1;
  }
  return jumps;
}

/** Label of a branch: "period 1" unless the JSON says otherwise (a period-2 branch from a doubling). */
export function branchLabel(branch) {
  return branch.label || (branch.period && branch.period !== 1 ? `period ${branch.period}` : 'period 1');
}

/** Bifurcations other than folds (period doubling, Neimark–Sacker) of every branch. */
export function bifurcationsOf(res) {
  return (res.branches || []).flatMap((b) => (b.bifurcations || []).filter((x) => x.kind !== 'fold'));
}

/** Folds of a result: the top-level list, else the branches' own. */
export function foldsOf(res) {
  if (Array.isArray(res.folds) && res.folds.length) return res.folds;
  return (res.branches || []).flatMap((b) => b.folds || []);
}

/**
 * frequencyResponseFigure(res, {selected}) -> {data, layout}: amplitude [the signal's SI unit: the
 * units switch converts rad to °] against the abscissa (abscissaOf). `selected` (an abscissa value)
 * draws the coexisting solutions there.
 */
export function frequencyResponseFigure(res, { selected = null, uirevision = 'frequency-response' } = {}) {
  const yUnit = amplitudeUnit(res ? res.signal : '');
  const yTitle = axisTitle(`amplitude of ${res && res.signal ? signalLabel(res.signal) : 'the signal'} (1st harmonic)`, yUnit || '–');
  const ab = abscissaOf(res || {});
  const xTitle = axisTitle(ab.label, ab.unit || '–');
  if (!res || !(res.branches || []).some((b) => (b.points || []).length)) return emptyFigure('no frequency response computed yet', { x: xTitle, y: yTitle, uirevision });
  const layout = baseLayout({ uirevision, x: xTitle, y: yTitle });
  const data = [];
  const shown = new Set();
  const legendOnce = (name) => { const first = !shown.has(name); shown.add(name); return first; };
  const folds = foldsOf(res);
  res.branches.forEach((b, bi) => {
    const pts = branchPoints(b, ab.key);
    // a period-2 branch (switched onto at a period doubling) is its own legend entry and colour; its
    // amplitude is the ω/2 component, so it rises from zero at the doubling
    const period = b.period || 1;
    const label = branchLabel(b);
    for (const run of stabilityRuns(pts)) {
      const st = run.stable === null ? 'stability not computed' : run.stable ? 'stable' : 'unstable';
      const name = period === 1 ? st : `${label} (ω/2 component), ${st}`;
      data.push({
        type: 'scatter', mode: 'lines', name, legendgroup: name, showlegend: legendOnce(name), x: run.x, y: run.a,
        line: { color: res.branches.length > 1 ? color(bi) : (run.stable === null ? STABLE : run.stable ? STABLE : UNSTABLE), width: 2,
          dash: run.stable === null ? 'dot' : run.stable ? 'solid' : 'dash' },
        meta: { branch: bi + 1, stable: run.stable, period, label },
      });
    }
    for (const j of sweepJumps(pts, b.folds && b.folds.length ? b.folds : folds, ab.key)) {
      const up = j.to > j.from;
      const name = `${j.direction} jump ${up ? 'up' : 'down'}`;
      data.push({
        type: 'scatter', mode: 'lines+markers', name: `${name} at ${formatNumber(j.x, 4)} ${ab.unit}`, legendgroup: name,
        x: [j.x, j.x], y: [j.from, j.to], line: { color: JUMP, width: 2, dash: 'dot' },
        marker: { size: [0, 11], symbol: up ? 'triangle-up' : 'triangle-down', color: JUMP },
        meta: { jump: j.direction, up },
      });
    }
  });
  if (folds.length) {
    const fx = folds.map((f) => (ab.key === 'frequency_Hz' ? f.frequency_Hz : f.value));
    data.push({
      type: 'scatter', mode: 'markers+text', name: 'folds', x: fx, y: folds.map((f) => f.amplitude),
      text: fx.map((x) => `fold ${formatNumber(x, 4)} ${ab.unit}`), textposition: 'middle right', textfont: { size: 11, color: FOLD },
      marker: { symbol: 'diamond-open', size: 11, color: FOLD, line: { width: 2, color: FOLD } }, meta: { folds: true },
    });
  }
  const bif = bifurcationsOf(res);
  if (bif.length) {
    const bx = bif.map((f) => (ab.key === 'frequency_Hz' ? f.frequency_Hz : f.value));
    data.push({
      type: 'scatter', mode: 'markers+text', name: 'bifurcations', x: bx, y: bif.map((f) => f.amplitude),
      text: bif.map((f, i) => `${f.kind} ${formatNumber(bx[i], 4)} ${ab.unit}`), textposition: 'top center',
      marker: { symbol: 'x', size: 11, color: '#6a4c9c' }, meta: { bifurcations: true },
    });
  }
  if (Number.isFinite(selected)) {
    const sols = coexistingSolutions(res, selected);
    data.push({
      type: 'scatter', mode: 'markers', name: `solutions at ${formatNumber(selected, 4)} ${ab.unit}`, x: sols.map((s) => s.x), y: sols.map((s) => s.amplitude),
      marker: { size: 12, symbol: sols.map((s) => (s.stable ? 'circle' : 'circle-open')), color: '#d98410', line: { width: 2, color: '#d98410' } },
      meta: { selected: true },
    });
    layout.shapes = [{ type: 'line', xref: 'x', yref: 'paper', x0: selected, x1: selected, y0: 0, y1: 1, line: { color: '#d98410', width: 1, dash: 'dot' } }];
  }
  layout.xaxis = axis(xTitle);
  layout.yaxis = axis(yTitle, { rangemode: 'tozero' });
  return { data, layout };
}

/** Table rows of the folds: [{branch, x, amplitude}] in the abscissa's and the signal's units. */
export function foldRows(res) {
  const ab = abscissaOf(res);
  const rows = [];
  (res.branches || []).forEach((b, i) => {
    const list = (b.folds && b.folds.length) ? b.folds : [];
    for (const f of list) rows.push({ branch: i + 1, x: ab.key === 'frequency_Hz' ? f.frequency_Hz : f.value, amplitude: f.amplitude });
  });
  if (!rows.length) for (const f of foldsOf(res)) rows.push({ branch: 1, x: ab.key === 'frequency_Hz' ? f.frequency_Hz : f.value, amplitude: f.amplitude });
  return rows.sort((u, w) => u.x - w.x);
}

/** Legend text of one coexisting rig loop: its dynamic stiffness, stability and how many starts reached it. */
export function loopLabel(lp, i) {
  const k = lp.metrics ? lp.metrics.dynamic_stiffness_Nm_per_deg : null;
  const st = lp.stable === true ? 'stable' : lp.stable === false ? 'unstable' : 'stability not computed';
  const fam = lp.neutral > 0 ? ', one of a family' : '';
  return `loop ${i + 1}: k_dyn ${formatNumber(k, 3)} N·m/° · ${st}${fam} · ${(lp.starts || []).length} start${(lp.starts || []).length === 1 ? '' : 's'}`;
}

/**
 * coexistingLoopsFigure(res) -> {data, layout}: every steady torsion-rig loop the multi-start search
 * found (job kind `coexisting-loops`), torque [N·m] against twist [°]; unstable loops dashed, loops
 * whose stability was not computed dotted.
 */
export function coexistingLoopsFigure(res, { uirevision = 'coexisting-loops' } = {}) {
  const x = axisTitle('twist', '°');
  const y = axisTitle('torque of the held side', 'N·m');
  if (!res || !(res.loops || []).length) return emptyFigure('no coexisting loops computed yet', { x, y, uirevision });
  const layout = baseLayout({ uirevision, x, y });
  const data = res.loops.map((lp, i) => ({
    type: 'scatter', mode: 'lines', name: loopLabel(lp, i), x: [...lp.twist_deg, lp.twist_deg[0]], y: [...lp.torque_Nm, lp.torque_Nm[0]],
    line: { color: color(i), width: 2, dash: lp.stable === false ? 'dash' : lp.stable == null ? 'dot' : 'solid' },
    meta: { loop: i + 1, stable: lp.stable },
  }));
  return { data, layout };
}
