// Time histories of POST /api/simulate: chosen signals stacked by quantity (one panel per display unit),
// speeds in rpm, angles in degrees, torques in N·m; relative angles between two inertias are derived here.

import { axisTitle, signalDisplay, signalLabel, signalQuantity } from '../units.js';
import { axis, baseLayout, color, decimateMinMax, emptyFigure, finiteOnly, MEASURED, stackedDomains } from './common.js';

const REL = /^rel:([^:]+):([^:]+)$/;

/** Name of a derived relative-angle signal: θ_a − θ_b. */
export function relativeName(a, b) { return `rel:${a}:${b}`; }

/** The API signals a selection needs (a relative angle needs both nodes' angles). */
export function requiredSignals(selection) {
  const out = [];
  for (const s of selection) {
    const m = REL.exec(s);
    const need = m ? [`${m[1]}.angle`, `${m[2]}.angle`] : [s];
    for (const n of need) if (!out.includes(n)) out.push(n);
  }
  return out;
}

/** Values (display units) and label of one selected signal; null when the answer lacks it. */
export function signalSeries(sim, name) {
  const m = REL.exec(name);
  if (m) {
    const a = sim.signals[`${m[1]}.angle`];
    const b = sim.signals[`${m[2]}.angle`];
    if (!a || !b) return null;
    const unit = (sim.units && sim.units[`${m[1]}.angle`]) || 'rad';
    const { unit: du, factor } = signalDisplay(`${m[1]}.angle`, unit);
    return { label: `θ ${m[1]} − θ ${m[2]}`, unit: du, group: 'relative angle', values: a.map((v, i) => (v - b[i]) * factor) };
  }
  const v = sim.signals[name];
  if (!v) return null;
  const { unit, factor } = signalDisplay(name, sim.units ? sim.units[name] : undefined);
  const q = signalQuantity(name);
  return { label: signalLabel(name), unit, group: `${q === 'twist' ? 'twist' : q}`, values: factor === 1 ? v.slice() : v.map((x) => x * factor) };
}

const GROUP_TITLE = { speed: 'speed', angle: 'angle', 'relative angle': 'relative angle', torque: 'torque', twist: 'twist',
  twist_rate: 'twist rate', acceleration: 'acceleration', capacity: 'friction capacity', state: 'state' };

/**
 * timeFigure(sim, selection, {measured, maxPoints}) -> {data, layout}
 * One panel per (quantity, unit), stacked, sharing the time axis.
 * measured: [{name, time_s, values, unit, group}] drawn in black in the panel of its group.
 */
export function timeFigure(sim, selection, { measured = [], maxPoints = 4000, uirevision = 'time' } = {}) {
  const xTitle = axisTitle('time', 's');
  if (!sim || !sim.time_s || selection.length === 0) return emptyFigure(sim ? 'choose signals to plot' : 'no simulation yet', { x: xTitle, y: '', uirevision });
  const series = selection.map((s) => [s, signalSeries(sim, s)]).filter(([, v]) => v);
  const groups = [];
  const key = (s) => `${s.group}|${s.unit}`;
  for (const [, s] of series) if (!groups.some((g) => g.key === key(s))) groups.push({ key: key(s), group: s.group, unit: s.unit });
  for (const m of measured) if (!groups.some((g) => g.key === `${m.group}|${m.unit}`)) groups.push({ key: `${m.group}|${m.unit}`, group: m.group, unit: m.unit });
  const domains = stackedDomains(groups.length, groups.length > 3 ? 0.04 : 0.07);
  const layout = baseLayout({ uirevision });
  layout.margin.l = 72;
  layout.height = undefined;
  const data = [];
  groups.forEach((g, i) => {
    const ax = i === 0 ? 'yaxis' : `yaxis${i + 1}`;
    layout[ax] = axis(axisTitle(GROUP_TITLE[g.group] || g.group, g.unit), { domain: domains[i], tickformat: '.6~g' });
  });
  const xAnchor = groups.length === 1 ? 'y' : `y${groups.length}`;
  layout.xaxis = axis(xTitle, { anchor: xAnchor });
  for (let i = 1; i < groups.length; i++) layout[`yaxis${i + 1}`].anchor = 'x';
  series.forEach(([name, s], i) => {
    const gi = groups.findIndex((g) => g.key === key(s));
    const d = decimateMinMax(sim.time_s, s.values, maxPoints);
    data.push({
      type: 'scatter', mode: 'lines', name: `${s.label} [${s.unit}]`, x: d.x, y: finiteOnly(d.y),
      xaxis: 'x', yaxis: gi === 0 ? 'y' : `y${gi + 1}`, line: { color: color(i), width: 1.5 },
      meta: { signal: name },
    });
  });
  measured.forEach((m) => {
    const gi = groups.findIndex((g) => g.key === `${m.group}|${m.unit}`);
    const d = decimateMinMax(m.time_s, m.values, maxPoints);
    data.push({
      type: 'scatter', mode: 'lines', name: `measured: ${m.name} [${m.unit}]`, x: d.x, y: finiteOnly(d.y),
      xaxis: 'x', yaxis: gi === 0 ? 'y' : `y${gi + 1}`, line: { color: MEASURED, width: 1.2, dash: 'dot' },
    });
  });
  // x axes of the upper panels follow the bottom one
  return { data, layout };
}

/** Signals offered by the picker, grouped by quantity, from GET /api/presets/{name}/signals. */
export function signalChoices(info) {
  const signals = (info && info.signals) || [];
  const groups = {};
  for (const s of signals) {
    const q = signalQuantity(s);
    (groups[q] ||= []).push(s);
  }
  return groups;
}
