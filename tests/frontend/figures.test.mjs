import assert from 'node:assert/strict';
import test from 'node:test';
import { decimateMinMax, emptyFigure, stackedDomains } from '../../frontend/js/figures/common.js';
import {
  calibrationCostFigure, comparisonFigure, curveXY, gapBarsFigure, normalizeCalibration, normalizeDiagnosis, normalizeObserver,
  observerFigure, parameterChangeRows, rmsError,
} from '../../frontend/js/figures/compare.js';
import { ENERGY_COLUMNS, energyBalanceRows, hysteresisFigure, hysteresisRequest, loopLabel, loopMetricsRows, measuredLoop, METRIC_COLUMNS } from '../../frontend/js/figures/hysteresis.js';
import { modeRows, modeShapeFigure, normalizeModes } from '../../frontend/js/figures/modes.js';
import { campbellCrossings, campbellFigure, normalizeCampbell, normalizeOrderTracks, orderTrackFigure } from '../../frontend/js/figures/orders.js';
import { frequencyGrid, normalizeStiffness, stiffnessFigure } from '../../frontend/js/figures/stiffness.js';
import { relativeName, requiredSignals, signalSeries, timeFigure } from '../../frontend/js/figures/timeseries.js';

/** Every value axis of a figure has its unit in brackets (category axes of bar charts excepted). */
function assertUnitsOnAxes(fig, { except = [] } = {}) {
  const axes = Object.keys(fig.layout).filter((k) => /^[xy]axis\d*$/.test(k));
  assert.ok(axes.length >= 2, 'has axes');
  for (const k of axes) {
    if (except.includes(k) || fig.layout[k].type === 'category') continue;
    const t = fig.layout[k].title;
    const text = typeof t === 'string' ? t : t && t.text;
    assert.match(text || '', /\[.+\]/, `${k} title "${text}" has no unit`);
  }
}

function loop(speed, amp, k = 10) {
  const n = 37;
  const twist = [];
  const torque = [];
  for (let i = 0; i < n; i++) {
    const ph = (2 * Math.PI * i) / (n - 1);
    twist.push(amp * Math.sin(ph));
    torque.push(k * amp * Math.sin(ph) + 20 * Math.cos(ph));
  }
  return {
    speed_rpm: speed, amplitude_deg: amp, frequency_Hz: 0.5, pretwist_deg: 0, twist_deg: twist, torque_Nm: torque,
    metrics: { loop_area_J: 1.2, complex_stiffness_Nm_per_deg: 10.5, dynamic_stiffness_Nm_per_deg: 10, lag_deg: 3, secant_stiffness_Nm_per_deg: 10, torque_at_zero_Nm: 0, width_at_zero_Nm: 40 },
    drive_work_J: 1.3,
    energy_balance: {
      drive_work_J: 1.3, other_input_work_J: 0, dissipated_J: 1.299, impact_loss_J: 0.1, impacts: 3, closure_error: 0.001,
      groups: { friction_J: 0.9, viscous_J: 0.2, contacts_J: 0.199, fractional_J: 0, conservative_J: 0, other_J: 0 },
    },
    steady: { kind: 'periodic', converged: true, periods: 4 },
  };
}

test('hysteresisFigure: one trace per loop, measured in black, units and uirevision set', () => {
  const loops = [loop(0, 40), loop(2000, 40)];
  const fig = hysteresisFigure(loops, { measured: [{ name: 'rig 1', twist_deg: [0, 1], torque_Nm: [0, 10] }] });
  assert.equal(fig.data.length, 3);
  assert.deepEqual(fig.data.map((t) => t.name), ['0 rpm', '2000 rpm', 'measured: rig 1']);
  assert.equal(fig.data[2].mode, 'markers');
  assert.equal(fig.data[2].marker.color, '#111111');
  assert.equal(fig.layout.uirevision, 'hysteresis', 'a constant uirevision keeps zoom across Plotly.react');
  assert.equal(fig.layout.xaxis.title.text, 'twist θ [°]');
  assert.equal(fig.layout.yaxis.title.text, 'torque at the held side [N·m]');
  assertUnitsOnAxes(fig);
  // the same inputs give the same figure: the builder is pure
  assert.deepEqual(hysteresisFigure(loops), hysteresisFigure(loops));
});

