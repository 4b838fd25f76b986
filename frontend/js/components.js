// Building blocks of the views: plot panel with CSV/PNG export, job runner with progress and cancel,
// option inputs with their error slots, tables, the "not available on this server" state.

import { followJob, groupFieldErrors, isAbort } from './api.js';
import { figureToCSV, tableToCSV } from './csv.js';
import { clear, downloadText, h, nextId } from './dom.js';
import { PLOT_CONFIG, prepareFigure } from './figures/common.js';
import { loadPlotly } from './plotly-loader.js';
import { axisTitle, formatNumber, onUnitsChange, parseNumberList, preferredUnit } from './units.js';

const Plotly = () => globalThis.Plotly;

// every live plot and table redraws when the units switch changes
const LIVE = new Set();
onUnitsChange(() => { for (const w of LIVE) w.refresh(); });

/**
 * Where pinned results come from: `overlayProvider(panel)` returns the traces to draw with the panel's
 * current result (js/pins.js sets it). Kept here so the plot does not depend on the pins module.
 */
let overlayProvider = () => [];
export function setOverlayProvider(fn) { overlayProvider = fn || (() => []); }

/** A server message in the user's words: routes and HTTP verbs mean nothing to an engineer. */
export function userWords(text) {
  return String(text ?? '')
    .replace(/;?\s*submit it as a job:?\s*\(?(POST|GET)\s+\/api\/\S+?\)?(?=[;.]|$)/gi, '; it runs as a background job instead')
    .replace(/\s*\((GET|POST|PUT|PATCH|DELETE)\s+\/api\/[^)]*\)/g, '')
    .replace(/\b(GET|POST|PUT|PATCH|DELETE)\s+\/api\/\S+/g, 'the server')
    .replace(/^Failed to fetch$|NetworkError when attempting to fetch resource\.?/i, 'the server does not answer');
}

/** A plot with its toolbar. render(fig) draws in place (Plotly.react keeps zoom through layout.uirevision). */
export class PlotPanel {
  constructor({ title = '', exportName = () => 'dmflab-plot', height = 420, cls = '' } = {}) {
    this.exportName = exportName;
    this.figure = null;   // what was drawn: units converted, pins overlaid (the CSV export writes it)
    this.source = null;   // the figure as the view built it (engineering units, no pins)
    this.showLegend = true;
    this.title = title;
    this.revision = 0;
    this.plot = h('div.plot', { role: 'img', 'aria-label': title || 'plot' });
    // through the CSSOM: a style attribute is inline style, which the dashboard's CSP (style-src 'self') blocks
    this.plot.style.height = `${height}px`;
    this.plot.__panel = this;
    this.note = h('div.plot-note', { hidden: true });
    this.busy = h('div.plot-busy', { hidden: true, 'aria-hidden': 'true' });
    const csv = h('button.btn.btn-small', { type: 'button', title: 'download the plotted data as CSV', onclick: () => this.exportCSV() }, 'CSV');
    const png = h('button.btn.btn-small', { type: 'button', title: 'download the plot as PNG', onclick: () => this.exportPNG() }, 'PNG');
    this.legendBtn = h('button.btn.btn-small.js-legend-toggle', { type: 'button', title: 'show or hide the legend', 'aria-pressed': 'true', onclick: () => this.toggleLegend() }, 'Legend');
    this.toolbar = h('div.plot-toolbar', {}, title ? h('h3.plot-title', { text: title }) : h('span'), h('div.plot-actions', {}, this.legendBtn, csv, png));
    this.el = h(`div.plot-panel${cls ? `.${cls}` : ''}`, {}, this.toolbar, h('div.plot-wrap', {}, this.busy, this.plot, this.note));
    this.el.__panel = this;
    LIVE.add(this);
  }

  toggleLegend() {
    this.showLegend = !this.showLegend;
    this.legendBtn.setAttribute('aria-pressed', String(this.showLegend));
    this.refresh();
  }

  /** Redraw the last figure (units switch, pins, legend). */
  refresh() { if (this.source) this.render(this.source); }

  async render(source) {
    this.source = source;
    let overlay = [];
    try { overlay = overlayProvider(this) || []; } catch (err) { console.error(err); }
    const fig = prepareFigure(source, { convert: (u) => preferredUnit(u), showLegend: this.showLegend, overlay });
    this.figure = fig;
    this.note.hidden = true;
    let P;
    try { P = await loadPlotly(); } catch (err) { this.showNote(err.message, 'warn'); return; }
    // a newer figure may have arrived while plotly was loading: draw only the latest
    if (this.figure !== fig) return;
    await P.react(this.plot, fig.data, fig.layout, PLOT_CONFIG);
    this.revision += 1;
    this.plot.dataset.revision = String(this.revision);
    this.el.dataset.revision = String(this.revision);
  }

