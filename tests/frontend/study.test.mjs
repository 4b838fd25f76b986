// Parameter study (figures/study.js, views/study.js) and the run-up overlay of the orders view.
import assert from 'node:assert/strict';
import test from 'node:test';
import { normalizeOrderTracks, orderTrackFigure } from '../../frontend/js/figures/orders.js';
import {
  defaultLevels, levelSpec, mainEffectsFigure, normalizeStudy, parseLevels, parseLevelSpec, studyRequest, studyResponseFigure,
  studyRows, studyRuns,
} from '../../frontend/js/figures/study.js';
import { runUpErrors, runUpRequest } from '../../frontend/js/views/orders.js';
import { parseGenerators, studyErrorField, studyOptions } from '../../frontend/js/views/study.js';

const model = { preset: 'heavy-duty-sliding-shoe', parameters: {} };

/** A result as the server's parameter-study job returns it: 2^(3-1), three modes, main effects. */
const RESULT = {
  model: 'heavy-duty-sliding-shoe',
  design: { kind: '2^(3-1)', factors: ['k_2a', 'k_3a', 'k_4a'], generators: { k_4a: 'AB' }, levels: { k_2a: [15000, 30000], k_3a: [8000, 12000], k_4a: [15000, 30000] },
    runs: [{ run: 1, k_2a: 15000, k_3a: 8000, k_4a: 30000 }, { run: 2, k_2a: 30000, k_3a: 8000, k_4a: 15000 }, { run: 3, k_2a: 15000, k_3a: 12000, k_4a: 15000 }, { run: 4, k_2a: 30000, k_3a: 12000, k_4a: 30000 }],
    coded: [[-1, -1, 1], [1, -1, -1], [-1, 1, -1], [1, 1, 1]] },
  response_names: ['f1_Hz', 'f2_Hz', 'f3_Hz'], response_units: ['Hz', 'Hz', 'Hz'],
  responses: [[10, 40, 90], [11, 42, 95], [10.5, 41, null], [12, 45, 99]],
  main_effects: { k_2a: [1.25, 3, 7], k_3a: [0.75, 2, 4], k_4a: [0.25, 1, 2] },
};

test('study request: fractional factorial with a generator, levels as low/high', () => {
  const o = studyOptions({ design: 'fractional-factorial', params: ['k_2a', 'k_3a', 'k_4a'], levels: ['k_2a=15000:30000', 'k_3a=8000:12000', 'k_4a=15000:30000'],
    gens: ['k_4a=AB'], response: 'modes', speed: '', nModes: 3, fMax: 1000, amplitude: 20, frequency: 1, staticLoad: 100 });
  assert.deepEqual(studyRequest(model, o), {
    model, design: 'fractional-factorial', generators: { k_4a: 'AB' },
    factors: [{ name: 'k_2a', low: 15000, high: 30000 }, { name: 'k_3a', low: 8000, high: 12000 }, { name: 'k_4a', low: 15000, high: 30000 }],
    response: { analysis: 'modes', n_modes: 3, f_max_Hz: 1000 },
  });
  assert.equal(studyRuns('fractional-factorial', [{ name: 'a' }, { name: 'b' }, { name: 'k_4a' }], { k_4a: 'AB' }), 4);
});

test('study request: grid and one-at-a-time send values, the loop response its rig options; table-2 its own', () => {
  const base = { params: ['c_spring'], levels: { c_spring: [300, 800] }, generators: {}, speed: null, nModes: 4, fMax: 150, amplitude: 20, frequency: 1, staticLoad: 100 };
  const g = studyRequest(model, { ...base, design: 'grid', response: 'hysteresis' });
  assert.deepEqual(g.factors, [{ name: 'c_spring', values: [300, 800] }]);
  assert.deepEqual(g.response, { analysis: 'hysteresis', amplitude_deg: 20, frequency_Hz: 1, speed_rpm: 0 });
  assert.equal(g.generators, undefined);
  assert.equal(studyRequest(model, { ...base, design: 'one-at-a-time', response: 'modes', speed: 2000 }).response.speed_rpm, 2000);
  const t2 = studyRequest({ preset: 'driveline-4cyl', parameters: {} }, { ...base, design: 'table-2', response: 'hysteresis', speed: 1000 });
  assert.deepEqual(t2, { model: { preset: 'driveline-4cyl', parameters: {} }, design: 'table-2', static_load_Nm: 100, response: { analysis: 'modes', n_modes: 4, f_max_Hz: 150, speed_rpm: 1000 } });
  assert.equal(studyRuns('one-at-a-time', [{ name: 'a', values: [1, 2] }, { name: 'b', values: [3] }]), 4);
  assert.equal(studyRuns('grid', [{ name: 'a', values: [1, 2] }, { name: 'b', values: [3, 4, 5] }]), 6);
  assert.equal(studyRuns('table-2', []), 8);
});

