// The Diagnosis view's pure pieces (job kind `diagnose`, docs/diagnosis.md "Report"): the request, the
// report normalised for display (verdict, steps with their named effect and parameters, ranking, nuisance
// terms), text formatters that never print a raw object, null, undefined or NaN, and the overlays of
// measured and modelled curves per test (one test, or a small multiple of all of them).

import { axisTitle, formatNumber } from '../units.js';
import { axis, baseLayout, color, emptyFigure, finiteOnly, MEASURED, stackedDomains } from './common.js';

/** The core's measurement kinds (dataset kinds too; `time_series` is a dataset kind the diagnosis does not read). */
export const DIAGNOSIS_KINDS = ['torsion_rig', 'dynamic_stiffness', 'order_tracks'];

/** The effect vocabulary when the server does not list it (GET /api/diagnosis/vocabulary). */
export const FALLBACK_EFFECTS = ['viscous_damping', 'coulomb_friction', 'centrifugal_friction', 'angle_dependent_friction',
  'clearance', 'stiffening_stage', 'stiction', 'fractional_damping', 'spring_mass'].map((name) => ({ name, title: name.replace(/_/g, ' '), parameters: [] }));

export const DASH = '—';

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);

/** "1.685 N·m", "12.6°", "0.57" (unit "-" or ""), "—" when not a finite number. */
export function withUnit(v, unit = '', sig = 4) {
  if (!isNum(v)) return DASH;
  const s = formatNumber(v, sig);
  if (!unit || unit === '-' || unit === '–') return s;
  return unit === '°' ? `${s}°` : `${s} ${unit}`;
}

/** A fraction as a percentage: 0.1015 -> "10.15 %"; "—" when missing. */
export function percent(v, digits = 2) {
  if (!isNum(v)) return DASH;
  return `${(v * 100).toFixed(Math.abs(v) >= 0.1 ? Math.max(0, digits - 1) : digits)} %`;
}

/** Any value as display text: numbers formatted, strings kept, lists joined, objects never printed raw. */
export function text(v, fallback = DASH) {
  if (v === null || v === undefined) return fallback;
  if (typeof v === 'number') return isNum(v) ? formatNumber(v, 4) : fallback;
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v === 'string') return v.trim() === '' ? fallback : v;
  if (Array.isArray(v)) return v.length ? v.map((x) => text(x, fallback)).join(', ') : fallback;
  if (typeof v === 'object' && 'value' in v) return withUnit(v.value, v.unit);
  if (typeof v === 'object' && 'text' in v) return text(v.text, fallback);
  return fallback;
}

/** Does shown text carry a value that leaked unformatted? (used by the tests, and as a last guard) */
export function leakedValues(s) {
  return (String(s).match(/\[object Object\]|\bnull\b|\bundefined\b|\bNaN\b/g) || []);
}

// ------------------------------------------------------------------------------------------ request

/**
 * The diagnose job's body: the dataset, the baseline (rig tests, stiffness tables), the measurement kind
 * when the dataset says it, and for order tracks the preset they are compared with (their baseline is
 * the preset itself, so no baseline is sent).
 */
export function diagnoseRequest({ dataset, kind = '', baseline = [], model = '' } = {}) {
  const body = { dataset };
  if (DIAGNOSIS_KINDS.includes(kind)) body.kind = kind;
  if (kind === 'order_tracks') {
    if (model) body.model = { preset: model };
  } else {
    body.baseline = [...new Set(baseline.filter(Boolean))];
  }
  return body;
}

// ------------------------------------------------------------------------------------------- report

const INTERVAL = { wald: 'Wald', profile: 'profile likelihood' };

