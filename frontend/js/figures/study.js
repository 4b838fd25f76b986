// Parameter studies (job kind `parameter-study`): the request of a design over preset parameters, the
// responses of every run and the main effects of two-level designs (003 Table 2: mean(y | +) − mean(y | −)).

import { axisTitle, formatNumber } from '../units.js';
import { axis, baseLayout, color, emptyFigure, finiteOnly, stackedDomains } from './common.js';

/** The designs the view offers: [value, label]. */
export const STUDY_DESIGNS = [
  ['table-2', '003 Table 2 — 2^(4−1) on driveline-4cyl'],
  ['fractional-factorial', 'two-level factorial 2^k / 2^(k−p)'],
  ['one-at-a-time', 'one-at-a-time'],
  ['grid', 'grid (every combination)'],
];
export const TABLE_2_PRESET = 'driveline-4cyl';
/** The server's bound on the runs of one study. */
export const MAX_STUDY_RUNS = 256;

/** 003 Table 2's factors as dmflab.calibration.driveline.TABLE_2 defines them (for the view's description). */
export const TABLE_2_FACTORS = [
  { letter: 'A', name: 'arc_spring_stiffness', sets: 'k1_arc, k2_arc', low: 6, high: 26, unit: 'N·m/°' },
  { letter: 'B', name: 'input_shaft_stiffness', sets: 'k_input', low: 0.75, high: 1.25, unit: '× nominal' },
  { letter: 'C', name: 'driveshaft_stiffness', sets: 'k_ds_left, k_ds_right', low: 0.75, high: 1.25, unit: '× nominal' },
  { letter: 'D = ABC', name: 'rig_inertia', sets: 'J_rig', low: 1.5, high: 10, unit: 'kg·m²' },
];

const round4 = (v) => Number(v.toPrecision(4));

/**
 * Default levels of a parameter from its metadata {value, low, high}: ±20 % around the value kept inside
 * the plausible range (the range's ends for a zero value); two levels for two-level designs and
 * one-at-a-time (the nominal run is added by the design), three (low, value, high) for grids.
 */
export function defaultLevels(meta, design) {
  const { value, low, high } = meta;
  let lo = value !== 0 ? value * 0.8 : low;
  let hi = value !== 0 ? value * 1.2 : high;
  if (lo > hi) [lo, hi] = [hi, lo];
  lo = Math.max(lo, low);
  hi = Math.min(hi, high);
  if (!(hi > lo)) { lo = low; hi = high; }
  const two = [round4(lo), round4(hi)];
  return design === 'grid' ? [two[0], round4(value), two[1]].filter((v, i, a) => a.indexOf(v) === i) : two;
}

/** "k_2a=15000:30000" -> ['k_2a', [15000, 30000]] (the CLI's --factor syntax, also the URL's). */
export function parseLevelSpec(text) {
  const i = String(text).indexOf('=');
  if (i <= 0) return null;
  const vals = text.slice(i + 1).split(':').filter((x) => x !== '').map(Number);
  return [text.slice(0, i), vals.every(Number.isFinite) ? vals : []];
}
export function levelSpec(name, values) { return `${name}=${values.join(':')}`; }

/** Parse the text of a level input ("0.8, 1.2" or "0.8 1.2"): numbers, or an Error with the rule. */
export function parseLevels(text, design) {
  const parts = String(text).split(/[\s,;]+/).filter(Boolean);
  if (parts.length === 0) throw new Error('needs levels');
  const v = parts.map(Number);
  if (!v.every(Number.isFinite)) throw new Error('levels must be numbers');
  if (design === 'fractional-factorial') {
    if (v.length !== 2) throw new Error('a two-level design needs exactly two levels: low, high');
    if (v[0] === v[1]) throw new Error('low and high must differ');
  }
  if (v.length > 64) throw new Error('at most 64 levels');
  return v;
}

