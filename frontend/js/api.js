// The dashboard's only way to the server: the endpoints of docs/api.md.
// Errors arrive as RFC 9457 problem+json; they become ApiError with the field errors mapped to the
// input that caused them (a parameter slider or a view option).

export class ApiError extends Error {
  constructor({ status, type = 'about:blank', title = '', detail = '', errors = [], retryAfter = null, url = '', extra = {} }) {
    super(detail || title || `HTTP ${status}`);
    this.name = 'ApiError';
    this.status = status;
    this.type = type;
    this.title = title;
    this.detail = detail;
    this.errors = errors;
    this.retryAfter = retryAfter;
    this.url = url;
    // the problem's other members: too-much-work carries estimated_s, max_s and job_route (docs/api.md, Limits)
    this.extra = extra || {};
  }

  /** The job kind that takes this refused synchronous request ("too much work"), or null. */
  get jobKind() {
    const route = this.status === 422 && /too-much-work/.test(this.type || '') ? this.extra.job_route : null;
    return route ? String(route).split('/').filter(Boolean).pop() : null;
  }

  /** The endpoint (or job kind) does not exist on this server: the view shows "not available". */
  get notAvailable() {
    if (this.status === 405 || this.status === 501) return true;
    // a 404 about the request's content (unknown preset or dataset) is an error of the input instead
    return this.status === 404 && this.errors.length === 0 && !/preset|dataset/i.test(this.detail || '');
  }
}

/** Build an ApiError from a response's status, headers and body text (pure, for tests). */
export function problemFromResponse(status, contentType, bodyText, { retryAfter = null, url = '' } = {}) {
  let body = null;
  if (bodyText) {
    try { body = JSON.parse(bodyText); } catch { body = null; }
  }
  const isProblem = /problem\+json/.test(contentType || '') || (body && typeof body === 'object' && ('title' in body || 'errors' in body));
  if (isProblem && body && typeof body === 'object') {
    const errors = Array.isArray(body.errors) ? body.errors.map((e) => ({
      field: String(e.field ?? e.loc ?? ''), rule: String(e.rule ?? e.msg ?? e.message ?? ''),
    })) : [];
    const { type: _t, title: _ti, detail: _d, errors: _e, status: _s, ...extra } = body;
    return new ApiError({ status, type: body.type, title: body.title || '', detail: body.detail || '', errors, retryAfter, url, extra });
  }
  // FastAPI's default {"detail": "..."} or {"detail": [{"loc": [...], "msg": ...}]}
  if (body && typeof body === 'object' && 'detail' in body) {
    if (Array.isArray(body.detail)) {
      const errors = body.detail.map((e) => ({ field: (e.loc || []).join('.'), rule: String(e.msg || '') }));
      return new ApiError({ status, title: 'Invalid request', detail: errors.map((e) => `${e.field}: ${e.rule}`).join('; '), errors, retryAfter, url });
    }
    return new ApiError({ status, title: String(body.detail), detail: String(body.detail), retryAfter, url });
  }
  const text = (bodyText || '').trim().slice(0, 300);
  return new ApiError({ status, title: statusTitle(status), detail: text || statusTitle(status), retryAfter, url });
}

function statusTitle(status) {
  return ({ 400: 'Bad request', 404: 'Not found', 409: 'Not finished yet', 413: 'Too large', 415: 'Wrong content type',
    422: 'Invalid input', 429: 'Server busy', 500: 'Server error', 503: 'Server shutting down' })[status] || `HTTP ${status}`;
}

/**
 * Where a problem's field points: "body.model.parameters.J_pri" -> {scope: "parameter", name: "J_pri"},
 * "body.amplitudes_deg.1" -> {scope: "option", name: "amplitudes_deg", index: 1},
 * "body.model.preset" -> {scope: "preset"}, "file" -> {scope: "option", name: "file"}.
 */
export function fieldTarget(field) {
  const parts = String(field || '').split(/[.[\]/]+/).filter(Boolean);
  while (parts.length && ['body', 'query', 'path', 'form'].includes(parts[0])) parts.shift();
  if (parts.length === 0) return { scope: 'general' };
  if (parts[0] === 'model') {
    if (parts[1] === 'parameters' && parts[2]) return { scope: 'parameter', name: parts[2] };
    if (parts[1] === 'preset') return { scope: 'preset' };
    return { scope: 'general' };
  }
  if (parts[0] === 'parameters' && parts[1]) return { scope: 'parameter', name: parts[1] };
  const index = parts.length > 1 && /^\d+$/.test(parts[1]) ? Number(parts[1]) : undefined;
  return index === undefined ? { scope: 'option', name: parts[0] } : { scope: 'option', name: parts[0], index };
}

/** Sort a problem's field errors by where they belong; unplaceable ones go to `general`. */
export function groupFieldErrors(error) {
  const out = { parameters: {}, options: {}, preset: [], general: [] };
  for (const e of error.errors || []) {
    const t = fieldTarget(e.field);
    if (t.scope === 'parameter') (out.parameters[t.name] ||= []).push(e.rule);
    else if (t.scope === 'option') (out.options[t.name] ||= []).push(e.rule);
    else if (t.scope === 'preset') out.preset.push(e.rule);
    else out.general.push(e.field ? `${e.field}: ${e.rule}` : e.rule);
  }
  return out;
}

