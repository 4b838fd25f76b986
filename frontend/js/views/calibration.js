// Calibration (job kind `calibration`): choose parameters (with bounds) and measured targets, run with a
// progress bar, then see before/after — parameter table, objective history, measured vs model overlays.

import { DataTable, JobRunner, numberField, PlotPanel } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import { calibrationCostFigure, comparisonFigure, normalizeCalibration, parameterChangeRows } from '../figures/compare.js';
import { formatNumber } from '../units.js';
import { DatasetPicker, scaffold } from './common.js';

export const CALIBRATION_OPTIONS = {
  params: { type: 'strs', default: [] },
  dataset: { type: 'str', default: '' },
  iterations: { type: 'num', default: 40 },
};

export function calibrationRequest(model, preset, o) {
  const meta = (n) => preset.parameters.find((p) => p.name === n);
  return {
    model,
    parameters: o.params.filter(meta).map((n) => ({ name: n, low: meta(n).low, high: meta(n).high })),
    targets: o.dataset ? [{ dataset: o.dataset }] : [],
    max_iterations: o.iterations,
  };
}

export function mountCalibrationView(root, ctx) {
  const v = scaffold(root, ctx, 'calibration', { title: 'Calibration', help: 'Identify the chosen parameters from measured data within their plausible ranges; the result can be applied to the model.' });
  const o = v.opts;
  const job = new JobRunner(ctx.api, { label: 'calibration' });
  const chooser = h('div.param-chooser.field', { dataset: { field: 'parameters' } }, h('span.field-label', { text: 'parameters to identify' }), h('div.chooser-list'), h('div.field-error'));
  const picker = new DatasetPicker(ctx, { label: 'target: measured data', selected: o.dataset, onSelect: (d) => v.setOpt('dataset', d ? d.id : '') });
  picker.field.dataset.field = 'targets';
  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run calibration');
  const applyBtn = h('button.btn', { type: 'button', disabled: true, onclick: () => apply() }, 'Apply calibrated values to the model');
  v.controls.append(chooser, picker.el,
    numberField({ label: 'max iterations', field: 'max_iterations', value: o.iterations, min: 1, max: 1000, step: 1, onChange: (x) => v.setOpt('iterations', x) }),
    h('div.field', {}, h('span.field-label', {}, ' '), h('div.btn-row', {}, runBtn, applyBtn)));
  const table = new DataTable({ caption: 'Parameters before → after', exportName: () => exportName('calibration', ctx.presetName(), '').replace(/\.$/, '') });
  const cost = new PlotPanel({ title: 'Objective', exportName: () => exportName('calibration-objective', ctx.presetName(), '').replace(/\.$/, ''), height: 300 });
  const compareBox = h('div.plot-grid.two');
  const costText = h('div.stats');
  v.body.append(job.el, h('div.plot-grid.two', {}, table.el, h('div', {}, cost.el, costText)), compareBox);
  let result = null;

  function renderChooser() {
    const list = chooser.querySelector('.chooser-list');
    clear(list);
    const p = ctx.preset();
    if (!p) return;
    for (const q of p.parameters) {
      const cb = h('input', { type: 'checkbox', value: q.name, checked: o.params.includes(q.name), dataset: { param: q.name } });
      cb.addEventListener('change', () => v.setOpt('params', cb.checked ? [...o.params, q.name] : o.params.filter((n) => n !== q.name)));
      list.append(h('label.check', { title: q.description }, cb, ` ${q.name} `, h('span.muted', { text: `${formatNumber(q.low, 3)}…${formatNumber(q.high, 3)} ${q.unit}` }), q.assumed ? h('span.badge.badge-assumed', { text: 'assumed' }) : null));
    }
  }

  function renderResult() {
    if (!result) { table.render([], []); cost.render(calibrationCostFigure([])); return; }
    table.render([
      { key: 'name', label: 'parameter' }, { key: 'unit', label: 'unit' }, { key: 'before', label: 'before' }, { key: 'after', label: 'after' }, { key: 'change_pct', label: 'change', unit: '%' },
    ], parameterChangeRows(result.parameters));
    cost.render(calibrationCostFigure(result.history));
    costText.textContent = result.costBefore !== undefined ? `objective ${formatNumber(result.costBefore, 4)} → ${formatNumber(result.costAfter, 4)}` : '';
    clear(compareBox);
    result.comparisons.slice(0, 4).forEach((c, i) => {
      const p = new PlotPanel({ title: c.name || `target ${i + 1}`, exportName: () => exportName(`calibration-fit-${i + 1}`, ctx.presetName(), '').replace(/\.$/, ''), height: 340 });
      compareBox.append(p.el);
      p.render(comparisonFigure(c));
    });
    applyBtn.disabled = result.parameters.length === 0;
  }

  async function start() {
    v.box.clear();
    const p = ctx.preset();
    if (!o.params.length) { chooser.classList.add('has-error'); chooser.querySelector('.field-error').textContent = 'choose at least one parameter'; return; }
    chooser.classList.remove('has-error'); chooser.querySelector('.field-error').textContent = '';
    try {
      const res = await job.run('calibration', calibrationRequest(ctx.model(), p, o));
      if (!res) { v.box.show('calibration cancelled', 'info'); return; }
      result = normalizeCalibration(res, p.parameters);
      v.ok();
      renderResult();
    } catch (err) {
      v.fail(err, 'Calibration (job kind "calibration")');
    }
  }

  function apply() {
    if (!result) return;
    for (const q of result.parameters) if (typeof q.after === 'number') ctx.setParameter(q.name, q.after);
    ctx.modelPanel.sync();
  }

  renderResult();
  const availability = () => { if (ctx.jobKindMissing('calibration')) v.unavailable('Calibration (job kind "calibration")'); };
  return {
    availability,
    activate() {
      renderChooser();
      picker.refresh();
      availability();
    },
    modelChanged(active, presetChanged) { if (presetChanged) { v.setOpt('params', []); result = null; renderResult(); } if (active) renderChooser(); },
  };
}
