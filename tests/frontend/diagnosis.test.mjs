// The Diagnosis view's pure pieces: request, report normalisation (with and without the report's newer keys),
// formatters that never print raw objects / null / undefined / NaN, and the per-test overlays.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import test from 'node:test';
import {
  chi2Limit, comparisonGrid, comparisonOverlay, diagnoseRequest, leakedValues, measuredTests, normalizeReport, parameterRow,
  percent, text, verdictText, withUnit,
} from '../../frontend/js/figures/diagnosis.js';
import { measuredLoop } from '../../frontend/js/figures/hysteresis.js';

// DiagnosisReport.as_dict() of examples/diagnosis/rig_tests_hidden_effect.csv with baseline coulomb_friction
// (before the verdict/nuisance keys), trimmed to three tests
const RIG = JSON.parse(readFileSync(new URL('./fixtures/diagnosis_rig_report.json', import.meta.url), 'utf8'));

/** Every string a view would show from the normalised report. */
function shownText(rep) {
  const out = [verdictText(rep.verdict, rep), percent(rep.gapBefore), percent(rep.gapAfter), percent(rep.gapNoise)];
  for (const s of rep.steps) {
    out.push(s.named, s.model.join(' + '), percent(s.gapBefore), text(s.reducedChi2), ...s.evidence, ...s.parameters.map((p) => `${p.line} ${p.value} ${p.stderr} ${p.interval} ${p.unit}`));
    out.push(...s.rejected.map((x) => `${x.name} ${x.reason}`));
  }
  for (const r of rep.ranking) out.push(r.name, percent(r.gap), text(r.reducedChi2), text(r.drop), text(r.threshold), r.significant, r.ownEvidence);
  if (rep.nuisance) out.push(rep.nuisance.angle, ...rep.nuisance.rows.map((r) => `${r.test} ${withUnit(r.offset)} ${withUnit(r.drift)}`));
  for (const t of rep.tests) out.push(t.name, t.conditions, ...t.regions.map((g) => g.name));
  return out.join('\n');
}

test('diagnose request: dataset, kind, baseline; for order tracks the preset instead of a baseline', () => {
  assert.deepEqual(diagnoseRequest({ dataset: 'ab12', kind: 'torsion_rig', baseline: ['coulomb_friction', 'coulomb_friction', ''] }),
    { dataset: 'ab12', kind: 'torsion_rig', baseline: ['coulomb_friction'] });
  assert.deepEqual(diagnoseRequest({ dataset: 'ab12', kind: 'order_tracks', baseline: ['coulomb_friction'], model: 'driveline-4cyl' }),
    { dataset: 'ab12', kind: 'order_tracks', model: { preset: 'driveline-4cyl' } });
  // a dataset of another kind: the server tells the kind from the header
  assert.deepEqual(diagnoseRequest({ dataset: 'ab12', kind: 'time_series' }), { dataset: 'ab12', baseline: [] });
});

test('formatters: units, percentages, and "—" for whatever is missing', () => {
  assert.equal(withUnit(1.68482, 'N·m'), '1.685 N·m');
  assert.equal(withUnit(12.56, '°'), '12.56°');
  assert.equal(withUnit(0.571, '-'), '0.571');
  for (const v of [null, undefined, NaN, Infinity, 'x']) assert.equal(withUnit(v, 'N·m'), '—');
  assert.equal(percent(0.101473), '10.1 %');
  assert.equal(percent(0.0048523), '0.49 %');
  assert.equal(percent(null), '—');
  assert.equal(text({ a: 1 }), '—');
  assert.equal(text({ value: 2, unit: 'N·m' }), '2 N·m');
  assert.equal(text([1, null, 'a']), '1, —, a');
  assert.deepEqual(leakedValues('a [object Object] b null undefined NaN'), ['[object Object]', 'null', 'undefined', 'NaN']);
});

test('a parameter: value ± stderr with its unit, the 95 % interval and how it was found', () => {
  const p = parameterRow('centrifugal_friction.torque_at_1000rpm_Nm', { value: 1.6848, unit: 'N·m', stderr: 0.0027164, ci95: [1.6795, 1.6902], interval: 'profile' },
    [{ name: 'centrifugal_friction', parameters: [{ name: 'torque_at_1000rpm_Nm', unit: 'N·m', description: 'friction torque at 1000 rpm (∝ speed²)' }] }]);
  assert.equal(p.line, 'friction torque at 1000 rpm (∝ speed²) = 1.685 ± 0.0027 N·m · 95 % interval 1.6795 N·m … 1.6902 N·m (profile likelihood)');
  assert.equal(p.effect, 'centrifugal_friction');
  // order tracks: a scanned knee has no stderr (null) but an interval and a note
  const k = parameterRow('stiffening_stage.knee_deg', { value: 12.56, unit: '°', stderr: null, ci95: [9.04, 16.08], note: 'between the loads' });
  assert.equal(k.line, 'knee = 12.56° · 95 % interval 9.04° … 16.08°');
  assert.equal(k.stderr, '—');
  assert.equal(k.note, 'between the loads');
  const bare = parameterRow('order', { value: 0.57, unit: '-', stderr: NaN, ci95: [null, null] });
  assert.equal(bare.line, 'order = 0.57');
  assert.deepEqual(leakedValues(`${bare.line}${bare.interval}${bare.stderr}`), []);
});

