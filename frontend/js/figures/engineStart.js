// Engine start / stop through the DMF resonance (job kind `engine-start`): speeds and
// the DMF twist against time, the resonance crossing marked (predicted speed from the linear DMF mode,
// observed time and speed at the largest twist envelope), the block (end stop) angle drawn.

import { axisTitle } from '../units.js';
import { axis, baseLayout, color, decimateMinMax, emptyFigure, finiteOnly, stackedDomains } from './common.js';

/** x with d decimals, '–' when missing. */
export function fx(x, d = 1) {
  return x === null || x === undefined || !Number.isFinite(Number(x)) ? '–' : Number(x).toFixed(d);
}

/** Request body of an engine-start job from the view's options (engineering units). */
export function engineStartRequest(model, o) {
  const settings = {};
  const put = (k, v) => { if (v !== null && v !== undefined && v !== '' && Number.isFinite(Number(v))) settings[k] = Number(v); };
  put('starter_stall_torque', o.starter);
  put('max_fuel', o.fuel);
  put('idle_rpm', o.idle);
  put('stop_angle_deg', o.stop);
  const body = { model, case: o.case === 'stop' ? 'stop' : 'start', settings, output_step_s: 5e-4 };
  const m = Number(o.misfire);
  if (Number.isInteger(m) && m >= 1 && m <= 4) body.misfire = m;
  return body;
}

/** The summary lines of a result: peak twist, impacts, crossing predicted and observed. */
export function engineStartSummary(r) {
  if (!r) return [];
  const f = fx;
  return [
    `peak twist ${f(r.peak_twist_deg)}° at ${f(r.peak_twist_time_s, 3)} s; largest envelope ${f(r.peak_envelope_twist_deg)}°`,
    `block impacts (|twist| > ${f(r.stop_angle_deg, 0)}°): ${r.impacts}${r.impacts ? `, peak stop torque ${f(r.peak_stop_torque_Nm, 0)} N·m` : ''}`,
    `linear DMF mode ${f(r.mode_frequency_Hz, 2)} Hz → order-${f(r.order, 0)} crossing predicted at ${f(r.predicted_crossing_rpm, 0)} rpm`,
    `observed: largest twist envelope at ${f(r.observed_crossing_rpm, 0)} rpm (t = ${f(r.observed_crossing_time_s, 3)} s), twist at ${f(r.observed_frequency_Hz, 1)} Hz = order ${f(r.observed_order, 2)}`,
    `final speed ${f(r.final_speed_rpm, 0)} rpm`,
  ];
}

/** engineStartFigure(result) -> three stacked panels: speeds and DMF twist against time, the twist envelope
 * against the primary speed (the passage's resonance curve), the predicted and observed crossing marked. */