export function isAbort(err) {
  return err && (err.name === 'AbortError' || err.name === 'Superseded');
}

/**
 * One request at a time per slot: starting a new one aborts the previous (a slider moved again before
 * the answer came). run() rejects superseded calls with an AbortError the caller ignores.
 */
export class RequestSlot {
  constructor() { this.controller = null; this.seq = 0; }

  run(task) {
    if (this.controller) this.controller.abort();
    const controller = new AbortController();
    this.controller = controller;
    const mine = ++this.seq;
    return Promise.resolve().then(() => task(controller.signal)).then((value) => {
      if (mine !== this.seq) { const e = new Error('superseded'); e.name = 'Superseded'; throw e; }
      if (this.controller === controller) this.controller = null;
      return value;
    }, (err) => {
      if (this.controller === controller) this.controller = null;
      throw err;
    });
  }

  abort() { if (this.controller) this.controller.abort(); this.controller = null; this.seq++; }

  get busy() { return this.controller !== null; }
}

/**
 * The API client. `getToken()` returns the signed-in user's bearer token (or null: no Authorization
 * header); `onUnauthorized(err)` is told of a 401 to a request that carried a token (revoked or expired).
 */
export function createClient({ base = '', fetchImpl = (...a) => globalThis.fetch(...a), getToken = () => null, onUnauthorized = () => {} } = {}) {
  let onUnreachable = () => {};
  let onReachable = () => {};
  async function request(method, path, { body, signal, form, headers = {} } = {}) {
    const init = { method, signal, headers: { Accept: 'application/json, application/problem+json', ...headers } };
    const token = getToken();
    if (token) init.headers.Authorization = `Bearer ${token}`;
    if (form) init.body = form;
    else if (body !== undefined) {
      init.body = JSON.stringify(body);
      init.headers['Content-Type'] = 'application/json';
    }
    const url = `${base}${path}`;
    let res;
    try {
      res = await fetchImpl(url, init);
    } catch (err) {
      if (isAbort(err)) throw err;
      // fetch's own words ("Failed to fetch", "NetworkError when …") say nothing to an engineer
      const e = new ApiError({ status: 0, title: 'Server unreachable', detail: 'the DMF Lab server does not answer — is it still running? The status light at the top right retries.', url });
      e.unreachable = true;
      onUnreachable(e);
      throw e;
    }
    onReachable();
    if (res.status === 204) return null;
    const text = await res.text();
    if (!res.ok) {
      const ra = res.headers.get('Retry-After');
      const err = problemFromResponse(res.status, res.headers.get('Content-Type') || '', text, { retryAfter: ra ? Number(ra) : null, url });
      if (res.status === 401 && token) onUnauthorized(err);
      throw err;
    }
    if (!text) return null;
    try { return JSON.parse(text); } catch {
      throw new ApiError({ status: res.status, title: 'Bad response', detail: `the server's answer to ${path} is not JSON`, url });
    }
  }

  const enc = encodeURIComponent;

  /**
   * A synchronous analysis that the server may refuse as too heavy (422 too-much-work with a job_route):
   * then the same body is submitted as a job of that kind, followed with `onProgress(p, message)` and its
   * result returned — the caller sees one answer either way. Aborting `signal` stops following and
   * cancels the job (it would otherwise keep a worker busy for an answer nobody waits for).
   */
  async function analysis(path, body, { signal, onProgress = () => {} } = {}) {
    try {
      return await request('POST', path, { body, signal });
    } catch (err) {
      const kind = err && err.jobKind;
      if (!kind) throw err;
      const est = Number(err.extra.estimated_s);
      onProgress(0, `more work than a quick answer${Number.isFinite(est) ? ` (about ${est < 10 ? est.toFixed(1) : Math.round(est)} s)` : ''}: running it in the background`);
      const rec = await request('POST', `/api/jobs/${enc(kind)}`, { body, signal });
      let final;
      try {
        final = await followJob(client, rec, { signal, onProgress });
      } catch (e) {
        if (isAbort(e)) request('POST', `/api/jobs/${enc(rec.id)}/cancel`).catch(() => {});
        throw e;
      }
      if (final.status !== 'succeeded') {
        const p = final.error || {};
        throw new ApiError({ status: 422, type: p.type, title: p.title || 'The background computation failed',
          detail: p.detail || final.message || `it ended ${final.status}`, errors: Array.isArray(p.errors) ? p.errors : [] });
      }
      return request('GET', `/api/jobs/${enc(rec.id)}/result`, { signal });
    }
  }

  const client = {
    request,
    /** lost(err) when a request finds no server, back() when one gets through (the status light). */
    setReachability({ lost, back } = {}) { onUnreachable = lost || (() => {}); onReachable = back || (() => {}); },
    /** True when requests carry a bearer token (EventSource cannot send one: jobs are polled then). */
    authorized: () => Boolean(getToken()),
    health: (o) => request('GET', '/api/health', o),
    whoami: (o) => request('GET', '/api/whoami', o),
    presets: (o) => request('GET', '/api/presets', o),
    preset: (name, o) => request('GET', `/api/presets/${enc(name)}`, o),
    signals: (name, o) => request('GET', `/api/presets/${enc(name)}/signals`, o),
    simulate: (body, o = {}) => analysis('/api/simulate', body, o),
    hysteresis: (body, o = {}) => analysis('/api/hysteresis', body, o),
    modes: (body, o = {}) => request('POST', '/api/modes', { ...o, body }),
    campbell: (body, o = {}) => request('POST', '/api/campbell', { ...o, body }),
    backCalculation: (body, o = {}) => request('POST', '/api/rig/back-calculation', { ...o, body }),
    jobKinds: (o) => request('GET', '/api/jobs/kinds', o),
    jobs: (o) => request('GET', '/api/jobs?limit=200', o),
    submitJob: (kind, body, o = {}) => request('POST', `/api/jobs/${enc(kind)}`, { ...o, body }),
    job: (id, o) => request('GET', `/api/jobs/${enc(id)}`, o),
    jobResult: (id, o) => request('GET', `/api/jobs/${enc(id)}/result`, o),
    cancelJob: (id, o) => request('POST', `/api/jobs/${enc(id)}/cancel`, o),
    deleteJob: (id, o) => request('DELETE', `/api/jobs/${enc(id)}`, o),
    jobEventsUrl: (id) => `${base}/api/jobs/${enc(id)}/events`,
    datasets: (o) => request('GET', '/api/datasets?limit=200', o),
    dataset: (id, o) => request('GET', `/api/datasets/${enc(id)}`, o),
    datasetData: (id, { columns, maxRows } = {}, o) => {
      const q = new URLSearchParams();
      if (columns && columns.length) q.set('columns', columns.join(','));
      if (maxRows) q.set('max_rows', String(maxRows));
      const qs = q.toString();
      return request('GET', `/api/datasets/${enc(id)}/data${qs ? `?${qs}` : ''}`, o);
    },
    uploadDataset: (file, options = {}, o = {}) => {
      const form = new FormData();
      form.append('file', file, file.name || 'upload.csv');
      for (const [k, v] of Object.entries(options)) {
        if (v !== undefined && v !== null && v !== '') form.append(k, typeof v === 'boolean' ? String(v) : v);
      }
      return request('POST', '/api/datasets', { ...o, form });
    },
    deleteDataset: (id, o) => request('DELETE', `/api/datasets/${enc(id)}`, o),
    diagnosisVocabulary: (o) => request('GET', '/api/diagnosis/vocabulary', o),
  };
  return client;
}

