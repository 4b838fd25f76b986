import assert from 'node:assert/strict';
import test from 'node:test';
import { exportName, figureToCSV, tableToCSV } from '../../frontend/js/csv.js';
import { debounce } from '../../frontend/js/timing.js';

function fakeTimers() {
  let now = 0;
  let next = 1;
  const pending = new Map();
  return {
    setTimeout(fn, ms) { const id = next++; pending.set(id, { fn, at: now + ms }); return id; },
    clearTimeout(id) { pending.delete(id); },
    advance(ms) {
      const end = now + ms;
      for (;;) {
        const due = [...pending.entries()].filter(([, t]) => t.at <= end).sort((a, b) => a[1].at - b[1].at)[0];
        if (!due) break;
        pending.delete(due[0]);
        now = due[1].at;
        due[1].fn();
      }
      now = end;
    },
  };
}

test('debounce calls once with the latest arguments after the quiet time', () => {
  const timers = fakeTimers();
  const calls = [];
  const d = debounce((x) => calls.push(x), 60, { timers });
  d(1); timers.advance(30); d(2); timers.advance(30); d(3);
  assert.deepEqual(calls, []);
  timers.advance(59);
  assert.deepEqual(calls, []);
  timers.advance(1);
  assert.deepEqual(calls, [3]);
});

test('with maxWait a continuous drag still recomputes regularly', () => {
  const timers = fakeTimers();
  const calls = [];
  const d = debounce((x) => calls.push(x), 60, { maxWait: 250, timers });
  for (let t = 0; t < 600; t += 20) { d(t); timers.advance(20); }
  assert.ok(calls.length >= 2, `called ${calls.length} times during the drag`);
  timers.advance(100);
  assert.equal(calls[calls.length - 1], 580, 'ends on the last value');
});

test('flush runs now, cancel drops the pending call', () => {
  const timers = fakeTimers();
  const calls = [];
  const d = debounce((x) => calls.push(x), 60, { timers });
  d('a'); d.flush();
  assert.deepEqual(calls, ['a']);
  d('b'); d.cancel(); timers.advance(100);
  assert.deepEqual(calls, ['a']);
  assert.equal(d.pending(), false);
});

test('CSV export names columns by trace and axis (with unit) and pads short traces', () => {
  const fig = {
    data: [
      { name: '0 rpm', x: [1, 2, 3], y: [10, 20, 30] },
      { name: 'measured, "rig"', x: [1.5], y: [15], yaxis: 'y2' },
      { name: 'guide', x: [0], y: [0], meta: { export: false } },
    ],
    layout: { xaxis: { title: { text: 'twist θ [°]' } }, yaxis: { title: { text: 'torque [N·m]' } }, yaxis2: { title: { text: 'lag ψ [°]' } } },
  };
  const lines = figureToCSV(fig).trim().split('\n');
  assert.equal(lines[0], '0 rpm | twist θ [°],0 rpm | torque [N·m],"measured, ""rig"" | twist θ [°]","measured, ""rig"" | lag ψ [°]"');
  assert.equal(lines.length, 4);
  assert.equal(lines[1], '1,10,1.5,15');
  assert.equal(lines[3], '3,30,,');
});

test('table CSV has units in the header; export names are file-safe', () => {
  const csv = tableToCSV([{ key: 'a', label: 'speed', unit: 'rpm' }, { key: 'b', label: 'note' }], [{ a: 1000, b: 'x,y' }, { a: NaN, b: null }]);
  assert.equal(csv, 'speed [rpm],note\n1000,"x,y"\n,\n');
  assert.equal(exportName('hysteresis', 'arc-spring-5-mass', 'csv'), 'dmflab-hysteresis-arc-spring-5-mass.csv');
  assert.equal(exportName('a b/c', '', 'png'), 'dmflab-a-b-c.png');
});

test('leading: a single move runs at once, a burst ends with one trailing call', () => {
  const timers = fakeTimers();
  const calls = [];
  const d = debounce((x) => calls.push(x), 60, { leading: true, timers });
  d(1);
  assert.deepEqual(calls, [1], 'no wait after a quiet period');
  d(2); timers.advance(20); d(3); timers.advance(20); d(4);
  assert.deepEqual(calls, [1]);
  timers.advance(60);
  assert.deepEqual(calls, [1, 4], 'the burst collapses to its last value');
  timers.advance(200);
  d(5);
  assert.deepEqual(calls, [1, 4, 5], 'quiet again: immediate');
});

test('CSV export neutralises formula cells; numbers stay numbers (OWASP CSV injection)', async () => {
  const { neutralise } = await import('../../frontend/js/csv.js');
  for (const evil of ['=1+1', '+SUM(A1)', '-2+3', '@cmd', '\tx', '\rx', '=HYPERLINK("http://x")']) {
    assert.equal(neutralise(evil), `'${evil}`);
  }
  for (const plain of ['-1.5', '+2', '-3e-7', '1e3', 'torque', '', 'a=b']) assert.equal(neutralise(plain), plain);
  const csv = tableToCSV([{ key: 'name', label: 'name' }, { key: 'v', label: 'v', unit: 'N·m' }],
    [{ name: '=cmd|"/c calc"!A1', v: -12.5 }, { name: '-0.25', v: -1e-9 }]);
  const lines = csv.trim().split('\n');
  assert.equal(lines[1], `"'=cmd|""/c calc""!A1",-12.5`);
  assert.equal(lines[2], '-0.25,-1e-9');
});