/** Number of runs of a design (as the server counts them); factors: [{name, values}]. */
export function studyRuns(design, factors, generators = {}) {
  if (design === 'table-2') return 8;
  if (factors.length === 0) return 0;
  if (design === 'fractional-factorial') return 2 ** (factors.length - Object.keys(generators).filter((g) => factors.some((f) => f.name === g)).length);
  if (design === 'grid') return factors.reduce((n, f) => n * f.values.length, 1);
  return 1 + factors.reduce((n, f) => n + f.values.length, 0);
}

/**
 * Request body of a parameter-study job. o = {design, params: [names], levels: {name: [values]},
 * generators: {name: word}, response: 'modes'|'hysteresis', speed (rpm or null), nModes, fMax,
 * amplitude, frequency, staticLoad}.
 */
export function studyRequest(model, o) {
  const response = o.response === 'hysteresis' && o.design !== 'table-2'
    ? { analysis: 'hysteresis', amplitude_deg: o.amplitude, frequency_Hz: o.frequency, speed_rpm: o.speed ?? 0 }
    : { analysis: 'modes', n_modes: o.nModes, f_max_Hz: o.fMax, ...(o.speed !== null && o.speed !== undefined ? { speed_rpm: o.speed } : {}) };
  if (o.design === 'table-2') return { model, design: 'table-2', static_load_Nm: o.staticLoad, response };
  const factors = o.params.map((name) => {
    const v = o.levels[name] || [];
    return o.design === 'fractional-factorial' ? { name, low: v[0], high: v[1] } : { name, values: v };
  });
  const body = { model, design: o.design, factors, response };
  const gens = Object.fromEntries(Object.entries(o.generators || {}).filter(([g, w]) => w && o.params.includes(g)));
  if (o.design === 'fractional-factorial' && Object.keys(gens).length) body.generators = gens;
  return body;
}

/** The job's result -> {kind, factors, generators, levels, runs, coded, names, units, responses, effects, overrides}. */
export function normalizeStudy(res) {
  if (!res) return null;
  const d = res.design || {};
  const factors = d.factors || [];
  return {
    kind: d.kind || '', factors, generators: d.generators || {}, levels: d.levels || {},
    runs: (d.runs || []).map((r, i) => ({ run: r.run ?? i + 1, values: Object.fromEntries(factors.map((f) => [f, r[f]])) })),
    coded: d.coded || null,
    names: res.response_names || [], units: res.response_units || [],
    responses: (res.responses || []).map((row) => row.map((v) => (v === null ? NaN : v))),
    effects: res.main_effects || null,
    overrides: res.overrides || null,
  };
}

/** "f1_Hz" -> "f1", "dynamic_stiffness_Nm_per_deg" -> "dynamic stiffness" (the unit goes to the axis). */
export function responseLabel(name) {
  return String(name).replace(/_(Hz|Nm_per_deg|deg|J|Nm|rpm)$/, '').replace(/_/g, ' ');
}

/** Responses grouped by unit; a response no run has (a mode above f_max in every run) is left out. */
function groupsByUnit(study) {
  const has = (j) => study.responses.some((row) => Number.isFinite(row[j]));
  const idx = study.names.map((_, j) => j).filter(has);
  const units = [...new Set(idx.map((j) => study.units[j]))];
  return units.map((u) => ({ unit: u, idx: idx.filter((j) => study.units[j] === u) }));
}

function runHover(study, i) {
  const r = study.runs[i];
  return r ? study.factors.map((f) => `${f} = ${formatNumber(r.values[f], 4)}`).join('<br>') : '';
}

