// Report export: one self-contained HTML file of the current case — the model's parameters with their
// sources, the plots of the open view or of every view with a result (their plotly figures inlined as
// JSON, drawn by the vendored plotly.js inlined in the same file: no CDN, no server needed to read it),
// their tables, and the DMF Lab version. Plots and tables are as drawn, so in the units switch's units;
// each parameter keeps its source's unit and is given in the switch's unit beside it.

import { downloadText, h } from './dom.js';
import { formatNumber, preferredUnit, unitPrefs } from './units.js';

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
  const switched = (p) => (p.converted ? `${esc(p.converted)}` : '');
  const params = report.parameters.map((p) => `<tr${p.value !== p.default ? ' class="changed"' : ''}><td>${esc(p.name)}</td><td class="num">${esc(p.value)}</td><td>${esc(p.unit)}</td><td class="num">${switched(p)}</td><td class="num">${esc(p.default)}</td><td>${esc(p.description)}</td><td>${esc(p.source)}${p.assumed && !/assumed/i.test(p.source) ? ' (assumed)' : ''}</td></tr>`).join('\n');
  // one section per view: the open view's, or every view with a result
  const sections = report.sections || [{ view: report.view, viewTitle: report.viewTitle, options: report.options, figures: report.figures, tables: report.tables }];
  const allFigures = [];
  const optionsTable = (o) => {
    const rows = Object.entries(o || {}).map(([k, v]) => `<tr><td>${esc(k)}</td><td>${esc(Array.isArray(v) ? v.join(', ') : (v && typeof v === 'object' ? JSON.stringify(v) : v))}</td></tr>`).join('\n');
    return rows ? `<table class="options"><thead><tr><th>option</th><th>value</th></tr></thead><tbody>${rows}</tbody></table>` : '';
  };
  const body = sections.map((sec) => {
    const figs = (sec.figures || []).map((f) => { const i = allFigures.push(f) - 1; return `<figure><div id="fig${i}" class="plot"></div>${f.title ? `<figcaption>${esc(f.title)}</figcaption>` : ''}</figure>`; }).join('\n');
    return `<section class="report-view" data-view="${esc(sec.view)}">
<h2>${esc(sec.viewTitle || sec.view)}</h2>
${sec.operating ? `<p class="meta">${esc(sec.operating)}</p>` : ''}
${optionsTable(sec.options)}
${figs || '<p class="meta">No plot was drawn in this view.</p>'}
${(sec.tables || []).length ? `<h3>Tables</h3>\n${sec.tables.join('\n')}` : ''}
</section>`;
  }).join('\n');
  return `<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="generator" content="DMF Lab ${esc(report.version)}">
<title>${esc(report.title)}</title>
<style>
body{font:14px/1.45 system-ui,sans-serif;margin:24px auto;max-width:1100px;color:#1b1f24;padding:0 16px}
h1{font-size:22px;margin:0 0 4px}h2{font-size:17px;margin:28px 0 8px;border-bottom:1px solid #d0d7de}h3{font-size:15px;margin:16px 0 6px}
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
<table class="params"><thead><tr><th>parameter</th><th>value</th><th>unit</th><th>value${report.unitsText ? ` (${esc(report.unitsText)})` : ''}</th><th>preset value</th><th>meaning</th><th>source</th></tr></thead><tbody>
${params}
</tbody></table>
${body}
<script>${scriptText(plotlyJs)}</script>
<script>
var FIGURES = ${scriptJson(allFigures.map((f) => ({ data: f.data, layout: f.layout })))};
FIGURES.forEach(function (f, i) { Plotly.newPlot('fig' + i, f.data, f.layout, {responsive: true, displaylogo: false}); });
</script>
</body></html>
`;
}

/** Whether `el` is drawn in its view: hidden only because its view is not the open one counts as drawn. */
function shownIn(el, section) {
  const hid = el.closest('[hidden]');
  return !hid || hid === section;
}

/** The plots and tables of one view's section as drawn now: {figures, tables}. */
function sectionContent(section) {
  const figures = [...section.querySelectorAll('.js-plotly-plot')]
    .filter((gd) => shownIn(gd, section) && Array.isArray(gd.data) && gd.data.length)
    .map((gd) => ({ title: gd.getAttribute('aria-label') || '', ...figureJson(gd) }));
  const tables = [...section.querySelectorAll('table')].filter((t) => shownIn(t, section) && t.querySelector('tbody tr')).map((t) => {
    const c = t.cloneNode(true);
    c.querySelectorAll('button, input, select').forEach((x) => x.remove());
    return c.outerHTML;
  });
  return { figures, tables };
}

