// What every analysis view shares: layout scaffold, recompute with debounce and cancellation of superseded
// requests, the unavailable state, and the measured-data picker with upload.

import { FINAL, isAbort, RequestSlot } from '../api.js';
import { installJobMemory, rememberedJobs, submissionKey } from '../history.js';
import { MessageBox, selectField, setFieldError, setOverlayProvider, showApiError, unavailableBanner } from '../components.js';
import { clear, h, nextId } from '../dom.js';
import { addPin, comparisonElement, makePin, onPinsChange, overlayTraces, pinnableTraces, pinsOf, removePin, updatePin } from '../pins.js';
import { debounce } from '../timing.js';
import { formatNumber, onUnitsChange, preferredUnit } from '../units.js';
import { bareName, DATASETS_CHANGED, guessRoles, headerColumns, mappingProblem, measuredName, REQUIRED, ROLES, selectTest, testColumn, testsOf, testText } from '../datasetPicker.js';

/** The view a plot panel sits in ("hysteresis" for a panel inside section.view-hysteresis) and its index there. */
function panelPlace(panel) {
  const sec = panel.el.closest('.view');
  if (!sec) return null;
  const cls = [...sec.classList].find((c) => c.startsWith('view-'));
  const index = [...sec.querySelectorAll('.plot-panel')].indexOf(panel.el);
  return cls && index >= 0 ? { view: cls.slice(5), index } : null;
}
setOverlayProvider((panel) => { const at = panelPlace(panel); return at ? overlayTraces(at.view, at.index) : []; });

const panelsOf = (root) => [...root.querySelectorAll('.plot-panel')].map((el) => el.__panel).filter(Boolean);
/** Every filled table of a view, in engineering units (as the view built it): what a pin keeps and compares. */
const viewTables = (root) => [...root.querySelectorAll('.table-panel')].map((el) => el.__table)
  .filter((t) => t && t.source && !t.el.closest('[hidden]:not(.view)')).map((t) => ({ caption: t.caption, columns: t.source[0], rows: t.source[1] }));

/** Dataset kinds: the diagnosis core's measurement kinds plus time series (docs/api.md, "Datasets"). */
export const DATASET_KINDS = ['torsion_rig', 'dynamic_stiffness', 'order_tracks', 'time_series'];

export const DEBOUNCE_MS = 60;       // quiet time after the last slider event before recomputing
export const DEBOUNCE_MAX_MS = 250;  // during a continuous drag, recompute at least this often

/**
 * scaffold(root, ctx, name, {title, help}) -> {controls, body, box, unavailable(on), compute}
 * `compute(task)` runs task(signal) in this view's request slot: a newer call aborts the older request.
 */
