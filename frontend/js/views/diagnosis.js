// Diagnosis (job kind `diagnose`): upload a measured CSV, see where the model disagrees per test and per
// loop region, the named effect with its evidence, and the gap before and after adding it, plotted.

import { JobRunner, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import { comparisonFigure, gapBarsFigure, normalizeDiagnosis } from '../figures/compare.js';
import { hysteresisFigure, measuredLoop } from '../figures/hysteresis.js';
import { formatNumber } from '../units.js';
import { DatasetPicker, scaffold } from './common.js';

export const DIAGNOSIS_OPTIONS = {
  dataset: { type: 'str', default: '' },
  test: { type: 'num', default: 0 },
};

export function mountDiagnosisView(root, ctx) {
  const v = scaffold(root, ctx, 'diagnosis', { title: 'Diagnosis', help: 'Where the model and the measurement disagree, which effect explains it, and how much of the gap it closes.' });
  const o = v.opts;
  const job = new JobRunner(ctx.api, { label: 'diagnosis' });
  const picker = new DatasetPicker(ctx, { label: 'measured data', selected: o.dataset, onSelect: (d) => { v.setOpt('dataset', d ? d.id : ''); showMeasured(d); } });
  picker.field.dataset.field = 'dataset';
  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Diagnose');
  v.controls.append(picker.el, h('div.field', {}, h('span.field-label', {}, ' '), runBtn));
  const effectCard = h('div.effect-card', { hidden: true, 'aria-live': 'polite' });
  const perTest = new PlotPanel({ title: 'Gap per test', exportName: () => exportName('diagnosis-tests', ctx.presetName(), '').replace(/\.$/, ''), height: 300 });
  const perRegion = new PlotPanel({ title: 'Gap per loop region', exportName: () => exportName('diagnosis-regions', ctx.presetName(), '').replace(/\.$/, ''), height: 300 });
  const testSel = selectField({ label: 'test', field: 'test', value: String(o.test), choices: [['0', '–']], onChange: (x) => { v.setOpt('test', Number(x)); renderRegions(); renderComparison(); } });
  const overlay = new PlotPanel({ title: 'Measured and model, before and after', exportName: () => exportName('diagnosis-overlay', ctx.presetName(), '').replace(/\.$/, ''), height: 380, cls: 'plot-diagnosis' });
  v.body.append(job.el, effectCard, overlay.el, h('div.plot-grid.two', {}, perTest.el, h('div', {}, testSel, perRegion.el)));
  let report = null;

  async function showMeasured(d) {
    if (report || !d) return;
    try {
      const r = await ctx.api.datasetData(d.id, { maxRows: 20000 });
      if (d.kind === 'torsion-rig') overlay.render(hysteresisFigure([], { measured: [{ name: d.name, ...measuredLoop(r.columns, d.units || {}) }] }));
      else {
        const cols = Object.keys(r.columns);
        overlay.render(comparisonFigure({ measured: { x: r.columns[cols[0]], y: r.columns[cols[1]] }, name: d.name }));
      }
      overlay.showNote(ctx.jobKindMissing('diagnose') ? 'Diagnosis is not available on this server yet; the measured data is shown alone.' : 'Run the diagnosis to compare with the model.', 'info');
    } catch (err) {
      overlay.showNote(`measured data ${d.name}: ${err.message}`, 'warn');
    }
  }

  function renderEffect() {
    clear(effectCard);
    const e = report && report.effect;
    effectCard.hidden = !e;
    if (!e) return;
    const params = Object.entries(e.parameters || {});
    effectCard.append(
      h('div.effect-head', {}, h('span.effect-label', { text: 'Named effect' }), h('h3.effect-name', { text: e.name }), e.confidence !== null ? h('span.badge', { text: `score ${formatNumber(e.confidence, 3)}` }) : null),
      e.description ? h('p', { text: e.description }) : null,
      e.evidence.length ? h('div', {}, h('strong', { text: 'Evidence' }), h('ul.evidence', {}, e.evidence.map((x) => h('li', { text: x })))) : null,
      params.length ? h('p.muted', { text: `fitted: ${params.map(([k, x]) => `${k} = ${typeof x === 'number' ? formatNumber(x, 4) : x}`).join(', ')}` }) : null,
      report.gapBefore !== undefined ? h('p.gap-total', {}, 'total gap ', h('strong', { text: formatNumber(report.gapBefore, 3) }), ' → ', h('strong', { text: formatNumber(report.gapAfter, 3) })) : null,
      report.alternatives.length ? h('p.muted', { text: `also considered: ${report.alternatives.map((a) => `${a.name}${a.score !== null ? ` (${formatNumber(a.score, 3)})` : ''}`).join(', ')}` }) : null,
    );
  }

  function renderRegions() {
    const t = report && report.tests[o.test];
    perRegion.render(gapBarsFigure(t ? t.regions : [], { unit: t && t.unit }));
  }

  function renderComparison() {
    if (!report) return;
    const c = report.comparisons[o.test] || report.comparisons[0];
    if (c) { overlay.showNote(''); overlay.render(comparisonFigure(c)); }
  }

  function renderReport() {
    renderEffect();
    const tests = report ? report.tests : [];
    perTest.render(gapBarsFigure(tests, { unit: tests[0] && tests[0].unit }));
    clear(testSel.input);
    tests.forEach((t, i) => testSel.input.append(h('option', { value: String(i), selected: i === o.test }, t.name)));
    if (o.test >= tests.length) v.setOpt('test', 0);
    renderRegions();
    renderComparison();
  }

  async function start() {
    v.box.clear();
    if (!o.dataset) { picker.field.classList.add('has-error'); picker.field.querySelector('.field-error').textContent = 'choose or upload the measured data first'; return; }
    picker.field.classList.remove('has-error'); picker.field.querySelector('.field-error').textContent = '';
    try {
      const res = await job.run('diagnose', { model: ctx.model(), dataset: o.dataset });
      if (!res) { v.box.show('diagnosis cancelled', 'info'); return; }
      report = normalizeDiagnosis(res);
      v.ok();
      renderReport();
    } catch (err) {
      v.fail(err, 'Diagnosis (job kind "diagnose")');
    }
  }

  renderReport();
  overlay.render(hysteresisFigure([]));
  const availability = () => { if (ctx.jobKindMissing('diagnose')) v.unavailable('Diagnosis (job kind "diagnose"); upload works and shows the measured data'); };
  return {
    availability,
    activate() {
      picker.refresh().then(() => showMeasured(picker.current()));
      availability();
    },
    modelChanged() {},
  };
}
