// Engine start / stop view (figures/engineStart.js): the request body and the figure with the crossing marked.
import assert from 'node:assert/strict';
import test from 'node:test';
import { engineStartFigure, engineStartRequest, engineStartSummary, fx } from '../../frontend/js/figures/engineStart.js';

const model = { preset: 'driveline-4cyl', parameters: {} };
const RESULT = {
  preset: 'driveline-4cyl', case: 'start',
  time_s: [0, 0.1, 0.2, 0.3], primary_speed_rpm: [0, 200, 400, 700], secondary_speed_rpm: [0, 180, 420, 690],
  twist_deg: [0, 5, -8, 2], envelope_time_s: [0.1, 0.2], envelope_speed_rpm: [250, 400], envelope_twist_deg: [4, 7],
  peak_twist_deg: 8, peak_twist_time_s: 0.2, peak_envelope_twist_deg: 7, impacts: 2, peak_stop_torque_Nm: 900,
  stop_angle_deg: 60, mode_frequency_Hz: 12.66, order: 2, predicted_crossing_rpm: 379.7, observed_crossing_rpm: 400,
  observed_crossing_time_s: 0.2, observed_frequency_Hz: 13.3, observed_order: 2.0, final_speed_rpm: 780,
};

test('request: case, settings in engineering units, misfire only when a cylinder is chosen', () => {
  const b = engineStartRequest(model, { case: 'stop', starter: 200, fuel: 0.3, idle: 750, stop: 55, misfire: 'none' });
  assert.deepEqual(b, { model, case: 'stop', settings: { starter_stall_torque: 200, max_fuel: 0.3, idle_rpm: 750, stop_angle_deg: 55 }, output_step_s: 5e-4 });
  assert.equal(engineStartRequest(model, { case: 'start', misfire: '3' }).misfire, 3);
  assert.equal(engineStartRequest(model, { case: 'x', misfire: '7' }).case, 'start');
  assert.equal(engineStartRequest(model, { case: 'start', misfire: '7' }).misfire, undefined);
});

test('figure: speeds on top, twist and envelope below, the predicted crossing speed and the observed time marked', () => {
  const f = engineStartFigure(RESULT);
  assert.deepEqual(f.data.map((t) => t.name), ['primary speed', 'secondary speed', 'DMF twist θ_p − θ_s', 'twist envelope (½ peak-to-peak)', 'envelope vs speed']);
  assert.deepEqual(f.data[4].x, [250, 400]);
  assert.equal(f.data[4].xaxis, 'x3');
  assert.ok(f.layout.shapes.some((s) => s.xref === 'x3' && s.x0 === 379.7));
  assert.match(f.layout.xaxis3.title.text, /primary speed \[rpm\]/);
  assert.equal(f.data[2].yaxis, 'y2');
  const horiz = f.layout.shapes.find((s) => s.yref === 'y' && s.y0 === s.y1);
  assert.equal(horiz.y0, 379.7);
  const vert = f.layout.shapes.filter((s) => s.x0 === 0.2 && s.x1 === 0.2);
  assert.equal(vert.length, 2);
  assert.equal(f.layout.shapes.filter((s) => s.yref === 'y2' && Math.abs(s.y0) === 60).length, 2);
  assert.match(f.layout.annotations[0].text, /380 rpm = 60·12\.7 Hz \/ 2/);
  assert.match(f.layout.yaxis2.title.text, /twist \[°\]/);
});

test('empty figure before a run; summary lines name peak twist, impacts and the crossing', () => {
  assert.ok(engineStartFigure(null).layout);
  const lines = engineStartSummary(RESULT);
  assert.match(lines[0], /peak twist 8\.0°/);
  assert.match(lines[1], /block impacts .*: 2, peak stop torque 900 N·m/);
  assert.match(lines[2], /predicted at 380 rpm/);
  assert.equal(fx(null), '–');
});
