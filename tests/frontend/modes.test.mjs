// Issue 15 item 6: the Modes and Campbell views name each frequency (modal |λ|/2π, damped Im λ/2π,
// undamped from K, M) and send the friction state, sliding by default.
import assert from 'node:assert/strict';
import test from 'node:test';

import { MODE_COLUMNS, modeLegend, modeRows, normalizeModes } from '../../frontend/js/figures/modes.js';
import { normalizeCampbell, campbellFigure } from '../../frontend/js/figures/orders.js';
import { frictionRequest, MODE_OPTIONS, modesRequest } from '../../frontend/js/views/modes.js';
import { campbellRequest, ORDER_OPTIONS } from '../../frontend/js/views/orders.js';

const SERVER = {
  model: 'arc-spring-5-mass', speed_rpm: 2000, friction: 'sliding', stiffness: 'tangent', amplitudes_deg: null, nodes: ['primary', 'secondary'],
  modes: [{ index: 1, modal_frequency_Hz: 32.89, damped_frequency_Hz: 31.26, undamped_frequency_Hz: 33.47, damping_ratio: 0.311, label: 'secondary', shape: [-0.2, 1], shape_imag: [0, 0] }],
  undamped: [{ undamped_frequency_Hz: 33.47, shape: [-0.2, 1] }],
};

test('modes: three named frequencies in the table and the legend', () => {
  const m = normalizeModes(SERVER);
  assert.equal(m.friction, 'sliding');
  const row = modeRows(m)[0];
  assert.equal(row.modal_frequency_Hz, 32.89);
  assert.equal(row.damped_frequency_Hz, 31.26);
  assert.equal(row.undamped_frequency_Hz, 33.47);
  assert.ok(Math.abs(row.frequency_rpm_order2 - 32.89 * 30) < 1e-9, 'order-2 resonance speed from the modal frequency');
  const labels = MODE_COLUMNS.map((c) => c.label).join(' | ');
  assert.match(labels, /modal \|λ\|\/2π/);
  assert.match(labels, /damped Im λ\/2π/);
  assert.match(labels, /undamped \(K, M\)/);
  assert.ok(!MODE_COLUMNS.some((c) => c.label === 'natural frequency'), 'no unnamed frequency column');
  assert.match(modeLegend(m.modes[0]), /32\.89 Hz modal, 31\.26 Hz damped, ζ 31\.1 %/);
});

test('modes: the core\'s as_dict shape with modal and damped arrays', () => {
  const m = normalizeModes({ nodes: ['a'], modal_frequencies_Hz: [10], damped_frequencies_Hz: [8.66], damping_ratios: [0.5], shapes_real: [[1]] });
  assert.equal(m.modes[0].modal_frequency_Hz, 10);
  assert.equal(m.modes[0].damped_frequency_Hz, 8.66);
});

test('friction state: sliding by default, amplitude only with equivalent', () => {
  assert.equal(MODE_OPTIONS.friction.default, 'sliding');
  assert.equal(ORDER_OPTIONS.friction.default, 'sliding');
  const model = { preset: 'arc-spring-5-mass', parameters: {} };
  assert.deepEqual(modesRequest(model, { speed: 2000, friction: 'sliding', amplitude: 10 }), { model, speed_rpm: 2000, friction: 'sliding' });
  assert.deepEqual(frictionRequest({ friction: 'equivalent', amplitude: 5 }), { friction: 'equivalent', amplitude_deg: 5 });
  assert.deepEqual(frictionRequest({ friction: 'stuck', amplitude: 5 }), { friction: 'stuck' });
  assert.deepEqual(frictionRequest({ friction: 'nonsense', amplitude: 5 }), { friction: 'sliding' }, 'an unknown stored value falls back to the default');
  const o = { nmin: 800, nmax: 6000, points: 24, orders: [2], friction: 'equivalent', amplitude: 20 };
  const body = campbellRequest(model, o);
  assert.equal(body.friction, 'equivalent');
  assert.equal(body.amplitude_deg, 20);
});

test('Campbell: the modal-frequency grid is plotted and the axis says so', () => {
  const c = normalizeCampbell({ speeds_rpm: [1000, 2000], orders: [2], modal_frequencies_Hz: [[33, 60], [33.2, null]], damped_frequencies_Hz: [[31, 59], [31.1, null]],
    mode_labels: ['DMF', 'b'], crossings: [{ order: 2, mode: 0, mode_label: 'DMF', speed_rpm: 995, modal_frequency_Hz: 33.17 }], friction: 'sliding' });
  assert.deepEqual(c.modes[0].frequency_Hz, [33, 33.2]);
  assert.deepEqual(c.modes[0].damped_frequency_Hz, [31, 31.1]);
  assert.ok(Number.isNaN(c.modes[1].frequency_Hz[1]));
  assert.equal(c.crossings[0].frequency_Hz, 33.17);
  const fig = campbellFigure(c);
  assert.match(fig.layout.yaxis.title.text || fig.layout.yaxis.title, /modal frequency \|λ\|\/2π/);
});