/** Every response of every run: x the run number, one trace per response, one panel per unit. */
export function studyResponseFigure(study, { uirevision = 'study-runs', emptyUnit = 'Hz' } = {}) {
  const x = 'run';
  if (!study || study.responses.length === 0) return emptyFigure('no parameter study run yet', { x, y: axisTitle(emptyUnit === 'Hz' ? 'natural frequency' : 'response', emptyUnit), uirevision });
  const groups = groupsByUnit(study);
  const domains = stackedDomains(groups.length);
  const layout = baseLayout({ uirevision });
  const runs = (study.runs.length ? study.runs.map((r) => r.run) : study.responses.map((_, i) => i + 1)).map(String);
  groups.forEach((g, gi) => {
    const label = g.unit === 'Hz' ? 'natural frequency' : g.idx.length === 1 ? responseLabel(study.names[g.idx[0]]) : 'response';
    layout[gi === 0 ? 'yaxis' : `yaxis${gi + 1}`] = axis(axisTitle(label, g.unit), { domain: domains[gi], anchor: 'x' });
  });
  layout.xaxis = axis(x, { type: 'category', anchor: groups.length === 1 ? 'y' : `y${groups.length}` });
  const text = runs.map((_, i) => runHover(study, i));
  const data = [];
  groups.forEach((g, gi) => g.idx.forEach((j) => {
    data.push({
      type: 'scatter', mode: 'lines+markers', name: `${responseLabel(study.names[j])} [${study.units[j]}]`,
      x: runs, y: finiteOnly(study.responses.map((row) => row[j])), yaxis: gi === 0 ? 'y' : `y${gi + 1}`,
      line: { color: color(j), width: 1, dash: 'dot' }, marker: { color: color(j), size: 7 },
      text, hovertemplate: `%{y:.4g} ${study.units[j]}<br>run %{x}<br>%{text}<extra>${responseLabel(study.names[j])}</extra>`,
    });
  }));
  return { data, layout };
}

/** Main effects as grouped bars: x the factors, one bar series per response, one panel per unit. */
export function mainEffectsFigure(study, { uirevision = 'study-effects', emptyUnit = 'Hz' } = {}) {
  const y = 'main effect';
  const unit = study && study.units.length ? study.units[0] : emptyUnit;
  if (!study) return emptyFigure('no parameter study run yet', { x: 'factor', y: axisTitle(y, unit), uirevision });
  if (!study.effects) return emptyFigure('main effects need a two-level design (factorial or 003 Table 2)', { x: 'factor', y: axisTitle(y, unit), uirevision });
  const groups = groupsByUnit(study);
  const domains = stackedDomains(groups.length);
  const layout = baseLayout({ uirevision, extra: { barmode: 'group' } });
  groups.forEach((g, gi) => {
    layout[gi === 0 ? 'yaxis' : `yaxis${gi + 1}`] = axis(axisTitle(g.idx.length === 1 ? `effect on ${responseLabel(study.names[g.idx[0]])}` : y, g.unit), { domain: domains[gi], anchor: 'x', zeroline: true });
  });
  layout.xaxis = axis('factor', { type: 'category', anchor: groups.length === 1 ? 'y' : `y${groups.length}` });
  const factors = study.factors.filter((f) => Array.isArray(study.effects[f]));
  const data = [];
  groups.forEach((g, gi) => g.idx.forEach((j) => {
    data.push({
      type: 'bar', name: `${responseLabel(study.names[j])} [${study.units[j]}]`, x: factors,
      y: finiteOnly(factors.map((f) => study.effects[f][j])), yaxis: gi === 0 ? 'y' : `y${gi + 1}`, marker: { color: color(j) },
      hovertemplate: `%{x}: %{y:.4g} ${study.units[j]}<extra>${responseLabel(study.names[j])}</extra>`,
    });
  }));
  return { data, layout };
}

/** Table of the runs: columns run, each factor, each response (with units); rows of numbers. */
export function studyRows(study, unitOf = () => '') {
  if (!study) return { columns: [], rows: [] };
  const columns = [{ key: 'run', label: 'run' },
    ...study.factors.map((f) => ({ key: `x:${f}`, label: f, unit: unitOf(f) })),
    ...study.names.map((n, j) => ({ key: `y:${n}`, label: responseLabel(n), unit: study.units[j] }))];
  const rows = study.responses.map((row, i) => {
    const r = { run: study.runs[i] ? study.runs[i].run : i + 1 };
    for (const f of study.factors) r[`x:${f}`] = study.runs[i] ? study.runs[i].values[f] : undefined;
    study.names.forEach((n, j) => { r[`y:${n}`] = Number.isFinite(row[j]) ? row[j] : undefined; });
    return r;
  });
  return { columns, rows };
}
