import assert from 'node:assert/strict';
import test from 'node:test';

// comparisonElement builds DOM: the browser test (test_engineer_dashboard.py) covers it
const { makePin, metricDifferences, pinTables, tablePairs } = await import('../../frontend/js/pins.js');
const { preferredUnit } = await import('../../frontend/js/units.js');

const loops = (k) => ({ caption: 'Loop metrics', columns: [{ key: 'speed', label: 'speed', unit: 'rpm' }, { key: 'k', label: '|k_T|', unit: 'N·m/°' }], rows: [{ speed: 1200, k: k }] });
const energy = (w) => ({ caption: 'Energy per period', columns: [{ key: 'speed', label: 'speed', unit: 'rpm' }, { key: 'w', label: 'drive work', unit: 'J' }], rows: [{ speed: 1200, w: w }] });
const RAD_HZ = (u) => preferredUnit(u, { angle: 'rad', speed: 'Hz' });

test('a pin keeps every table; an older pin with one table still compares', () => {
  const pin = makePin({ view: 'hysteresis', label: 'P', preset: 'a', values: {}, options: {}, figures: [], tables: [loops(10), energy(2)] });
  assert.equal(pinTables(pin).length, 2);
  assert.equal(pin.table.caption, 'Loop metrics');
  assert.deepEqual(pinTables({ table: loops(1) }).map((t) => t.caption), ['Loop metrics']);
  assert.deepEqual(pinTables({}), []);
});

test('tables pair by caption first, then by position', () => {
  const pairs = tablePairs([energy(1), loops(1)], [loops(2), energy(2), { caption: 'new', columns: [], rows: [] }]);
  assert.deepEqual(pairs.map(([p, c]) => [p && p.caption, c.caption]), [['Loop metrics', 'Loop metrics'], ['Energy per period', 'Energy per period'], [null, 'new']]);
});

test('metric differences are given in the units of the switch', () => {
  // 10 → 12 N·m/° is 572.96 → 687.55 N·m/rad (×180/π); the row's speed 1200 rpm is 20 Hz
  const [d] = metricDifferences(loops(10), loops(12), { convert: RAD_HZ });
  assert.equal(d.unit, 'N·m/rad');
  assert.ok(Math.abs(d.pinned - 10 * 180 / Math.PI) < 1e-9 && Math.abs(d.delta - 2 * 180 / Math.PI) < 1e-9);
  assert.ok(Math.abs(d.relative - 0.2) < 1e-12);  // a ratio: the same in any unit
  assert.equal(d.row, 'speed 20 Hz · |k_T| 687.5 N·m/rad');
  const [e] = metricDifferences(loops(10), loops(12));
  assert.equal(e.unit, 'N·m/°');
  assert.equal(e.delta, 2);
});

