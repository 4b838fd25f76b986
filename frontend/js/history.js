// Job history and reattachment. Two parts:
//  * installJobMemory(api): wraps api.submitJob so that (a) a second identical submission while the first is
//    being sent or is still running returns that same job instead of starting another (a double click on
//    Run), and (b) jobs in flight are remembered in localStorage: after a reload, the same request (the URL
//    holds the state, so the view sends the same body) reattaches to the job still running on the server.
//  * mountHistory(el, api): the list of the user's jobs (GET /api/jobs) with status, progress, cancel and delete.

import { FINAL } from './api.js';
import { clear, downloadText, h } from './dom.js';

const KEY = 'dmflab.jobs.inflight.v1';
/** A remembered job older than this is not reattached to (the server's own retention decides beyond) [ms]. */
const REMEMBER_MS = 24 * 3600 * 1000;

/** The identity of a submission: kind plus the body with its keys sorted (key order is not meaning). */
export function submissionKey(kind, body) {
  const norm = (v) => (Array.isArray(v) ? v.map(norm)
    : (v && typeof v === 'object') ? Object.fromEntries(Object.keys(v).sort().map((k) => [k, norm(v[k])])) : v);
  return `${kind} ${JSON.stringify(norm(body ?? null))}`;
}

function readMemory(storage) {
  try {
    const raw = JSON.parse(storage?.getItem(KEY) || '[]');
    const now = Date.now();
    return Array.isArray(raw) ? raw.filter((r) => r && typeof r.id === 'string' && now - (r.at || 0) < REMEMBER_MS) : [];
  } catch { return []; }
}

function writeMemory(storage, list) {
  try { storage?.setItem(KEY, JSON.stringify(list.slice(-20))); } catch { /* storage full or off: no reattachment */ }
}

/** Jobs submitted from this browser that were not seen to finish (newest last): [{id, kind, key, at}]. */
export function rememberedJobs(storage = globalThis.localStorage) { return readMemory(storage); }

/**
 * Wrap api.submitJob (in place; returns api). `storage` defaults to localStorage.
 * A submission identical to one in flight gets the same promise; identical to a remembered job that the
 * server still reports queued or running, gets that job's record (no POST).
 */
export function installJobMemory(api, { storage = globalThis.localStorage } = {}) {
  if (api.__jobMemory) return api;
  const submit = api.submitJob.bind(api);
  const inflight = new Map(); // key -> promise of the record while the POST is on its way
  const forget = (id) => writeMemory(storage, readMemory(storage).filter((r) => r.id !== id));

  async function attach(key) {
    for (const r of readMemory(storage).filter((x) => x.key === key).reverse()) {
      let rec = null;
      try { rec = await api.job(r.id); } catch { rec = null; }
      if (rec && !FINAL.has(rec.status)) return rec;
      forget(r.id);
    }
    return null;
  }

  api.submitJob = (kind, body, o = {}) => {
    const key = submissionKey(kind, body);
    if (inflight.has(key)) return inflight.get(key);
    const p = (async () => {
      const running = await attach(key);
      if (running) { running.reattached = true; return running; }
      const rec = await submit(kind, body, o);
      if (rec && rec.id) {
        writeMemory(storage, [...readMemory(storage).filter((r) => r.id !== rec.id), { id: rec.id, kind, key, at: Date.now() }]);
      }
      return rec;
    })();
    inflight.set(key, p);
    // the key stays "in flight" while the job runs: a second click follows the same job
    p.then((rec) => watchUntilFinal(api, rec, () => { inflight.delete(key); if (rec) forget(rec.id); }),
      () => inflight.delete(key));
    return p;
  };
  api.__jobMemory = { inflight, forget };
  return api;
}

// a watch never keeps a Node process (the unit tests) alive; in the browser unref does not exist
const later = (fn, ms) => { const t = setTimeout(fn, ms); t?.unref?.(); return t; };