export function scaffold(root, ctx, name, { title, help = '' }) {
  const box = new MessageBox();
  const controls = h('div.view-controls');
  const body = h('div.view-body');
  const banner = h('div.unavailable-slot');
  const pinBtn = h('button.btn.btn-small.js-pin', { type: 'button', title: 'keep the current result to compare later results with it (kept in this browser)' }, 'Pin result');
  const operating = h('p.operating-point', { hidden: true, 'aria-live': 'polite' });
  const pinsBox = h('section.pins', { hidden: true, 'aria-label': 'pinned results' });
  root.append(h('div.view-head', {}, h('h2.view-title', { text: title }), help ? h('p.view-help', { text: help }) : null, pinBtn), operating, controls, banner, box.el, pinsBox, body);
  const slot = new RequestSlot();
  let comparing = null;

  function currentState() {
    const preset = ctx.preset();
    const values = {};
    const units = {};
    for (const p of (preset ? preset.parameters : [])) { values[p.name] = ctx.value(p.name); units[p.name] = p.unit; }
    return { preset: ctx.presetName(), values, units, options: ctx.options(name) };
  }

  function renderPins() {
    const list = pinsOf(name);
    clear(pinsBox);
    pinsBox.hidden = list.length === 0;
    if (!list.length) return;
    if (!list.some((p) => p.id === comparing)) comparing = list[list.length - 1].id;
    const rows = list.map((p) => {
      const overlay = h('input', { type: 'checkbox', checked: p.overlay, 'aria-label': `overlay ${p.label}` });
      overlay.addEventListener('change', () => updatePin(p.id, { overlay: overlay.checked }));
      const cmp = h('button.btn.btn-small', { type: 'button', 'aria-pressed': String(p.id === comparing), onclick: () => { comparing = p.id; renderPins(); } }, 'Compare');
      const del = h('button.btn.btn-small', { type: 'button', 'aria-label': `remove ${p.label}`, onclick: () => removePin(p.id) }, 'Remove');
      return h('li.pin', { dataset: { pin: p.id } }, h('label.check', {}, overlay, ` ${p.label}`), h('span.muted', { text: ` ${p.preset} · ${new Date(p.created).toLocaleTimeString()}` }), cmp, del);
    });
    const pin = list.find((p) => p.id === comparing);
    pinsBox.append(h('h3.plot-title', { text: 'Pinned results (dashed grey in the plots)' }), h('ul.pin-list', {}, rows), comparisonElement(pin, currentState(), viewTables(root)));
  }
  onPinsChange(() => { renderPins(); for (const p of panelsOf(root)) p.refresh(); });
  // the comparison follows the current result and parameters
  root.addEventListener('dmf:table', () => { if (!pinsBox.hidden) renderPins(); });
  document.addEventListener('dmf:model', () => { if (!pinsBox.hidden) renderPins(); });
  onUnitsChange(() => { if (!pinsBox.hidden) renderPins(); });

  pinBtn.addEventListener('click', () => {
    const panels = panelsOf(root);
    if (!panels.some((p) => p.source && (p.source.data || []).length)) { box.show('Nothing to pin yet: wait for a result.', 'info'); return; }
    const n = pinsOf(name).length + 1;
    const pin = addPin(makePin({ view: name, label: `Pin ${n}`, ...currentState(),
      figures: panels.map((p) => ({ title: p.title, traces: pinnableTraces(p.source) })), tables: viewTables(root) }));
    comparing = pin.id;
    renderPins();
  });

  const view = {
    name, root, controls, body, box, slot,
    /** The operating point the result uses, in words ("2000 rpm, from this view's speed"); '' hides it. */
    setOperatingPoint(text) { operating.textContent = text || ''; operating.hidden = !text; },
    opts: ctx.options(name),
    setOpt(key, value) { view.opts[key] = value; ctx.setOption(name, key, value); },
    unavailable(what) {
      clear(banner);
      if (what) banner.append(unavailableBanner(what));
      root.classList.toggle('is-unavailable', !!what);
    },
    /** Show an error next to its input; returns true if it was the "not available" kind. */
    fail(err, what) {
      if (isAbort(err)) return false;
      if (err && err.notAvailable) { view.unavailable(what); box.clear(); return true; }
      showApiError(err, { root, box, modelPanel: ctx.modelPanel });
      return false;
    },
    ok() { box.clear(); view.unavailable(null); ctx.modelPanel && ctx.modelPanel.clearErrors(); for (const w of root.querySelectorAll('.field.has-error')) setFieldError(w, ''); },
  };
  renderPins();
  return view;
}

/**
 * Debounced recompute: a move after a quiet period (one key press, a click on the track) runs at once;
 * a drag collapses into a trailing call, and at least every DEBOUNCE_MAX_MS so the plot follows the hand.
 * Superseded requests are aborted by the view's RequestSlot.
 */
export function debouncedCompute(fn) {
  return debounce(fn, DEBOUNCE_MS, { maxWait: DEBOUNCE_MAX_MS, leading: true });
}

/**
 * Measured data, one picker for every view: a select of the server's datasets (optionally filtered by
 * kind), a per-test select when the dataset holds several tests (a test/run/case column,
 * datasetPicker.js testColumn), and an upload form (file, kind, delimiter, decimal, unit row, and the
 * column roles read from the file's header before it is sent) posting to /api/datasets.
 * onSelect(dataset|null) on a choice of dataset; onData({dataset, data, test, testColumn, name}|null)
 * once the chosen dataset's columns are loaded and on every choice of test (`data` is restricted to
 * the test's rows; `name` is "<dataset> <test>" for the legend).
 */