test('levels: defaults from the metadata stay in the plausible range; parsing names the rule', () => {
  assert.deepEqual(defaultLevels({ value: 500, low: 100, high: 3000 }, 'fractional-factorial'), [400, 600]);
  assert.deepEqual(defaultLevels({ value: 500, low: 450, high: 3000 }, 'one-at-a-time'), [450, 600]);
  assert.deepEqual(defaultLevels({ value: 0, low: 0, high: 0.05 }, 'grid'), [0, 0.05]);
  assert.deepEqual(defaultLevels({ value: 10, low: 1, high: 100 }, 'grid'), [8, 10, 12]);
  assert.deepEqual(parseLevels('300, 800', 'fractional-factorial'), [300, 800]);
  assert.throws(() => parseLevels('300', 'fractional-factorial'), /exactly two/);
  assert.throws(() => parseLevels('3, 3', 'fractional-factorial'), /differ/);
  assert.throws(() => parseLevels('3, x', 'grid'), /numbers/);
  assert.deepEqual(parseLevels('1 2 3', 'grid'), [1, 2, 3]);
  assert.deepEqual(parseLevelSpec(levelSpec('k_2a', [1.5, 2])), ['k_2a', [1.5, 2]]);
  assert.deepEqual(parseGenerators('k_4a=ab, J_rig=ABC'), { k_4a: 'AB', J_rig: 'ABC' });
  assert.throws(() => parseGenerators('k_4a'), /factor=WORD/);
});

test('server errors of a study go to the input that caused them', () => {
  const params = ['k_2a', 'k_3a'];
  assert.equal(studyErrorField('body.factors.1.values', params), 'body.factor-k_3a');
  assert.equal(studyErrorField('body.factors.0', params), 'body.factor-k_2a');
  assert.equal(studyErrorField('body.factors', params), 'body.factors');
  assert.equal(studyErrorField('body.response.speed_rpm', params), 'body.speed_rpm');
  assert.equal(studyErrorField('body.generators.k_4a', params), 'body.generators');
  assert.equal(studyErrorField('body.model.preset', params), 'body.model.preset');
});

test('study figures: responses per run with units, main effects as grouped bars', () => {
  const s = normalizeStudy(RESULT);
  assert.equal(s.runs.length, 4);
  assert.ok(Number.isNaN(s.responses[2][2]));
  const fig = studyResponseFigure(s);
  assert.equal(fig.data.length, 3);
  assert.deepEqual(fig.data[0].x, ['1', '2', '3', '4']);
  assert.deepEqual(fig.data[2].y, [90, 95, null, 99]);
  assert.equal(fig.layout.yaxis.title.text, 'natural frequency [Hz]');
  assert.match(fig.data[0].text[0], /k_2a = 15000/);
  const eff = mainEffectsFigure(s);
  assert.equal(eff.layout.barmode, 'group');
  assert.deepEqual(eff.data.map((t) => t.type), ['bar', 'bar', 'bar']);
  assert.deepEqual(eff.data[0].x, ['k_2a', 'k_3a', 'k_4a']);
  assert.deepEqual(eff.data[1].y, [3, 2, 1]);
  assert.match(eff.layout.yaxis.title.text, /\[Hz\]/);
  assert.equal(eff.layout.xaxis.type, 'category');
  // without main effects (one-at-a-time, grid): a plain note, still with a unit on the axis
  const oat = mainEffectsFigure({ ...s, effects: null });
  assert.equal(oat.data.length, 0);
  assert.match(oat.layout.annotations[0].text, /two-level/);
  assert.match(studyResponseFigure(null).layout.yaxis.title.text, /\[Hz\]/);
  // a mode no run has (above f_max everywhere) is not drawn
  const padded = normalizeStudy({ ...RESULT, responses: RESULT.responses.map((r) => [...r, null]), response_names: [...RESULT.response_names, 'f4_Hz'], response_units: ['Hz', 'Hz', 'Hz', 'Hz'] });
  assert.equal(studyResponseFigure(padded).data.length, 3);
  assert.equal(mainEffectsFigure(padded).data.length, 3);
});

