// The engineer's tools in the top bar: Workspaces, Jobs (history), Datasets and Report. Mounted on its own
// (a module script) once the dashboard has started (globalThis.__dmf.app); the panels open under the bar.

import { createClient } from './api.js';
import { h } from './dom.js';
import { mountDatasetManager } from './datasetPicker.js';
import { installJobMemory, mountHistory } from './history.js';
import { exportReport } from './report.js';
import { getToken } from './session.js';
import { mountWorkspaces } from './workspaces.js';

// its styles are in css/app.css ("Top-bar tools"): the server's Content-Security-Policy refuses inline <style>

const PANELS = {
  workspaces: ['Workspaces', (el, api, views) => mountWorkspaces(el, api, { views })],
  jobs: ['Jobs', (el, api) => mountHistory(el, api)],
  datasets: ['Datasets', (el, api) => mountDatasetManager(el, api)],
};

export function mountWorktools({ api = createClient({ getToken: () => getToken() }), doc = document } = {}) {
  if (doc.querySelector('.js-worktools')) return null;
  const bar = h('div.worktools.js-worktools', { role: 'toolbar', 'aria-label': 'workspaces, jobs, datasets and report' });
  const panel = h('section.worktools-panel.js-worktools-panel', { hidden: true, 'aria-live': 'polite' });
  const body = h('div');
  const closeBtn = h('button.btn.btn-small.close', { type: 'button', 'aria-label': 'close', onclick: () => close() }, '×');
  panel.append(closeBtn, body);
  let open = null;
  let mounted = null;
  const views = [...doc.querySelectorAll('.js-tabs [data-view]')].map((b) => b.dataset.view);

  function close() {
    panel.hidden = true;
    if (mounted && mounted.stop) mounted.stop();
    mounted = null;
    if (open) bar.querySelector(`[data-panel="${open}"]`)?.setAttribute('aria-expanded', 'false');
    open = null;
  }
  function toggle(name) {
    const was = open;
    close();
    if (was === name) return;
    open = name;
    // under the tool buttons, wherever the top bar wrapped them (phone and tablet widths)
    panel.style.top = `${Math.max(8, Math.round(bar.getBoundingClientRect().bottom + 6))}px`;
    panel.hidden = false;
    panel.dataset.panel = name;
    bar.querySelector(`[data-panel="${name}"]`).setAttribute('aria-expanded', 'true');
    mounted = PANELS[name][1](body, api, views);
  }
  for (const [name, [label]] of Object.entries(PANELS)) {
    bar.append(h('button.btn.btn-small', { type: 'button', dataset: { panel: name }, 'aria-expanded': 'false', 'aria-controls': 'worktools-panel', onclick: () => toggle(name) }, label));
  }
  panel.id = 'worktools-panel';
  const reportBtn = h('button.btn.btn-small.js-report', { type: 'button', title: 'Save this case as a self-contained HTML file (parameters with sources, plots, tables)' }, 'Report');
  reportBtn.addEventListener('click', async () => {
    reportBtn.disabled = true;
    try { reportBtn.dataset.file = await exportReport(api); reportBtn.title = `Saved ${reportBtn.dataset.file}`; } catch (err) { reportBtn.title = `The report could not be written: ${err.message}`; reportBtn.dataset.error = err.message; } finally { reportBtn.disabled = false; }
  });
  // the same report over every view that has a result (report.js collectReport scope 'all')
  const reportAllBtn = h('button.btn.btn-small.js-report-all', { type: 'button', title: 'Save every view with a result in one self-contained HTML file' }, 'Report (all)');
  reportAllBtn.addEventListener('click', async () => {
    reportAllBtn.disabled = true;
    try { reportAllBtn.dataset.file = await exportReport(api, { scope: 'all' }); reportAllBtn.title = `Saved ${reportAllBtn.dataset.file}`; } catch (err) { reportAllBtn.title = `The report could not be written: ${err.message}`; reportAllBtn.dataset.error = err.message; } finally { reportAllBtn.disabled = false; }
  });
  bar.append(reportBtn, reportAllBtn);
  doc.addEventListener('keydown', (ev) => { if (ev.key === 'Escape' && open) close(); });
  const top = doc.querySelector('.topbar') || doc.body;
  const anchor = top.querySelector('.js-server');
  if (anchor) top.insertBefore(bar, anchor); else top.append(bar);
  doc.body.append(panel);
  return { bar, panel, toggle, close };
}

/**
 * The dashboard's own client (globalThis.__dmf.app.ctx.api, the one every view submits jobs with) gets the
 * job memory as soon as the dashboard has started: one job per double click, reattachment after a reload.
 */
function guardJobs(tries = 600) {
  const api = globalThis.__dmf?.app?.ctx?.api;
  if (api) { installJobMemory(api); return; }
  if (tries > 0) setTimeout(() => guardJobs(tries - 1), 50);
}

if (globalThis.document && !globalThis.__dmfNoWorktools) {
  // a signed-out page has no dashboard to save
  const go = () => { if (!document.body.classList.contains('signed-out')) { mountWorktools(); guardJobs(); } };
  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', go); else go();
}
