// Nonlinear frequency-response figure (figures/frequencyResponse.js): stable runs solid and unstable runs
// dashed, fold markers, the jumps of an up- and a down-sweep derived from the continued branch, and the
// coexisting solutions at one frequency.
//
// The synthetic S-curve is x(s) = X0 + c·(s³/3 − s), a(s) = A0 − b·s: x turns at s = −1 (upper fold,
// x = X0 + 2c/3) and s = +1 (lower fold, x = X0 − 2c/3), unstable between. The up-sweep leaves the
// upper fold and lands where x(s) = x(−1) again: s³ − 3s − 2 = (s − 2)(s + 1)² = 0, s = 2; the
// down-sweep leaves the lower fold and lands at s = −2. The grid holds s = ±1 and ±2 exactly, so the
// interpolated landings are exact.
//
// fixtures/duffing_frequency_response.json is the output of
//   dmflab frequency-response --model duffing --signal rotor.angle --from-hz 25 --to-hz 45 --continuation --json
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import test from 'node:test';
import {
  abscissaOf, amplitudeUnit, branchPoints, coexistingLoopsFigure, coexistingSolutions, foldRows, frequencyResponseFigure, solutionsAt, stabilityRuns, sweepJumps,
} from '../../frontend/js/figures/frequencyResponse.js';

const X0 = 35.85;
const C = 1.74;
const A0 = 0.015;
const B = 0.005;
const xs = (s) => X0 + C * (s ** 3 / 3 - s);
const as = (s) => A0 - B * s;

function sCurve() {
  const points = [];
  for (let i = -50; i <= 50; i++) {
    const s = i / 20;
    // stability changes exactly at the folds: |s| < 1 unstable (the middle branch)
    points.push({ value: xs(s), frequency_Hz: xs(s), amplitude: as(s), stable: Math.abs(s) >= 1, max_multiplier: 0.9 });
  }
  const folds = [-1, 1].map((s) => ({ value: xs(s), frequency_Hz: xs(s), amplitude: as(s) }));
  return { signal: 'rotor.angle', parameter: 'frequency', unit: 'Hz', branches: [{ points, folds, bifurcations: [] }], folds };
}

