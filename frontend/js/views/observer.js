// Torque observer (job kind `observer`): on a simulated engine launch, the observer's estimates of the
// engine and clutch torques from the flywheel speeds (001 eqs 18) against the simulated truth.

import { DataTable, JobRunner, numberField, PlotPanel } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { normalizeObserver, observerFigure, rmsError } from '../figures/compare.js';
import { formatNumber } from '../units.js';
import { appliedLoadParameters, reattachRunning, scaffold, speedsText } from './common.js';

export const OBSERVER_OPTIONS = {
  from: { type: 'num', default: 900 },
  to: { type: 'num', default: 4500 },
  duration: { type: 'num', default: 4 },
  torque: { type: 'num', default: 150 },
};

/** Request body of an observer job: an engine launch from `from` to `to` rpm (engineering units). */
export function observerRequest(model, o) {
  return { model, from_rpm: o.from, to_rpm: o.to, duration_s: o.duration, engine_torque_Nm: o.torque };
}

export function mountObserverView(root, ctx) {
  const v = scaffold(root, ctx, 'observer', { title: 'Torque observer', help: 'An engine launch of the model, observed from the primary and secondary speeds: estimated engine and clutch torque against the simulated truth.' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Observer estimate against truth', exportName: () => exportName('observer', ctx.presetName(), '').replace(/\.$/, ''), height: 460 });
  const table = new DataTable({ caption: 'Clutch-torque error by speed band', exportName: () => exportName('observer-error', ctx.presetName(), '').replace(/\.$/, '') });
  const job = new JobRunner(ctx.api, { label: 'observer' });
  const summary = h('div.stats', { 'aria-live': 'polite' });
  const set = (k) => (x) => { v.setOpt(k, x); operatingPoint(); };
  // launch_demo (analyses/observer.py) replaces the model's torques, prescribed motions and speed by the
  // launch: the speed ramp from/to, the engine torque with its 2nd order and the clutch load
  const operatingPoint = () => v.setOperatingPoint(`Engine launch ${speedsText([o.from, o.to]).replace(', ', ' → ')} in ${formatNumber(o.duration, 3)} s at ${formatNumber(o.torque, 4)} N·m mean engine torque (this view's): the panel's speed, applied torques and engine parameters are not used — the launch replaces them.`);
  operatingPoint();
  v.controls.append(
    numberField({ label: 'launch from', unit: 'rpm', field: 'from_rpm', value: o.from, min: 0, onChange: set('from') }),
    numberField({ label: 'to', unit: 'rpm', field: 'to_rpm', value: o.to, min: 1, onChange: set('to') }),
    numberField({ label: 'duration', unit: 's', field: 'duration_s', value: o.duration, min: 0.01, onChange: set('duration') }),
    numberField({ label: 'engine torque', unit: 'N·m', field: 'engine_torque_Nm', value: o.torque, onChange: set('torque') }),
    h('div.field', {}, h('span.field-label', {}, ' '), h('button.btn.btn-primary', { type: 'button', onclick: () => start() }, 'Run observer')),
  );
  v.body.append(job.el, plot.el, summary, table.el);

  async function start() {
    v.box.clear();
    try {
      const res = await job.run('observer', observerRequest(ctx.model(), o));
      if (!res) { v.box.show('observer run cancelled', 'info'); return; }
      const obs = normalizeObserver(res);
      v.ok();
      plot.render(observerFigure(obs));
      const rms = obs.rms ?? rmsError(obs);
      summary.textContent = rms === null ? '' : `RMS error of the ${obs.label}: ${formatNumber(rms, 3)} N·m`;
      table.render([{ key: 'from_rpm', label: 'from', unit: 'rpm' }, { key: 'to_rpm', label: 'to', unit: 'rpm' }, { key: 'rms_Nm', label: 'RMS error', unit: 'N·m' }, { key: 'relative', label: 'relative', unit: '–' }], obs.bySpeed);
    } catch (err) {
      v.fail(err, 'The torque observer (job kind "observer")');
    }
  }
  plot.render(observerFigure(null));
  const availability = () => { if (ctx.jobKindMissing('observer')) v.unavailable('The torque observer (job kind "observer")'); };
  let reattachTried = false;
  return {
    availability,
    activate() {
      availability();
      operatingPoint();
      // after a reload: a launch of this case still running on the server is followed again
      if (!reattachTried) { reattachTried = true; reattachRunning(ctx, 'observer', observerRequest(ctx.model(), o), start); }
    },
    modelChanged() {},
    ignores: () => appliedLoadParameters(ctx),
  };
}
