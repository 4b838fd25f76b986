// Model view: the preset's source, description and every parameter with its metadata (value, unit,
// range, source, assumed) — the sliders themselves live in the model panel beside every view.

import { DataTable } from '../components.js';
import { clear, h } from '../dom.js';
import { formatNumber } from '../units.js';
import { scaffold } from './common.js';

export const MODEL_OPTIONS = {};

export function mountOverviewView(root, ctx) {
  const v = scaffold(root, ctx, 'model', { title: 'Model' });
  const info = h('div.model-info');
  const table = new DataTable({ caption: 'Parameters (current value against the preset)', exportName: () => `dmflab-parameters-${ctx.presetName()}` });
  v.body.append(info, table.el);

  function render() {
    const p = ctx.preset();
    clear(info);
    if (!p) return;
    const rig = p.rig ? `torsion rig: ${p.rig.driven} driven, ${p.rig.held} held` : '';
    info.append(
      h('h3.model-title', { text: p.title || p.name }),
      h('p.model-source', {}, h('strong', { text: 'Source: ' }), p.source || '–'),
      rig ? h('p.muted', { text: rig }) : null,
      h('details.model-desc', {}, h('summary', { text: 'Description' }), h('pre.model-description', { text: p.description || '' })),
      p.signals && p.signals.length ? h('p.muted', { text: `main signals: ${p.signals.join(', ')}` }) : null,
    );
    const cols = [
      { key: 'name', label: 'parameter' }, { key: 'value', label: 'value' }, { key: 'preset', label: 'preset' }, { key: 'unit', label: 'unit' },
      { key: 'range', label: 'range' }, { key: 'group', label: 'group' }, { key: 'source', label: 'source' }, { key: 'description', label: 'description' },
    ];
    const rows = p.parameters.map((q) => ({
      name: q.name, value: ctx.value(q.name), preset: q.value, unit: q.unit, range: `${formatNumber(q.low, 3)} … ${formatNumber(q.high, 3)}`,
      group: q.group, source: q.assumed && !/^assumed/i.test(q.source) ? `assumed — ${q.source}` : q.source, description: q.description,
    }));
    table.render(cols, rows, { format: { value: (x, r) => (x !== r.preset ? `${formatNumber(x, 5)} *` : formatNumber(x, 5)), preset: (x) => formatNumber(x, 5) } });
  }
  return { activate: render, modelChanged(active) { if (active) render(); } };
}