/** `centrifugal_friction.torque_at_1000rpm_Nm` -> {effect, name, label}. */
export function splitKey(key, effects = []) {
  const i = key.indexOf('.');
  const effect = i > 0 ? key.slice(0, i) : '';
  const name = i > 0 ? key.slice(i + 1) : key;
  const meta = (effects.find((e) => e.name === effect) || { parameters: [] }).parameters.find((p) => p.name === name);
  const label = meta && meta.description ? meta.description : name.replace(/_(Nm_per_deg|Nms_per_deg|Nm|deg_s|deg|kgm2|rpm|Hz|s)$/, '').replace(/_/g, ' ');
  return { effect, name, label };
}

/** One fitted parameter as rows of display text. */
export function parameterRow(key, p, effects = []) {
  const { effect, name, label } = splitKey(key, effects);
  const entry = p && typeof p === 'object' ? p : { value: p };
  const unit = entry.unit && entry.unit !== '-' ? entry.unit : '';
  const ci = Array.isArray(entry.ci95) && entry.ci95.length === 2 && entry.ci95.every(isNum) ? entry.ci95 : null;
  const value = withUnit(entry.value, unit);
  const stderr = isNum(entry.stderr) ? withUnit(entry.stderr, unit, 2) : '';
  // enough digits that the two bounds differ in print (a tight interval around 1.685 is 1.6795 … 1.6902)
  const sig = ci ? Math.min(8, Math.max(4, 2 + Math.ceil(Math.log10(Math.max(Math.abs(ci[0]), Math.abs(ci[1])) / Math.max(ci[1] - ci[0], 1e-300))))) : 4;
  const interval = ci ? `${withUnit(ci[0], unit, sig)} … ${withUnit(ci[1], unit, sig)}` : '';
  const method = INTERVAL[entry.interval] || '';
  const line = [
    `${label} = ${isNum(entry.value) ? formatNumber(entry.value, 4) : DASH}${isNum(entry.stderr) ? ` ± ${formatNumber(entry.stderr, 2)}` : ''}${unit ? (unit === '°' ? '°' : ` ${unit}`) : ''}`,
    interval ? `95 % interval ${interval}${method ? ` (${method})` : ''}` : '',
  ].filter(Boolean).join(' · ');
  return { key, effect, name, label, unit: unit || DASH, value, stderr: stderr || DASH, interval: interval || DASH, method: method || DASH, note: typeof entry.note === 'string' ? entry.note : '', line };
}

function parameterRows(params, effects) {
  return Object.entries(params && typeof params === 'object' ? params : {}).map(([k, p]) => parameterRow(k, p, effects));
}

function rankingRows(list, step, named) {
  return (Array.isArray(list) ? list : []).map((r) => ({
    step,
    name: r.name || r.effect || DASH,
    gap: r.gap_cv ?? r.gap,
    reducedChi2: r.reduced_chi2,
    drop: r.significance,
    threshold: r.threshold,
    significant: r.significant === true ? 'yes' : r.significant === false ? 'no' : DASH,
    ownEvidence: r.own_evidence === true ? 'yes' : r.own_evidence === false ? `no${r.own_evidence_reason ? `: ${r.own_evidence_reason}` : ''}` : DASH,
    named: r.name === named,
  }));
}

/** chi2_limit(N) of dmflab.diagnosis.workflow, for reports older than the verdict. */
export function chi2Limit(N) { return 1 + Math.max(0.5, 4 * Math.sqrt(2 / Math.max(N || 1, 1))); }

