import assert from 'node:assert/strict';
import test from 'node:test';
import {
  axisTitle, canonicalUnit, conversionFactor, convertArray, displayUnit, formatNumber, parseNumberList,
  radPerSToRpm, rpmToRadPerS, signalDisplay, signalLabel,
} from '../../frontend/js/units.js';

const close = (a, b, tol = 1e-12) => assert.ok(Math.abs(a - b) <= tol * Math.max(1, Math.abs(b)), `${a} != ${b}`);

test('speed: 1000 rpm is 104.72 rad/s and back', () => {
  close(rpmToRadPerS(1000), 1000 * Math.PI / 30);
  close(radPerSToRpm(rpmToRadPerS(2345.6)), 2345.6);
});

test('display units: rad/s -> rpm, rad -> degrees, N·m/rad -> N·m/°', () => {
  assert.deepEqual(displayUnit('rad/s').unit, 'rpm');
  close(displayUnit('rad/s').factor * Math.PI, 30);
  assert.equal(displayUnit('rad').unit, '°');
  close(displayUnit('rad').factor * Math.PI, 180);
  close(displayUnit('N·m/rad').factor * 180 / Math.PI, 1);
  assert.deepEqual(displayUnit('N·m'), { unit: 'N·m', factor: 1 });
});

test('the server\'s "rad (deviation from the mean rotation)" is radians', () => {
  assert.equal(canonicalUnit('rad (deviation from the mean rotation)'), 'rad');
  assert.equal(canonicalUnit('Nm'), 'N·m');
  assert.equal(canonicalUnit('deg'), '°');
  assert.equal(canonicalUnit('1/min'), 'rpm');
});

test('signals display by their quantity when the unit is missing', () => {
  assert.equal(signalDisplay('secondary.speed').unit, 'rpm');
  assert.equal(signalDisplay('S1.twist').unit, '°');
  assert.equal(signalDisplay('S6.torque', 'N·m').unit, 'N·m');
  assert.equal(signalDisplay('F1.twist_rate').unit, 'rpm');
  assert.equal(signalLabel('S6.twist_rate'), 'S6 twist rate');
});

test('conversion between compatible units; incompatible ones throw', () => {
  close(conversionFactor('deg', 'rad'), Math.PI / 180);
  close(conversionFactor('N·m/°', 'N·m/rad'), 180 / Math.PI);
  assert.equal(conversionFactor('N·m', 'Nm'), 1);
  assert.throws(() => conversionFactor('rpm', 'N·m'), /cannot convert/);
  assert.deepEqual(convertArray([0, 60], 'rpm', 'rad/s').map((x) => Number(x.toFixed(6))), [0, 6.283185]);
});

test('axis titles carry the unit in brackets', () => {
  assert.equal(axisTitle('twist θ', '°'), 'twist θ [°]');
  assert.equal(axisTitle('iteration', ''), 'iteration');
});

test('number formatting: significant digits, no float noise, exponent for extremes', () => {
  assert.equal(formatNumber(0.30000000000000004), '0.3');
  assert.equal(formatNumber(1234.5678, 4), '1235');
  assert.equal(formatNumber(0.012345, 3), '0.0123');
  assert.equal(formatNumber(1e12, 3), '1e12');
  assert.equal(formatNumber(2.5e-5, 2), '2.5e-5');
  assert.equal(formatNumber(NaN), '–');
  assert.equal(formatNumber(0), '0');
});

test('lists of numbers: commas, spaces, semicolons; a bad item is named', () => {
  assert.deepEqual(parseNumberList('0, 2000 4000;6000'), [0, 2000, 4000, 6000]);
  assert.deepEqual(parseNumberList(''), []);
  assert.throws(() => parseNumberList('10, abc'), /"abc" is not a number/);
});

test('a value typed in the switch unit goes back exactly to the source unit', async () => {
  const { toSourceUnit } = await import('../../frontend/js/units.js');
  assert.equal(toSourceUnit(25, 'Hz', 'rpm'), 1500);
  assert.equal(toSourceUnit(500 * Math.PI / 180, 'N·m/°', 'N·m/rad'), 500);   // 8.7266… N·m/° is 500 N·m/rad
  assert.equal(toSourceUnit(Math.PI, 'rad', '°'), 180);
  assert.equal(toSourceUnit(90, '°', 'rad'), Number((Math.PI / 2).toPrecision(12)));
  assert.equal(toSourceUnit(7, 'rpm', 'rpm'), 7);
  assert.throws(() => toSourceUnit(1, 'N·m', 'rpm'), /cannot convert/);
});
