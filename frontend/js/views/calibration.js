// Calibration (job kind `calibration`): choose parameters (with bounds) and measured targets, run with a
// progress bar, then see before/after — parameter table, objective history, measured vs model overlays.

import { DataTable, JobRunner, numberField, PlotPanel } from '../components.js';
import { exportName } from '../csv.js';
import { clear, h } from '../dom.js';
import { calibrationCostFigure, comparisonFigure, normalizeCalibration, parameterChangeRows } from '../figures/compare.js';
import { formatNumber } from '../units.js';
import { DatasetPicker, reattachRunning, scaffold } from './common.js';

export const CALIBRATION_OPTIONS = {
  params: { type: 'strs', default: [] },
  targets: { type: 'strs', default: [] },
  iterations: { type: 'num', default: 40 },
};

export function calibrationRequest(model, preset, o) {
  const meta = (n) => preset.parameters.find((p) => p.name === n);
  return {
    model,
    parameters: o.params.filter(meta).map((n) => ({ name: n, low: meta(n).low, high: meta(n).high })),
    targets: o.targets.map((id) => ({ dataset: id })),
    max_iterations: o.iterations,
  };
}

export function mountCalibrationView(root, ctx) {
  const v = scaffold(root, ctx, 'calibration', { title: 'Calibration', help: 'Identify the chosen parameters from measured data within their plausible ranges; the result can be applied to the model.' });
  const o = v.opts;
  const job = new JobRunner(ctx.api, { label: 'calibration' });
  const chooser = h('div.param-chooser.field', { dataset: { field: 'parameters' } }, h('span.field-label', { text: 'parameters to identify' }), h('div.chooser-list'), h('div.field-error'));
  const picker = new DatasetPicker(ctx, { label: 'measured data', onSelect: () => {} });
  const targetList = h('div.chips');
  const addTarget = h('button.btn.btn-small', { type: 'button', onclick: () => {
    const d = picker.current();
    if (d && !o.targets.includes(d.id)) { v.setOpt('targets', [...o.targets, d.id]); renderTargets(); }
  } }, 'Add as target');
  const targetsField = h('div.field', { dataset: { field: 'targets' } }, h('span.field-label', { text: 'targets (measured tests to fit)' }), targetList, h('div.field-error'));
  picker.el.append(h('div.field', {}, h('span.field-label', {}, ' '), addTarget));
  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run calibration');
  const applyBtn = h('button.btn', { type: 'button', disabled: true, onclick: () => apply() }, 'Apply calibrated values to the model');
  v.controls.append(chooser, picker.el, targetsField,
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

  function renderTargets() {
    clear(targetList);
    if (o.targets.length === 0) targetList.append(h('span.muted', { text: 'none yet: choose or upload a dataset, then "Add as target"' }));
    for (const id of o.targets) {
      const d = picker.datasets.find((x) => x.id === id);
      const name = d ? `${d.name} (${d.kind})` : id;
      targetList.append(h('span.chip', {}, name, h('button.btn-icon', { type: 'button', 'aria-label': `remove target ${name}`, onclick: () => { v.setOpt('targets', o.targets.filter((x) => x !== id)); renderTargets(); } }, '×')));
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
    if (!o.targets.length) { targetsField.classList.add('has-error'); targetsField.querySelector('.field-error').textContent = 'add at least one measured test as a target'; return; }
    targetsField.classList.remove('has-error'); targetsField.querySelector('.field-error').textContent = '';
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
  let reattachTried = false;
  const availability = () => { if (ctx.jobKindMissing('calibration')) v.unavailable('Calibration (job kind "calibration")'); };
  return {
    availability,
    activate() {
      renderChooser();
      picker.refresh().then(renderTargets);
      availability();
      // the starting values of the identified parameters are the panel's: every parameter is used
      v.setOperatingPoint(o.params.length ? `Identifies ${o.params.join(', ')} from the panel's values as the start; every other parameter from the panel.` : '');
      if (!reattachTried && o.params.length && o.targets.length) { reattachTried = true; reattachRunning(ctx, 'calibration', calibrationRequest(ctx.model(), ctx.preset(), o), start); }
    },
    modelChanged(active, presetChanged) { if (presetChanged) { v.setOpt('params', []); result = null; renderResult(); } if (active) renderChooser(); },
  };
}
