// Measured overlays of the loops, stiffness, orders and time views: the columns chosen by the roles mapped at
// upload, the conversion to the plots' engineering units, the per-test split, and the k_dyn / lag of
// measured loops checked against the closed form of a Kelvin–Voigt element (T = kθ + cθ̇: k_T = k + iωc,
// k_dyn = Re k_T = k, tan ψ = ωc/k; 002 §4.2 eq 26 with a linear element).

import assert from 'node:assert/strict';
import { test } from 'node:test';

const dp = await import('../../frontend/js/datasetPicker.js');
const { measuredSignal } = await import('../../frontend/js/views/timeseries.js');
const { orderTrackFigure } = await import('../../frontend/js/figures/orders.js');
const { hysteresisFigure } = await import('../../frontend/js/figures/hysteresis.js');

const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b} (tol ${tol})`);

test('units of measured columns are converted to the plots\' engineering units, other quantities refused', () => {
  close(dp.engineeringUnit('rad', '°').factor, 180 / Math.PI, 1e-12, 'rad → °');
  close(dp.engineeringUnit('rad/s', 'rpm').factor, 30 / Math.PI, 1e-12, 'rad/s → rpm');
  assert.equal(dp.engineeringUnit('Hz', 'rpm').factor, 60); // a speed in rev/s
  assert.equal(dp.engineeringUnit('Hz', 'Hz').factor, 1); // a frequency stays in Hz
  assert.equal(dp.engineeringUnit('ms', 's').factor, 1e-3);
  close(dp.engineeringUnit('N·m/rad', 'N·m/°').factor, Math.PI / 180, 1e-15, 'N·m/rad → N·m/°');
  assert.equal(dp.engineeringUnit('kNm', 'N·m').factor, 1000);
  assert.deepEqual(dp.engineeringUnit('', '°'), { unit: '°', factor: 1 }); // no unit: taken as the axis's
  assert.throws(() => dp.engineeringUnit('N·m', '°', 'phi'), /column phi is in N·m, the overlay needs a °/);
  assert.throws(() => dp.engineeringUnit('furlong', 's', 'zeit'), /column zeit: unit "furlong"/);
  const ds = { units: { w: 'rad/s' } };
  assert.deepEqual(dp.columnIn(ds, { w: [0, Math.PI, null] }, 'w', 'rpm'), [0, 30, null]);
  assert.throws(() => dp.columnIn(ds, { w: [1] }, 'nope', 'rpm'), /no column nope; columns: w/);
});

test('the loop overlay uses the columns mapped at upload, whatever their names, and draws twist in °', () => {
  // "phi" and "M" match no name guess: only the mapping says they are the angle and the torque
  const ds = { name: 'rig', columns: ['phi', 'M', 'lfd'], channels: { angle: 'phi', torque: 'M' }, units: { phi: 'rad', M: 'N·m' } };
  const data = { phi: [0, Math.PI / 180, -Math.PI / 90], M: [0, 5, -10], lfd: [3, 1, 2] };
  const m = dp.measuredLoopOf(ds, data);
  assert.equal(m.twistColumn, 'phi');
  assert.equal(m.torqueColumn, 'M');
  m.twist_deg.forEach((v, i) => close(v, [0, 1, -2][i], 1e-12, `twist ${i}`));
  assert.deepEqual(m.torque_Nm, [0, 5, -10]);
  assert.throws(() => dp.measuredLoopOf({ ...ds, channels: {} }, data), /needs an angle \(twist\) and a torque column/);
  const fig = hysteresisFigure([], { measured: [{ name: dp.measuredName(ds, null, null), ...m }] });
  assert.equal(fig.data.length, 1);
  assert.equal(fig.data[0].mode, 'markers');
  assert.equal(fig.data[0].name, 'measured: rig');
  assert.match(fig.layout.xaxis.title.text ?? fig.layout.xaxis.title, /\[°\]/);
});

test('the per-test split keeps the rows of one test; label tests are named by their position', () => {
  const ds = { name: 'sweep', columns: ['t', 'twist', 'T', 'case'], units: { case: 'label' } };
  const data = { t: [0, 1, 2, 3, 4], twist: [1, 2, 3, 4, 5], T: [9, 8, 7, 6, 5], case: [0, 0, 1, 1, 1] };
  const tc = dp.testColumn(ds.columns);
  assert.equal(tc, 'case');
  assert.deepEqual(dp.testsOf(data, tc), [0, 1]);
  assert.deepEqual(dp.selectTest(data, tc, 1).twist, [3, 4, 5]);
  assert.equal(dp.testText(ds, tc, 1), 'case #2'); // codes 0, 1, … in order of appearance (readers.py)
  assert.equal(dp.testText({ ...ds, summary: { [tc]: { labels: ['warm', 'cold'] } } }, tc, 1), 'case cold'); // the texts kept by the server
  assert.equal(dp.testText({ ...ds, summary: { [tc]: { labels: ['warm'] } } }, tc, 1), 'case #2'); // a code beyond the kept texts
  assert.equal(dp.measuredName(ds, tc, 1), 'sweep case #2');
  assert.equal(dp.testText({ units: {} }, 'run', 7), 'run 7');
});

/** A Kelvin–Voigt loop sampled unevenly over a non-whole number of periods. */
function kelvinLoop({ k, c, f, amp, offset = 0, periods = 2.37, n = 400 }) {
  const w = 2 * Math.PI * f;
  const t = [];
  for (let i = 0; i < n; i++) { const u = i / (n - 1); t.push((periods / f) * (u + 0.003 * Math.sin(37 * u))); }
  const th = t.map((s) => offset + amp * Math.sin(w * s + 0.4));
  const T = t.map((s, i) => k * th[i] + c * amp * w * Math.cos(w * s + 0.4));
  return { t, th, T };
}

test('k_dyn and lag of a measured loop match the closed form of a Kelvin–Voigt element', () => {
  const k = 12; const c = 0.05; const f = 3; // N·m/°, N·m·s/°, Hz
  const { t, th, T } = kelvinLoop({ k, c, f, amp: 20, offset: 5 });
  const r = dp.loopStiffness(t, th, T); // frequency from the mean-crossings
  close(r.frequency_Hz, f, 1e-3 * f, 'frequency');
  close(r.k_dyn_Nm_per_deg, k, 1e-3 * k, 'k_dyn');
  close(r.lag_deg, Math.atan2(2 * Math.PI * f * c, k) * 180 / Math.PI, 0.05, 'lag');
  close(r.amplitude_deg, 20, 0.02, 'amplitude');
  // a pure spring has no lag; the known drive frequency is used as given
  const s = kelvinLoop({ k, c: 0, f, amp: 10 });
  const r0 = dp.loopStiffness(s.t, s.th, s.T, f);
  assert.equal(r0.frequency_Hz, f);
  close(r0.lag_deg, 0, 1e-9, 'lag of a spring');
  assert.throws(() => dp.loopStiffness([0, 1, 2, 3], [1, 1, 1, 1], [0, 0, 0, 0]), /does not cross its mean/);
});

test('measured stiffness: one loop per test reduced and sorted by frequency; or the dataset\'s own columns', () => {
  const k = 8; const c = 0.02;
  const data = { time: [], angle: [], torque: [], run: [], f: [] };
  [5, 1, 2].forEach((f, j) => {
    const l = kelvinLoop({ k, c, f, amp: 15, n: 300 });
    data.time.push(...l.t); data.angle.push(...l.th); data.torque.push(...l.T); data.run.push(...l.t.map(() => j + 1)); data.f.push(...l.t.map(() => f));
  });
  const ds = { name: 'rig sweep', kind: 'torsion_rig', columns: ['time', 'angle', 'torque', 'run', 'f'], channels: { time: 'time', angle: 'angle', torque: 'torque' }, units: { time: 's', angle: 'deg', torque: 'N·m' } };
  // without the frequency column the stiffness would need the crossings; with it, each test's drive frequency
  const m = dp.measuredStiffness({ ...ds, columns: ds.columns }, data);
  assert.equal(m.source, 'loops');
  assert.deepEqual(m.frequency_Hz, [1, 2, 5]);
  m.k_dyn_Nm_per_deg.forEach((v) => close(v, k, 1e-6 * k, 'k_dyn per loop'));
  m.lag_deg.forEach((v, i) => close(v, Math.atan2(2 * Math.PI * [1, 2, 5][i] * c, k) * 180 / Math.PI, 1e-6, `lag ${i}`));
  // a dynamic_stiffness dataset: its columns, N·m/rad and rad converted
  const kd = { name: 'k', columns: ['frequency', 'k_dyn', 'lag'], units: { frequency: 'Hz', k_dyn: 'N·m/rad', lag: 'rad' } };
  const cm = dp.measuredStiffness(kd, { frequency: [1, 10], k_dyn: [180 / Math.PI, 360 / Math.PI], lag: [0, Math.PI / 18] });
  assert.equal(cm.source, 'columns');
  cm.k_dyn_Nm_per_deg.forEach((v, i) => close(v, [1, 2][i], 1e-12, 'k in N·m/°'));
  close(cm.lag_deg[1], 10, 1e-12, 'lag in °');
  assert.throws(() => dp.measuredStiffness({ name: 'x', columns: ['a'] }, { a: [1] }), /needs frequency and k_dyn columns, or loops/);
});

test('measured order tracks: the speed role in rpm, every other column a track, drawn as markers', () => {
  const ds = { name: 'run-up', columns: ['n', 'o2', 'o4 [deg]', 'test'], channels: { speed: 'n' }, units: { n: 'rad/s', o2: 'rpm', 'o4 [deg]': 'rad', test: '' } };
  const data = { n: [100, 200, 300, 100, 200], o2: [5, 6, 7, 1, 2], 'o4 [deg]': [0.01, 0.02, 0.03, 0, 0], test: [1, 1, 1, 2, 2] };
  const one = dp.selectTest(data, 'test', 1);
  const tracks = dp.measuredOrderTracks(ds, one);
  assert.deepEqual(tracks.map((t) => t.column), ['o2', 'o4 [deg]']);
  tracks[0].speed_rpm.forEach((v, i) => close(v, [100, 200, 300][i] * 30 / Math.PI, 1e-9, 'speed in rpm'));
  assert.equal(tracks[1].unit, '°');
  close(tracks[1].values[2], 0.03 * 180 / Math.PI, 1e-12, 'order amplitude in °');
  const fig = orderTrackFigure([], { measured: tracks.map((t) => ({ ...t, name: `run-up test 1 ${t.column}` })) });
  assert.equal(fig.data.length, 2);
  assert.ok(fig.data.every((tr) => tr.mode === 'markers' && tr.x.length === 3 && tr.name.startsWith('measured: run-up test 1')));
  // a rpm track and a ° track: two panels, each with its unit
  const titles = ['yaxis', 'yaxis2'].map((a) => fig.layout[a].title.text ?? fig.layout[a].title);
  assert.deepEqual(titles.map((x) => /\[(.*)\]/.exec(x)[1]), ['rpm', '°']);
  assert.throws(() => dp.measuredOrderTracks({ name: 'x', columns: ['a'], channels: {} }, { a: [1] }), /needs a speed column/);
});

test('measured time signals: the mapped time in s, the value in the unit of its quantity\'s panel', () => {
  const ds = { name: 'bench', columns: ['zeit', 'w2', 'M'], channels: { time: 'zeit', speed: 'w2' }, units: { zeit: 'ms', w2: 'rad/s', M: 'kNm' } };
  const data = { zeit: [0, 10, 20], w2: [Math.PI, 2 * Math.PI, 0], M: [0.1, 0.2, 0.3] };
  const s = measuredSignal(ds, data, 'w2', 'bench run 1');
  assert.deepEqual(s.time_s, [0, 0.01, 0.02]);
  assert.equal(s.group, 'speed');
  assert.equal(s.unit, 'rpm');
  s.values.forEach((v, i) => close(v, [30, 60, 0][i], 1e-9, 'speed in rpm'));
  assert.equal(s.name, 'bench run 1 w2');
  const m = measuredSignal(ds, data, 'M', 'bench');
  assert.equal(m.group, 'torque'); // kNm is a torque: drawn in the N·m panel
  m.values.forEach((v, i) => close(v, [100, 200, 300][i], 1e-9, 'torque in N·m'));
  // an unmapped time column named like none of the usual names: the error says to map it
  assert.throws(() => measuredSignal({ ...ds, channels: {} }, { stamp: data.zeit, M: data.M }, 'M', 'x'), /needs a time column \(map the time role/);
  // unmapped but named "zeit": found by its name
  assert.deepEqual(measuredSignal({ ...ds, channels: {} }, data, 'M', 'x').time_s, [0, 0.01, 0.02]);
});

test('orders of a measured run-up (angle domain, the run-up job\'s method) recover known order amplitudes', () => {
  // speed ramps 1200 → 3000 rpm in 2 s; y = 3 cos 2φ + A4(n) cos(4φ + 1) + 7 with A4 rising linearly with speed
  const n0 = 1200; const n1 = 3000; const T = 2; const fs = 4000;
  const w0 = n0 * Math.PI / 30; const alpha = (n1 - n0) * Math.PI / 30 / T;
  const t = []; const rpm = []; const y = [];
  const a4 = (n) => 0.5 + (n - n0) / 1000;
  for (let i = 0; i <= T * fs; i++) {
    const s = i / fs;
    const phi = w0 * s + 0.5 * alpha * s * s;
    const n = n0 + (n1 - n0) * s / T;
    t.push(s); rpm.push(n); y.push(7 + 3 * Math.cos(2 * phi) + a4(n) * Math.cos(4 * phi + 1));
  }
  const tracks = dp.runUpOrders(t, rpm, { y: { values: y, unit: 'N·m' } }, { orders: [2, 4], windowRevs: 8 });
  assert.deepEqual(tracks.map((tr) => tr.column), ['y order 2', 'y order 4']);
  const [o2, o4] = tracks;
  assert.ok(o2.speed_rpm.length >= 10, `${o2.speed_rpm.length} windows`);
  // window speeds: increasing, inside the ramp
  o2.speed_rpm.forEach((n, i) => { assert.ok(n > n0 && n < n1); if (i) assert.ok(n > o2.speed_rpm[i - 1]); });
  o2.values.forEach((v) => close(v, 3, 0.01, 'order 2 amplitude'));
  // A4 is linear in speed, speed nearly linear in angle over a window: the fit gives A4 at the mean speed
  o4.values.forEach((v, i) => close(v, a4(o4.speed_rpm[i]), 0.02, `order 4 amplitude at ${o4.speed_rpm[i].toFixed(0)} rpm`));
  assert.equal(o4.unit, 'N·m');
  assert.throws(() => dp.runUpOrders([0, 1, 2, 3], [60, 60, 60, 60], { y: { values: [0, 0, 0, 0], unit: '' } }, { orders: [1] }), /fewer than one 8-revolution window/);
  assert.throws(() => dp.runUpOrders([0, 1, 1, 2], [60, 60, 60, 60], { y: { values: [0, 0, 0, 0], unit: '' } }, { orders: [1] }), /time must increase \(row 3\)/);
});