function normalizeVerdict(r, steps) {
  const d = r.verdict_detail && typeof r.verdict_detail === 'object' ? r.verdict_detail : null;
  const status = typeof r.verdict === 'string' ? r.verdict : d && d.status;
  if (status) {
    return {
      status, estimated: false,
      text: (d && typeof d.text === 'string' && d.text) || '',
      reducedChi2: d ? d.reduced_chi2 : undefined, limit: d ? d.chi2_limit : undefined,
      worstTests: (d && Array.isArray(d.worst_tests) ? d.worst_tests : []).map((t) => ({ name: t.name, reducedChi2: t.reduced_chi2, gap: t.gap })),
      worstRegions: (d && Array.isArray(d.worst_regions) ? d.worst_regions : []).map((t) => ({ name: t.name, gap: t.gap })),
    };
  }
  // an older report: the same rule on the final model's held-out reduced χ², marked as the dashboard's
  const N = r.noise && r.noise.residuals;
  const last = steps[steps.length - 1];
  const named = (r.effects_added || []).length > 0;
  let red;
  if (last) red = last.named === 'none' || !last.named ? last.reducedChi2 : (last.ranking.find((x) => x.named) || {}).reducedChi2;
  if (!isNum(red) || !isNum(N)) return null;
  const limit = chi2Limit(N);
  const st = red <= limit ? 'explained' : named ? 'partly explained' : 'not explained';
  return { status: st, estimated: true, text: '', reducedChi2: red, limit, worstTests: [], worstRegions: [] };
}

function normalizeNuisance(n, testNames) {
  if (!n || typeof n !== 'object') return null;
  const per = (k) => (n[k] && typeof n[k] === 'object' && !Array.isArray(n[k]) ? n[k] : {});
  const off = per('torque_offset_Nm');
  const drift = per('torque_drift_Nm_per_s');
  const out = per('outliers_removed');
  const ids = [...new Set([...testNames, ...Object.keys(off), ...Object.keys(drift), ...Object.keys(out)])]
    .filter((t) => t in off || t in drift || t in out);
  const rows = ids.map((t) => ({ test: t, offset: off[t], drift: drift[t], outliers: out[t] }));
  const a = n.angle_offset_deg && typeof n.angle_offset_deg === 'object' ? n.angle_offset_deg : null;
  let angle = '';
  if (a) {
    angle = a.fitted === false ? 'angle offset: not fitted'
      : `angle offset ${parameterRow('angle_offset_deg', { ...a, unit: '°' }).line.replace(/^angle offset = /, '')}`;
  }
  if (!rows.length && !angle) return null;
  return { rows, angle };
}

/**
 * The report as the view shows it. Accepts DiagnosisReport.as_dict() with or without the newer keys
 * (verdict, verdict_detail, nuisance, steps[].parameters with intervals, ranking[].own_evidence).
 */
export function normalizeReport(r, { effects = [] } = {}) {
  if (!r || typeof r !== 'object') return null;
  const added = Array.isArray(r.effects_added) ? r.effects_added : (r.missing_effect && r.missing_effect !== 'none' ? [r.missing_effect] : []);
  const steps = (Array.isArray(r.steps) ? r.steps : []).map((s, i) => {
    const named = typeof s.named === 'string' ? s.named : 'none';
    return {
      step: s.step ?? i + 1,
      model: Array.isArray(s.model) ? s.model : [],
      named,
      parameters: parameterRows(s.parameters, effects),
      gapBefore: s.gap_cv, gapAfter: s.gap_cv_after,
      reducedChi2: s.reduced_chi2,
      ranking: rankingRows(s.ranking, s.step ?? i + 1, named),
      rejected: (Array.isArray(s.rejected) ? s.rejected : []).concat(Array.isArray(s.skipped) ? s.skipped : []).map((x) => ({ name: x.name || DASH, reason: x.reason || '' })),
      evidence: (Array.isArray(s.evidence) ? s.evidence : []).map((x) => text(x, '')).filter(Boolean),
    };
  });
  const tests = (Array.isArray(r.tests) ? r.tests : []).map((t, i) => ({
    name: t.name || `test ${i + 1}`, unit: t.unit || '', gapBefore: t.gap_before, gapAfter: t.gap_after,
    conditions: conditionText(t),
    regions: (t.regions || []).map((g) => ({ name: String(g.name || '').replace(/_/g, ' '), gapBefore: g.gap_before, gapAfter: g.gap_after })),
  }));
  const comparisons = (Array.isArray(r.comparisons) ? r.comparisons : []).map((c, i) => ({ ...c, name: c.name || `curve ${i + 1}` }));
  const e = r.effect && typeof r.effect === 'object' ? r.effect : null;
  const evidence = e && Array.isArray(e.evidence) ? e.evidence.map((x) => text(x, '')).filter(Boolean)
    : typeof r.evidence === 'string' ? [r.evidence] : [];
  // the first step's parameters are the named effect's; a report without steps has them at the top
  if (steps.length && !steps.some((s) => s.parameters.length) && r.parameters && added.length === 1) {
    const s = steps.find((x) => x.named === added[0]);
    if (s) s.parameters = parameterRows(r.parameters, effects);
  }
  return {
    kind: r.kind || '',
    baseline: Array.isArray(r.baseline) ? r.baseline : [],
    effectsAdded: added,
    missing: r.missing_effect || (added[0] ?? 'none'),
    title: e && e.title ? e.title : '',
    description: e && e.description ? e.description : '',
    source: e && e.source ? e.source : '',
    evidence,
    verdict: normalizeVerdict(r, steps),
    steps, tests, comparisons,
    ranking: steps.length ? steps.flatMap((s) => s.ranking) : rankingRows(r.ranking, 1, added[0]),
    nuisance: normalizeNuisance(r.nuisance, comparisons.map((c) => c.name)),
    gapBefore: r.gap_before, gapAfter: r.gap_after, gapNoise: r.gap_noise, gapUnit: r.gap_unit || '',
    gapPreset: r.gap_preset,
    summary: typeof r.description === 'string' ? r.description : '',
  };
}