test('an older report (no verdict, no nuisance): the named effect, steps, ranking and a marked verdict', () => {
  const rep = normalizeReport(RIG);
  assert.deepEqual(rep.effectsAdded, ['centrifugal_friction']);
  assert.equal(rep.steps.length, 2);
  assert.equal(rep.steps[0].named, 'centrifugal_friction');
  assert.equal(rep.steps[0].parameters[0].key, 'centrifugal_friction.torque_at_1000rpm_Nm');
  assert.match(rep.steps[0].parameters[0].line, /^torque at 1000rpm = 1\.685 ± 0\.0027 N·m · 95 % interval 1\.6795 N·m … 1\.6902 N·m$/);
  assert.equal(rep.steps[1].named, 'none');
  assert.ok(rep.ranking.length >= 8 && rep.ranking.some((r) => r.named && r.name === 'centrifugal_friction'));
  assert.equal(rep.nuisance, null);
  // the rule of docs/diagnosis.md on the final held-out reduced χ² (0.88 ≤ 1.5 with N = 1024), marked as estimated
  assert.equal(rep.verdict.status, 'explained');
  assert.ok(rep.verdict.estimated);
  assert.equal(chi2Limit(1024), 1.5);
  assert.match(verdictText(rep.verdict, rep), /^Explained: held-out reduced χ² 0\.881 ≤ 1\.5; gap 0\.49 % against 0\.52 %/);
  assert.equal(rep.tests[0].conditions, '0 rpm · ±10° at 1 Hz');
  assert.equal(rep.tests[0].regions[0].name, 'near reversal');
  assert.deepEqual(leakedValues(shownText(rep)), []);
});

test('a newer report: the server\'s verdict, two named effects, intervals, own evidence, nuisance terms', () => {
  const r = structuredClone(RIG);
  r.verdict = 'partly explained';
  r.verdict_detail = { status: 'partly explained', reduced_chi2: 2.4, chi2_limit: 1.5, gap_after: 0.02, gap_noise: 0.005, text: 'Partly explained: the final model stays above the measurement noise.', worst_tests: [{ name: 'T02', reduced_chi2: 6.1, gap: 0.04 }], worst_regions: [{ name: 'near_reversal', gap: 0.03 }] };
  r.effects_added = ['centrifugal_friction', 'stiction'];
  r.steps[1] = { ...r.steps[1], named: 'stiction', parameters: { 'stiction.breakaway_excess_Nm': { value: 2.1, unit: 'N·m', stderr: 0.3, ci95: [1.5, 2.7], interval: 'wald' }, 'stiction.stribeck_speed_deg_s': { value: 4, unit: '°/s', stderr: null, ci95: [null, null], interval: 'profile' } }, gap_cv_after: 0.02, rejected: [{ name: 'spring_mass', reason: 'not identifiable at ≤ 5 Hz' }], evidence: ['torque overshoot after each reversal'] };
  r.steps[0].ranking = r.steps[0].ranking.map((x, i) => ({ ...x, own_evidence: i !== 1, own_evidence_reason: i === 1 ? 'the 95 % interval of x includes 0' : '' }));
  r.nuisance = { torque_offset_Nm: { T01: 0.12, T02: -0.3 }, torque_drift_Nm_per_s: { T01: 0.001, T02: null }, angle_offset_deg: { value: 0.011, stderr: 0.002, ci95: [0.007, 0.015], fitted: true }, outliers_removed: { T01: 0, T02: 3 } };
  const rep = normalizeReport(r);
  assert.equal(rep.verdict.status, 'partly explained');
  assert.equal(rep.verdict.estimated, false);
  assert.equal(verdictText(rep.verdict, rep), 'Partly explained: the final model stays above the measurement noise.');
  assert.deepEqual(rep.verdict.worstTests, [{ name: 'T02', reducedChi2: 6.1, gap: 0.04 }]);
  assert.deepEqual(rep.steps.map((s) => s.named), ['centrifugal_friction', 'stiction']);
  assert.equal(rep.steps[1].parameters[0].line, 'breakaway excess = 2.1 ± 0.3 N·m · 95 % interval 1.5 N·m … 2.7 N·m (Wald)');
  assert.equal(rep.steps[1].parameters[1].line, 'stribeck speed = 4 °/s');
  assert.deepEqual(rep.steps[1].rejected, [{ name: 'spring_mass', reason: 'not identifiable at ≤ 5 Hz' }]);
  assert.equal(rep.ranking[1].ownEvidence, 'no: the 95 % interval of x includes 0');
  assert.equal(rep.ranking[0].ownEvidence, 'yes');
  assert.deepEqual(rep.nuisance.rows.map((x) => x.test), ['T01', 'T02']);
  assert.equal(rep.nuisance.rows[1].outliers, 3);
  assert.equal(withUnit(rep.nuisance.rows[1].drift), '—');
  assert.equal(rep.nuisance.angle, 'angle offset 0.011 ± 0.002° · 95 % interval 0.007° … 0.015°');
  assert.equal(normalizeReport({ ...r, nuisance: { ...r.nuisance, angle_offset_deg: { value: 0, fitted: false } } }).nuisance.angle, 'angle offset: not fitted');
  assert.deepEqual(leakedValues(shownText(rep)), []);
});

