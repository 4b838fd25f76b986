import assert from 'node:assert/strict';
import test from 'node:test';
import { ApiError, createClient, fieldTarget, followJob, groupFieldErrors, isAbort, problemFromResponse, RequestSlot } from '../../frontend/js/api.js';

const PROBLEM = JSON.stringify({
  type: 'https://dmflab.dev/problems/validation-error', title: 'Invalid request', status: 422,
  detail: 'body.model.parameters.J_pri: must be > 0 [kg·m²]',
  errors: [{ field: 'body.model.parameters.J_pri', rule: 'must be > 0 [kg·m²]' }, { field: 'body.amplitudes_deg.1', rule: 'must be > 0 [°]' }, { field: 'body', rule: 'too many loops' }],
});

test('problem+json becomes an ApiError with its field errors', () => {
  const e = problemFromResponse(422, 'application/problem+json', PROBLEM);
  assert.ok(e instanceof ApiError);
  assert.equal(e.status, 422);
  assert.equal(e.title, 'Invalid request');
  assert.equal(e.errors.length, 3);
  assert.equal(e.notAvailable, false);
});

test('field errors are sorted to the input that caused them', () => {
  const g = groupFieldErrors(problemFromResponse(422, 'application/problem+json', PROBLEM));
  assert.deepEqual(g.parameters, { J_pri: ['must be > 0 [kg·m²]'] });
  assert.deepEqual(g.options, { amplitudes_deg: ['must be > 0 [°]'] });
  assert.deepEqual(g.general, ['body: too many loops']);
});

test('field paths', () => {
  assert.deepEqual(fieldTarget('body.model.parameters.c_spring'), { scope: 'parameter', name: 'c_spring' });
  assert.deepEqual(fieldTarget('body.model.preset'), { scope: 'preset' });
  assert.deepEqual(fieldTarget('body.speeds_rpm[2]'), { scope: 'option', name: 'speeds_rpm', index: 2 });
  assert.deepEqual(fieldTarget('query.max_rows'), { scope: 'option', name: 'max_rows' });
  assert.deepEqual(fieldTarget('file'), { scope: 'option', name: 'file' });
  assert.deepEqual(fieldTarget(''), { scope: 'general' });
});

test('missing endpoints read as "not available"; a 404 about the input does not', () => {
  const route = problemFromResponse(404, 'application/problem+json', JSON.stringify({ title: 'Not Found', status: 404, detail: 'Not Found' }));
  assert.equal(route.notAvailable, true);
  const method = problemFromResponse(405, 'application/problem+json', JSON.stringify({ title: 'Method Not Allowed', status: 405, detail: 'Method Not Allowed' }));
  assert.equal(method.notAvailable, true);
  const preset = problemFromResponse(404, 'application/problem+json', JSON.stringify({ title: 'Unknown preset', status: 404, detail: "unknown preset 'x'" }));
  assert.equal(preset.notAvailable, false);
});

test('FastAPI\'s default shapes and plain text are mapped too', () => {
  const list = problemFromResponse(422, 'application/json', JSON.stringify({ detail: [{ loc: ['body', 'duration_s'], msg: 'must be ≤ 5' }] }));
  assert.deepEqual(list.errors, [{ field: 'body.duration_s', rule: 'must be ≤ 5' }]);
  const text = problemFromResponse(413, 'text/plain', 'Request body too large');
  assert.equal(text.detail, 'Request body too large');
  assert.equal(text.title, 'Too large');
  const busy = problemFromResponse(429, '', '', { retryAfter: 5 });
  assert.equal(busy.retryAfter, 5);
});

function fakeFetch(routes, log = []) {
  return async (url, init) => {
    log.push({ url, init });
    const r = routes[`${init.method} ${url}`];
    if (!r) return new Response(JSON.stringify({ title: 'Not Found', status: 404, detail: 'Not Found' }), { status: 404, headers: { 'Content-Type': 'application/problem+json' } });
    const [status, body, headers = {}] = typeof r === 'function' ? r(init) : r;
    return new Response(status === 204 ? null : JSON.stringify(body), { status, headers: { 'Content-Type': status >= 400 ? 'application/problem+json' : 'application/json', ...headers } });
  };
}