/** Final job statuses. */
export const FINAL = new Set(['succeeded', 'failed', 'cancelled']);

/**
 * Follow a job to its end: server-sent events from /api/jobs/{id}/events (progress, then status),
 * falling back to polling the record if the stream cannot be opened. Resolves with the final record.
 * `onProgress(progress, message)`; `signal` stops following (it does not cancel the job).
 */
export function followJob(api, record, { onProgress = () => {}, signal, EventSourceImpl = globalThis.EventSource, pollMs = 500 } = {}) {
  return new Promise((resolve, reject) => {
    let done = false;
    let es = null;
    let timer = null;
    const finish = (fn, v) => {
      if (done) return;
      done = true;
      if (es) es.close();
      if (timer) clearTimeout(timer);
      fn(v);
    };
    if (signal) {
      if (signal.aborted) { const e = new Error('aborted'); e.name = 'AbortError'; reject(e); return; }
      signal.addEventListener('abort', () => { const e = new Error('aborted'); e.name = 'AbortError'; finish(reject, e); });
    }
    const poll = async () => {
      if (done) return;
      try {
        const r = await api.job(record.id);
        onProgress(r.progress ?? 0, r.message || '');
        if (FINAL.has(r.status)) { finish(resolve, r); return; }
      } catch (err) {
        finish(reject, err);
        return;
      }
      timer = setTimeout(poll, pollMs);
    };
    // an EventSource cannot carry the Authorization header: with a token the record is polled
    if (!EventSourceImpl || (api.authorized && api.authorized())) { poll(); return; }
    es = new EventSourceImpl(api.jobEventsUrl(record.id));
    es.addEventListener('progress', (ev) => {
      try { const d = JSON.parse(ev.data); onProgress(d.progress ?? 0, d.message || ''); } catch { /* a malformed event is skipped */ }
    });
    es.addEventListener('status', (ev) => {
      let r = null;
      try { r = JSON.parse(ev.data); } catch { r = null; }
      if (r && FINAL.has(r.status)) finish(resolve, r);
      else if (r) onProgress(r.progress ?? 0, r.message || '');
    });
    es.onerror = () => {
      // the stream ended or failed: the record tells the truth
      if (done) return;
      es.close();
      es = null;
      poll();
    };
  });
}