/** "0 rpm · ±10° at 1 Hz · pretwist 12°" from a test's conditions (rig tests; other kinds give ''). */
export function conditionText(t) {
  const parts = [];
  if (isNum(t.speed_rpm)) parts.push(`${formatNumber(t.speed_rpm, 4)} rpm`);
  if (isNum(t.amplitude_deg)) parts.push(`±${formatNumber(t.amplitude_deg, 3)}°${isNum(t.frequency_Hz) ? ` at ${formatNumber(t.frequency_Hz, 3)} Hz` : ''}`);
  if (isNum(t.pretwist_deg) && Math.abs(t.pretwist_deg) >= 0.05) parts.push(`pretwist ${formatNumber(t.pretwist_deg, 3)}°`);
  if (isNum(t.load)) parts.push(`load ${formatNumber(t.load, 3)}`);
  return parts.join(' · ');
}

/** The verdict as one sentence: the server's text, else built from its numbers. */
export function verdictText(v, report = {}) {
  if (!v) return '';
  if (v.text) return v.text;
  const head = `${v.status[0].toUpperCase()}${v.status.slice(1)}`;
  const chi = isNum(v.reducedChi2) ? `held-out reduced χ² ${formatNumber(v.reducedChi2, 3)}${isNum(v.limit) ? ` ${v.reducedChi2 <= v.limit ? '≤' : '>'} ${formatNumber(v.limit, 3)}` : ''}` : '';
  const gap = isNum(report.gapAfter) ? `gap ${percent(report.gapAfter)}${isNum(report.gapNoise) ? ` against ${percent(report.gapNoise)} from the noise alone` : ''}` : '';
  return `${head}: ${[chi, gap].filter(Boolean).join('; ')}${v.estimated ? ' (the dashboard applied the rule of docs/diagnosis.md: this server\'s report carries no verdict)' : ''}.`;
}

export function effectTitle(name, effects = []) {
  if (!name || name === 'none') return 'nothing missing';
  const e = effects.find((x) => x.name === name);
  return e && e.title ? e.title : name.replace(/_/g, ' ');
}

// ------------------------------------------------------------------------------------------- figures