export class DatasetPicker {
  constructor(ctx, { kinds = null, defaultKind = 'torsion_rig', label = 'measured data', onSelect = () => {}, onData = null, selected = '', test = '', onTest = () => {}, maxRows = 20000 } = {}) {
    this.ctx = ctx;
    this.kinds = kinds;
    this.onSelect = onSelect;
    this.onData = onData;
    this.onTest = onTest;
    this.maxRows = maxRows;
    this.datasets = [];
    this.selectedId = selected || '';
    this.test = test === null || test === undefined ? '' : String(test);
    this.loaded = null; // {id, data}: the columns of the chosen dataset
    const sel = selectField({ label, field: 'dataset', value: '', choices: [['', 'none']], onChange: (v) => this.select(v) });
    this.select_ = sel.input;
    this.field = sel;
    const testSel = selectField({ label: 'test', field: 'dataset_test', value: '', choices: [['', 'all rows']], onChange: (v) => { this.test = v; this.onTest(v); this.emit(); } });
    this.testSelect = testSel.input;
    this.testField = testSel;
    this.testField.hidden = true;
    const fid = nextId('upload');
    this.file = h('input.input', { id: fid, type: 'file', accept: '.csv,.txt,.tsv,.mf4', dataset: { field: 'file' } });
    this.kind = h('select.input', { 'aria-label': 'dataset kind', dataset: { field: 'kind' } },
      DATASET_KINDS.map((k) => h('option', { value: k, selected: k === defaultKind }, k)));
    this.delim = h('select.input', { 'aria-label': 'delimiter', dataset: { field: 'delimiter' } }, [[',', 'comma ,'], [';', 'semicolon ;'], ['\t', 'tab']].map(([v, t]) => h('option', { value: v }, t)));
    this.decimal = h('select.input', { 'aria-label': 'decimal separator', dataset: { field: 'decimal' } }, [['.', 'decimal point .'], [',', 'decimal comma ,']].map(([v, t]) => h('option', { value: v }, t)));
    this.unitRow = h('input', { type: 'checkbox', 'aria-label': 'second header line has units', dataset: { field: 'unit_row' } });
    this.uploadBtn = h('button.btn.btn-small', { type: 'button', onclick: () => this.upload() }, 'Upload');
    this.uploadErr = h('div.field-error', { 'aria-live': 'polite' });
    this.roles = h('div.ds-roles.js-picker-roles');
    this.roleSelects = {};
    this.columns = [];
    this.file.addEventListener('change', () => this.readHeader());
    this.delim.addEventListener('change', () => this.readHeader(false));
    this.kind.addEventListener('change', () => this.drawRoles());
    this.uploadWrap = h('div.field.upload', { dataset: { field: 'file' } },
      h('label.field-label', { for: fid }, 'upload a CSV'),
      h('div.upload-row', {}, this.file, this.kind, this.delim, this.decimal, h('label.check', {}, this.unitRow, ' unit row'), this.uploadBtn),
      this.roles, this.uploadErr);
    // the data endpoint thins a long dataset to maxRows evenly spaced rows: the view says so
    this.thinned = h('p.field-warn.ds-thinned', { hidden: true, role: 'status' });
    this.el = h('div.dataset-picker', {}, this.field, this.testField, this.thinned, this.uploadWrap);
    // the top bar's Datasets panel uploaded, renamed or deleted one: the list follows, and a deleted
    // choice clears its overlay
    globalThis.document?.addEventListener(DATASETS_CHANGED, async () => {
      const had = this.selectedId;
      await this.refresh();
      if (had && !this.selectedId) this.select(''); else if (had) this.emit(); // a rename: the legend's name
    });
  }

  /** The header of the chosen file: its columns and the roles guessed from their names (editable). */
  async readHeader(guessDelimiter = true) {
    const f = this.file.files && this.file.files[0];
    this.columns = [];
    if (f && !/\.mf4$/i.test(f.name)) {
      const head = await f.slice(0, 64 * 1024).text();
      if (guessDelimiter) {
        const first = head.split(/\r?\n/, 1)[0] || '';
        this.delim.value = [',', ';', '\t'].sort((a, b) => first.split(b).length - first.split(a).length)[0];
        if (this.delim.value === ';' && /\d,\d/.test(head.split(/\r?\n/).slice(1, 3).join(' '))) this.decimal.value = ',';
      }
      this.columns = headerColumns(head, this.delim.value);
    }
    this.drawRoles();
  }

