// Issue 15 item 6: the Modes and Campbell views name each frequency (modal |λ|/2π, damped Im λ/2π,
// undamped from K, M) and send the friction state, sliding by default.
import assert from 'node:assert/strict';
import test from 'node:test';

import { ELEMENT_COLUMNS, elementAmplitudeRows, MODE_COLUMNS, modeLegend, modeRows, normalizeModes, steadyStateNote } from '../../frontend/js/figures/modes.js';
import { normalizeCampbell, campbellFigure } from '../../frontend/js/figures/orders.js';
import { campbellSteadyNote, FRICTION_CHOICES, frictionRequest, MODE_OPTIONS, modesRequest } from '../../frontend/js/views/modes.js';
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

const STEADY = {
  ...SERVER, friction: 'equivalent', amplitudes_deg: { F1: 1e-7, F5: 3.18 },
  steady_state: { speed_rpm: 1500, period_s: 0.02, measure: 'half-range', kind: 'periodic', converged: true, periods_integrated: 24.5,
    elements: {
      F1: { amplitude_deg: 1e-7, twist_deg: 30, half_range_deg: 0, first_harmonic_deg: 0, frequency_Hz: 50, mean_deg: 30, mid_deg: 30, capacity_Nm: 4, slip_speed_deg_per_s: 1, stuck: true },
      F5: { amplitude_deg: 3.18, twist_deg: 120, half_range_deg: 3.18, first_harmonic_deg: 3.05, frequency_Hz: 50, mean_deg: 119, mid_deg: 120, capacity_Nm: 4, slip_speed_deg_per_s: 900, stuck: false },
    } },
};

test('amplitude from the operating point: one friction choice, sent as equivalent + steady-state, in both views', () => {
  assert.ok(FRICTION_CHOICES.some(([v, label]) => v === 'steady-state' && /operating point/.test(label)));
  assert.deepEqual(frictionRequest({ friction: 'steady-state', amplitude: 5 }), { friction: 'equivalent', amplitude_source: 'steady-state' },
    'no amplitude_deg: the server refuses both together');
  const model = { preset: 'driveline-4cyl', parameters: { throttle: 0.2 } };
  assert.deepEqual(modesRequest(model, { speed: 1200, friction: 'steady-state', amplitude: 10 }),
    { model, speed_rpm: 1200, friction: 'equivalent', amplitude_source: 'steady-state' });
  const body = campbellRequest(model, { nmin: 800, nmax: 3000, points: 24, orders: [2], friction: 'steady-state', amplitude: 10 });
  assert.equal(body.amplitude_source, 'steady-state');
  assert.equal(body.amplitude_deg, undefined);
});

test('per-element amplitude table: the amplitude used, its measures and the stuck state', () => {
  const m = normalizeModes(STEADY);
  const rows = elementAmplitudeRows(m);
  assert.deepEqual(rows.map((r) => r.element), ['F1', 'F5']);
  assert.equal(rows[1].amplitude_deg, 3.18);
  assert.equal(rows[1].first_harmonic_deg, 3.05);
  assert.match(rows[0].state, /stuck/);
  assert.match(rows[1].state, /describing function/);
  assert.deepEqual(Object.keys(rows[0]).sort(), ELEMENT_COLUMNS.map((c) => c.key).sort());
  assert.match(steadyStateNote(m.steady_state), /half the peak-to-peak twist .* 1500 rpm — periodic/);
  // given amplitudes: the table shows them as given; stuck/sliding: no table
  const given = elementAmplitudeRows(normalizeModes({ ...SERVER, friction: 'equivalent', amplitudes_deg: { F1: 10 } }));
  assert.deepEqual(given.map((r) => [r.element, r.amplitude_deg, r.state]), [['F1', 10, 'given']]);
  assert.deepEqual(elementAmplitudeRows(normalizeModes(SERVER)), []);
  assert.equal(steadyStateNote(null), '');
});

test('Campbell note: the solved speeds with their largest amplitude, nothing for given amplitudes', () => {
  const note = campbellSteadyNote([STEADY.steady_state, { ...STEADY.steady_state, speed_rpm: 3000, kind: 'irregular' }]);
  assert.match(note, /steady states at 1500 rpm \(F5 3\.18°\), 3000 rpm \(F5 3\.18°, irregular\)/);
  assert.match(note, /interpolated linearly in speed/);
  assert.equal(campbellSteadyNote(null), '');
  assert.equal(campbellSteadyNote([]), '');
});