export function engineStartFigure(r, { uirevision = 'engine-start' } = {}) {
  if (!r || !Array.isArray(r.time_s) || r.time_s.length === 0) {
    return emptyFigure('run a start or a stop', { x: axisTitle('time', 's'), y: axisTitle('speed', 'rpm'), uirevision });
  }
  const [top, middle, bottom] = stackedDomains(3, 0.09);
  const line = (name, x, y, i, extra = {}) => {
    const d = decimateMinMax(x, y, 4000);
    return { type: 'scatter', mode: 'lines', name, x: d.x, y: finiteOnly(d.y), line: { color: color(i), width: 1.4 }, ...extra };
  };
  const t = r.time_s;
  const data = [
    line('primary speed', t, r.primary_speed_rpm, 0, { legendgroup: 'speed' }),
    line('secondary speed', t, r.secondary_speed_rpm, 1, { legendgroup: 'speed' }),
    line('DMF twist θ_p − θ_s', t, r.twist_deg, 2, { xaxis: 'x2', yaxis: 'y2' }),
  ];
  if (Array.isArray(r.envelope_time_s) && r.envelope_time_s.length) {
    data.push({ type: 'scatter', mode: 'lines', name: 'twist envelope (½ peak-to-peak)', x: r.envelope_time_s, y: finiteOnly(r.envelope_twist_deg),
      xaxis: 'x2', yaxis: 'y2', line: { color: '#1d2430', width: 2 } });
    // the envelope against the engine speed: the resonance curve of the passage
    data.push({ type: 'scatter', mode: 'lines+markers', name: 'envelope vs speed', x: finiteOnly(r.envelope_speed_rpm), y: finiteOnly(r.envelope_twist_deg),
      xaxis: 'x3', yaxis: 'y3', line: { color: '#1d2430', width: 1.5 }, marker: { size: 4 }, showlegend: false });
  }
  const tEnd = t[t.length - 1];
  const shapes = [];
  const annotations = [];
  if (Number.isFinite(r.predicted_crossing_rpm)) {
    shapes.push({ type: 'line', xref: 'x', yref: 'y', x0: t[0], x1: tEnd, y0: r.predicted_crossing_rpm, y1: r.predicted_crossing_rpm, line: { color: '#c0392b', width: 1.5, dash: 'dash' } });
    annotations.push({ xref: 'x', yref: 'y', x: tEnd, y: r.predicted_crossing_rpm, xanchor: 'right', yanchor: 'bottom', showarrow: false,
      text: `resonance (linear): ${fx(r.predicted_crossing_rpm, 0)} rpm = 60·${fx(r.mode_frequency_Hz, 1)} Hz / ${fx(r.order, 0)}`, font: { size: 11, color: '#c0392b' } });
  }
  if (Number.isFinite(r.observed_crossing_time_s)) {
    for (const [xr, yr] of [['x', 'y domain'], ['x2', 'y2 domain']]) {
      shapes.push({ type: 'line', xref: xr, yref: yr, x0: r.observed_crossing_time_s, x1: r.observed_crossing_time_s, y0: 0, y1: 1, line: { color: '#c0392b', width: 1, dash: 'dot' } });
    }
    annotations.push({ xref: 'x2', yref: 'y2 domain', x: r.observed_crossing_time_s, y: 1, xanchor: 'left', yanchor: 'top', showarrow: false,
      text: `observed: ${fx(r.observed_crossing_rpm, 0)} rpm`, font: { size: 11, color: '#c0392b' } });
  }
  if (Number.isFinite(r.predicted_crossing_rpm)) {
    shapes.push({ type: 'line', xref: 'x3', yref: 'y3 domain', x0: r.predicted_crossing_rpm, x1: r.predicted_crossing_rpm, y0: 0, y1: 1, line: { color: '#c0392b', width: 1.5, dash: 'dash' } });
  }
  if (Number.isFinite(r.observed_crossing_rpm)) {
    shapes.push({ type: 'line', xref: 'x3', yref: 'y3 domain', x0: r.observed_crossing_rpm, x1: r.observed_crossing_rpm, y0: 0, y1: 1, line: { color: '#c0392b', width: 1, dash: 'dot' } });
  }
  if (Number.isFinite(r.stop_angle_deg)) {
    for (const s of [1, -1]) {
      shapes.push({ type: 'line', xref: 'x2', yref: 'y2', x0: t[0], x1: tEnd, y0: s * r.stop_angle_deg, y1: s * r.stop_angle_deg, line: { color: '#8a8f98', width: 1, dash: 'dashdot' } });
    }
  }
  const layout = baseLayout({ uirevision, title: `${r.preset}: engine ${r.case}` });
  layout.legend = { ...layout.legend, orientation: 'h', x: 1, xanchor: 'right', y: 1.01, yanchor: 'bottom' };
  layout.xaxis = axis('', { domain: [0, 1], anchor: 'y', matches: 'x2', showticklabels: false });
  layout.yaxis = axis(axisTitle('speed', 'rpm'), { domain: top });
  layout.xaxis2 = axis(axisTitle('time', 's'), { domain: [0, 1], anchor: 'y2' });
  layout.yaxis2 = axis(axisTitle('twist', '°'), { domain: middle });
  layout.xaxis3 = axis(axisTitle('primary speed', 'rpm'), { domain: [0, 1], anchor: 'y3' });
  layout.yaxis3 = axis(axisTitle('envelope', '°'), { domain: bottom, rangemode: 'tozero' });
  layout.shapes = shapes;
  layout.annotations = annotations;
  return { data, layout };
}