test('loop labels name what varies', () => {
  const a = [loop(0, 20), loop(0, 40)];
  assert.equal(loopLabel(a[1], a), '±40°');
  const b = [loop(0, 20), loop(3000, 40)];
  assert.equal(loopLabel(b[1], b), '3000 rpm · ±40°');
  assert.equal(loopLabel(loop(1500, 40)), '1500 rpm');
});

test('metrics rows and the request carry engineering units', () => {
  const rows = loopMetricsRows([loop(2000, 40)]);
  assert.equal(rows[0].speed_rpm, 2000);
  assert.equal(rows[0].dynamic_stiffness_Nm_per_deg, 10);
  assert.equal(rows[0].steady, 'periodic, 4 periods');
  // the drive work and the loop area are two columns with names that cannot be confused
  assert.equal(rows[0].drive_work_J, 1.3);
  assert.equal(rows[0].loop_area_J, 1.2);
  assert.ok(!METRIC_COLUMNS.some((c) => /dissipat/i.test(c.label)));
  assert.deepEqual(METRIC_COLUMNS.filter((c) => c.unit === 'J').map((c) => c.label), ['drive work ∮T_in dθ_in', 'loop area']);
  const e = energyBalanceRows([loop(2000, 40), { ...loop(0, 40), energy_balance: null }]);
  assert.equal(e.length, 1);
  assert.equal(e[0].friction_J, 0.9);
  assert.equal(e[0].impact_loss_J, 0.1);
  assert.ok(Math.abs(e[0].closure_pct - 0.1) < 1e-12);
  assert.deepEqual(ENERGY_COLUMNS.map((c) => c.key).filter((k) => !(k in e[0])), []);
  const body = hysteresisRequest({ preset: 'p', parameters: { c_spring: 600 } }, { speeds: [0], amplitudes: [40], frequency: 0.5, pretwist: 0, samples: 360 });
  assert.deepEqual(body, { model: { preset: 'p', parameters: { c_spring: 600 } }, amplitudes_deg: [40], frequency_Hz: 0.5, pretwist_deg: 0, speeds_rpm: [0], samples: 360 });
});

test('measured loops: columns found by name, radians converted to degrees', () => {
  const m = measuredLoop({ time_s: [0, 1], twist: [0, Math.PI / 18], torque_Nm: [0, 100] }, { twist: 'rad', torque_Nm: 'N·m' });
  assert.ok(Math.abs(m.twist_deg[1] - 10) < 1e-12);
  assert.deepEqual(m.torque_Nm, [0, 100]);
  assert.throws(() => measuredLoop({ a: [1], b: [2] }), /twist column and a torque column/);
});

test('empty figures still have titled axes and a note', () => {
  const fig = hysteresisFigure([]);
  assert.equal(fig.data.length, 0);
  assert.match(fig.layout.annotations[0].text, /no loop/);
  assertUnitsOnAxes(fig);
  assert.equal(emptyFigure('x').layout.annotations[0].text, 'x');
});

const SIM = {
  model: 'arc-spring-5-mass', time_s: [0, 0.1, 0.2],
  signals: { 'primary.speed': [Math.PI * 200, Math.PI * 200, Math.PI * 200], 'secondary.angle': [0, Math.PI / 180, 0], 'primary.angle': [0, 0, -Math.PI / 180], 'S6.torque': [1, 2, 3] },
  units: { 'primary.speed': 'rad/s', 'secondary.angle': 'rad (deviation from the mean rotation)', 'primary.angle': 'rad', 'S6.torque': 'N·m' },
};

