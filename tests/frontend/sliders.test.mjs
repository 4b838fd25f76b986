import assert from 'node:assert/strict';
import test from 'node:test';
import { checkValue, groupParameters, niceStep, overridesOf, roundSig, sliderScale } from '../../frontend/js/sliders.js';

// the metadata shape of GET /api/presets (backend/dmflab/models/parameters.py ParameterSpec.as_dict)
const c_spring = { name: 'c_spring', value: 500, unit: 'N·m/rad', low: 100, high: 3000, source: '001 Table I', description: 'spring stiffness', si_scale: 1, rule: 'positive', group: 'spring', assumed: false };
const contact = { name: 'k_contact', value: 1e8, unit: 'N·m/rad', low: 1e5, high: 1e12, source: 'assumed', description: 'stopper stiffness', si_scale: 1, rule: 'positive', group: 'contacts', assumed: true };
const pretwist = { name: 'offset', value: 0, unit: '°', low: -20, high: 20, source: 'assumed', description: 'x', rule: 'any', group: 'rig', assumed: true };
const share = { name: 'share', value: 0.5, unit: '-', low: 0, high: 1, source: 'x', description: 'x', rule: 'fraction', group: 'model', assumed: false };

test('niceStep rounds to 1-2-5 steps', () => {
  assert.equal(niceStep(0.37), 0.5);
  assert.equal(niceStep(14.5), 20);
  assert.equal(niceStep(1), 1);
  assert.equal(niceStep(0.0011), 0.002);
  assert.equal(roundSig(0.1 + 0.2, 4), 0.3);
});

test('a linear range works in the parameter unit with a nice step', () => {
  const s = sliderScale(c_spring);
  assert.equal(s.kind, 'linear');
  assert.equal(s.min, 100);
  assert.equal(s.max, 3000);
  assert.equal(s.step, 20);
  assert.equal(s.toValue(s.toPosition(500)), 500);
  assert.equal(s.toValue(5000), 3000, 'clamped to the range');
});

test('a range over more than 50× moves logarithmically, ends exact', () => {
  const s = sliderScale(contact);
  assert.equal(s.kind, 'log');
  assert.equal(s.toValue(s.min), 1e5);
  assert.equal(s.toValue(s.max), 1e12);
  const mid = s.toValue(s.max / 2);
  assert.ok(Math.abs(Math.log10(mid) - 8.5) < 0.02, `mid ${mid}`);
  // every position maps to a value that maps back to the same position
  for (let p = 0; p <= s.max; p += 7) assert.equal(s.toPosition(s.toValue(p)), p);
});

test('ranges through zero stay linear; a degenerate range is refused', () => {
  assert.equal(sliderScale(pretwist).kind, 'linear');
  assert.equal(sliderScale(pretwist).step, 0.2);
  assert.throws(() => sliderScale({ ...c_spring, low: 5, high: 5 }), /low < high/);
});

test('typed values follow the same rules as the server', () => {
  assert.deepEqual(checkValue(c_spring, '600'), { ok: true, value: 600, outside: false });
  assert.equal(checkValue(c_spring, '-1').ok, false);
  assert.match(checkValue(c_spring, '-1').rule, /must be > 0 \[N·m\/rad\]/);
  assert.equal(checkValue(c_spring, 'abc').ok, false);
  assert.equal(checkValue(c_spring, '').ok, false);
  assert.equal(checkValue(c_spring, '5000').outside, true, 'outside the plausible range is allowed but flagged');
  assert.equal(checkValue(share, 1.5).ok, false);
  assert.equal(checkValue(pretwist, -5).ok, true);
  assert.equal(checkValue(c_spring, '6,5e2').value, 650, 'a decimal comma is accepted');
});

test('only changed values become overrides; groups keep the preset order', () => {
  const params = [c_spring, contact, share];
  assert.deepEqual(overridesOf(params, { c_spring: 500, k_contact: 1e9, share: 0.5 }), { k_contact: 1e9 });
  assert.deepEqual(groupParameters(params).map((g) => g.name), ['spring', 'contacts', 'model']);
});
