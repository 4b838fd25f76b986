// DMF Lab dashboard: boots the app, binds mount functions to CSS classes, keeps the state in the URL.

import { createClient } from './api.js';
import { clearToken, getToken, mountSignIn } from './session.js';
import { h } from './dom.js';
import { overridesOf } from './sliders.js';
import { allowPlotly, loadPlotly } from './plotly-loader.js';
import { decodeState, encodeState, optionsFrom } from './state.js';
import { REOPEN_OPTIONS_KEY } from './workspaces.js';
import { setUnitPrefs, UNIT_CHOICES, unitPrefs } from './units.js';
import { CALIBRATION_OPTIONS, mountCalibrationView } from './views/calibration.js';
import { DIAGNOSIS_OPTIONS, mountDiagnosisView } from './views/diagnosis.js';
import { FREQUENCY_RESPONSE_OPTIONS, mountFrequencyResponseView } from './views/frequencyResponse.js';
import { mountEngineStartView, START_OPTIONS } from './views/engineStart.js';
import { GALLERY_OPTIONS, mountGalleryView } from './views/gallery.js';
import { HYSTERESIS_OPTIONS, mountHysteresisView } from './views/hysteresis.js';
import { mountModelPanel } from './views/modelPanel.js';
import { MODE_OPTIONS, mountModesView } from './views/modes.js';
import { mountObserverView, OBSERVER_OPTIONS } from './views/observer.js';
import { mountOrdersView, ORDER_OPTIONS } from './views/orders.js';
import { MODEL_OPTIONS, mountOverviewView } from './views/overview.js';
import { mountStiffnessView, STIFFNESS_OPTIONS } from './views/stiffness.js';
import { mountStudyView, STUDY_OPTIONS } from './views/study.js';
import { mountTimeView, TIME_OPTIONS } from './views/timeseries.js';

/** view name -> [CSS class of its section, mount function, option schema] */
const VIEWS = {
  model: ['view-model', mountOverviewView, MODEL_OPTIONS],
  time: ['view-time', mountTimeView, TIME_OPTIONS],
  hysteresis: ['view-hysteresis', mountHysteresisView, HYSTERESIS_OPTIONS],
  stiffness: ['view-stiffness', mountStiffnessView, STIFFNESS_OPTIONS],
  orders: ['view-orders', mountOrdersView, ORDER_OPTIONS],
  'frequency-response': ['view-frequency-response', mountFrequencyResponseView, FREQUENCY_RESPONSE_OPTIONS],
  modes: ['view-modes', mountModesView, MODE_OPTIONS],
  calibration: ['view-calibration', mountCalibrationView, CALIBRATION_OPTIONS],
  study: ['view-study', mountStudyView, STUDY_OPTIONS],
  diagnosis: ['view-diagnosis', mountDiagnosisView, DIAGNOSIS_OPTIONS],
  observer: ['view-observer', mountObserverView, OBSERVER_OPTIONS],
  start: ['view-start', mountEngineStartView, START_OPTIONS],
  gallery: ['view-gallery', mountGalleryView, GALLERY_OPTIONS],
};
const DEFAULT_VIEW = 'hysteresis';
const SCHEMAS = Object.fromEntries(Object.entries(VIEWS).map(([k, v]) => [k, v[2]]));

const perf = (globalThis.__dmf = globalThis.__dmf || { timings: [], marks: {} });
function mark(name) { if (!(name in perf.marks)) { perf.marks[name] = performance.now(); try { performance.mark(`dmf:${name}`); } catch { /* old browsers */ } } }

/** Every view's options of a workspace being reopened (workspaces.js reopen), taken once. */
function takeReopenedOptions() {
  try {
    const raw = sessionStorage.getItem(REOPEN_OPTIONS_KEY);
    sessionStorage.removeItem(REOPEN_OPTIONS_KEY);
    const v = raw ? JSON.parse(raw) : null;
    return v && typeof v === 'object' ? v : {};
  } catch { return {}; }
}