test('timeFigure: speeds in rpm, one panel per quantity, shared time axis', () => {
  const fig = timeFigure(SIM, ['primary.speed', 'S6.torque']);
  assert.equal(fig.data.length, 2);
  assert.ok(Math.abs(fig.data[0].y[0] - 6000) < 1e-9, 'rad/s converted to rpm');
  assert.equal(fig.data[0].yaxis, 'y');
  assert.equal(fig.data[1].yaxis, 'y2');
  assert.equal(fig.layout.yaxis.title.text, 'speed [rpm]');
  assert.equal(fig.layout.yaxis2.title.text, 'torque [N·m]');
  assert.equal(fig.layout.xaxis.title.text, 'time [s]');
  assertUnitsOnAxes(fig);
});

test('relative angles are derived from two angle signals, in degrees', () => {
  const rel = relativeName('secondary', 'primary');
  assert.deepEqual(requiredSignals(['primary.speed', rel]), ['primary.speed', 'secondary.angle', 'primary.angle']);
  const s = signalSeries(SIM, rel);
  assert.equal(s.unit, '°');
  assert.deepEqual(s.values.map((v) => Number(v.toFixed(9))), [0, 1, 1]);
  assert.equal(signalSeries(SIM, 'nope.speed'), null);
});

test('decimation keeps peaks and the end point', () => {
  const n = 100000;
  const x = Array.from({ length: n }, (_, i) => i);
  const y = x.map((i) => (i === 54321 ? 99 : Math.sin(i / 1000)));
  const d = decimateMinMax(x, y, 2000);
  assert.ok(d.x.length <= 2002);
  assert.ok(d.y.includes(99), 'a one-sample spike survives');
  assert.equal(d.x[d.x.length - 1], n - 1);
  const short = decimateMinMax([1, 2], [3, 4], 10);
  assert.deepEqual(short, { x: [1, 2], y: [3, 4] });
  assert.deepEqual(stackedDomains(1), [[0, 1]]);
});

test('dynamic stiffness: curves or flat points; two panels with units', () => {
  const curves = normalizeStiffness({ points: [
    { amplitude_deg: 5, pretwist_deg: 0, frequency_Hz: 10, k_dyn_Nm_per_deg: 12, lag_deg: 4 },
    { amplitude_deg: 5, pretwist_deg: 0, frequency_Hz: 1, k_dyn_Nm_per_deg: 10, lag_deg: 5 },
    { amplitude_deg: 40, pretwist_deg: 0, frequency_Hz: 1, k_dyn_Nm_per_deg: 8, lag_deg: 9 },
  ] });
  assert.equal(curves.length, 2);
  assert.deepEqual(curves[0].frequency_Hz, [1, 10], 'sorted by frequency');
  const fig = stiffnessFigure(curves, { logFrequency: true });
  assert.equal(fig.data.length, 4);
  assert.equal(fig.layout.xaxis.type, 'log');
  assert.equal(fig.layout.yaxis.title.text, 'dynamic stiffness k_dyn [N·m/°]');
  assert.equal(fig.layout.yaxis2.title.text, 'lag angle ψ [°]');
  assertUnitsOnAxes(fig);
  assert.equal(normalizeStiffness({ curves: [{ amplitude_deg: 5, frequency_Hz: [1], k_dyn_Nm_per_deg: [3], lag_deg: [1] }] })[0].pretwist_deg, 0);
  assert.deepEqual(frequencyGrid(1, 100, 3, true), [1, 10, 100]);
  assert.deepEqual(frequencyGrid(0, 10, 3), [0, 5, 10]);
});