  setBusy(on) { this.busy.hidden = !on; this.el.classList.toggle('is-busy', !!on); }

  showNote(text, kind = 'info') {
    this.note.textContent = text;
    this.note.className = `plot-note plot-note-${kind}`;
    this.note.hidden = !text;
  }

  exportCSV() {
    if (!this.figure) return;
    downloadText(figureToCSV(this.figure), `${this.exportName()}.csv`);
  }

  exportPNG() {
    const P = Plotly();
    if (!P || !this.figure) return;
    P.downloadImage(this.plot, { format: 'png', filename: this.exportName(), scale: 2, width: this.plot.clientWidth || 900, height: this.plot.clientHeight || 420 });
  }

  resize() { const P = Plotly(); if (P && this.figure) P.Plots.resize(this.plot); }
}

/** "Not available on this server" banner for views whose endpoint answers 404. */
export function unavailableBanner(what) {
  return h('div.unavailable', { role: 'status' },
    h('strong', {}, 'Not available on this server. '),
    `${what} — the dashboard is ready and will show results as soon as the server provides this endpoint.`);
}

/** A view-level message area (errors that belong to no single input). */
export class MessageBox {
  constructor() { this.el = h('div.message', { role: 'alert', hidden: true }); }
  show(text, kind = 'error') { this.el.textContent = text; this.el.className = `message message-${kind}`; this.el.hidden = !text; }
  clear() { this.show(''); }
}

/** A labelled option input with unit, help and an error slot; data-field names the request field.
 *  Returns the field's element; its `.input` is the input. */
export function optionField({ label, unit = '', field, value, type = 'text', help = '', attrs = {}, onChange, parse }) {
  const id = nextId(`opt-${field}`);
  const errId = `${id}-err`;
  const input = h('input.input', { id, type, value: value ?? '', name: field, 'aria-describedby': errId, dataset: { field }, ...attrs });
  const err = h('div.field-error', { id: errId, 'aria-live': 'polite' });
  const wrap = h('div.field', { dataset: { field } },
    h('label.field-label', { for: id }, label, unit ? h('span.unit', { text: ` [${unit}]` }) : null),
    input, help ? h('div.field-help', { text: help }) : null, err);
  const commit = () => {
    clearFieldError(wrap);
    try {
      const v = parse ? parse(input.value) : input.value;
      onChange && onChange(v);
    } catch (e) {
      setFieldError(wrap, e.message);
    }
  };
  input.addEventListener('change', commit);
  input.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') commit(); });
  wrap.input = input;
  return wrap;
}

/**
 * A number or number-list field in an engineering unit governed by the units switch (°, rpm, N·m/° …):
 * shown and typed in the switch's unit, handed to `onChange` (and checked against min/max) in its own.
 */
function convertibleField(opts, { list }) {
  const shown = (v, f) => (list ? (v || []).map((x) => formatNumber(x * f, 6)).join(', ') : (v === null || v === undefined || v === '' ? '' : formatNumber(v * f, 6)));
  let conv = preferredUnit(opts.unit || '');
  let canonical = opts.value;
  const check = (v) => {
    if (opts.min !== undefined && v < opts.min) throw new Error(`must be ≥ ${formatNumber(opts.min * conv.factor, 6)}${conv.unit ? ` ${conv.unit}` : ''}`);
    if (opts.max !== undefined && v > opts.max) throw new Error(`must be ≤ ${formatNumber(opts.max * conv.factor, 6)}${conv.unit ? ` ${conv.unit}` : ''}`);
  };
  const parse = (text) => {
    if (list) {
      const v = parseNumberList(text).map((x) => x / conv.factor);
      if (v.length === 0) throw new Error('needs at least one value');
      if (opts.max && v.length > opts.max) throw new Error(`at most ${opts.max} values`);
      canonical = v;
      return v;
    }
    const x = Number(text);
    if (text === '' || !Number.isFinite(x)) throw new Error('needs a number');
    const v = x / conv.factor;
    check(v);
    canonical = v;
    return v;
  };
  const attrs = list ? {} : { step: opts.step ?? 'any', ...(conv.factor === 1 ? { min: opts.min, max: opts.max } : {}) };
  const wrap = optionField({ ...opts, unit: conv.unit, value: shown(opts.value, conv.factor), type: list ? 'text' : 'number', attrs, parse });
  if (opts.unit) {
    // the field follows the units switch; weakly held so a field that left the page is not kept
    const ref = new WeakRef(wrap);
    const off = onUnitsChange(() => {
      const w = ref.deref();
      if (!w) { off(); return; }
      conv = preferredUnit(opts.unit);
      w.input.value = shown(canonical, conv.factor);
      const u = w.querySelector('.field-label .unit');
      if (u) u.textContent = conv.unit ? ` [${conv.unit}]` : '';
      if (conv.factor !== 1) { w.input.removeAttribute('min'); w.input.removeAttribute('max'); }
    });
  }
  /** set the field's value from the program (in the field's own unit) */
  wrap.setValue = (v) => { canonical = v; wrap.input.value = shown(v, conv.factor); };
  return wrap;
}

