import assert from 'node:assert/strict';
import test from 'node:test';
import { decodeState, defaultOptions, encodeState } from '../../frontend/js/state.js';

const SCHEMAS = {
  model: {},
  hysteresis: {
    speeds: { type: 'nums', default: [0, 2000] }, amplitudes: { type: 'nums', default: [40] },
    frequency: { type: 'num', default: 0.5 }, dataset: { type: 'str', default: '' },
  },
  time: { signals: { type: 'strs', default: [] }, log: { type: 'bool', default: false } },
};

test('state round-trips through the URL hash', () => {
  const state = { view: 'hysteresis', preset: 'arc-spring-5-mass', params: { c_spring: 600, J_pri: 0.12 }, options: { speeds: [0, 3000, 6000], amplitudes: [40], frequency: 1, dataset: 'ds-1' } };
  const hash = encodeState(state, SCHEMAS.hysteresis);
  assert.match(hash, /^#\/hysteresis\?/);
  assert.match(hash, /speeds=0,3000,6000/, 'lists stay readable');
  const back = decodeState(hash, SCHEMAS);
  assert.equal(back.view, 'hysteresis');
  assert.equal(back.preset, 'arc-spring-5-mass');
  assert.deepEqual(back.params, { c_spring: 600, J_pri: 0.12 });
  assert.deepEqual(back.options, state.options);
  assert.deepEqual(back.dropped, []);
});

test('defaults are left out of the URL', () => {
  const hash = encodeState({ view: 'hysteresis', preset: 'p', params: {}, options: defaultOptions(SCHEMAS.hysteresis) }, SCHEMAS.hysteresis);
  assert.equal(hash, '#/hysteresis?preset=p');
});

test('malformed or unknown keys are dropped, the rest still opens', () => {
  const s = decodeState('#/hysteresis?preset=p&p.c_spring=abc&p.J_pri=0.2&speeds=1,x&bogus=1&frequency=2', SCHEMAS);
  assert.deepEqual(s.params, { J_pri: 0.2 });
  assert.deepEqual(s.options.speeds, [0, 2000], 'bad list falls back to the default');
  assert.equal(s.options.frequency, 2);
  assert.deepEqual(s.dropped.sort(), ['bogus', 'p.c_spring', 'speeds']);
});

test('unknown or empty views fall back; strings and booleans decode', () => {
  assert.equal(decodeState('#/nope', SCHEMAS, 'model').view, 'model');
  assert.equal(decodeState('', SCHEMAS, 'hysteresis').view, 'hysteresis');
  const s = decodeState(encodeState({ view: 'time', options: { signals: ['primary.speed', 'rel:secondary:primary'], log: true } }, SCHEMAS.time), SCHEMAS);
  assert.deepEqual(s.options, { signals: ['primary.speed', 'rel:secondary:primary'], log: true });
});

test('special characters in values survive', () => {
  const h = encodeState({ view: 'hysteresis', preset: 'a b&c', options: { ...defaultOptions(SCHEMAS.hysteresis), dataset: 'x=y&z' } }, SCHEMAS.hysteresis);
  const s = decodeState(h, SCHEMAS);
  assert.equal(s.preset, 'a b&c');
  assert.equal(s.options.dataset, 'x=y&z');
});

test('optionsFrom takes stored options of the right type and defaults the rest', async () => {
  const { optionsFrom } = await import('../../frontend/js/state.js');
  const schema = { from: { type: 'num', default: 900 }, speeds: { type: 'nums', default: [0] }, dataset: { type: 'str', default: '' }, on: { type: 'bool', default: false } };
  const o = optionsFrom({ from: 1100, speeds: [0, 'x'], dataset: 'abc', on: 'yes', extra: 1 }, schema);
  assert.deepEqual(o, { from: 1100, speeds: [0], dataset: 'abc', on: false });
  assert.deepEqual(optionsFrom(null, schema), { from: 900, speeds: [0], dataset: '', on: false });
  assert.deepEqual(optionsFrom({ from: Infinity }, schema).from, 900);
});