test('order tracks: amplitudes in display units, one panel per unit', () => {
  const tracks = normalizeOrderTracks({ speed_rpm: [1000, 2000], tracks: [
    { signal: 'secondary.speed', order: 2, amplitude: [Math.PI / 30, 2 * Math.PI / 30] },
    { signal: 'S6.torque', order: 2, unit: 'N·m', amplitude: [5, 7] },
  ] });
  assert.deepEqual(tracks[0].speed_rpm, [1000, 2000]);
  const fig = orderTrackFigure(tracks);
  assert.ok(Math.abs(fig.data[0].y[1] - 2) < 1e-12, 'rad/s amplitude shown in rpm');
  assert.equal(fig.data[0].name, 'secondary speed · order 2');
  assert.equal(fig.data[1].yaxis, 'y2');
  assertUnitsOnAxes(fig);
});

test('Campbell: crossings where the order line meets a mode, order lines not exported as data', () => {
  const c = normalizeCampbell({ speed_rpm: [0, 3000, 6000], modes: [{ name: 'mode 1', frequency_Hz: 50 }, { index: 2, frequency_Hz: [100, 100, 100] }, { index: 3, frequency_Hz: [300, 310, 320] }] }, [2]);
  assert.deepEqual(c.modes[0].frequency_Hz, [50, 50, 50], 'a constant frequency is spread over the speeds');
  const x = campbellCrossings(c);
  // order 2 meets 50 Hz at 1500 rpm and 100 Hz exactly on the 3000 rpm sample (counted once);
  // the 300..320 Hz mode stays above the line (200 Hz at 6000 rpm)
  assert.equal(x.length, 2);
  assert.ok(Math.abs(x[0].speed_rpm - 1500) < 1e-9);
  assert.equal(x[0].mode, 'mode 1');
  assert.equal(x[1].speed_rpm, 3000);
  assert.equal(x[1].mode, 'mode 2');
  const fig = campbellFigure(c);
  assert.equal(fig.layout.xaxis.title.text, 'engine speed [rpm]');
  assert.ok(fig.data.some((t) => t.name === 'resonance (order × mode)'));
  assertUnitsOnAxes(fig);
});

test('mode shapes: normalised to max |x| = 1 with the largest entry positive', () => {
  const m = normalizeModes({ nodes: ['primary', 'm1', 'secondary'], modes: [{ frequency_Hz: 0, shape: [1, 1, 1] }, { frequency_Hz: 42, damping_ratio: 0.05, shape: [0.5, -0.1, -2] }] });
  assert.deepEqual(m.modes[1].shape, [-0.25, 0.05, 1]);
  const fig = modeShapeFigure(m);
  assert.equal(fig.data.length, 1, 'the rigid-body mode is hidden by default');
  assert.match(fig.data[0].name, /mode 2 — 42 Hz modal, ζ 5 %/, 'a bare frequency_Hz (older servers) is |λ|/2π: the modal frequency');
  assert.equal(modeShapeFigure(m, { showRigid: true }).data.length, 2);
  assert.equal(modeRows(m)[1].frequency_rpm_order2, 1260);
  assertUnitsOnAxes(fig);
});

test('calibration result: parameter changes, objective history, comparisons', () => {
  const r = normalizeCalibration({ before: { parameters: { c_spring: 500 }, cost: 2 }, after: { parameters: { c_spring: 550 }, cost: 0.5 }, history: [2, 1, 0.5],
    comparisons: [{ name: 'loop ±40°', measured: { twist_deg: [0, 1], torque_Nm: [0, 1] }, before: { twist_deg: [0, 1], torque_Nm: [0, 2] }, after: { twist_deg: [0, 1], torque_Nm: [0, 1.1] } }] },
  [{ name: 'c_spring', unit: 'N·m/rad' }]);
  assert.deepEqual(r.parameters, [{ name: 'c_spring', unit: 'N·m/rad', before: 500, after: 550 }]);
  assert.equal(r.costBefore, 2);
  assert.equal(r.costAfter, 0.5);
  assert.equal(parameterChangeRows(r.parameters)[0].change_pct, 10);
  const cost = calibrationCostFigure(r.history);
  assert.equal(cost.layout.yaxis.type, 'log');
  const cmp = comparisonFigure(r.comparisons[0]);
  assert.deepEqual(cmp.data.map((t) => t.name), ['measured', 'model before', 'model after']);
  assertUnitsOnAxes(cmp);
  const list = normalizeCalibration({ parameters: [{ name: 'mu', before: 0.1, after: 0.12, unit: '-' }], cost_before: 3, cost_after: 1 });
  assert.equal(list.parameters[0].after, 0.12);
  assert.equal(list.costAfter, 1);
});