/** "angles in rad, stiffnesses in N·m/rad, speeds in Hz": what the units switch says now. */
export function unitsText(p = unitPrefs()) {
  return `units switch: angles in ${p.angle}, stiffnesses in N·m/${p.angle}, speeds in ${p.speed === 'Hz' ? 'Hz (rev/s)' : 'rpm'}`;
}

/**
 * What the running dashboard shows now (DOM + __dmf.app): the report object of reportHtml.
 * scope 'view': the open view; 'all': every view with a plot drawn or a table filled, the open one first.
 */
export function collectReport(dmf, { version = '', viewTitle = '', scope = 'view', titleOf = (v) => v } = {}) {
  const s = dmf.state();
  const preset = dmf.ctx.preset() || { name: s.preset, title: '', source: '', parameters: [] };
  const views = scope === 'all' ? [s.view, ...(dmf.views || []).filter((v) => v !== s.view)] : [s.view];
  const sections = [];
  for (const v of views) {
    const section = document.querySelector(`.view-${v}`) || (v === s.view ? document : null);
    if (!section) continue;
    const { figures, tables } = sectionContent(section);
    if (scope === 'all' && v !== s.view && !figures.length && !tables.length) continue;
    const op = section.querySelector?.('.operating-point');
    sections.push({ view: v, viewTitle: v === s.view ? (viewTitle || titleOf(v)) : titleOf(v), options: v === s.view ? (s.options || {}) : (dmf.ctx.options(v) || {}),
      operating: op && !op.hidden ? op.textContent : '', figures, tables });
  }
  const first = sections[0] || { figures: [], tables: [] };
  const units = unitPrefs();
  return {
    title: `DMF Lab — ${preset.name} — ${scope === 'all' ? 'all views with results' : (viewTitle || s.view)}`, version, created: new Date().toISOString().replace('T', ' ').slice(0, 19) + ' UTC',
    preset: { name: preset.name, title: preset.title || '', source: preset.source || '' },
    parameters: (preset.parameters || []).map((p) => {
      const value = dmf.ctx.value(p.name);
      const c = preferredUnit(p.unit || '', units);
      // the switch's unit beside the source's, where the switch governs it (500 N·m/rad = 8.727 N·m/°)
      const converted = c.unit !== (p.unit || '') && c.factor !== 1 && Number.isFinite(value) ? `${formatNumber(value * c.factor, 4)} ${c.unit}` : '';
      return { name: p.name, value, default: p.value, unit: p.unit || '', converted, source: p.source || '', description: p.description || '', assumed: !!p.assumed };
    }),
    view: s.view, viewTitle, options: s.options || {}, figures: first.figures, tables: first.tables, sections, unitsText: unitsText(units),
    notes: [`Link of this case: ${location.href}`, `Plots and tables in the ${unitsText(units)}; view options in the units of their fields.`],
  };
}

/** Write the report of the current case as a download (scope 'view' or 'all'); resolves with its file name. */
export async function exportReport(api, { fetchImpl = (...a) => globalThis.fetch(...a), scope = 'view' } = {}) {
  const dmf = globalThis.__dmf?.app;
  if (!dmf) throw new Error('the dashboard has not started yet');
  const [health, lib] = await Promise.all([
    api.health().catch(() => ({})),
    fetchImpl(PLOTLY_PATH).then((r) => { if (!r.ok) throw new Error(`plotly.js could not be read (${r.status})`); return r.text(); }),
  ]);
  const titleOf = (v) => { const tab = document.querySelector(`.js-tabs [data-view="${v}"]`); return tab ? tab.textContent.trim() : v; };
  const report = collectReport(dmf, { version: health.version || '', viewTitle: titleOf(dmf.state().view), scope, titleOf });
  const name = `dmflab-${report.preset.name}-${scope === 'all' ? 'all-views' : report.view}-${new Date().toISOString().slice(0, 16).replace(/[:T]/g, '')}.html`;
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
