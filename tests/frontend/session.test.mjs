import assert from 'node:assert/strict';
import test from 'node:test';
import { createClient, followJob } from '../../frontend/js/api.js';
import { clearToken, getToken, normaliseToken, setToken } from '../../frontend/js/session.js';

function memoryStorage() {
  const m = new Map();
  return { getItem: (k) => (m.has(k) ? m.get(k) : null), setItem: (k, v) => m.set(k, String(v)), removeItem: (k) => m.delete(k), m };
}

test('the token is kept in the given (session) storage and cleared on sign-out', () => {
  const s = memoryStorage();
  assert.equal(getToken(s), null);
  setToken('  dmf_abc  ', s);
  assert.equal(getToken(s), 'dmf_abc');
  clearToken(s);
  assert.equal(getToken(s), null);
});

test('a pasted "Bearer <token>" is the token', () => {
  assert.equal(normaliseToken(' Bearer dmf_x '), 'dmf_x');
  assert.equal(normaliseToken('dmf_y\n'), 'dmf_y');
});

test('requests carry the bearer token; a 401 with a token is reported', async () => {
  const seen = [];
  let told = null;
  const fetchImpl = async (url, init) => {
    seen.push(init.headers.Authorization);
    const status = init.headers.Authorization === 'Bearer good' ? 200 : 401;
    return new Response(status === 200 ? '{"user":"alice"}' : '{"type":"x","title":"Unauthorized","status":401,"detail":"token"}',
      { status, headers: { 'Content-Type': status === 200 ? 'application/json' : 'application/problem+json' } });
  };
  let token = 'good';
  const api = createClient({ fetchImpl, getToken: () => token, onUnauthorized: (e) => { told = e; } });
  assert.deepEqual(await api.whoami(), { user: 'alice' });
  assert.equal(api.authorized(), true);
  token = 'bad';
  await assert.rejects(api.whoami(), (e) => e.status === 401);
  assert.equal(told.status, 401);
  token = null;
  told = null;
  await assert.rejects(api.jobs(), (e) => e.status === 401);
  assert.equal(told, null, 'no token sent: nothing to report');
  assert.deepEqual(seen, ['Bearer good', 'Bearer bad', undefined]);
});

test('with a token, a job is followed by polling (EventSource cannot send the header)', async () => {
  let opened = 0;
  class FakeES { constructor() { opened += 1; } addEventListener() {} close() {} }
  const api = { authorized: () => true, job: async () => ({ id: 'j', status: 'succeeded', progress: 1 }), jobEventsUrl: () => '/x' };
  const rec = await followJob(api, { id: 'j' }, { EventSourceImpl: FakeES, pollMs: 1 });
  assert.equal(rec.status, 'succeeded');
  assert.equal(opened, 0);
});