test('the client sends JSON and maps errors, 204 and Retry-After', async () => {
  const log = [];
  const api = createClient({
    fetchImpl: fakeFetch({
      'POST /api/hysteresis': (init) => [200, { echo: JSON.parse(init.body) }],
      'POST /api/simulate': [422, JSON.parse(PROBLEM)],
      'POST /api/jobs/simulate': [429, { title: 'Queue full', status: 429, detail: 'queue full' }, { 'Retry-After': '3' }],
      'POST /api/jobs/j1/cancel': [200, { id: 'j1', status: 'cancelled' }],
      'DELETE /api/jobs/j1': [204, null],
      'GET /api/datasets/d%201/data?columns=a%2Cb&max_rows=10': [200, { columns: { a: [1], b: [2] } }],
    }, log),
  });
  const r = await api.hysteresis({ model: { preset: 'p', parameters: {} }, speeds_rpm: [0] });
  assert.deepEqual(r.echo.speeds_rpm, [0]);
  assert.equal(log[0].init.headers['Content-Type'], 'application/json');
  await assert.rejects(api.simulate({}), (e) => e.status === 422 && e.errors[0].field === 'body.model.parameters.J_pri');
  await assert.rejects(api.submitJob('simulate', {}), (e) => e.status === 429 && e.retryAfter === 3);
  assert.equal((await api.cancelJob('j1')).status, 'cancelled');
  assert.equal(await api.deleteJob('j1'), null);
  assert.deepEqual(await api.datasetData('d 1', { columns: ['a', 'b'], maxRows: 10 }), { columns: { a: [1], b: [2] } });
  await assert.rejects(api.modes({}), (e) => e.notAvailable);
});

test('a new request in a slot aborts the superseded one', async () => {
  const slot = new RequestSlot();
  const signals = [];
  const slow = (value, ms) => (signal) => new Promise((resolve, reject) => {
    signals.push(signal);
    const t = setTimeout(() => resolve(value), ms);
    signal.addEventListener('abort', () => { clearTimeout(t); const e = new Error('aborted'); e.name = 'AbortError'; reject(e); });
  });
  const first = slot.run(slow('old', 50));
  const second = slot.run(slow('new', 5));
  await assert.rejects(first, (e) => isAbort(e));
  assert.equal(await second, 'new');
  assert.equal(signals[0].aborted, true);
  assert.equal(signals[1].aborted, false);
  assert.equal(slot.busy, false);
});

test('a request that ignores abort still cannot deliver a stale answer', async () => {
  const slot = new RequestSlot();
  const first = slot.run(() => new Promise((r) => setTimeout(() => r('stale'), 20)));
  const second = slot.run(() => Promise.resolve('fresh'));
  assert.equal(await second, 'fresh');
  await assert.rejects(first, (e) => e.name === 'Superseded');
});

class FakeEventSource {
  static last = null;
  constructor(url) { this.url = url; this.listeners = {}; this.closed = false; FakeEventSource.last = this; }
  addEventListener(type, fn) { (this.listeners[type] ||= []).push(fn); }
  emit(type, data) { for (const fn of this.listeners[type] || []) fn({ data: JSON.stringify(data) }); }
  close() { this.closed = true; }
}

test('followJob reports progress from the event stream and resolves with the final record', async () => {
  const api = createClient({ fetchImpl: fakeFetch({}) });
  const seen = [];
  const p = followJob(api, { id: 'j9' }, { EventSourceImpl: FakeEventSource, onProgress: (x, m) => seen.push([x, m]) });
  const es = FakeEventSource.last;
  assert.equal(es.url, '/api/jobs/j9/events');
  es.emit('progress', { progress: 0.25, message: 'loop 1 of 4' });
  es.emit('progress', { progress: 0.5, message: 'loop 2 of 4' });
  es.emit('status', { id: 'j9', status: 'cancelled', progress: 0.5 });
  const rec = await p;
  assert.equal(rec.status, 'cancelled');
  assert.deepEqual(seen, [[0.25, 'loop 1 of 4'], [0.5, 'loop 2 of 4']]);
  assert.equal(es.closed, true);
});

test('followJob falls back to polling when the stream fails', async () => {
  let calls = 0;
  const api = createClient({ fetchImpl: fakeFetch({ 'GET /api/jobs/j2': () => { calls += 1; return [200, { id: 'j2', status: calls < 3 ? 'running' : 'succeeded', progress: calls / 3 }]; } }) });
  const p = followJob(api, { id: 'j2' }, { EventSourceImpl: FakeEventSource, pollMs: 1 });
  FakeEventSource.last.onerror();
  const rec = await p;
  assert.equal(rec.status, 'succeeded');
  assert.equal(calls, 3);
});