function boot(api, presetsEarly = null) {
  const initial = decodeState(location.hash, SCHEMAS, DEFAULT_VIEW);
  const reopened = takeReopenedOptions();
  const app = {
    view: initial.view,
    presets: [],
    presetName: initial.preset,
    values: {},
    // the open view's options come from the link; the others from a reopened workspace, or their defaults
    options: Object.fromEntries(Object.keys(VIEWS).map((k) => [k, k === initial.view ? initial.options : optionsFrom(reopened[k], SCHEMAS[k])])),
    pendingParams: initial.params,
    jobKinds: null,
    mounted: {},
  };
  let lastHash = '';

  const preset = () => app.presets.find((p) => p.name === app.presetName) || null;
  const writeUrl = (push = false) => {
    const hash = encodeState({ view: app.view, preset: app.presetName, params: ctx.overrides(), options: app.options[app.view] }, SCHEMAS[app.view]);
    if (hash === location.hash) return;
    lastHash = hash;
    if (push) history.pushState(null, '', hash); else history.replaceState(null, '', hash);
  };
  let urlTimer = null;
  const writeUrlSoon = () => { clearTimeout(urlTimer); urlTimer = setTimeout(() => writeUrl(false), 150); };

  const ctx = {
    api,
    preset,
    presetName: () => app.presetName,
    value: (name) => (name in app.values ? app.values[name] : (preset()?.parameters.find((p) => p.name === name) || {}).value),
    overrides: () => (preset() ? overridesOf(preset().parameters, app.values) : {}),
    model: () => ({ preset: app.presetName, parameters: ctx.overrides() }),
    setParameter(name, value) {
      if (app.values[name] === value) return;
      app.values[name] = value;
      writeUrlSoon();
      notifyModel(false, name);
    },
    resetParameters() {
      app.values = Object.fromEntries((preset()?.parameters || []).map((p) => [p.name, p.value]));
      writeUrlSoon();
      notifyModel(false);
    },
    options: (view) => app.options[view],
    setOption(view, key, value) { app.options[view][key] = value; if (view === app.view) writeUrlSoon(); },
    jobKindMissing: (kind) => Array.isArray(app.jobKinds) && !app.jobKinds.includes(kind),
    timing(name, ms) { perf.timings.push({ name, ms, at: performance.now() }); if (name === 'hysteresis') mark('first-hysteresis'); },
    modelPanel: null,
  };

  /** Parameters the view's result cannot depend on (it declares them): moving them recomputes nothing. */
  const ignoredBy = (name) => { const v = app.mounted[name]; return v && v.ignores ? v.ignores() : new Set(); };

  function notifyModel(presetChanged, param = null) {
    for (const [name, view] of Object.entries(app.mounted)) {
      if (param && !presetChanged && ignoredBy(name).has(param)) { if (view.modelNoted) view.modelNoted(param); continue; }
      view.modelChanged(name === app.view, presetChanged);
    }
    document.dispatchEvent(new CustomEvent('dmf:model', { detail: { param, presetChanged } }));
    markIgnored();
  }

  // a view whose unused parameters follow its own options (the study's factors) asks for a redraw of the marks
  ctx.refreshRelevance = () => markIgnored();

  function markIgnored() {
    if (ctx.modelPanel && ctx.modelPanel.markIgnored) ctx.modelPanel.markIgnored(ignoredBy(app.view), buttons[app.view] ? buttons[app.view].textContent : app.view);
  }

  // ----- layout: tabs and the sections the mount functions bind to
  const tabs = document.querySelector('.js-tabs');
  const buttons = {};
  for (const [name] of Object.entries(VIEWS)) {
    const btn = tabs.querySelector(`[data-view="${name}"]`);
    if (!btn) continue;
    buttons[name] = btn;
    btn.addEventListener('click', () => show(name, true));
    btn.addEventListener('keydown', (ev) => {
      const names = Object.keys(buttons);
      const i = names.indexOf(name);
      if (ev.key === 'ArrowRight' || ev.key === 'ArrowLeft') {
        const next = names[(i + (ev.key === 'ArrowRight' ? 1 : names.length - 1)) % names.length];
        buttons[next].focus();
        show(next, true);
        ev.preventDefault();
      }
    });
  }

  function show(name, push) {
    if (!VIEWS[name]) name = DEFAULT_VIEW;
    app.view = name;
    for (const [n, [cls]] of Object.entries(VIEWS)) {
      const sec = document.querySelector(`.${cls}`);
      if (sec) sec.hidden = n !== name;
      if (buttons[n]) { buttons[n].setAttribute('aria-selected', String(n === name)); buttons[n].tabIndex = n === name ? 0 : -1; }
    }
    document.body.dataset.view = name;
    writeUrl(push);
    if (app.mounted[name]) app.mounted[name].activate();
    markIgnored();
    // plots mounted while hidden have no width yet
    requestAnimationFrame(() => window.dispatchEvent(new Event('resize')));
  }

  // ----- preset picker
  const presetSel = document.querySelector('.js-preset');
  presetSel.addEventListener('change', () => selectPreset(presetSel.value, {}));

  function selectPreset(name, params, { notify = true } = {}) {
    const changed = name !== app.presetName;
    app.presetName = name;
    const p = preset();
    app.values = Object.fromEntries(p.parameters.map((q) => [q.name, q.value]));
    for (const [k, v] of Object.entries(params || {})) if (k in app.values) app.values[k] = v;
    presetSel.value = name;
    document.querySelector('.js-preset-source').textContent = p.source || '';
    ctx.modelPanel.render();
    writeUrl(false);
    if (notify) notifyModel(changed); else markIgnored();
  }

  // "Skip to the analysis" moves the focus; following its #main would read as a new link and reload
  document.querySelector('.js-skip').addEventListener('click', (ev) => { ev.preventDefault(); document.getElementById('main').focus(); });

  // ----- units switch (top bar): angles, stiffnesses and speeds in every view, table and export
  for (const [key, choices] of Object.entries(UNIT_CHOICES)) {
    const sel = document.querySelector(`.js-units-${key}`);
    if (!sel) continue;
    sel.replaceChildren(...choices.map((u) => h('option', { value: u, selected: unitPrefs()[key] === u }, key === 'angle' ? (u === '°' ? '° · N·m/°' : 'rad · N·m/rad') : (u === 'rpm' ? 'rpm' : 'Hz (rev/s)'))));
    sel.addEventListener('change', () => setUnitPrefs({ [key]: sel.value }));
  }

  // ----- collapsible parameter panel (kept across reloads)
  const panelBtn = document.querySelector('.js-panel-toggle');
  const setCollapsed = (on) => {
    document.body.classList.toggle('panel-collapsed', on);
    panelBtn.setAttribute('aria-expanded', String(!on));
    panelBtn.textContent = on ? 'Show parameters' : 'Hide parameters';
    try { localStorage.setItem('dmflab.panel-collapsed', on ? '1' : '0'); } catch { /* not kept */ }
    requestAnimationFrame(() => window.dispatchEvent(new Event('resize')));
  };
  let collapsed = false;
  try { collapsed = localStorage.getItem('dmflab.panel-collapsed') === '1'; } catch { /* default */ }
  setCollapsed(collapsed);
  panelBtn.addEventListener('click', () => setCollapsed(!document.body.classList.contains('panel-collapsed')));

  // ----- mount: each section's class selects its mount function
  ctx.modelPanel = mountModelPanel(document.querySelector('.js-model-panel'), ctx);
  for (const [name, [cls, mount]] of Object.entries(VIEWS)) {
    const sec = document.querySelector(`.${cls}`);
    if (sec) app.mounted[name] = mount(sec, ctx);
  }

  window.addEventListener('hashchange', () => {
    if (location.hash === lastHash) return;
    const s = decodeState(location.hash, SCHEMAS, DEFAULT_VIEW);
    const sameModel = s.preset === app.presetName && JSON.stringify(s.params) === JSON.stringify(ctx.overrides());
    const sameOptions = JSON.stringify(s.options) === JSON.stringify(app.options[s.view]);
    if (sameModel && sameOptions) show(s.view, false);
    else location.reload(); // a pasted link: start from it
  });

  // ----- server: health (watched: a lost server turns the light red, with a retry), job kinds, presets
  const status = document.querySelector('.js-server');
  const retry = document.querySelector('.js-server-retry');
  let healthTimer = null;
  const HEALTH_EVERY_MS = 15000;
  function showHealth(hl) {
    status.textContent = `server ${hl.version || ''} · ${hl.workers ?? '?'} workers${hl.jobs ? ` · ${hl.jobs.running} running` : ''}`;
    status.classList.add('ok'); status.classList.remove('bad');
    status.title = 'the server answers';
    retry.hidden = true;
  }
  function showLost(err) {
    status.textContent = err && err.status ? `server: ${err.title || err.message}` : 'server unreachable';
    status.title = err && err.unreachable ? 'the DMF Lab server does not answer: restart it (make serve) and retry' : (err && err.message) || '';
    status.classList.add('bad'); status.classList.remove('ok');
    retry.hidden = false;
  }
  function checkHealth() {
    clearTimeout(healthTimer);
    return api.health().then(showHealth, showLost).finally(() => { healthTimer = setTimeout(checkHealth, HEALTH_EVERY_MS); });
  }
  retry.addEventListener('click', () => { retry.disabled = true; checkHealth().finally(() => { retry.disabled = false; }); });
  // a failed request of any view tells at once, a request that got through after a loss clears it
  api.setReachability && api.setReachability({ lost: (e) => showLost(e), back: () => { if (status.classList.contains('bad')) checkHealth(); } });
  checkHealth();
  api.jobKinds().then((k) => {
    const list = Array.isArray(k) ? k : (k && (k.kinds || k.items)) || null;
    app.jobKinds = list ? list.map((x) => (typeof x === 'string' ? x : x.kind)) : null; const v = app.mounted[app.view]; if (v && v.availability) v.availability(); })
    .catch(() => { app.jobKinds = null; });

  (presetsEarly || api.presets()).then((list) => {
    app.presets = Array.isArray(list) ? list : (list.presets || []);
    presetSel.replaceChildren(...app.presets.map((p) => h('option', { value: p.name, title: p.title }, p.name)));
    const name = app.presets.some((p) => p.name === app.presetName) ? app.presetName : (app.presets[0] || {}).name;
    if (!name) throw new Error('the server lists no presets');
    // at boot the views compute when shown, not on this first model notification
    selectPreset(name, app.pendingParams, { notify: false });
    mark('ready');
    show(app.view, false);
    // the view's first request is on its way: now the plotting library may take the main thread
    allowPlotly();
  }).catch((err) => {
    allowPlotly();
    document.querySelector('.js-boot-error').hidden = false;
    document.querySelector('.js-boot-error').textContent = `Cannot load the presets from the server: ${err.message}`;
  });

  loadPlotly().then(() => mark('plotly')).catch(() => {});

  globalThis.__dmf.app = { ctx, show, views: Object.keys(VIEWS), state: () => ({ view: app.view, preset: app.presetName, params: ctx.overrides(), options: app.options[app.view] }) };
}