const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b} (tol ${tol})`);

test('stability runs split the branch where the stability changes and share the boundary point', () => {
  const pts = branchPoints(sCurve().branches[0]);
  const runs = stabilityRuns(pts);
  assert.deepEqual(runs.map((r) => r.stable), [true, false, true]);
  // each run starts where the previous one ended: the drawn curve is continuous
  for (let i = 1; i < runs.length; i++) {
    assert.equal(runs[i].x[0], runs[i - 1].x[runs[i - 1].x.length - 1]);
    assert.equal(runs[i].a[0], runs[i - 1].a[runs[i - 1].a.length - 1]);
  }
  // every point appears once, plus one shared point per change
  assert.equal(runs.reduce((n, r) => n + r.x.length, 0), pts.length + 2);
});

test('jumps of an S-curve: the up-sweep jumps down at the upper fold, the down-sweep up at the lower fold', () => {
  const res = sCurve();
  const jumps = sweepJumps(branchPoints(res.branches[0]), res.folds);
  assert.equal(jumps.length, 2);
  const up = jumps.find((j) => j.direction === 'up-sweep');
  const down = jumps.find((j) => j.direction === 'down-sweep');
  assert.equal(up.x, res.folds[0].frequency_Hz);     // the jump frequencies are the folds'
  assert.equal(down.x, res.folds[1].frequency_Hz);
  close(up.x, X0 + (2 * C) / 3, 1e-12, 'upper fold');
  close(down.x, X0 - (2 * C) / 3, 1e-12, 'lower fold');
  close(up.from, as(-1), 1e-12, 'up-sweep leaves the upper fold');
  close(up.to, as(2), 1e-9, 'up-sweep lands at s = 2');
  close(down.from, as(1), 1e-12, 'down-sweep leaves the lower fold');
  close(down.to, as(-2), 1e-9, 'down-sweep lands at s = -2');
  assert.ok(up.to < up.from && down.to > down.from);
});

test('a branch without a fold has no jump; a monotone softening branch neither', () => {
  const pts = Array.from({ length: 20 }, (_, i) => ({ x: 10 + i, a: 1 / (1 + Math.abs(i - 10)), stable: true }));
  assert.deepEqual(sweepJumps(pts, []), []);
});

test('the figure: stable solid, unstable dashed, two labelled fold markers, two jump segments with arrows', () => {
  const fig = frequencyResponseFigure(sCurve());
  const lines = fig.data.filter((t) => t.meta && 'stable' in t.meta);
  assert.deepEqual(lines.map((t) => t.line.dash), ['solid', 'dash', 'solid']);
  assert.deepEqual(lines.map((t) => t.name), ['stable', 'unstable', 'stable']);
  assert.deepEqual(lines.map((t) => t.showlegend), [true, true, false]);   // one legend entry per kind
  const folds = fig.data.find((t) => t.meta && t.meta.folds);
  assert.equal(folds.x.length, 2);
  assert.match(folds.text[0], /^fold 37\.01 Hz$/);
  assert.match(folds.text[1], /^fold 34\.69 Hz$/);
  const jumps = fig.data.filter((t) => t.meta && t.meta.jump);
  assert.equal(jumps.length, 2);
  for (const j of jumps) {
    assert.equal(j.x[0], j.x[1]);                                     // vertical
    assert.equal(j.marker.symbol, j.meta.up ? 'triangle-up' : 'triangle-down');
  }
  assert.deepEqual(jumps.map((j) => j.x[0]).sort(), [xs(1), xs(-1)].sort());
  assert.equal(fig.layout.xaxis.title.text, 'excitation frequency [Hz]');
  assert.match(fig.layout.yaxis.title.text, /\[rad\]$/);                 // SI: the units switch converts to °
});

test('coexisting solutions: three inside the fold interval (one unstable), one outside', () => {
  const res = sCurve();
  const inside = coexistingSolutions(res, X0);
  assert.equal(inside.length, 3);
  assert.deepEqual(inside.map((s) => s.stable), [true, false, true]);
  // at x = X0 the cubic s³/3 − s = 0 has the roots s = −√3, 0, √3: amplitudes A0 ∓ B√3 and A0
  close(inside[0].amplitude, as(Math.sqrt(3)), 2e-4, 'lower stable');
  close(inside[1].amplitude, A0, 1e-12, 'middle unstable');
  close(inside[2].amplitude, as(-Math.sqrt(3)), 2e-4, 'upper stable');
  assert.equal(coexistingSolutions(res, 32).length, 1);
  assert.equal(coexistingSolutions(res, 60).length, 0);
  // a point at a grid vertex is counted once
  assert.equal(solutionsAt(branchPoints(res.branches[0]), xs(-2.5)).length, 1);
  const fig = frequencyResponseFigure(res, { selected: X0 });
  const sel = fig.data.find((t) => t.meta && t.meta.selected);
  assert.equal(sel.x.length, 3);
  assert.deepEqual(sel.marker.symbol, ['circle', 'circle-open', 'circle']);
  assert.equal(fig.layout.shapes[0].x0, X0);
});

test('the duffing preset (CLI output): folds near 34.69 and 37.01 Hz, the jumps at those folds', () => {
  const res = JSON.parse(readFileSync(new URL('./fixtures/duffing_frequency_response.json', import.meta.url)));
  const fig = frequencyResponseFigure(res);
  assert.ok(fig.data.some((t) => t.line && t.line.dash === 'dash'), 'an unstable (dashed) part');
  const folds = fig.data.find((t) => t.meta && t.meta.folds);
  const fx = [...folds.x].sort((a, b) => a - b);
  close(fx[0], 34.69, 0.01, 'lower fold');
  close(fx[1], 37.01, 0.01, 'upper fold');
  // the JSON's bifurcation list repeats the folds (kind "fold"): not drawn twice
  assert.equal(fig.data.filter((t) => t.meta && t.meta.bifurcations).length, 0);
  const jumps = sweepJumps(branchPoints(res.branches[0]), res.folds);
  assert.deepEqual(jumps.map((j) => j.x).sort((a, b) => a - b), fx);
  const up = jumps.find((j) => j.direction === 'up-sweep');
  assert.ok(up.to < up.from / 2, 'the up-sweep drops to the lower branch');
  // the landing of each jump is the stable one of the coexisting solutions at the fold frequency
  for (const j of jumps) {
    const sols = coexistingSolutions(res, j.x).filter((s) => s.stable);
    assert.ok(sols.some((s) => Math.abs(s.amplitude - j.to) < 1e-12), `landing at ${j.x} Hz`);
  }
  assert.deepEqual(foldRows(res).map((r) => r.x), fx);
});

test('abscissa and amplitude units by continuation kind and signal', () => {
  assert.deepEqual(abscissaOf({ parameter: 'speed' }), { key: 'value', label: 'mean speed', unit: 'rpm' });
  assert.deepEqual(abscissaOf({ parameter: 'F', unit: 'N·m' }), { key: 'value', label: 'parameter F', unit: 'N·m' });
  assert.equal(amplitudeUnit('spring.torque'), 'N·m');
  assert.equal(amplitudeUnit('rotor.speed'), 'rad/s');
  const fig = frequencyResponseFigure({ signal: 'rotor.angle', parameter: 'speed', unit: 'rpm', branches: [{ points: [{ value: 1000, frequency_Hz: 33.3, amplitude: 0.1, stable: true }, { value: 1100, frequency_Hz: 36.7, amplitude: 0.2, stable: true }] }], folds: [] });
  assert.deepEqual(fig.data[0].x, [1000, 1100]);
  assert.equal(fig.layout.xaxis.title.text, 'mean speed [rpm]');
});

test('coexisting rig loops: one closed trace per loop, unstable dashed, the label says stability and starts', () => {
  const ring = (k) => { const th = Array.from({ length: 8 }, (_, i) => 5 * Math.sin((2 * Math.PI * i) / 8)); return { twist_deg: th, torque_Nm: th.map((t, i) => k * t + Math.cos((2 * Math.PI * i) / 8)) }; };
  const res = { loops: [
    { ...ring(1.2), stable: true, neutral: 0, starts: ['rest', 'linear×3'], metrics: { dynamic_stiffness_Nm_per_deg: 1.2 } },
    { ...ring(0.2), stable: false, neutral: 0, starts: ['sliding +2 rad/s'], metrics: { dynamic_stiffness_Nm_per_deg: 0.2 } },
    { ...ring(0.5), stable: null, neutral: 3, starts: ['free-angle +5.00°'], metrics: { dynamic_stiffness_Nm_per_deg: 0.5 } },
  ] };
  const fig = coexistingLoopsFigure(res);
  assert.equal(fig.data.length, 3);
  assert.deepEqual(fig.data.map((t) => t.line.dash), ['solid', 'dash', 'dot']);
  for (const t of fig.data) { assert.equal(t.x[0], t.x[t.x.length - 1]); assert.equal(t.y[0], t.y[t.y.length - 1]); }  // closed
  assert.equal(fig.data[0].name, 'loop 1: k_dyn 1.2 N·m/° · stable · 2 starts');
  assert.match(fig.data[2].name, /stability not computed, one of a family · 1 start$/);
  assert.equal(fig.layout.xaxis.title.text, 'twist [°]');
  assert.equal(coexistingLoopsFigure({ loops: [] }).data.length, 0);
});

test('request bodies: frequency range, speed range as order × speed, parameter at a fixed frequency', async () => {
  const { frequencyResponseRequest, refusalInWords } = await import('../../frontend/js/views/frequencyResponse.js');
  const model = { preset: 'duffing', parameters: {} };
  const base = { signal: 'rotor.angle', harmonics: 5, points: 200, fmin: 25, fmax: 45, smin: 300, smax: 700, order: 2, parameter: 'F', pmin: 0.1, pmax: 1, pfreq: 36 };
  assert.deepEqual(frequencyResponseRequest(model, { ...base, range: 'frequency' }),
    { model, signal: 'rotor.angle', continuation: true, n_harmonics: 5, max_points: 200, from_Hz: 25, to_Hz: 45 });
  const sp = frequencyResponseRequest(model, { ...base, range: 'speed' });
  close(sp.from_Hz, 10, 1e-12, '2nd order at 300 rpm');
  close(sp.to_Hz, (2 * 700) / 60, 1e-12, '2nd order at 700 rpm');
  const pa = frequencyResponseRequest(model, { ...base, range: 'parameter' });
  assert.deepEqual([pa.parameter, pa.from_value, pa.to_value, pa.frequency_Hz, pa.from_Hz], ['F', 0.1, 1, 36, undefined]);
  const words = refusalInWords('harmonic balance needs a smooth model; not supported: F1 (CoulombFriction), seal (CoulombFriction) — friction (stick–slip), rigid contacts and centrifugal pendulums need shooting');
  assert.match(words, /^This preset has friction \(F1 \(CoulombFriction\), seal \(CoulombFriction\)\): harmonic balance cannot follow it/);
  assert.equal(refusalInWords('from_Hz: must be below to_Hz'), null);
});

test('a period-2 branch is its own legend entry labelled "period 2"; unknown stability is dotted', () => {
  const p1 = sCurve().branches[0];
  // a period-2 branch born at a doubling at 30 Hz: its ω/2 amplitude rises from zero
  const p2pts = [0, 0.01, 0.02, 0.04].map((a, i) => ({ frequency_Hz: 30 + i, value: 30 + i, amplitude: a, stable: i !== 0 }));
  const res = { signal: 'rotor.angle', parameter: 'frequency', unit: 'Hz', folds: [],
    branches: [{ ...p1, period: 1, label: 'period 1' }, { period: 2, label: 'period 2', points: p2pts, folds: [], bifurcations: [] }] };
  const fig = frequencyResponseFigure(res);
  const p2traces = fig.data.filter((d) => d.meta && d.meta.period === 2);
  assert.equal(p2traces.length, 2);   // unstable first point, then the stable run
  assert.ok(p2traces.every((d) => d.name.startsWith('period 2 (ω/2 component)')));
  assert.deepEqual(p2traces.map((d) => d.line.dash), ['dash', 'solid']);
  assert.ok(fig.data.filter((d) => d.meta && d.meta.period === 1).every((d) => !d.name.includes('period')));
  // stability not computed (Jenkins friction): one dotted run, not drawn as unstable
  const jen = { signal: 'mass.angle', parameter: 'frequency', unit: 'Hz', folds: [],
    branches: [{ points: [20, 25, 30].map((f) => ({ frequency_Hz: f, value: f, amplitude: 0.01, stable: null })), folds: [], bifurcations: [] }] };
  assert.equal(branchPoints(jen.branches[0])[0].stable, null);
  const runs = frequencyResponseFigure(jen).data.filter((d) => d.meta && 'stable' in d.meta);
  assert.equal(runs.length, 1);
  assert.equal(runs[0].line.dash, 'dot');
  assert.equal(runs[0].name, 'stability not computed');
});

test('request body: period_two only when asked for', async () => {
  const { frequencyResponseRequest } = await import('../../frontend/js/views/frequencyResponse.js');
  const model = { preset: 'duffing', parameters: {} };
  const base = { signal: 'rotor.angle', harmonics: 5, points: 200, fmin: 25, fmax: 45, range: 'frequency' };
  assert.equal(frequencyResponseRequest(model, { ...base, p2: 'on' }).period_two, true);
  assert.equal('period_two' in frequencyResponseRequest(model, { ...base, p2: 'off' }), false);
});
