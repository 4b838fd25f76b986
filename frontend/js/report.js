// Report export: one self-contained HTML file of the current case — the model's parameters with their
// sources, the open view's plots (their plotly figures inlined as JSON, drawn by the vendored plotly.js
// inlined in the same file: no CDN, no server needed to read it), its tables, and the DMF Lab version.

import { downloadText, h } from './dom.js';

export const PLOTLY_PATH = 'vendor/plotly-cartesian-4.1.1.min.js';

const esc = (s) => String(s ?? '').replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
/** JSON safe inside <script>: no "</script", no "<!--" (every "<" escaped). */
export const scriptJson = (v) => JSON.stringify(v).replace(/</g, '\\u003c').replace(/\u2028/g, '\\u2028').replace(/\u2029/g, '\\u2029');
/** Script text safe inside <script>…</script>. */
export const scriptText = (s) => String(s).replace(/<\/(script)/gi, '<\\/$1');

/** A figure's data and layout as plain JSON (Plotly's graph div carries internal fields; keep the user's). */
export function figureJson(gd) {
  const keep = (t) => JSON.parse(JSON.stringify(t, (k, v) => (k.startsWith('_') || typeof v === 'function' ? undefined : v)));
  const layout = keep(gd.layout || {});
  delete layout.uirevision;
  return { data: (gd.data || []).map(keep), layout: { ...layout, autosize: true } };
}

/**
 * The report's HTML (pure). report = {title, version, created, preset: {name, title, source},
 * parameters: [{name, value, default, unit, source, description, assumed}], view, options, figures: [{title,
 * data, layout}], tables: [html], notes: [text]}; plotlyJs: the library's text.
 */
export function reportHtml(report, plotlyJs) {
  const params = report.parameters.map((p) => `<tr${p.value !== p.default ? ' class="changed"' : ''}><td>${esc(p.name)}</td><td class="num">${esc(p.value)}</td><td>${esc(p.unit)}</td><td class="num">${esc(p.default)}</td><td>${esc(p.description)}</td><td>${esc(p.source)}${p.assumed && !/assumed/i.test(p.source) ? ' (assumed)' : ''}</td></tr>`).join('\n');
  const figs = report.figures.map((f, i) => `<figure><div id="fig${i}" class="plot"></div>${f.title ? `<figcaption>${esc(f.title)}</figcaption>` : ''}</figure>`).join('\n');
  const opts = Object.entries(report.options || {}).map(([k, v]) => `<tr><td>${esc(k)}</td><td>${esc(Array.isArray(v) ? v.join(', ') : (v && typeof v === 'object' ? JSON.stringify(v) : v))}</td></tr>`).join('\n');
  return `<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="generator" content="DMF Lab ${esc(report.version)}">
<title>${esc(report.title)}</title>
<style>
body{font:14px/1.45 system-ui,sans-serif;margin:24px auto;max-width:1100px;color:#1b1f24;padding:0 16px}
h1{font-size:22px;margin:0 0 4px}h2{font-size:17px;margin:28px 0 8px;border-bottom:1px solid #d0d7de}
.meta{color:#57606a}table{border-collapse:collapse;width:100%;margin:8px 0}th,td{border:1px solid #d0d7de;padding:3px 6px;text-align:left;vertical-align:top}
th{background:#f6f8fa}td.num{text-align:right;font-variant-numeric:tabular-nums}tr.changed td{background:#fff8c5}
.plot{width:100%;height:440px}figure{margin:12px 0}figcaption{color:#57606a}
@media print{.plot{break-inside:avoid}}
</style></head><body>
<h1>${esc(report.title)}</h1>
<p class="meta">DMF Lab ${esc(report.version)} · ${esc(report.created)} · model <b>${esc(report.preset.name)}</b> — ${esc(report.preset.title)}${report.preset.source ? ` (${esc(report.preset.source)})` : ''}</p>
${(report.notes || []).map((n) => `<p class="meta">${esc(n)}</p>`).join('\n')}
<h2>Model parameters</h2>
<p class="meta">Highlighted: changed from the preset value.</p>
<table class="params"><thead><tr><th>parameter</th><th>value</th><th>unit</th><th>preset value</th><th>meaning</th><th>source</th></tr></thead><tbody>
${params}
</tbody></table>
<h2>${esc(report.viewTitle || report.view)}</h2>
${opts ? `<table class="options"><thead><tr><th>option</th><th>value</th></tr></thead><tbody>${opts}</tbody></table>` : ''}
${figs || '<p class="meta">No plot was drawn in this view.</p>'}
${report.tables.length ? `<h2>Tables</h2>\n${report.tables.join('\n')}` : ''}
<script>${scriptText(plotlyJs)}</script>
<script>
var FIGURES = ${scriptJson(report.figures.map((f) => ({ data: f.data, layout: f.layout })))};
FIGURES.forEach(function (f, i) { Plotly.newPlot('fig' + i, f.data, f.layout, {responsive: true, displaylogo: false}); });
</script>
</body></html>
`;
}

