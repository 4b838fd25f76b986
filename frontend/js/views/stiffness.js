// Dynamic stiffness and lag angle against frequency for several amplitudes and pretwists (job kind
// `dynamic-stiffness`): a sweep of steady-state rig loops, run as a job with progress and cancel.

import { JobRunner, numberField, numberListField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { frequencyGrid, normalizeStiffness, stiffnessFigure } from '../figures/stiffness.js';
import { DatasetPicker, scaffold } from './common.js';
import { measuredStiffness } from '../datasetPicker.js';

export const STIFFNESS_OPTIONS = {
  amplitudes: { type: 'nums', default: [5, 20, 40] },
  pretwists: { type: 'nums', default: [0] },
  fmin: { type: 'num', default: 0.5 },
  fmax: { type: 'num', default: 20 },
  points: { type: 'num', default: 10 },
  log: { type: 'bool', default: true },
  speed: { type: 'num', default: 0 },
  dataset: { type: 'str', default: '' },
  test: { type: 'str', default: '' },
};

/** Request body of a dynamic-stiffness job (all engineering units). */
export function stiffnessRequest(model, o) {
  return {
    model, amplitudes_deg: o.amplitudes, pretwists_deg: o.pretwists,
    frequencies_Hz: frequencyGrid(o.fmin, o.fmax, o.points, o.log), speed_rpm: o.speed,
  };
}

export function mountStiffnessView(root, ctx) {
  const v = scaffold(root, ctx, 'stiffness', { title: 'Dynamic stiffness & lag angle', help: 'Rig sweep: for each amplitude and pretwist, steady loops at each frequency; k_dyn = |k_T|·cos ψ (002 eq 26).' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'k_dyn and lag ψ against frequency', exportName: () => exportName('stiffness', ctx.presetName(), '').replace(/\.$/, ''), height: 480 });
  const job = new JobRunner(ctx.api, { label: 'stiffness sweep' });
  let curves = [];
  let measured = [];
  let resultFor = null;
  const outdated = h('div.message.message-info', { hidden: true }, 'The model changed since this sweep: run it again to update.');
  const set = (k) => (x) => v.setOpt(k, x);
  const runBtn = h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run sweep');
  v.controls.append(
    numberListField({ label: 'amplitudes', unit: '°', field: 'amplitudes_deg', value: o.amplitudes, max: 8, onChange: set('amplitudes') }),
    numberListField({ label: 'pretwists', unit: '°', field: 'pretwists_deg', value: o.pretwists, max: 8, onChange: set('pretwists') }),
    numberField({ label: 'from', unit: 'Hz', field: 'fmin', value: o.fmin, min: 0.001, onChange: set('fmin') }),
    numberField({ label: 'to', unit: 'Hz', field: 'fmax', value: o.fmax, min: 0.001, onChange: set('fmax') }),
    numberField({ label: 'frequencies', field: 'frequencies_Hz', value: o.points, min: 2, max: 60, step: 1, onChange: set('points') }),
    selectField({ label: 'spacing', field: 'log', value: o.log ? '1' : '0', choices: [['1', 'logarithmic'], ['0', 'linear']], onChange: (x) => { v.setOpt('log', x === '1'); draw(); } }),
    numberField({ label: 'speed', unit: 'rpm', field: 'speed_rpm', value: o.speed, min: 0, onChange: set('speed') }),
    h('div.field', {}, h('span.field-label', {}, ' '), runBtn),
  );
  // measured k_dyn / lag: a dynamic_stiffness dataset's columns, or one torsion-rig loop per test (each
  // at its own frequency) reduced to k_dyn and ψ by the first harmonics (datasetPicker.js measuredStiffness);
  // the whole dataset is used (its tests are its frequencies), so no per-test choice here
  const measuredNote = h('p.muted.measured-note', { hidden: true, 'aria-live': 'polite' });
  const picker = new DatasetPicker(ctx, { kinds: ['dynamic_stiffness', 'torsion_rig'], defaultKind: 'dynamic_stiffness', label: 'measured stiffness (overlay)', selected: o.dataset,
    onSelect: (d) => v.setOpt('dataset', d ? d.id : ''), onData: (c) => showMeasured(c) });
  picker.testField.classList.add('is-whole-dataset');
  v.controls.append(picker.el);
  v.body.append(job.el, outdated, measuredNote, plot.el);

  function draw() { plot.render(stiffnessFigure(curves, { measured, logFrequency: o.log })); }

  function showMeasured(c) {
    measured = [];
    measuredNote.hidden = true;
    picker.testField.hidden = true;
    if (c) {
      try {
        const m = measuredStiffness(c.dataset, c.allData);
        measured = [{ name: c.dataset.name, ...m }];
        measuredNote.textContent = m.source === 'loops'
          ? `measured: ${c.dataset.name} — k_dyn and ψ computed here from ${m.frequency_Hz.length} measured loop${m.frequency_Hz.length > 1 ? 's' : ''} (one per ${c.testColumn || 'dataset'}), first harmonics of torque and twist`
          : `measured: ${c.dataset.name} — k_dyn${m.lag_deg ? ' and lag' : ''} as given in the dataset's columns`;
        measuredNote.hidden = false;
      } catch (err) { v.box.show(`measured data ${c.dataset.name}: ${err.message}`); }
    }
    draw();
  }

  async function start() {
    v.box.clear();
    outdated.hidden = true;
    const key = JSON.stringify(ctx.model());
    try {
      const res = await job.run('dynamic-stiffness', stiffnessRequest(ctx.model(), o));
      if (res) { curves = normalizeStiffness(res); resultFor = key; v.ok(); draw(); } else v.box.show('sweep cancelled', 'info');
    } catch (err) {
      v.fail(err, 'Dynamic stiffness sweeps (job kind "dynamic-stiffness")');
    }
  }

  draw();
  const availability = () => { if (ctx.jobKindMissing('dynamic-stiffness')) v.unavailable('Dynamic stiffness sweeps (job kind "dynamic-stiffness")'); };
  return {
    availability,
    activate() {
      picker.refresh().then(() => { if (o.dataset && !picker.chosen()) picker.load(); });
      availability();
    },
    modelChanged() { outdated.hidden = !(resultFor && resultFor !== JSON.stringify(ctx.model())); },
  };
}