const STYLE = {
  measured: { mode: 'markers', marker: { color: MEASURED, size: 4, opacity: 0.8 } },
  preset: { mode: 'lines', line: { color: '#b07d2b', width: 1.5, dash: 'dot' } },
  before: { mode: 'lines', line: { color: '#8a8f98', width: 1.8, dash: 'dash' } },
  after: { mode: 'lines', line: { color: color(0), width: 2.2 } },
};
const LABEL = { measured: 'measured', preset: 'preset as given', before: 'baseline (calibrated)', after: 'with the named effects' };

/** Axes of a comparison curve by the report's kind. */
export function curveAxes(kind, c) {
  const m = (c && c.measured) || {};
  if (kind === 'order_tracks' || (Array.isArray(m.x) && !Array.isArray(m.twist_deg))) return { x: 'x', y: 'y', xTitle: axisTitle('engine speed', 'rpm'), yTitle: axisTitle('order amplitude', orderUnit(c && c.name)) };
  if (kind === 'dynamic_stiffness' || Array.isArray(m.k_dyn_Nm_per_deg)) return { x: 'frequency_Hz', y: 'k_dyn_Nm_per_deg', y2: 'lag_deg', xTitle: axisTitle('frequency', 'Hz'), yTitle: axisTitle('dynamic stiffness k_dyn', 'N·m/°'), y2Title: axisTitle('lag angle ψ', '°') };
  return { x: 'twist_deg', y: 'torque_Nm', xTitle: axisTitle('twist θ', '°'), yTitle: axisTitle('torque', 'N·m') };
}

function orderUnit(name) {
  const s = String(name || '');
  if (/\.speed\b/.test(s)) return 'rpm';
  if (/torque/.test(s)) return 'N·m';
  if (/twist|angle/.test(s)) return '°';
  return '–';
}

function traces(c, ax, { xaxis = 'x', yaxis = 'y', showlegend = true, which = ax.y } = {}) {
  const out = [];
  for (const part of ['measured', 'preset', 'before', 'after']) {
    const cur = c[part];
    if (!cur || !Array.isArray(cur[ax.x]) || !Array.isArray(cur[which])) continue;
    out.push({ type: 'scatter', name: LABEL[part], legendgroup: part, showlegend, xaxis, yaxis, x: finiteOnly(cur[ax.x]), y: finiteOnly(cur[which]), ...STYLE[part], ...(part === 'measured' && ax.x !== 'twist_deg' ? { mode: 'markers', marker: { ...STYLE.measured.marker, size: 6 } } : {}) });
  }
  return out;
}

/** One test: measured and modelled curves overlaid (twist against torque; k_dyn and lag; order amplitude). */
export function comparisonOverlay(c, { kind = '', title = '', uirevision = 'diagnosis-one' } = {}) {
  const ax = curveAxes(kind, c);
  if (!c || !c.measured) return emptyFigure('no comparison for this test', { x: ax.xTitle, y: ax.yTitle, uirevision });
  if (ax.y2 && Array.isArray(c.measured[ax.y2])) {
    const [d1, d2] = stackedDomains(2, 0.1);
    const layout = baseLayout({ uirevision, title });
    layout.xaxis = axis(ax.xTitle, { anchor: 'y2' });
    layout.yaxis = axis(ax.yTitle, { domain: d1 });
    layout.yaxis2 = axis(ax.y2Title, { domain: d2, anchor: 'x' });
    return { data: [...traces(c, ax), ...traces(c, ax, { yaxis: 'y2', showlegend: false, which: ax.y2 })], layout };
  }
  const layout = baseLayout({ uirevision, title, x: ax.xTitle, y: ax.yTitle });
  if (ax.x === 'twist_deg') { layout.xaxis.zeroline = true; layout.yaxis.zeroline = true; }
  return { data: traces(c, ax), layout };
}

/**
 * Every test in a small multiple: one panel per comparison (a grid of `columns`), the same legend once,
 * axis titles on the outer panels only; the panel titles name the test and its conditions.
 */