/** What the running dashboard shows now (DOM + __dmf.app): the report object of reportHtml. */
export function collectReport(dmf, { version = '', viewTitle = '' } = {}) {
  const s = dmf.state();
  const preset = dmf.ctx.preset() || { name: s.preset, title: '', source: '', parameters: [] };
  const section = document.querySelector(`.view-${s.view}`) || document;
  const figures = [...section.querySelectorAll('.js-plotly-plot')]
    .filter((gd) => gd.offsetParent !== null && Array.isArray(gd.data) && gd.data.length)
    .map((gd) => ({ title: gd.getAttribute('aria-label') || '', ...figureJson(gd) }));
  const tables = [...section.querySelectorAll('table')].filter((t) => t.offsetParent !== null).map((t) => {
    const c = t.cloneNode(true);
    c.querySelectorAll('button, input, select').forEach((x) => x.remove());
    return c.outerHTML;
  });
  return {
    title: `DMF Lab — ${preset.name} — ${viewTitle || s.view}`, version, created: new Date().toISOString().replace('T', ' ').slice(0, 19) + ' UTC',
    preset: { name: preset.name, title: preset.title || '', source: preset.source || '' },
    parameters: (preset.parameters || []).map((p) => ({ name: p.name, value: dmf.ctx.value(p.name), default: p.value, unit: p.unit || '', source: p.source || '', description: p.description || '', assumed: !!p.assumed })),
    view: s.view, viewTitle, options: s.options || {}, figures, tables, notes: [`Link of this case: ${location.href}`],
  };
}

/** Write the report of the current case as a download; resolves with its file name. */
export async function exportReport(api, { fetchImpl = (...a) => globalThis.fetch(...a) } = {}) {
  const dmf = globalThis.__dmf?.app;
  if (!dmf) throw new Error('the dashboard has not started yet');
  const [health, lib] = await Promise.all([
    api.health().catch(() => ({})),
    fetchImpl(PLOTLY_PATH).then((r) => { if (!r.ok) throw new Error(`plotly.js could not be read (${r.status})`); return r.text(); }),
  ]);
  const tab = document.querySelector(`.js-tabs [data-view="${dmf.state().view}"]`);
  const report = collectReport(dmf, { version: health.version || '', viewTitle: tab ? tab.textContent.trim() : '' });
  const name = `dmflab-${report.preset.name}-${report.view}-${new Date().toISOString().slice(0, 16).replace(/[:T]/g, '')}.html`;
  downloadText(reportHtml(report, lib), name, 'text/html');
  return name;
}

/** The report button: one click writes the file. */
export function reportButton(api) {
  const btn = h('button.btn.btn-small.js-report', { type: 'button', title: 'Save a self-contained HTML report of this case' }, 'Report');
  btn.addEventListener('click', async () => {
    btn.disabled = true;
    try { await exportReport(api); } catch (err) { btn.title = `The report could not be written: ${err.message}`; } finally { btn.disabled = false; }
  });
  return btn;
}
