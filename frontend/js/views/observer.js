// Torque observer (job kind `observer`): the observer's estimate of the transmitted torque from the
// speed signals against the simulated truth.

import { JobRunner, numberField, optionField, PlotPanel } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { normalizeObserver, observerFigure, rmsError } from '../figures/compare.js';
import { formatNumber } from '../units.js';
import { scaffold } from './common.js';

export const OBSERVER_OPTIONS = {
  duration: { type: 'num', default: 1 },
  noise: { type: 'num', default: 0 },
  torque: { type: 'str', default: '' },
};

export function observerRequest(model, o) {
  const body = { model, duration_s: o.duration, speed_noise_rpm: o.noise };
  if (o.torque) body.torque_signal = o.torque;
  return body;
}

export function mountObserverView(root, ctx) {
  const v = scaffold(root, ctx, 'observer', { title: 'Torque observer', help: 'Estimate of the torque through the DMF from the two flywheel speeds, compared with the simulated truth.' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Observer estimate against truth', exportName: () => exportName('observer', ctx.presetName(), '').replace(/\.$/, ''), height: 460 });
  const job = new JobRunner(ctx.api, { label: 'observer' });
  const summary = h('div.stats', { 'aria-live': 'polite' });
  const set = (k) => (x) => v.setOpt(k, x);
  v.controls.append(
    numberField({ label: 'duration', unit: 's', field: 'duration_s', value: o.duration, min: 0.01, onChange: set('duration') }),
    numberField({ label: 'speed noise (1σ)', unit: 'rpm', field: 'speed_noise_rpm', value: o.noise, min: 0, onChange: set('noise') }),
    optionField({ label: 'true torque signal', field: 'torque_signal', value: o.torque, help: 'optional, e.g. S6.torque', onChange: set('torque') }),
    h('div.field', {}, h('span.field-label', {}, ' '), h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run observer')),
  );
  v.body.append(job.el, plot.el, summary);

  async function start() {
    v.box.clear();
    try {
      const res = await job.run('observer', observerRequest(ctx.model(), o));
      if (!res) { v.box.show('observer run cancelled', 'info'); return; }
      const obs = normalizeObserver(res);
      v.ok();
      plot.render(observerFigure(obs));
      const rms = obs.rms ?? rmsError(obs);
      summary.textContent = rms === null ? '' : `RMS error ${formatNumber(rms, 3)} N·m`;
    } catch (err) {
      v.fail(err, 'The torque observer (job kind "observer")');
    }
  }
  plot.render(observerFigure(null));
  const availability = () => { if (ctx.jobKindMissing('observer')) v.unavailable('The torque observer (job kind "observer")'); };
  return {
    availability,
    activate: availability,
    modelChanged() {},
  };
}
