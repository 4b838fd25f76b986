import assert from 'node:assert/strict';
import test from 'node:test';
import { installJobMemory, submissionKey } from '../../frontend/js/history.js';
import { reportHtml, scriptJson, scriptText } from '../../frontend/js/report.js';
import { warmupText } from '../../frontend/js/startup.js';
import { workspaceHash } from '../../frontend/js/workspaces.js';

function memoryStorage() {
  const m = new Map();
  return { getItem: (k) => (m.has(k) ? m.get(k) : null), setItem: (k, v) => m.set(k, String(v)), removeItem: (k) => m.delete(k), m };
}

/** A fake server: jobs it was asked to start, each "running" until finish(id). */
function fakeApi() {
  const jobs = new Map();
  let n = 0;
  const api = {
    posts: 0,
    async submitJob(kind, body) { api.posts += 1; n += 1; const rec = { id: `j${n}`, kind, status: 'queued', progress: 0, body }; jobs.set(rec.id, rec); await new Promise((r) => setTimeout(r, 5)); return { ...rec }; },
    async job(id) { const r = jobs.get(id); if (!r) { const e = new Error('no job'); e.status = 404; throw e; } return { ...r }; },
    finish(id) { jobs.get(id).status = 'succeeded'; },
  };
  return api;
}

test('the submission key ignores key order but not values', () => {
  assert.equal(submissionKey('sweep', { a: 1, b: { c: 2, d: 3 } }), submissionKey('sweep', { b: { d: 3, c: 2 }, a: 1 }));
  assert.notEqual(submissionKey('sweep', { a: 1 }), submissionKey('sweep', { a: 2 }));
  assert.notEqual(submissionKey('sweep', { a: 1 }), submissionKey('run-up', { a: 1 }));
});

test('a double click submits one job: the second identical submission gets the same record', async () => {
  const api = installJobMemory(fakeApi(), { storage: memoryStorage() });
  const [a, b] = await Promise.all([api.submitJob('sweep', { x: 1 }), api.submitJob('sweep', { x: 1 })]);
  assert.equal(api.posts, 1);
  assert.equal(a.id, b.id);
  // while it runs, the same request again is still that job
  assert.equal((await api.submitJob('sweep', { x: 1 })).id, a.id);
  assert.equal(api.posts, 1);
  // a different request is a new job
  assert.notEqual((await api.submitJob('sweep', { x: 2 })).id, a.id);
  assert.equal(api.posts, 2);
});

test('after a reload the same request reattaches to the job still running; a finished one is not reused', async () => {
  const storage = memoryStorage();
  const server = fakeApi();
  const first = installJobMemory({ ...server, submitJob: server.submitJob, job: server.job }, { storage });
  const rec = await first.submitJob('run-up', { speed: [800, 6000] });
  // "reload": a new client wrapper, same storage and server
  const again = installJobMemory({ submitJob: server.submitJob, job: server.job }, { storage });
  const re = await again.submitJob('run-up', { speed: [800, 6000] });
  assert.equal(re.id, rec.id);
  assert.equal(re.reattached, true);
  assert.equal(server.posts, 1);
  server.finish(rec.id);
  const third = installJobMemory({ submitJob: server.submitJob, job: server.job }, { storage });
  const fresh = await third.submitJob('run-up', { speed: [800, 6000] });
  assert.notEqual(fresh.id, rec.id);
  assert.equal(server.posts, 2);
});

test('the report inlines its figures and library without breaking out of <script>', () => {
  const report = {
    title: 'DMF Lab — <arc>', version: '1.2.3', created: '2026-12-17 23:00:00 UTC',
    preset: { name: 'arc-spring-5-mass', title: 'Arc spring', source: '000 Table 1' },
    parameters: [{ name: 'c_spring', value: 600, default: 500, unit: 'N·m/rad', source: '000, Table 1', description: 'stiffness', assumed: false }],
    view: 'hysteresis', options: { amplitudes_deg: [10, 30] },
    figures: [{ title: 'loop', data: [{ x: [1, 2], y: [3, 4], name: '</script><b>' }], layout: { title: { text: 'T [N·m]' } } }],
    tables: ['<table><tr><td>1</td></tr></table>'],
  };
  const html = reportHtml(report, 'var Plotly={newPlot:function(){}}; "</script>"');
  // only the two script elements of the file close
  assert.equal(html.match(/<\/script>/g).length, 2);
  assert.match(html, /DMF Lab 1\.2\.3/);
  // the source's value and unit, then the value in the switch's unit (none given here), then the preset's
  assert.match(html, /<tr class="changed"><td>c_spring<\/td><td class="num">600<\/td><td>N·m\/rad<\/td><td class="num"><\/td><td class="num">500<\/td>/);
  assert.match(html, /000, Table 1/);
  assert.match(html, /DMF Lab — &lt;arc&gt;/);
  assert.ok(!/src="http|href="http/.test(html), 'no external resource');
  const json = html.slice(html.indexOf('var FIGURES = ') + 14, html.indexOf(';\nFIGURES.forEach'));
  assert.deepEqual(JSON.parse(json)[0].data[0].name, '</script><b>');
  assert.equal(scriptJson('<!--'), '"\\u003c!--"');
  assert.equal(scriptText('a</SCRIPT>b'), 'a<\\/SCRIPT>b');
});