test('study figures: mixed units get one panel each; the runs table carries units', () => {
  const s = normalizeStudy({ design: { kind: 'one-at-a-time', factors: ['c_spring'], runs: [{ run: 1, c_spring: 500 }, { run: 2, c_spring: 300 }] },
    response_names: ['dynamic_stiffness_Nm_per_deg', 'lag_deg', 'loop_area_J'], response_units: ['N·m/°', '°', 'J'],
    responses: [[10, 5, 1], [6, 4, 0.8]], main_effects: null });
  const fig = studyResponseFigure(s);
  assert.deepEqual(fig.data.map((t) => t.yaxis), ['y', 'y2', 'y3']);
  assert.equal(fig.layout.yaxis.title.text, 'dynamic stiffness [N·m/°]');
  const { columns, rows } = studyRows(s, () => 'N·m/rad');
  assert.deepEqual(columns.map((c) => c.unit), [undefined, 'N·m/rad', 'N·m/°', '°', 'J']);
  assert.deepEqual(rows[1], { run: 2, 'x:c_spring': 300, 'y:dynamic_stiffness_Nm_per_deg': 6, 'y:lag_deg': 4, 'y:loop_area_J': 0.8 });
});

test('run-up request and its client-side checks', () => {
  const o = { orders: [2], signals: ['secondary.speed'], upFrom: 1000, upTo: 3000, upRate: 14, upRevs: 8 };
  assert.deepEqual(runUpRequest(model, o), { model, from_rpm: 1000, to_rpm: 3000, rate_rpm_per_s: 14, window_revs: 8, orders: [2], signals: ['secondary.speed'] });
  assert.deepEqual(runUpErrors(o), {});
  assert.match(runUpErrors({ ...o, upTo: 900 }).to_rpm, /above/);
  const slow = runUpErrors({ ...o, upFrom: 800, upTo: 6000, upRate: 5 });
  assert.match(slow.rate_rpm_per_s, /1040 s/);
  assert.match(slow.rate_rpm_per_s, /≥ 9 rpm\/s/);
});

test('order tracks: the run-up is overlaid dashed in the colour of the stepped track of the same order', () => {
  const res = (speeds, amps, method) => ({ method, speeds_rpm: speeds, orders: [2, 4], signals: ['secondary.speed'], units: { 'secondary.speed': 'rad/s' },
    tracks: [{ signal: 'secondary.speed', order: 2, load: null, unit: 'rad/s', amplitude: amps[0] }, { signal: 'secondary.speed', order: 4, load: null, unit: 'rad/s', amplitude: amps[1] }] });
  const stepped = normalizeOrderTracks(res([1000, 2000], [[1, 0.5], [0.1, 0.05]], 'stepped'));
  const runUp = normalizeOrderTracks(res([1000, 1500, 2000], [[1.1, 0.7, 0.5], [0.1, 0.07, 0.05]], 'run-up'));
  const fig = orderTrackFigure(stepped, { runUp });
  assert.deepEqual(fig.data.map((t) => t.name), ['secondary speed · order 2', 'secondary speed · order 4', 'secondary speed · order 2 · run-up', 'secondary speed · order 4 · run-up']);
  assert.equal(fig.data[2].line.color, fig.data[0].line.color);
  assert.notEqual(fig.data[1].line.color, fig.data[0].line.color);
  assert.equal(fig.data[2].line.dash, 'dot');
  assert.equal(fig.data[0].line.dash, undefined);
  assert.deepEqual(fig.data[2].x, [1000, 1500, 2000]);
  assert.equal(fig.layout.yaxis2, undefined, 'one unit, one panel');
  // the run-up alone draws too
  assert.equal(orderTrackFigure([], { runUp }).data.length, 2);
});