test('one test overlaid: twist against torque, measured, baseline and after', () => {
  const rep = normalizeReport(RIG);
  const fig = comparisonOverlay(rep.comparisons[1], { kind: rep.kind, title: 'T02' });
  assert.deepEqual(fig.data.map((t) => t.name), ['measured', 'baseline (calibrated)', 'with the named effects']);
  assert.deepEqual(fig.data[0].x, RIG.comparisons[1].measured.twist_deg);
  assert.equal(fig.layout.xaxis.title.text, 'twist θ [°]');
  assert.equal(fig.layout.yaxis.title.text, 'torque [N·m]');
  // a stiffness table: k_dyn on top, lag below, one legend
  const dyn = comparisonOverlay({ name: '5°', measured: { frequency_Hz: [1, 2], k_dyn_Nm_per_deg: [10, 11], lag_deg: [3, 4] }, after: { frequency_Hz: [1, 2], k_dyn_Nm_per_deg: [10, 11.1], lag_deg: [3, 4.1] } }, { kind: 'dynamic_stiffness' });
  assert.deepEqual(dyn.data.map((t) => [t.name, t.yaxis, t.showlegend]), [['measured', 'y', true], ['with the named effects', 'y', true], ['measured', 'y2', false], ['with the named effects', 'y2', false]]);
  assert.equal(dyn.layout.yaxis2.title.text, 'lag angle ψ [°]');
  // order tracks: speed against amplitude with the preset as given
  const ot = comparisonOverlay({ name: 'secondary.speed order 2 at load 0.2', measured: { x: [1000], y: [0.3] }, preset: { x: [1000], y: [0.31] }, before: { x: [1000], y: [0.4] } }, { kind: 'order_tracks' });
  assert.deepEqual(ot.data.map((t) => t.name), ['measured', 'preset as given', 'baseline (calibrated)']);
  assert.equal(ot.layout.xaxis.title.text, 'engine speed [rpm]');
  assert.equal(ot.layout.yaxis.title.text, 'order amplitude [rpm]');
  assert.match(comparisonOverlay(undefined).layout.annotations[0].text, /no comparison/);
});

test('small multiple: one panel per test, one legend, titles with the conditions', () => {
  const rep = normalizeReport(RIG);
  const fig = comparisonGrid(rep.comparisons, { kind: 'torsion_rig', labels: { T01: '0 rpm · ±10° at 1 Hz' } });
  assert.equal(fig.data.length, 9);
  assert.deepEqual([...new Set(fig.data.map((t) => t.xaxis))], ['x', 'x2', 'x3']);
  assert.equal(fig.data.filter((t) => t.showlegend).length, 3);
  assert.equal(fig.layout.annotations[0].text, 'T01 · 0 rpm · ±10° at 1 Hz');
  assert.equal(fig.layout.annotations[2].text, 'T03');
  for (const k of ['xaxis', 'xaxis2', 'xaxis3']) assert.ok(fig.layout[k].domain[1] <= 1 && fig.layout[k].domain[0] >= 0);
  assert.equal(fig.layout.xaxis.title.text, 'twist θ [°]');
  assert.equal(fig.layout.yaxis2.title.text, '');
});

test('measured rig tests before the diagnosis: one loop per test, twist from the angle column, not the pretwist', () => {
  const cols = { test_id: [0, 0, 1, 1], speed_rpm: [0, 0, 1000, 1000], pretwist_deg: [0, 0, 12, 12], angle_deg: [-1, 1, 11, 13], torque_Nm: [-5, 5, 70, 90] };
  const tests = measuredTests(cols, { test_id: 'label' });
  assert.deepEqual(tests.map((t) => t.name), ['test 1', 'test 2']);
  assert.deepEqual(tests[1].measured, { twist_deg: [11, 13], torque_Nm: [70, 90] });
  assert.equal(measuredLoop(cols).twistColumn, 'angle_deg');
  assert.deepEqual(measuredTests({ a: [1] }), []);
});
