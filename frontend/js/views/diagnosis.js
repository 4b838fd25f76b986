// Diagnosis (job kind `diagnose`): upload a measured CSV, say what the model already has (the baseline,
// or for order tracks the preset), and see the verdict, each step's named effect with its fitted
// parameters, the ranking of the candidates, the nuisance terms, and measured against modelled curves
// per test — one test at a time or all of them as a small multiple.

import { DataTable, JobRunner, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h, nextId } from '../dom.js';
import { gapBarsFigure } from '../figures/compare.js';
import {
  comparisonGrid, comparisonOverlay, DASH, diagnoseRequest, DIAGNOSIS_KINDS, effectTitle, FALLBACK_EFFECTS, measuredTests,
  normalizeReport, percent, text, verdictText, withUnit,
} from '../figures/diagnosis.js';
import { DatasetPicker, scaffold } from './common.js';

export const DIAGNOSIS_OPTIONS = {
  dataset: { type: 'str', default: '' },
  baseline: { type: 'strs', default: [] },
  model: { type: 'str', default: '' },
  test: { type: 'str', default: '' },   // '' the first test, 'all' a small multiple, else a test's name
};

const ALL = 'all';

export function mountDiagnosisView(root, ctx) {
  const v = scaffold(root, ctx, 'diagnosis', { title: 'Diagnosis', help: 'Where the model and the measurement disagree, which effect explains it, and how much of the gap it closes.' });
  const o = v.opts;
  const job = new JobRunner(ctx.api, { label: 'diagnosis' });
  let vocabulary = { effects: FALLBACK_EFFECTS, order_track_presets: ['driveline-4cyl'], default_order_track_preset: 'driveline-4cyl' };
  let report = null;
  let measured = [];   // before the diagnosis: the dataset's own curves

  const picker = new DatasetPicker(ctx, { label: 'measured data', selected: o.dataset, onSelect: (d) => { v.setOpt('dataset', d ? d.id : ''); kindChanged(); showMeasured(d); } });
  picker.field.dataset.field = 'dataset';

  // baseline: what the model already has besides the linear spring
  const baselineBox = h('div.check-group', { role: 'group', 'aria-label': 'baseline effects' });
  const baselineField = h('fieldset.field.baseline-field', { dataset: { field: 'baseline' } },
    h('legend.field-label', {}, 'baseline: spring plus'), baselineBox, h('div.field-error', { 'aria-live': 'polite' }));
  function renderBaseline() {
    clear(baselineBox);
    for (const e of vocabulary.effects) {
      const id = nextId('baseline');
      const box = h('input', { type: 'checkbox', id, value: e.name, checked: o.baseline.includes(e.name), dataset: { effect: e.name } });
      box.addEventListener('change', () => {
        const set = new Set([...baselineBox.querySelectorAll('input:checked')].map((x) => x.value));
        v.setOpt('baseline', vocabulary.effects.map((x) => x.name).filter((n) => set.has(n)));
      });
      baselineBox.append(h('label.check', { for: id, title: e.description || '' }, box, ` ${e.name}`));
    }
  }
  const modelSel = selectField({ label: 'order tracks against preset', field: 'model', value: o.model, choices: [['', '–']], onChange: (x) => v.setOpt('model', x) });
  function renderModels() {
    clear(modelSel.input);
    const names = vocabulary.order_track_presets && vocabulary.order_track_presets.length ? vocabulary.order_track_presets : ['driveline-4cyl'];
    const cur = o.model || vocabulary.default_order_track_preset || names[0];
    for (const n of names) modelSel.input.append(h('option', { value: n, selected: n === cur }, n));
  }
  const datasetKind = () => { const d = picker.current(); return d && DIAGNOSIS_KINDS.includes(d.kind) ? d.kind : ''; };
  function kindChanged() {
    const orders = datasetKind() === 'order_tracks';
    modelSel.hidden = !orders;
    baselineField.hidden = orders;
  }

  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Diagnose');
  v.controls.append(picker.el, baselineField, modelSel, h('div.field', {}, h('span.field-label', {}, ' '), runBtn));

  // ------------------------------------------------------------------ result panels
  const summary = h('section.diag-summary', { hidden: true, 'aria-live': 'polite' });
  const stepsEl = h('div.diag-steps', { hidden: true });
  const testSel = selectField({ label: 'test', field: 'test', value: o.test, choices: [['', '–']], onChange: (x) => { v.setOpt('test', x); renderOverlay(); renderRegions(); } });
  const overlay = new PlotPanel({ title: 'Measured and model per test', exportName: () => exportName('diagnosis-overlay', o.test || 'first', '').replace(/\.$/, ''), height: 420, cls: 'plot-diagnosis' });
  overlay.toolbar.insertBefore(testSel, overlay.toolbar.lastChild);
  const perTest = new PlotPanel({ title: 'Held-out gap per test', exportName: () => exportName('diagnosis-tests', ctx.presetName(), '').replace(/\.$/, ''), height: 280 });
  const perRegion = new PlotPanel({ title: 'Gap per loop region of the test', exportName: () => exportName('diagnosis-regions', ctx.presetName(), '').replace(/\.$/, ''), height: 280 });
  const ranking = new DataTable({ caption: 'Candidates ranked (every step)', exportName: () => 'diagnosis-ranking' });
  const nuisanceTable = new DataTable({ caption: 'Nuisance terms per test', exportName: () => 'diagnosis-nuisance' });
  const nuisanceNote = h('p.muted.diag-angle');
  const nuisanceEl = h('div.diag-nuisance', { hidden: true }, nuisanceTable.el, nuisanceNote);
  const rankingEl = h('div.diag-ranking', { hidden: true }, ranking.el);
  v.body.append(job.el, summary, stepsEl, overlay.el, h('div.plot-grid.two', {}, perTest.el, perRegion.el), rankingEl, nuisanceEl);

  async function loadVocabulary() {
    try {
      const r = await ctx.api.diagnosisVocabulary();
      if (r && Array.isArray(r.effects) && r.effects.length) vocabulary = r;
    } catch { /* an older server: the built-in list */ }
    renderBaseline();
    renderModels();
  }

  async function showMeasured(d) {
    if (report || !d) return;
    try {
      const r = await ctx.api.datasetData(d.id, { maxRows: 20000 });
      measured = measuredCurves(r.columns, d);
      renderTestChoices(measured.map((c) => [c.name, c.name]));
      renderOverlay();
      overlay.showNote(ctx.jobKindMissing('diagnose') ? 'Diagnosis is not available on this server yet; the measured data is shown alone.' : 'Run the diagnosis to compare with the model.', 'info');
    } catch (err) {
      overlay.showNote(`measured data ${d.name}: ${err.message}`, 'warn');
    }
  }

  function curves() { return report ? report.comparisons : measured; }

  function renderTestChoices(pairs) {
    clear(testSel.input);
    if (pairs.length > 1) testSel.input.append(h('option', { value: ALL, selected: o.test === ALL }, `all ${pairs.length} (small multiple)`));
    pairs.forEach(([value, label], i) => testSel.input.append(h('option', { value, selected: o.test === value || (i === 0 && o.test === '') }, label)));
    if (o.test && o.test !== ALL && !pairs.some(([x]) => x === o.test)) v.setOpt('test', '');
    testSel.hidden = pairs.length === 0;
  }

  function labels() {
    const out = {};
    if (report) for (const t of report.tests) if (t.conditions) out[t.name] = t.conditions;
    return out;
  }

  function renderOverlay() {
    const list = curves();
    const kind = report ? report.kind : datasetKind();
    const grid = o.test === ALL && list.length > 1;
    overlay.plot.style.height = grid ? `${Math.max(420, 150 * Math.ceil(list.length / Math.min(list.length, Math.ceil(Math.sqrt(list.length * 1.6)))) + 90)}px` : '420px';
    if (grid) { overlay.render(comparisonGrid(list, { kind, labels: labels() })).then(() => overlay.resize()); return; }
    const c = list.find((x) => x.name === o.test) || list[0];
    const lab = c ? labels()[c.name] : '';
    overlay.render(comparisonOverlay(c, { kind, title: c ? `${c.name}${lab ? ` · ${lab}` : ''}` : '' })).then(() => overlay.resize());
  }

  function renderRegions() {
    const tests = report ? report.tests : [];
    const t = tests.find((x) => x.name === o.test) || tests[0];
    perRegion.render(gapBarsFigure(t ? t.regions : [], { unit: t && t.unit, title: t ? t.name : '' }));
  }

  function renderSummary() {
    clear(summary);
    summary.hidden = !report;
    if (!report) return;
    const r = report;
    const vd = r.verdict;
    const badge = vd ? h(`span.verdict.verdict-${vd.status.replace(/\s+/g, '-')}`, { text: vd.status }) : h('span.verdict.verdict-unknown', { text: 'no verdict' });
    const named = r.effectsAdded.length ? r.effectsAdded : ['none'];
    // Element.append writes a null child as the text "null": leave the optional lines out instead
    summary.append(...[
      h('div.diag-head', {}, h('span.effect-label', { text: 'Verdict' }), badge,
        h('span.effect-label', { text: r.effectsAdded.length > 1 ? 'Named effects' : 'Named effect' }),
        ...named.map((n, i) => h('span.effect-chip', {}, i ? '+ ' : '', h('strong.effect-name', { text: n }), n !== 'none' ? h('span.muted', { text: ` ${effectTitle(n, vocabulary.effects)}` }) : null))),
      h('p.verdict-text', { text: vd ? verdictText(vd, r) : 'This report carries no verdict and not enough to apply the rule.' }),
      vd && vd.status !== 'explained' && vd.worstTests.length ? h('p.muted', { text: `largest misfit: ${vd.worstTests.map((t) => `${t.name} (reduced χ² ${text(t.reducedChi2)}${typeof t.gap === 'number' ? `, gap ${percent(t.gap)}` : ''})`).join(', ')}` }) : null,
      h('p.gap-total', {}, `held-out gap `, h('strong', { text: percent(r.gapBefore) }), ' → ', h('strong', { text: percent(r.gapAfter) }),
        `, measurement noise alone ${percent(r.gapNoise)}`, typeof r.gapPreset === 'number' ? `, preset as given ${percent(r.gapPreset)}` : '',
        r.gapUnit ? h('span.muted', { text: ` (${r.gapUnit})` }) : null),
      h('p.muted', { text: `baseline: spring${r.baseline.length ? ` + ${r.baseline.join(' + ')}` : ' only'}${r.kind ? ` · measurement: ${r.kind}` : ''}` }),
    ].filter(Boolean));
  }

  function renderSteps() {
    clear(stepsEl);
    stepsEl.hidden = !report || report.steps.length === 0;
    if (!report) return;
    for (const s of report.steps) {
      const card = h('article.effect-card.diag-step', { dataset: { step: String(s.step), named: s.named } });
      const head = h('div.effect-head', {}, h('span.effect-label', { text: `Step ${s.step}` }),
        h('h3.effect-name', { text: s.named === 'none' ? 'nothing more named' : s.named }),
        s.named !== 'none' ? h('span.muted', { text: effectTitle(s.named, vocabulary.effects) }) : null);
      card.append(head, h('p.muted', { text: `model: ${s.model.length ? s.model.join(' + ') : DASH} · held-out gap ${percent(s.gapBefore)}${typeof s.gapAfter === 'number' ? ` → ${percent(s.gapAfter)}` : ''} · reduced χ² ${text(s.reducedChi2)}` }));
      if (s.parameters.length) {
        card.append(h('ul.param-list', {}, s.parameters.map((p) => h('li', { dataset: { key: p.key } }, h('code', { text: p.key }), ' ', h('span', { text: p.line }), p.note ? h('span.muted', { text: ` — ${p.note}` }) : null))));
      }
      if (s.evidence.length) card.append(h('ul.evidence', {}, s.evidence.map((x) => h('li', { text: x }))));
      if (s.named === 'none' && s.ranking.length) {
        const b = s.ranking[0];
        card.append(h('p.muted', { text: `best candidate ${b.name}: held-out gap ${percent(b.gap)}, χ² drop ${text(b.drop)} against a threshold of ${text(b.threshold)}${b.ownEvidence !== DASH && b.ownEvidence !== 'yes' ? `; own evidence ${b.ownEvidence}` : ''}` }));
      }
      if (s.rejected.length) card.append(h('p.muted', { text: `not considered: ${s.rejected.map((x) => `${x.name}${x.reason ? ` (${x.reason})` : ''}`).join('; ')}` }));
      stepsEl.append(card);
    }
    if (report.evidence.length && !report.steps.some((s) => s.evidence.length)) {
      stepsEl.append(h('ul.evidence', {}, report.evidence.map((x) => h('li', { text: x }))));
    }
  }

  function renderTables() {
    const rows = report ? report.ranking : [];
    rankingEl.hidden = rows.length === 0;
    ranking.render([
      { key: 'step', label: 'step' }, { key: 'name', label: 'candidate' }, { key: 'gap', label: 'held-out gap' },
      { key: 'reducedChi2', label: 'reduced χ²' }, { key: 'drop', label: 'χ² drop' }, { key: 'threshold', label: 'threshold' },
      { key: 'significant', label: 'significant' }, { key: 'ownEvidence', label: 'own evidence' },
    ], rows, { format: { step: (x) => String(x), name: (x, r) => (r.named ? `${x} ✓ named` : x), gap: (x) => percent(x), reducedChi2: (x) => text(x), drop: (x) => text(x), threshold: (x) => text(x) } });
    const n = report && report.nuisance;
    nuisanceEl.hidden = !n;
    nuisanceTable.render([
      { key: 'test', label: 'test' }, { key: 'offset', label: 'torque offset', unit: 'N·m' },
      { key: 'drift', label: 'torque drift', unit: 'N·m/s' }, { key: 'outliers', label: 'outliers removed' },
    ], n ? n.rows : [], { format: { offset: (x) => withUnit(x, ''), drift: (x) => withUnit(x, ''), outliers: (x) => (typeof x === 'number' ? String(x) : DASH) } });
    nuisanceNote.textContent = n ? n.angle : '';
  }

  function renderReport() {
    renderSummary();
    renderSteps();
    const tests = report ? report.tests : [];
    perTest.render(gapBarsFigure(tests, { unit: tests[0] && tests[0].unit }));
    if (report) renderTestChoices(report.comparisons.map((c) => [c.name, labels()[c.name] ? `${c.name} · ${labels()[c.name]}` : c.name]));
    renderRegions();
    renderOverlay();
    renderTables();
  }

  async function start() {
    v.box.clear();
    if (!o.dataset) { picker.field.classList.add('has-error'); picker.field.querySelector('.field-error').textContent = 'choose or upload the measured data first'; return; }
    picker.field.classList.remove('has-error'); picker.field.querySelector('.field-error').textContent = '';
    const kind = datasetKind();
    const body = diagnoseRequest({ dataset: o.dataset, kind, baseline: o.baseline, model: kind === 'order_tracks' ? (modelSel.input.value || o.model) : '' });
    try {
      const res = await job.run('diagnose', body);
      if (!res) { v.box.show('diagnosis cancelled', 'info'); return; }
      report = normalizeReport(res, { effects: vocabulary.effects });
      overlay.showNote('');
      v.ok();
      renderReport();
    } catch (err) {
      v.fail(err, 'Diagnosis (job kind "diagnose")');
    }
  }

  renderBaseline();
  renderModels();
  kindChanged();
  renderReport();
  const availability = () => { if (ctx.jobKindMissing('diagnose')) v.unavailable('Diagnosis (job kind "diagnose"); upload works and shows the measured data'); };
  let loaded = false;
  return {
    availability,
    activate() {
      if (!loaded) { loaded = true; loadVocabulary(); }
      picker.refresh().then(() => { kindChanged(); showMeasured(picker.current()); });
      availability();
    },
    modelChanged() {},
  };
}

/** The dataset's own curves before a diagnosis, in the report's comparison shape. */
function measuredCurves(columns, d) {
  const names = Object.keys(columns || {});
  const find = (re) => names.find((n) => re.test(n));
  if (d.kind === 'dynamic_stiffness') {
    const f = find(/^freq/i);
    const k = find(/k_dyn|stiff/i);
    const lag = find(/lag|phase/i);
    return f && k ? [{ name: d.name, measured: { frequency_Hz: columns[f], k_dyn_Nm_per_deg: columns[k], ...(lag ? { lag_deg: columns[lag] } : {}) } }] : [];
  }
  if (d.kind === 'order_tracks') {
    const s = find(/speed_rpm|rpm|speed/i);
    const a = find(/amplitude/i);
    return s && a ? [{ name: d.name, measured: { x: columns[s], y: columns[a] } }] : [];
  }
  return measuredTests(columns, d.units || {});
}