const ENDED = 'dmflab.signin-message';

/** A server with authentication on answers GET /api/whoami 401 without a valid token: sign in first. */
async function start() {
  let booted = false;
  const api = createClient({
    getToken: () => getToken(),
    onUnauthorized: () => {
      // the token was revoked or expired while the dashboard ran: back to the sign-in
      if (!booted) return;
      clearToken();
      try { sessionStorage.setItem(ENDED, 'The server no longer accepts your token: sign in again.'); } catch { /* no storage */ }
      location.reload();
    },
  });
  let me = null;
  // the presets are asked for alongside whoami (one round trip less before the panel is ready); with
  // authentication on, an unsigned request is refused and boot() asks again with the token
  const early = api.presets();
  early.catch(() => {});
  try {
    me = await api.whoami();
  } catch (err) {
    if (err.status === 401) {
      const hadToken = Boolean(getToken());
      clearToken();
      signIn(hadToken ? 'The server did not accept the stored token: sign in again.' : '');
      return;
    }
    // an older server without /api/whoami, or none at all: the views report it
  }
  if (me && me.user) {
    const user = document.querySelector('.js-user');
    user.textContent = `${me.user}${me.admin ? ' (admin)' : ''}`;
    user.hidden = false;
    const out = document.querySelector('.js-signout');
    out.hidden = false;
    out.addEventListener('click', () => { clearToken(); location.reload(); });
  }
  booted = true;
  boot(api, early.catch(() => api.presets()));
}

function signIn(message) {
  document.body.classList.add('signed-out');
  const status = document.querySelector('.js-server');
  status.textContent = 'sign-in required';
  status.classList.add('bad');
  let msg = message;
  try { msg = sessionStorage.getItem(ENDED) || message; sessionStorage.removeItem(ENDED); } catch { /* no storage */ }
  const check = (token) => createClient({ getToken: () => token }).whoami();
  mountSignIn(document.querySelector('.js-signin'), { check, onSignedIn: () => location.reload(), message: msg });
}

start();