  drawRoles() {
    clear(this.roles);
    this.roleSelects = {};
    if (!this.columns.length) return;
    const guess = guessRoles(this.columns);
    for (const role of ROLES) {
      const need = (REQUIRED[this.kind.value] || []).includes(role);
      this.roleSelects[role] = h('select.input', { 'aria-label': `${role} column`, dataset: { role } },
        h('option', { value: '' }, need ? '— choose —' : 'none'), this.columns.map((c) => h('option', { value: bareName(c), selected: guess[role] === c }, c)));
      this.roles.append(h('label.field', {}, h('span.field-label', {}, `${role}${need ? ' *' : ''}`), this.roleSelects[role]));
    }
  }

  async refresh() {
    try {
      const r = await this.ctx.api.datasets();
      this.datasets = (r && r.datasets) || [];
    } catch (err) {
      this.datasets = [];
      this.uploadErr.textContent = err.notAvailable ? 'datasets are not available on this server' : `could not list datasets: ${err.message}`;
    }
    const list = this.kinds ? this.datasets.filter((d) => this.kinds.includes(d.kind)) : this.datasets;
    clear(this.select_);
    this.select_.append(h('option', { value: '' }, 'none'));
    for (const d of list) this.select_.append(h('option', { value: d.id, selected: d.id === this.selectedId }, `${d.name} (${d.kind}, ${d.rows} rows)`));
    if (this.selectedId && !list.some((d) => d.id === this.selectedId)) this.selectedId = '';
    this.select_.value = this.selectedId;
  }

  current() { return this.datasets.find((d) => d.id === this.selectedId) || null; }

  select(id) {
    if ((id || '') !== this.selectedId) this.test = '';
    this.selectedId = id || '';
    this.onSelect(this.current());
    if (this.onData) this.load();
  }

  /** Load the chosen dataset's columns (once per dataset), offer its tests, and hand the chosen test on. */
  async load() {
    const d = this.current();
    if (!d) { this.loaded = null; this.testField.hidden = true; this.showThinned(null); this.onData(null); return; }
    try {
      if (!this.loaded || this.loaded.id !== d.id) {
        const r = await this.ctx.api.datasetData(d.id, { maxRows: this.maxRows });
        if (this.selectedId !== d.id) return; // another dataset was chosen meanwhile
        this.loaded = { id: d.id, data: r.columns, rows: r.rows, total: r.total_rows };
      }
      this.showThinned(this.loaded);
    } catch (err) {
      this.loaded = null;
      this.uploadErr.textContent = `could not read the dataset ${d.name}: ${err.message}`;
      this.onData(null);
      return;
    }
    const tc = testColumn(d.columns || Object.keys(this.loaded.data));
    const tests = tc ? testsOf(this.loaded.data, tc) : [];
    clear(this.testSelect);
    this.testSelect.append(h('option', { value: '' }, 'all rows'));
    for (const t of tests) this.testSelect.append(h('option', { value: String(t) }, testText(d, tc, t)));
    this.testField.hidden = tests.length < 2;
    if (!tests.some((t) => String(t) === this.test)) this.test = tests.length > 1 ? String(tests[0]) : '';
    this.testSelect.value = this.test;
    this.emit();
  }

  /** The loaded data of the chosen test, {dataset, data, test, testColumn, name}, or null. */
  chosen() {
    const d = this.current();
    if (!d || !this.loaded || this.loaded.id !== d.id) return null;
    const tc = testColumn(d.columns || Object.keys(this.loaded.data));
    const test = tc && this.test !== '' ? testsOf(this.loaded.data, tc).find((t) => String(t) === this.test) ?? null : null;
    const data = test === null ? this.loaded.data : selectTest(this.loaded.data, tc, test);
    return { dataset: d, data, allData: this.loaded.data, test, testColumn: tc, name: measuredName(d, tc, test) };
  }

  emit() { if (this.onData) this.onData(this.chosen()); }

