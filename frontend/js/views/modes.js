// Mode shapes (POST /api/modes): natural frequencies and shapes of the linearised model at a speed,
// recomputed as the sliders move.

import { isAbort } from '../api.js';
import { DataTable, numberField, PlotPanel, selectField } from '../components.js';
import { exportName } from '../csv.js';
import { h } from '../dom.js';
import { MODE_COLUMNS, modeRows, modeShapeFigure, normalizeModes } from '../figures/modes.js';
import { debouncedCompute, scaffold } from './common.js';

export const MODE_OPTIONS = {
  speed: { type: 'num', default: 2000 },
  rigid: { type: 'bool', default: false },
};

export function mountModesView(root, ctx) {
  const v = scaffold(root, ctx, 'modes', { title: 'Mode shapes', help: 'Linearised torsional modes about the operating point (contacts open, friction stuck or sliding as at that point).' });
  const o = v.opts;
  const plot = new PlotPanel({ title: 'Mode shapes', exportName: () => exportName('modes', ctx.presetName(), '').replace(/\.$/, ''), height: 400 });
  const table = new DataTable({ caption: 'Natural frequencies', exportName: () => exportName('modes-table', ctx.presetName(), '').replace(/\.$/, '') });
  let modes = { nodes: [], modes: [] };
  let stale = true;
  v.controls.append(
    numberField({ label: 'speed', unit: 'rpm', field: 'speed_rpm', value: o.speed, min: 0, onChange: (x) => { v.setOpt('speed', x); run(); run.flush(); } }),
    selectField({ label: 'rigid-body mode', field: 'rigid', value: o.rigid ? '1' : '0', choices: [['0', 'hidden'], ['1', 'shown']], onChange: (x) => { v.setOpt('rigid', x === '1'); draw(); } }),
  );
  v.body.append(h('div.plot-grid.two', {}, plot.el, table.el));

  function draw() {
    plot.render(modeShapeFigure(modes, { showRigid: o.rigid }));
    table.render(MODE_COLUMNS, modeRows(modes));
  }

  async function compute() {
    plot.setBusy(true);
    try {
      const body = { model: ctx.model(), speed_rpm: o.speed };
      const res = await v.slot.run((signal) => ctx.api.modes(body, { signal }));
      modes = normalizeModes(res);
      stale = false;
      v.ok();
      draw();
      plot.setBusy(false);
    } catch (err) {
      if (isAbort(err)) return;
      plot.setBusy(false);
      if (v.fail(err, 'Mode shapes (POST /api/modes)')) stale = false;
    }
  }
  const run = debouncedCompute(compute);
  draw();
  return {
    activate() { if (stale) { run(); run.flush(); } },
    modelChanged(active) { stale = true; if (active) run(); },
  };
}