export function numberListField(opts) { return convertibleField(opts, { list: true }); }

export function numberField(opts) { return convertibleField(opts, { list: false }); }

export function selectField({ label, field, value, choices, onChange, help = '' }) {
  const id = nextId(`opt-${field}`);
  const errId = `${id}-err`;
  const sel = h('select.input', { id, name: field, 'aria-describedby': errId, dataset: { field } },
    choices.map(([v, text]) => h('option', { value: v, selected: String(v) === String(value) }, text)));
  sel.addEventListener('change', () => onChange && onChange(sel.value));
  const wrap = h('div.field', { dataset: { field } }, h('label.field-label', { for: id }, label), sel, help ? h('div.field-help', { text: help }) : null, h('div.field-error', { id: errId, 'aria-live': 'polite' }));
  wrap.input = sel;
  return wrap;
}

export function setFieldError(wrap, text) {
  const err = wrap.querySelector('.field-error');
  if (err) err.textContent = text;
  wrap.classList.toggle('has-error', !!text);
  const input = wrap.querySelector('input, select, textarea');
  if (input) { if (text) input.setAttribute('aria-invalid', 'true'); else input.removeAttribute('aria-invalid'); }
}

export function clearFieldError(wrap) { setFieldError(wrap, ''); }

/**
 * Put an ApiError's field errors next to their inputs: parameters go to the model panel, options to the
 * view's fields (matched by data-field, with or without the unit suffix), the rest to `box`.
 */
export function showApiError(err, { root, box, modelPanel }) {
  if (!err || isAbort(err)) return;
  for (const w of root.querySelectorAll('.field.has-error')) clearFieldError(w);
  const g = groupFieldErrors(err);
  if (modelPanel) modelPanel.showErrors(g.parameters);
  const general = [...g.general, ...g.preset];
  for (const [name, rules] of Object.entries(g.options)) {
    const base = name.replace(/_(deg|rpm|Hz|s|Nm)$/, '');
    const wrap = root.querySelector(`.field[data-field="${name}"]`) || root.querySelector(`.field[data-field="${base}"]`);
    if (wrap) setFieldError(wrap, rules.join('; '));
    else general.push(`${name}: ${rules.join('; ')}`);
  }
  const placed = Object.keys(g.parameters).length + Object.keys(g.options).length;
  const head = err.title && err.title !== err.detail ? `${userWords(err.title)}: ` : '';
  if (general.length || placed === 0) {
    const extra = general.length ? ` (${general.map(userWords).join('; ')})` : '';
    box.show(`${head}${userWords(err.detail || err.message)}${extra}${err.retryAfter ? ` — retry in ${err.retryAfter} s` : ''}`);
  } else {
    box.show(`${head}${userWords(err.detail) || 'see the marked inputs'}`, 'warning');
  }
}

/** A table of rows with formatted numbers; columns [{key, label, unit}]. Exports as CSV too. */
export class DataTable {
  constructor({ caption = '', exportName = () => 'dmflab-table' } = {}) {
    this.exportName = exportName;
    this.columns = [];
    this.rows = [];
    this.caption = caption;
    this.source = null;
    this.table = h('table.data-table');
    const btn = h('button.btn.btn-small', { type: 'button', onclick: () => downloadText(tableToCSV(this.columns, this.rows), `${this.exportName()}.csv`) }, 'CSV');
    this.el = h('div.table-panel', {}, h('div.plot-toolbar', {}, h('h3.plot-title', { text: caption }), h('div.plot-actions', {}, btn)), h('div.table-scroll', {}, this.table));
    this.el.__table = this;
    LIVE.add(this);
  }

  refresh() { if (this.source) this.render(...this.source); }