function watchUntilFinal(api, rec, done, pollMs = 1000) {
  if (!rec || FINAL.has(rec.status)) { done(); return; }
  const tick = async () => {
    let r = null;
    try { r = await api.job(rec.id); } catch (err) { if (err && err.status === 404) { done(); return; } }
    if (r && FINAL.has(r.status)) done(); else later(tick, pollMs);
  };
  later(tick, pollMs);
}

const STATUS_TEXT = { queued: 'waiting', running: 'running', succeeded: 'done', failed: 'failed', cancelled: 'cancelled' };

function when(iso) {
  const d = new Date(iso);
  return Number.isFinite(d.getTime()) ? d.toLocaleString() : '';
}

/** One row of the history table (pure DOM builder). */
export function historyRow(job, { onCancel, onDelete, onResult }) {
  const pct = Math.round(Math.max(0, Math.min(1, job.progress || 0)) * 100);
  const live = !FINAL.has(job.status);
  const err = job.status === 'failed' && job.error ? (job.error.detail || job.error.title || job.message || '') : (job.message || '');
  return h('tr', { dataset: { jobId: job.id, status: job.status } },
    h('td', {}, job.kind),
    h('td.job-status', {}, `${STATUS_TEXT[job.status] || job.status}${live ? ` ${pct} %` : ''}`),
    h('td', {}, when(job.created)),
    h('td.muted', { title: err }, err.length > 80 ? `${err.slice(0, 79)}…` : err),
    h('td', {},
      job.status === 'succeeded' ? h('button.btn.btn-small', { type: 'button', onclick: () => onResult(job) }, 'Save result') : null,
      live ? h('button.btn.btn-small.btn-danger', { type: 'button', onclick: () => onCancel(job) }, 'Cancel') : null,
      h('button.btn.btn-small', { type: 'button', 'aria-label': `delete job ${job.kind}`, onclick: () => onDelete(job) }, 'Delete')));
}

/**
 * The job history panel: the user's jobs newest first; refreshes every 2 s while any is queued or running.
 * Returns {el, refresh}.
 */
export function mountHistory(el, api, { pollMs = 2000 } = {}) {
  const body = h('tbody');
  const note = h('p.muted.js-history-note', { 'aria-live': 'polite' });
  const table = h('table.table.js-history', {},
    h('thead', {}, h('tr', {}, ['job', 'status', 'started', 'message', ''].map((t) => h('th', { scope: 'col' }, t)))), body);
  clear(el);
  el.append(h('h3', {}, 'Job history'), note, table);
  let timer = null;
  let stopped = false;

  async function refresh() {
    clearTimeout(timer);
    let r;
    try { r = await api.jobs(); } catch (err) {
      note.textContent = err.unreachable ? 'The server does not answer; the list shows again when it is back.' : `The job list is not available: ${err.message}`;
      if (!stopped) timer = setTimeout(refresh, pollMs * 3);
      return;
    }
    const jobs = (r && r.jobs) || [];
    clear(body);
    for (const j of jobs) {
      body.append(historyRow(j, {
        // fetched through the client (it carries the bearer token a plain link would not)
        onResult: async (job) => {
          try { downloadText(JSON.stringify(await api.jobResult(job.id), null, 1), `dmflab-${job.kind}-${job.id.slice(0, 8)}.json`, 'application/json'); } catch (err) { note.textContent = `The result could not be read: ${err.message}`; }
        },
        onCancel: async (job) => { try { await api.cancelJob(job.id); } finally { refresh(); } },
        onDelete: async (job) => { try { await api.deleteJob(job.id); api.__jobMemory?.forget(job.id); } finally { refresh(); } },
      }));
    }
    const live = jobs.filter((j) => !FINAL.has(j.status)).length;
    note.textContent = jobs.length === 0 ? 'No jobs yet: long computations (sweeps, run-ups, calibrations) appear here.'
      : `${jobs.length} job${jobs.length === 1 ? '' : 's'}${live ? `, ${live} still running — they go on when you reload the page` : ''}.`;
    if (live && !stopped) timer = setTimeout(refresh, pollMs);
  }
  refresh();
  return { el, refresh, stop: () => { stopped = true; clearTimeout(timer); } };
}
