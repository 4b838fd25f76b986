// Hysteresis view: torsion-rig loops for several speeds and amplitudes, recomputed as the sliders move,
// with loop metrics and measured loops overlaid.

import { DataTable, numberField, numberListField, PlotPanel } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import {
  ENERGY_COLUMNS, energyBalanceRows, hysteresisFigure, hysteresisRequest, loopMetricsRows, METRIC_COLUMNS,
} from '../figures/hysteresis.js';
import { measuredLoopOf } from '../datasetPicker.js';
import { DatasetPicker, debouncedCompute, parametersIn, scaffold, speedsText } from './common.js';

export const HYSTERESIS_OPTIONS = {
  speeds: { type: 'nums', default: [0, 2000] },
  amplitudes: { type: 'nums', default: [40] },
  frequency: { type: 'num', default: 0.5 },
  pretwist: { type: 'num', default: 0 },
  samples: { type: 'num', default: 360 },
  dataset: { type: 'str', default: '' },
  test: { type: 'str', default: '' },
  // the energy balance per element group costs one more integrated period per loop: asked for only
  // while its table is shown
  energy: { type: 'bool', default: false },
};

export function mountHysteresisView(root, ctx) {
  const v = scaffold(root, ctx, 'hysteresis', {
    title: 'Hysteresis loops',
    help: 'Torsion rig: one side driven sinusoidally, the other held; steady-state torque against twist. Loops for every speed × amplitude (at most 12).',
  });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Torque–twist loops', exportName: () => exportName('hysteresis', ctx.presetName(), ''), height: 430, cls: 'plot-hysteresis' });
  const table = new DataTable({ caption: 'Loop metrics', exportName: () => `${exportName('hysteresis-metrics', ctx.presetName(), '')}`.replace(/\.$/, '') });
  const energyTable = new DataTable({ caption: 'Energy per period: drive work and where it is dissipated', exportName: () => `${exportName('hysteresis-energy', ctx.presetName(), '')}`.replace(/\.$/, '') });
  let loops = [];
  let measured = [];
  let stale = true;
  // per preset, the parameters the server found cannot change a rig loop (the inertias of the driven
  // and held nodes, whose motions are prescribed: HysteresisResponse.unused_parameters)
  const unusedByPreset = new Map();
  // answers by request: moving a slider back to a value already seen redraws without asking the server
  const cache = new Map();
  const CACHE_SIZE = 48;

  const changed = (key) => (val) => { v.setOpt(key, val); run(); run.flush(); };
  v.controls.append(
    numberListField({ label: 'speeds', unit: 'rpm', field: 'speeds_rpm', value: o.speeds, max: 12, help: 'comma-separated', onChange: changed('speeds') }),
    numberListField({ label: 'amplitudes', unit: '°', field: 'amplitudes_deg', value: o.amplitudes, max: 12, onChange: changed('amplitudes') }),
    numberField({ label: 'frequency', unit: 'Hz', field: 'frequency_Hz', value: o.frequency, min: 0.001, onChange: changed('frequency') }),
    numberField({ label: 'pretwist', unit: '°', field: 'pretwist_deg', value: o.pretwist, onChange: changed('pretwist') }),
    numberField({ label: 'samples per loop', field: 'samples', value: o.samples, min: 32, max: 4096, step: 1, onChange: changed('samples') }),
  );
  // the angle and torque roles mapped at upload, of the chosen test: twist vs torque in °/N·m (the axes'
  // units; the units switch converts the plot)
  const picker = new DatasetPicker(ctx, {
    kinds: ['torsion_rig'], label: 'measured loops (overlay)', selected: o.dataset, test: o.test,
    onSelect: (d) => v.setOpt('dataset', d ? d.id : ''),
    onTest: (t) => v.setOpt('test', t),
    onData: (c) => showMeasured(c),
  });
  v.controls.append(picker.el);
  const energyBox = h('input', { type: 'checkbox', checked: Boolean(o.energy), dataset: { field: 'energy_balance' } });
  energyBox.addEventListener('change', () => { v.setOpt('energy', energyBox.checked); showEnergy(); run(); run.flush(); });
  v.controls.append(h('div.field', { dataset: { field: 'energy_balance' } }, h('span.field-label', { text: 'energy balance' }),
    h('label.check', {}, energyBox, ' per element group (one more period per loop)')));
  v.body.append(h('div.plot-grid', {}, plot.el), table.el, energyTable.el);
  function showEnergy() { energyTable.el.hidden = !o.energy; if (!o.energy) energyTable.render(ENERGY_COLUMNS, []); }
  showEnergy();

  function tables() {
    table.render(METRIC_COLUMNS, loopMetricsRows(loops));
    // a hidden table is not built on every move (the loops then carry no balance anyway)
    if (o.energy) energyTable.render(ENERGY_COLUMNS, energyBalanceRows(loops));
  }

  function draw() {
    plot.render(hysteresisFigure(loops, { measured }));
    tables();
  }

  function showMeasured(c) {
    measured = [];
    if (c) {
      try {
        measured = [{ name: c.name, ...measuredLoopOf(c.dataset, c.data) }];
        v.box.clear();
      } catch (err) {
        v.box.show(`measured data ${c.dataset.name}: ${err.message}`);
      }
    }
    draw();
  }

  const operatingPoint = () => {
    const pinned = [...(unusedByPreset.get(ctx.presetName()) || [])];
    const inertias = pinned.length ? ` Nor are ${pinned.join(', ')}: the inertias of the driven and held sides, whose motion the rig imposes.` : '';
    v.setOperatingPoint(`Torsion rig at ${speedsText(o.speeds)} (this view's speeds): the panel's speed, applied torques and engine parameters are not used — the rig replaces them.${inertias}`);
  };
  operatingPoint();

  async function compute() {
    operatingPoint();
    const pairs = o.speeds.length * o.amplitudes.length;
    if (pairs > 12) { v.box.show(`${pairs} loops requested: at most 12 (speeds × amplitudes)`); return; }
    plot.setBusy(true);
    const t0 = performance.now();
    try {
      const body = hysteresisRequest(ctx.model(), o);
      const key = JSON.stringify(body);
      const onProgress = (p, m) => plot.showNote(`${Math.round((p || 0) * 100)} %${m ? ` — ${m}` : ''}`, 'info');
      const res = await v.slot.run((signal) => (cache.has(key) ? Promise.resolve(cache.get(key)) : ctx.api.hysteresis(body, { signal, onProgress })));
      cache.delete(key);
      cache.set(key, res);
      if (cache.size > CACHE_SIZE) cache.delete(cache.keys().next().value);
      loops = res.loops || [];
      stale = false;
      learnUnused(body.model.preset, res.unused_parameters);
      v.ok();
      await plot.render(hysteresisFigure(loops, { measured }));
      tables();
      ctx.timing('hysteresis', performance.now() - t0);
      plot.setBusy(false);
    } catch (err) {
      if (err && (err.name === 'AbortError' || err.name === 'Superseded')) return; // a newer request owns the busy state
      plot.setBusy(false);
      plot.showNote('');
      v.fail(err, 'Hysteresis loops');
    }
  }
  const run = debouncedCompute(compute);

  function learnUnused(preset, names) {
    if (!Array.isArray(names)) return;
    const before = [...(unusedByPreset.get(preset) || [])].join();
    unusedByPreset.set(preset, new Set(names));
    if (names.join() === before) return;
    operatingPoint();
    if (ctx.refreshRelevance) ctx.refreshRelevance();
    else if (ctx.modelPanel && ctx.modelPanel.markIgnored && !root.hidden) ctx.modelPanel.markIgnored(ignores(), 'Hysteresis');
  }
  function ignores() {
    const out = parametersIn(ctx, ['excitation', 'engine']);
    for (const n of unusedByPreset.get(ctx.presetName()) || []) out.add(n);
    return out;
  }

  draw();
  return {
    activate() { picker.refresh().then(() => { if (o.dataset && !picker.chosen()) picker.load(); }); if (stale) { run(); run.flush(); } },
    modelChanged(active) { stale = true; if (active) run(); },
    ignores,
    flush() { run.flush(); },
  };
}