test('diagnosis report: per test and per region gaps, the named effect with evidence', () => {
  const d = normalizeDiagnosis({
    gap_before: 0.3, gap_after: 0.08,
    tests: [{ name: 'loop ±40° at 0 rpm', gap_before: 0.3, gap_after: 0.08, regions: [{ name: 'stopper', gap_before: 0.5, gap_after: 0.1 }, { name: 'free play', gap_before: 0.2, gap_after: 0.05 }] }],
    effect: { name: 'stopper contact stiffness', evidence: ['gap concentrated at the loop ends', { text: 'torque rises 8° early' }], parameters: { k_stop: 2e5 } },
    comparisons: [{ name: 'loop', measured: { twist_deg: [0], torque_Nm: [0] }, before: { twist_deg: [0], torque_Nm: [1] }, after: { twist_deg: [0], torque_Nm: [0.1] } }],
  });
  assert.equal(d.tests[0].regions.length, 2);
  assert.equal(d.effect.name, 'stopper contact stiffness');
  assert.deepEqual(d.effect.evidence, ['gap concentrated at the loop ends', 'torque rises 8° early']);
  assert.equal(d.gapAfter, 0.08);
  const bars = gapBarsFigure(d.tests[0].regions, { unit: 'N·m' });
  assert.deepEqual(bars.data.map((t) => t.name), ['before', 'after']);
  assert.deepEqual(bars.data[1].y, [0.1, 0.05]);
  assert.equal(bars.layout.barmode, 'group');
  assertUnitsOnAxes(bars);
});

test('observer: estimate against truth with the error panel', () => {
  const obs = normalizeObserver({ time_s: [0, 1, 2], estimate_Nm: [1, 2, 3], truth_Nm: [1, 2, 5] });
  assert.deepEqual(obs.truth, [1, 2, 5]);
  assert.ok(Math.abs(rmsError(obs) - Math.sqrt(4 / 3)) < 1e-12);
  const fig = observerFigure(obs);
  assert.equal(fig.data.length, 3);
  assert.deepEqual(fig.data[2].y, [0, 0, -2]);
  assertUnitsOnAxes(fig);
  const nested = normalizeObserver({ time_s: [0], signals: { torque_estimate: [1], torque_true: [2] } });
  assert.deepEqual([nested.estimate, nested.truth], [[1], [2]]);
});

test('curveXY recognises the API\'s curve shapes', () => {
  assert.equal(curveXY({ twist_deg: [1], torque_Nm: [2] }).xUnit, '°');
  const g = curveXY({ speed_rpm: [1], amplitude_Nm: [2] });
  assert.equal(g.xUnit, 'rpm');
  assert.equal(curveXY(null), null);
});

// ------------------------------------------------------------------ the core's result shapes (as_dict)

test('modes in the core\'s ModalResult shape', () => {
  const m = normalizeModes({ nodes: ['primary', 'secondary'], frequencies_Hz: [12.5, 80], damping_ratios: [0.02, 0.1], shapes_real: [[1, 0.5], [-0.2, 1]] });
  assert.equal(m.modes.length, 2);
  assert.equal(m.modes[1].modal_frequency_Hz, 80);
  assert.deepEqual(m.modes[0].shape, [1, 0.5]);
  assert.equal(m.modes[1].damping_ratio, 0.1);
});

