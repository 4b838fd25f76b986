// Saved workspaces on the server (/api/workspaces): the preset, its parameter overrides, the open view and
// every view's options, the datasets in use and the pins. Saving reads the running dashboard
// (globalThis.__dmf.app, set by main.js); reopening writes the pins, keeps every view's options for the
// next start (sessionStorage, REOPEN_OPTIONS_KEY) and opens the workspace's link, so the dashboard starts
// from it as from a pasted link with the other views' options restored as well.

import { clear, h } from './dom.js';

// pins.js (pin and compare) is loaded when first needed: a dashboard without it saves no pins
let pinsModule = null;
async function pinsApi() {
  if (!pinsModule) pinsModule = await import('./pins.js').catch(() => ({ getPins: () => [], setPins: () => {} }));
  return pinsModule;
}

const DATASETS_KEY = 'dmflab.workspace.datasets.v1';

/** The workspace state of the running dashboard (the shape of WorkspaceState in the API). */
export function currentState(dmf = globalThis.__dmf?.app, { pins = [], views = [] } = {}) {
  if (!dmf) throw new Error('the dashboard has not started yet');
  const s = dmf.state();
  const viewOptions = {};
  for (const v of new Set([s.view, ...views, ...(dmf.views || [])])) {
    const o = dmf.ctx.options(v);
    if (o) viewOptions[v] = JSON.parse(JSON.stringify(o));
  }
  const datasets = new Set();
  for (const o of Object.values(viewOptions)) if (o && typeof o.dataset === 'string' && o.dataset) datasets.add(o.dataset);
  return {
    preset: s.preset, parameters: { ...(s.params || {}) }, view: s.view, view_options: viewOptions,
    datasets: [...datasets], dataset_columns: {}, pins: pins.slice(0, 50),
  };
}

/** One option as the dashboard's link writes it (state.js): lists comma-joined, booleans 1/0. */
function optionText(v) {
  if (Array.isArray(v)) return v.map(String).join(',');
  if (typeof v === 'boolean') return v ? '1' : '0';
  return String(v);
}

/**
 * The link (URL hash) of a workspace: the view, the preset, its parameter overrides and the open view's
 * options — the dashboard starts from it as from any pasted link (state.js decodes and types it).
 */
export function workspaceHash(state) {
  const q = new URLSearchParams();
  if (state.preset) q.set('preset', state.preset);
  for (const k of Object.keys(state.parameters || {}).sort()) {
    const v = state.parameters[k];
    if (Number.isFinite(v)) q.set(`p.${k}`, String(v));
  }
  const opts = (state.view_options || {})[state.view] || {};
  for (const k of Object.keys(opts).sort()) {
    const v = opts[k];
    if (v === null || v === undefined || (typeof v === 'object' && !Array.isArray(v))) continue;
    q.set(k, optionText(v));
  }
  const qs = q.toString().replace(/%2C/g, ',');
  return `#/${state.view || ''}${qs ? `?${qs}` : ''}`;
}

/** sessionStorage key of every view's options of a workspace being reopened (main.js reads it once at boot). */
export const REOPEN_OPTIONS_KEY = 'dmflab.workspace.view-options.v1';

/**
 * Reopen: the pins now, every view's options for the next start (main.js takes them once, typed by each
 * view's option schema), then the workspace's link (preset, parameters, the open view and its options).
 */
export async function reopen(state, { navigate = (hash) => { location.hash = hash; location.reload(); }, storage = globalThis.sessionStorage } = {}) {
  (await pinsApi()).setPins(Array.isArray(state.pins) ? state.pins : []);
  try { storage?.setItem(REOPEN_OPTIONS_KEY, JSON.stringify(state.view_options || {})); } catch { /* storage off: the other views start at their defaults */ }
  try {
    globalThis.localStorage?.setItem(DATASETS_KEY, JSON.stringify({ datasets: state.datasets || [], columns: state.dataset_columns || {} }));
  } catch { /* storage off: the views' own dataset choice comes from the link */ }
  navigate(workspaceHash(state));
}

/**
 * The workspace panel: a name and Save (a new workspace, or over the one opened last), the saved ones with
 * Open, Rename and Delete. Returns {el, refresh}.
 */
