// Gallery figures: the examples' JSON (examples/paper_NNN.py, copied to frontend/gallery/ by
// examples/gallery_table.py --dashboard) to plotly figures, and the reference table's rows to table rows.
// Pure: data in, {data, layout} out.

import { baseLayout, color } from './common.js';

const DASH = { line: 'solid', dashed: 'dash', dotted: 'dot', markers: 'solid', 'line+markers': 'solid' };
const MODE = { line: 'lines', dashed: 'lines', dotted: 'lines', markers: 'markers', 'line+markers': 'lines+markers' };

/** One panel of a gallery figure: {title, x_label, y_label, series: [{label, x, y, style}]}. */
export function galleryPanelFigure(panel, { uirevision = 'gallery' } = {}) {
  const data = (panel.series || []).map((s, i) => ({
    type: 'scatter',
    name: s.label,
    x: s.x,
    y: s.y,
    mode: MODE[s.style] || 'lines',
    line: { color: color(i), width: 1.6, dash: DASH[s.style] || 'solid' },
    marker: { color: color(i), size: 4 },
    hovertemplate: `${s.label}<br>%{x:.4g}, %{y:.4g}<extra></extra>`,
  }));
  const layout = baseLayout({ uirevision, title: panel.title, x: panel.x_label, y: panel.y_label });
  return { data, layout };
}

/** "name = value" strings of a figure's parameters (preset overrides, in the parameters' units). */
export function parameterList(fig) {
  const p = fig.parameters || {};
  const names = Object.keys(p).sort();
  return names.length ? names.map((k) => `${k} = ${p[k]}`) : ['preset defaults'];
}

/** The hash that opens the figure's case in the main views (#/<view>?preset=…&p.…&options). */
export function openHref(fig) {
  if (fig.open && typeof fig.open.href === 'string' && fig.open.href.startsWith('#/')) return fig.open.href;
  return `#/${(fig.open && fig.open.view) || 'model'}?preset=${encodeURIComponent(fig.preset || '')}`;
}

const STATUS = { pass: 'pass', fail: 'fail', missing: 'not run', info: 'not checked' };

function fmt(v) {
  if (v === null || v === undefined) return '–';
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v === 'number') {
    const a = Math.abs(v);
    return a !== 0 && (a < 1e-2 || a >= 1e5) ? v.toExponential(2) : String(Number(v.toPrecision(3)));
  }
  return String(v);
}

/** Rows of the reference table of one paper (or all when paper is falsy), ready for a DataTable. */
export function tableRows(table, paper) {
  return (table.rows || []).filter((r) => !paper || r.paper === paper).map((r) => ({
    figure: r.figure,
    quantity: r.quantity,
    paper: r.paper_value !== null && r.paper_value !== undefined ? `${fmt(r.paper_value)} ${r.unit || ''}`.trim() : r.paper_text,
    dmflab: r.value === null || r.value === undefined ? '–' : `${fmt(r.value)}${r.unit && r.unit !== '-' && typeof r.value === 'number' ? ` ${r.unit}` : ''}`,
    tolerance: r.tolerance_text,
    status: STATUS[r.status] + (r.status === 'fail' && r.expected === 'fail' ? ' (known)' : ''),
    statusKind: r.status,
    note: r.note,
  }));
}