test('Campbell in the core\'s shape: frequencies[speed][mode] with lost points', () => {
  const c = normalizeCampbell({ speeds_rpm: [1000, 2000, 3000], frequencies_Hz: [[10, 50], [11, null], [12, 52]], orders: [2], mode_labels: ['DMF', 'driveline'],
    crossings: [{ order: 2, mode: 0, speed_rpm: 330, frequency_Hz: 11 }] });
  assert.deepEqual(c.modes.map((m) => m.name), ['DMF', 'driveline']);
  assert.ok(Number.isNaN(c.modes[1].frequency_Hz[1]));
  assert.equal(c.crossings[0].mode, 'DMF');
  const fig = campbellFigure(c);
  assert.equal(fig.data[1].y[1], null, 'a lost point is a gap, not a zero');
});

test('dynamic stiffness in the core\'s shape: [pretwist][amplitude][frequency] in SI', () => {
  const r = { frequencies_Hz: [1, 2], amplitudes_rad: [Math.PI / 36, Math.PI / 18], pretwists_rad: [0], speed_rad_s: 0,
    dynamic_stiffness_Nm_per_rad: [[[180 / Math.PI * 10, 180 / Math.PI * 11], [180 / Math.PI * 8, 180 / Math.PI * 9]]], lag_angle_rad: [[[0.1, 0.2], [0.3, 0.4]]] };
  const c = normalizeStiffness(r);
  assert.equal(c.length, 2);
  assert.ok(Math.abs(c[0].amplitude_deg - 5) < 1e-12);
  assert.ok(Math.abs(c[1].k_dyn_Nm_per_deg[1] - 9) < 1e-9);
  assert.ok(Math.abs(c[0].lag_deg[0] - 0.1 * 180 / Math.PI) < 1e-9);
});

test('order tracks in the core\'s shape: amplitudes[signal][speed][order]', () => {
  const t = normalizeOrderTracks({ speeds_rpm: [1000, 2000], orders: [1, 2], signals: ['secondary.speed'], amplitudes: { 'secondary.speed': [[0.1, 1], [0.2, 2]] } });
  assert.equal(t.length, 2);
  assert.deepEqual(t[1].amplitude, [1, 2]);
  assert.equal(t[1].order, 2);
  const fig = orderTrackFigure(t);
  assert.ok(Math.abs(fig.data[1].y[0] - 30 / Math.PI) < 1e-9, 'rad/s shown in rpm');
});

test('observer in the core\'s ObserverRun shape: clutch and engine pairs', () => {
  const o = normalizeObserver({ time: [0, 1], speed_rpm: [900, 1000], true_clutch: [1, 2], est_clutch: [1.5, 2], true_engine: [3, 4], est_engine: [3, 3], rms_error_clutch: 0.35, error_by_speed: [[900, 1500, 0.3, 0.01]] });
  assert.deepEqual(o.pairs.map((p) => p.label), ['clutch torque', 'engine torque']);
  assert.equal(o.rms, 0.35);
  assert.deepEqual(o.bySpeed[0], { from_rpm: 900, to_rpm: 1500, rms_Nm: 0.3, relative: 0.01 });
  assert.equal(observerFigure(o).data.length, 6);
});