export function mountWorkspaces(el, api, { views = [] } = {}) {
  const name = h('input.input.js-ws-name', { type: 'text', maxlength: '200', placeholder: 'workspace name', 'aria-label': 'workspace name' });
  const msg = h('p.js-ws-msg.muted', { 'aria-live': 'polite' });
  const list = h('ul.js-ws-list.ws-list');
  const saveBtn = h('button.btn.btn-primary.btn-small.js-ws-save', { type: 'button', onclick: () => save() }, 'Save workspace');
  clear(el);
  el.append(h('h3', {}, 'Workspaces'), h('div.ws-save', {}, name, saveBtn), msg, list);
  let saving = false;

  const say = (text, bad = false) => { msg.textContent = text; msg.classList.toggle('field-error', bad); };

  async function save() {
    if (saving) return; // one save at a time
    const n = name.value.trim();
    if (!n) { say('Give the workspace a name first.', true); name.focus(); return; }
    saving = true;
    saveBtn.disabled = true;
    try {
      const state = currentState(undefined, { views, pins: (await pinsApi()).getPins() });
      const existing = [...list.querySelectorAll('li')].find((li) => li.dataset.name === n);
      const ws = existing ? await api.request('PUT', `/api/workspaces/${encodeURIComponent(existing.dataset.id)}`, { body: { name: n, state } })
        : await api.request('POST', '/api/workspaces', { body: { name: n, state } });
      say(`Saved “${ws.name}” (${state.pins.length} pin${state.pins.length === 1 ? '' : 's'}, ${state.datasets.length} dataset${state.datasets.length === 1 ? '' : 's'}).`);
      await refresh();
    } catch (err) {
      const rules = (err.errors || []).map((e) => e.rule).filter(Boolean);
      say(`Not saved: ${[err.detail || err.message, ...rules].join(' — ')}`, true);
    } finally {
      saving = false;
      saveBtn.disabled = false;
    }
  }

  async function open(id) {
    try {
      const ws = await api.request('GET', `/api/workspaces/${encodeURIComponent(id)}`);
      say(`Opening “${ws.name}”…`);
      await reopen(ws.state);
    } catch (err) { say(`Cannot open it: ${err.detail || err.message}`, true); }
  }

  async function rename(ws, li) {
    const input = h('input.input', { type: 'text', value: ws.name, maxlength: '200', 'aria-label': 'new workspace name' });
    const ok = async () => {
      try {
        await api.request('PATCH', `/api/workspaces/${encodeURIComponent(ws.id)}`, { body: { name: input.value.trim() } });
        await refresh();
      } catch (err) { say(`Not renamed: ${err.detail || err.message}`, true); }
    };
    input.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') ok(); if (ev.key === 'Escape') refresh(); });
    li.replaceChildren(input, h('button.btn.btn-small', { type: 'button', onclick: ok }, 'OK'));
    input.focus();
  }

  async function remove(ws) {
    if (!globalThis.confirm(`Delete the workspace “${ws.name}”? Its datasets and jobs are kept.`)) return;
    try { await api.request('DELETE', `/api/workspaces/${encodeURIComponent(ws.id)}`); } catch (err) { say(`Not deleted: ${err.detail || err.message}`, true); }
    await refresh();
  }

  async function refresh() {
    let r;
    try { r = await api.request('GET', '/api/workspaces?limit=200'); } catch (err) {
      say(err.notAvailable ? 'Workspaces are not available on this server.' : `The saved workspaces cannot be listed: ${err.message}`, true);
      return;
    }
    clear(list);
    for (const ws of r.workspaces || []) {
      const li = h('li', { dataset: { id: ws.id, name: ws.name } },
        h('span.ws-name', {}, ws.name), ' ', h('span.muted', {}, `${ws.preset} · ${new Date(ws.updated).toLocaleString()}`), ' ',
        h('button.btn.btn-small.js-ws-open', { type: 'button', onclick: () => open(ws.id) }, 'Open'),
        h('button.btn.btn-small', { type: 'button', onclick: () => rename(ws, li) }, 'Rename'),
        h('button.btn.btn-small.btn-danger', { type: 'button', onclick: () => remove(ws) }, 'Delete'));
      list.append(li);
    }
    if (!list.firstChild) list.append(h('li.muted', {}, 'No saved workspaces yet.'));
  }
  refresh();
  return { el, refresh, save };
}
