// Request bodies the views send (engineering units, the unit in the field name; docs/api.md conventions).
import assert from 'node:assert/strict';
import test from 'node:test';
import { calibrationRequest } from '../../frontend/js/views/calibration.js';
import { campbellRequest, orderTrackRequest } from '../../frontend/js/views/orders.js';
import { observerRequest } from '../../frontend/js/views/observer.js';
import { stiffnessRequest } from '../../frontend/js/views/stiffness.js';

const model = { preset: 'arc-spring-5-mass', parameters: { c_spring: 600 } };

test('dynamic-stiffness job: amplitudes, pretwists and a frequency grid', () => {
  const b = stiffnessRequest(model, { amplitudes: [5, 40], pretwists: [0, 20], fmin: 1, fmax: 100, points: 3, log: true, speed: 0 });
  assert.deepEqual(b, { model, amplitudes_deg: [5, 40], pretwists_deg: [0, 20], frequencies_Hz: [1, 10, 100], speed_rpm: 0 });
});

test('order-track job and Campbell request', () => {
  const o = { nmin: 1000, nmax: 3000, points: 3, orders: [1, 2], signals: ['secondary.speed'], loads: [] };
  assert.deepEqual(orderTrackRequest(model, o), { model, speeds_rpm: [1000, 2000, 3000], orders: [1, 2], signals: ['secondary.speed'] });
  const loaded = orderTrackRequest(model, { ...o, loads: [50, 150], loadParam: '' });
  assert.deepEqual(loaded.loads, [50, 150]);
  assert.equal(loaded.load_parameter, undefined, 'the server picks the preset\'s load parameter');
  assert.equal(orderTrackRequest(model, { ...o, loads: [0.2], loadParam: 'throttle' }).load_parameter, 'throttle');
  assert.equal(campbellRequest(model, { ...o, points: 200 }).speeds_rpm.length, 60, 'the Campbell diagram stays within the synchronous limit');
  assert.equal(campbellRequest(model, o).speeds_rpm.length, 24, 'the Campbell diagram gets at least 24 speeds');
});

test('observer job: an engine launch', () => {
  assert.deepEqual(observerRequest(model, { from: 900, to: 4500, duration: 4, torque: 150 }),
    { model, from_rpm: 900, to_rpm: 4500, duration_s: 4, engine_torque_Nm: 150 });
});

test('calibration job: chosen parameters with their plausible ranges, targets by dataset', () => {
  const preset = { parameters: [{ name: 'c_spring', low: 100, high: 3000 }, { name: 'mu', low: 0, high: 0.4 }] };
  const b = calibrationRequest(model, preset, { params: ['mu', 'gone'], targets: ['ds1', 'ds2'], iterations: 40 });
  assert.deepEqual(b, { model, parameters: [{ name: 'mu', low: 0, high: 0.4 }], targets: [{ dataset: 'ds1' }, { dataset: 'ds2' }], max_iterations: 40 });
});