// The shapes the server answers (docs/api.md: POST /api/modes, /api/campbell, jobs dynamic-stiffness,
// order-track / run-up, observer), as the normalisers see them.
test('server shapes: modes, Campbell, dynamic stiffness, order tracks, observer', () => {
  const modes = normalizeModes({ model: 'x', speed_rpm: 2000, friction: 'stuck', stiffness: 'tangent', nodes: ['primary', 'secondary'],
    modes: [{ index: 1, frequency_Hz: 12.5, damping_ratio: 0.1, label: 'secondary / primary', shape: [-0.4, 1], shape_imag: [0, 0] }], undamped: [] });
  assert.deepEqual(modes.nodes, ['primary', 'secondary']);
  assert.equal(modes.modes[0].modal_frequency_Hz, 12.5);
  assert.deepEqual(modes.modes[0].shape, [-0.4, 1]);
  assertUnitsOnAxes(modeShapeFigure(modes), { except: ['x'] });

  const camp = normalizeCampbell({ model: 'x', speeds_rpm: [1000, 2000], orders: [2], frequencies_Hz: [[40, 60], [41, null]], damping_ratios: [[0, 0], [0, null]],
    mac_min: [1, 1], mode_labels: ['a', 'b'], crossings: [{ order: 2, mode: 1, mode_label: 'b', speed_rpm: 1800, frequency_Hz: 60 }], friction: 'stuck', stiffness: 'tangent' });
  assert.deepEqual(camp.speed_rpm, [1000, 2000]);
  assert.equal(camp.modes.length, 2);
  assert.ok(Number.isNaN(camp.modes[1].frequency_Hz[1]), 'a lost mode is a gap');
  assert.equal(camp.crossings[0].mode, 'b');

  const curves = normalizeStiffness({ model: 'x', frequencies_Hz: [1, 2], amplitudes_deg: [5, 10], pretwists_deg: [0], speed_rpm: 0, driven: 'secondary', held: 'primary',
    method: 'integration', dynamic_stiffness_Nm_per_deg: [[[2, 2.1], [1.5, 1.6]]], lag_deg: [[[10, 11], [20, 21]]], complex_stiffness_Nm_per_deg: [[[2.2, 2.3], [1.7, 1.8]]] });
  assert.equal(curves.length, 2);
  assert.deepEqual(curves[1], { amplitude_deg: 10, pretwist_deg: 0, speed_rpm: 0, frequency_Hz: [1, 2], k_dyn_Nm_per_deg: [1.5, 1.6], lag_deg: [20, 21] });

  const tracks = normalizeOrderTracks({ model: 'x', method: 'stepped steady state', speeds_rpm: [1000, 2000], orders: [2], signals: ['secondary.speed'],
    units: { 'secondary.speed': 'rad/s' }, load_parameter: 'T_mean', loads: [50, 150],
    tracks: [{ signal: 'secondary.speed', order: 2, load: 50, unit: 'rad/s', amplitude: [1, 0.5], phase_deg: [0, 0], mean: [0, 0] },
      { signal: 'secondary.speed', order: 2, load: 150, unit: 'rad/s', amplitude: [1.1, 0.6], phase_deg: [0, 0], mean: [0, 0] }], steady: [] });
  assert.equal(tracks.length, 2);
  assert.deepEqual(tracks[1], { signal: 'secondary.speed', order: 2, load: 150, speed_rpm: [1000, 2000], amplitude: [1.1, 0.6], unit: 'rad/s' });
  const fig = orderTrackFigure(tracks);
  assert.ok(fig.data[1].name.includes('150'), 'tracks of several loads are told apart');
  assert.ok(fig.layout.yaxis.title.text.includes('[rpm]'), 'speed amplitudes shown in rpm');

  const obs = normalizeObserver({ model: 'x', time_s: [0, 1], speed_rpm: [900, 1000], true_clutch_Nm: [1, 2], est_clutch_Nm: [1.5, 2], true_engine_Nm: [3, 4],
    est_engine_Nm: [3, 3], rms_error_clutch_Nm: 0.35, rms_error_engine_Nm: 0.7, c_Nm_per_deg: 10,
    error_by_speed: [{ from_rpm: 900, to_rpm: 1500, rms_Nm: 0.3, relative: 0.01 }], stiffness_by_speed: [] });
  assert.equal(obs.rms, 0.35);
  assert.equal(obs.label, 'clutch torque');
  assert.deepEqual(obs.truth, [1, 2]);
  assert.equal(obs.pairs.length, 2);
  assertUnitsOnAxes(observerFigure(obs));
});