export function comparisonGrid(comparisons, { kind = '', labels = {}, columns = 0, uirevision = 'diagnosis-grid' } = {}) {
  const list = (comparisons || []).filter((c) => c && c.measured);
  const ax = curveAxes(kind, list[0]);
  if (list.length === 0) return emptyFigure('no comparisons in the report', { x: ax.xTitle, y: ax.yTitle, uirevision });
  const n = list.length;
  const cols = columns || Math.min(n, Math.ceil(Math.sqrt(n * 1.6)));
  const rows = Math.ceil(n / cols);
  const gx = 0.035;
  const gy = rows > 1 ? 0.075 : 0;
  const w = (1 - gx * (cols - 1)) / cols;
  const hgt = (1 - gy * (rows - 1)) / rows;
  const layout = baseLayout({ uirevision, extra: { showlegend: true } });
  layout.margin = { l: 60, r: 12, t: 24, b: 48 };
  layout.legend = { ...layout.legend, orientation: 'h', x: 0, xanchor: 'left', y: 1.0, yanchor: 'bottom' };
  layout.annotations = [];
  const data = [];
  list.forEach((c, i) => {
    const r = Math.floor(i / cols);
    const k = i % cols;
    const sx = i === 0 ? '' : String(i + 1);
    const x0 = k * (w + gx);
    const y1 = 1 - r * (hgt + gy);
    layout[`xaxis${sx}`] = axis(r === rows - 1 || i + cols >= n ? ax.xTitle : '', { domain: [x0, x0 + w], anchor: `y${sx}`, tickfont: { size: 9 }, zeroline: ax.x === 'twist_deg' });
    layout[`yaxis${sx}`] = axis(k === 0 ? ax.yTitle : '', { domain: [Math.max(0, y1 - hgt), y1], anchor: `x${sx}`, tickfont: { size: 9 }, zeroline: ax.x === 'twist_deg' });
    layout.annotations.push({ text: labels[c.name] ? `${c.name} · ${labels[c.name]}` : c.name, showarrow: false, xref: 'paper', yref: 'paper', x: x0 + w / 2, y: y1, xanchor: 'center', yanchor: 'bottom', font: { size: 10, color: '#1d2430' } });
    data.push(...traces(c, ax, { xaxis: `x${sx}`, yaxis: `y${sx}`, showlegend: i === 0 }));
  });
  // the top row's panel titles sit just above it: the legend goes above them
  layout.margin.t = 56;
  layout.legend.y = 1.035;
  return { data, layout, grid: { rows, cols } };
}

/**
 * Measured torsion-rig tests from a dataset's stored columns (before any diagnosis): one loop per test
 * (the `test_id` labels are stored as codes in order of appearance), twist from the angle column —
 * never from `pretwist_deg`.
 */
export function measuredTests(columns, units = {}) {
  const names = Object.keys(columns || {});
  const tw = names.find((n) => /^(angle|twist|theta|winkel)/i.test(n)) || names.find((n) => /(angle|twist|winkel)/i.test(n) && !/pre_?twist/i.test(n));
  const tq = names.find((n) => /torque|moment/i.test(n));
  if (!tw || !tq) return [];
  const k = String(units[tw] || (/_rad$/.test(tw) ? 'rad' : '')).toLowerCase().startsWith('rad') ? 180 / Math.PI : 1;
  const id = names.find((n) => /^(test_?id|test|versuch)$/i.test(n));
  const groups = new Map();
  const codes = id ? columns[id] : null;
  for (let i = 0; i < columns[tw].length; i++) {
    const key = codes ? codes[i] : 0;
    if (!groups.has(key)) groups.set(key, { twist_deg: [], torque_Nm: [] });
    const g = groups.get(key);
    g.twist_deg.push(columns[tw][i] === null ? null : columns[tw][i] * k);
    g.torque_Nm.push(columns[tq][i]);
  }
  return [...groups.entries()].map(([code, g], i) => ({ name: codes ? `test ${Number.isFinite(code) ? code + 1 : i + 1}` : 'measured', measured: g }));
}