  /** The warning under the picker when the overlay holds fewer rows than the dataset. */
  showThinned(loaded) {
    const cut = loaded && Number.isFinite(loaded.total) && Number.isFinite(loaded.rows) && loaded.total > loaded.rows;
    this.thinned.hidden = !cut;
    this.thinned.textContent = cut ? `Thinned for display: ${loaded.rows.toLocaleString('en')} of ${loaded.total.toLocaleString('en')} rows, evenly spaced (about one row in ${formatNumber(loaded.total / loaded.rows, 3)}); peaks between them may not show.` : '';
  }

  async upload() {
    const f = this.file.files && this.file.files[0];
    setFieldError(this.uploadWrap, '');
    if (!f) { setFieldError(this.uploadWrap, 'choose a file first'); return null; }
    const mapping = Object.fromEntries(ROLES.map((r) => [r, this.roleSelects[r]?.value || '']).filter(([, c]) => c));
    const problem = this.columns.length ? mappingProblem(this.kind.value, mapping) : '';
    if (problem) { setFieldError(this.uploadWrap, `not uploaded: ${problem}`); return null; }
    this.uploadBtn.disabled = true;
    try {
      const d = await this.ctx.api.uploadDataset(f, { kind: this.kind.value, delimiter: this.delim.value, decimal: this.decimal.value, unit_row: this.unitRow.checked,
        name: f.name.replace(/\.[^.]+$/, ''), channels: Object.keys(mapping).length ? JSON.stringify(mapping) : '' });
      this.selectedId = d.id;
      // the roles are kept with the dataset: the form is ready for the next file
      this.file.value = '';
      this.columns = [];
      this.drawRoles();
      await this.refresh();
      this.select(d.id);
      return d;
    } catch (err) {
      const rules = (err.errors || []).map((e) => (e.field && e.field !== 'file' ? `${e.field}: ${e.rule}` : e.rule));
      setFieldError(this.uploadWrap, err.notAvailable ? 'uploads are not available on this server' : [err.detail || err.message, ...rules].filter(Boolean).join(' — '));
      return null;
    } finally {
      this.uploadBtn.disabled = false;
    }
  }
}

/**
 * Parameters of the preset in `groups` (the rig views: the torsion rig removes every applied torque and
 * prescribed motion of the model — engine, load, the model's own speed — analyses/rig.py torsion_rig, and
 * the view gives its own speeds, so the 'excitation' and 'engine' groups cannot change a rig result).
 */
export function parametersIn(ctx, groups) {
  const p = ctx.preset();
  return new Set((p ? p.parameters : []).filter((q) => groups.includes(q.group)).map((q) => q.name));
}

/** "0, 2000 rpm" in the units of the switch. */
export function speedsText(rpmList) {
  const c = preferredUnit('rpm');
  return `${rpmList.map((v) => formatNumber(v * c.factor, 4)).join(', ')} ${c.unit}`;
}

/**
 * Parameters that only set the model's applied torques and its speed: the 'excitation' and 'engine'
 * groups, and the gains of a vehicle-side speed controller (driveline-4cyl's brake, kp_brake/ki_brake,
 * is a SpeedControl torque, models/presets/driveline.py). An analysis that replaces every torque and
 * the speed of the model (the observer's launch, analyses/observer.py launch_demo) cannot depend on them.
 */
export function appliedLoadParameters(ctx) {
  const names = parametersIn(ctx, ['excitation', 'engine']);
  for (const q of (ctx.preset() ? ctx.preset().parameters : [])) if (q.name === 'kp_brake' || q.name === 'ki_brake') names.add(q.name);
  return names;
}

/**
 * After a reload: if this browser submitted `kind` with exactly this body and the server still runs it,
 * call start() — the job memory (history.js installJobMemory) then follows that job instead of posting a
 * new one, so progress and then the result appear without pressing Run. Resolves true if it reattached.
 */
export async function reattachRunning(ctx, kind, body, start) {
  // the memory must wrap the client before start() submits (idempotent; worktools.js installs it too)
  installJobMemory(ctx.api);
  const key = submissionKey(kind, body);
  for (const r of rememberedJobs().filter((x) => x.key === key).reverse()) {
    let rec = null;
    try { rec = await ctx.api.job(r.id); } catch { rec = null; }
    if (rec && !FINAL.has(rec.status)) { start(); return true; }
  }
  return false;
}

export function ignoreAbort(err) { if (!isAbort(err)) throw err; }