test('the workspace link carries the view, the preset, its overrides and the open view\'s options', () => {
  assert.equal(workspaceHash({ view: 'stiffness', preset: 'arc-spring-5-mass', parameters: { speed: 1500, J_pri: 0.1 },
    view_options: { stiffness: { amplitudes: [5, 30], log: false, fmax: 20, nested: { a: 1 } }, hysteresis: { amplitudes: [1] } } }),
  '#/stiffness?preset=arc-spring-5-mass&p.J_pri=0.1&p.speed=1500&amplitudes=5,30&fmax=20&log=0');
});

test('the warm-up banner speaks only while the server is starting', () => {
  assert.equal(warmupText({ status: 'ok' }, 5), '');
  assert.equal(warmupText(null, 5), '');
  assert.match(warmupText({ status: 'starting' }, 12.4), /warming up.*12 s so far/);
});

test('the upload reads the header, guesses the roles and checks the kind\'s required columns', async () => {
  const { headerColumns, guessRoles, mappingProblem, bareName } = await import('../../frontend/js/datasetPicker.js');
  const cols = headerColumns('\uFEFFZeit;"Verdrehwinkel [deg]";Moment (Nm);test\r\n0;1,5;2;1\n', ';');
  assert.deepEqual(cols, ['Zeit', 'Verdrehwinkel [deg]', 'Moment (Nm)', 'test']);
  assert.equal(bareName('Verdrehwinkel [deg]'), 'Verdrehwinkel');
  assert.deepEqual(guessRoles(cols), { time: 'Zeit', angle: 'Verdrehwinkel [deg]', torque: 'Moment (Nm)' });
  assert.equal(mappingProblem('torsion_rig', { angle: 'a', torque: 'b' }), '');
  assert.match(mappingProblem('torsion_rig', { angle: 'a' }), /needs the torque column/);
  assert.match(mappingProblem('order_tracks', {}), /needs the speed column/);
  assert.match(mappingProblem('time_series', { angle: 'a', torque: 'a' }), /one role only/);
});

test('the per-test picker splits rows by the test column and the overlay uses the mapped columns', async () => {
  const { testColumn, testsOf, selectTest, measuredTrace } = await import('../../frontend/js/datasetPicker.js');
  const data = { twist: [0, 1, 2, 3], T: [0, 10, 5, 15], run: [1, 1, 2, 2] };
  const ds = { name: 'rig', columns: ['twist', 'T', 'run'], channels: { angle: 'twist', torque: 'T' }, units: { twist: 'deg', T: 'N·m' } };
  assert.equal(testColumn(ds.columns), 'run');
  assert.deepEqual(testsOf(data, 'run'), [1, 2]);
  assert.deepEqual(selectTest(data, 'run', 2), { twist: [2, 3], T: [5, 15], run: [2, 2] });
  const tr = measuredTrace(ds, data, { x: 'angle', y: 'torque', test: 2 });
  assert.deepEqual([tr.x, tr.y], [[2, 3], [5, 15]]);
  assert.match(tr.name, /run 2.*T \[N·m\] over twist \[deg\]/);
  assert.throws(() => measuredTrace({ ...ds, channels: {} }, data, { x: 'angle', y: 'torque' }), /no angle column/);
});

test('a report of several views has one section each, their figures numbered across the file', () => {
  const fig = (n) => ({ title: n, data: [{ x: [1], y: [2], name: n }], layout: {} });
  const report = {
    title: 'all', version: '1', created: 'now', preset: { name: 'p', title: '', source: '' }, unitsText: 'units switch: angles in rad',
    parameters: [{ name: 'c_spring', value: 500, default: 500, unit: 'N·m/rad', converted: '8.727 N·m/°', source: 's', description: '' }],
    sections: [
      { view: 'hysteresis', viewTitle: 'Hysteresis', options: {}, figures: [fig('a'), fig('b')], tables: [] },
      { view: 'modes', viewTitle: 'Modes', options: { speed: 2000 }, operating: 'Modes at 2000 rpm', figures: [fig('c')], tables: ['<table><tbody><tr><td>1</td></tr></tbody></table>'] },
    ],
  };
  const html = reportHtml(report, '');
  assert.equal(html.match(/<section class="report-view"/g).length, 2);
  assert.match(html, /<h2>Modes<\/h2>\n<p class="meta">Modes at 2000 rpm<\/p>/);
  assert.match(html, /id="fig2"/);
  assert.match(html, /<td class="num">8\.727 N·m\/°<\/td>/);
  assert.match(html, /value \(units switch: angles in rad\)/);
  const json = html.slice(html.indexOf('var FIGURES = ') + 14, html.indexOf(';\nFIGURES.forEach'));
  assert.deepEqual(JSON.parse(json).map((f) => f.data[0].name), ['a', 'b', 'c']);
});