  /** columns/rows in the engineering units; shown (and exported) in the units of the switch. */
  render(srcColumns, srcRows, opts = {}) {
    const { format = {} } = opts;
    this.source = [srcColumns, srcRows, opts];
    const conv = srcColumns.map((c) => (c.unit ? preferredUnit(c.unit) : { unit: c.unit, factor: 1 }));
    const columns = srcColumns.map((c, i) => (conv[i].factor !== 1 || conv[i].unit !== c.unit ? { ...c, unit: conv[i].unit } : c));
    const rows = srcRows.map((r) => {
      const out = { ...r };
      srcColumns.forEach((c, i) => { if (conv[i].factor !== 1 && typeof r[c.key] === 'number') out[c.key] = r[c.key] * conv[i].factor; });
      return out;
    });
    this.columns = columns;
    this.rows = rows;
    clear(this.table);
    this.table.append(h('thead', {}, h('tr', {}, columns.map((c) => h('th', { scope: 'col' }, c.label, c.unit ? h('span.unit', { text: ` [${c.unit}]` }) : null)))));
    const tb = h('tbody');
    for (const r of rows) {
      tb.append(h('tr', {}, columns.map((c) => {
        const v = r[c.key];
        const text = format[c.key] ? format[c.key](v, r) : typeof v === 'number' ? formatNumber(v, 4) : v ?? '–';
        return h(typeof v === 'number' ? 'td.num' : 'td', {}, text);
      })));
    }
    this.table.append(tb);
    // the pin comparison of the view follows its table
    this.el.dispatchEvent(new CustomEvent('dmf:table', { bubbles: true }));
  }
}

/**
 * Runs a job: POST /api/jobs/{kind}, progress from the event stream, Cancel sends POST /api/jobs/{id}/cancel.
 * run() resolves with the result, or with null when cancelled; rejects with ApiError when the server refuses
 * (err.notAvailable when the kind does not exist) or the job failed.
 */
export class JobRunner {
  constructor(api, { label = 'job' } = {}) {
    this.api = api;
    this.label = label;
    this.record = null;
    this.bar = h('div.progress-bar', { role: 'progressbar', 'aria-valuemin': '0', 'aria-valuemax': '100', 'aria-valuenow': '0', 'aria-label': `${label} progress` }, h('div.progress-fill'));
    this.text = h('span.progress-text', { 'aria-live': 'polite' });
    this.cancelBtn = h('button.btn.btn-danger.btn-small', { type: 'button', onclick: () => this.cancel() }, 'Cancel');
    this.el = h('div.job', { hidden: true }, this.bar, this.text, this.cancelBtn);
  }

  setProgress(p, message = '') {
    const pct = Math.max(0, Math.min(100, Math.round((p || 0) * 100)));
    this.bar.setAttribute('aria-valuenow', String(pct));
    this.bar.firstChild.style.width = `${pct}%`;
    this.text.textContent = `${pct} %${message ? ` — ${message}` : ''}`;
  }

  get running() { return !!this.record; }

  async run(kind, body) {
    if (this.follow) this.follow.abort();
    this.el.hidden = false;
    this.el.dataset.status = 'queued';
    this.cancelBtn.disabled = false;
    this.setProgress(0, 'submitting');
    try {
      const rec = await this.api.submitJob(kind, body);
      this.record = rec;
      this.el.dataset.jobId = rec.id;
      this.el.dataset.status = rec.status;
      this.setProgress(rec.progress || 0, rec.status);
      this.follow = new AbortController();
      const final = await followJob(this.api, rec, {
        signal: this.follow.signal,
        onProgress: (p, m) => { this.el.dataset.status = 'running'; this.setProgress(p, m); },
      });
      this.el.dataset.status = final.status;
      if (final.status === 'succeeded') {
        this.setProgress(1, 'done');
        return await this.api.jobResult(rec.id);
      }
      if (final.status === 'cancelled') { this.setProgress(final.progress || 0, 'cancelled'); return null; }
      const e = final.error || {};
      const err = new Error(e.detail || e.title || final.message || 'the job failed');
      err.problem = e;
      err.errors = e.errors || [];
      err.title = e.title || 'Job failed';
      err.detail = e.detail || final.message || 'the job failed';
      this.setProgress(final.progress || 0, 'failed');
      throw err;
    } catch (err) {
      if (!isAbort(err)) this.el.dataset.status = this.el.dataset.status === 'queued' ? 'refused' : this.el.dataset.status;
      if (err && err.status) this.el.hidden = true;
      throw err;
    } finally {
      this.record = null;
      this.cancelBtn.disabled = true;
    }
  }

  async cancel() {
    const rec = this.record;
    if (!rec) return;
    this.cancelBtn.disabled = true;
    this.text.textContent = 'cancelling…';
    try {
      const r = await this.api.cancelJob(rec.id);
      if (r && r.status === 'cancelled' && this.follow) {
        // the stream will also report it; stop waiting either way
        this.el.dataset.status = 'cancelled';
      }
    } catch (err) {
      this.text.textContent = `cancel failed: ${err.message}`;
    }
  }
}

export function unitLabel(label, unit) { return axisTitle(label, unit); }
