// Shared pieces of the pure figure builders. A builder takes API data and returns {data, layout}
// ready for Plotly.react; it never touches the DOM or the network, so node --test can check it.

export const PALETTE = ['#1f5fa8', '#c0392b', '#2e8b57', '#d98410', '#6a4c9c', '#8c564b', '#c2418a', '#138d90', '#7a7a1f', '#4d4d4d'];
export const MEASURED = '#111111';
export const FONT = 'system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif';

export function color(i) { return PALETTE[((i % PALETTE.length) + PALETTE.length) % PALETTE.length]; }

/** A cartesian axis with the unit in its title, the house grid style. */
export function axis(title, extra = {}) {
  return {
    title: { text: title, standoff: 6 },
    showline: true, linecolor: '#8a8f98', mirror: true, ticks: 'outside', tickcolor: '#8a8f98',
    gridcolor: '#e3e6ea', zerolinecolor: '#b9bec6', automargin: true, ...extra,
  };
}

/**
 * Base layout. `uirevision` keeps the user's zoom and legend choices across Plotly.react calls as
 * long as it stays the same: views pass a constant per plot and change it only when the axes' meaning
 * changes (another quantity on an axis).
 */
export function baseLayout({ uirevision, title, x, y, legendTitle, extra = {} } = {}) {
  const layout = {
    uirevision: uirevision ?? 'keep',
    font: { family: FONT, size: 12, color: '#1d2430' },
    margin: { l: 64, r: 16, t: title ? 34 : 12, b: 48 },
    paper_bgcolor: '#ffffff', plot_bgcolor: '#ffffff',
    hovermode: 'closest',
    legend: { orientation: 'v', x: 1, xanchor: 'right', y: 1, bgcolor: 'rgba(255,255,255,0.85)', bordercolor: '#d5d9df', borderwidth: 1, font: { size: 11 } },
    ...extra,
  };
  if (legendTitle) layout.legend.title = { text: legendTitle };
  if (title) layout.title = { text: title, x: 0.01, xanchor: 'left', font: { size: 13 } };
  if (x) layout.xaxis = axis(x);
  if (y) layout.yaxis = axis(y);
  return layout;
}

/** Plotly config shared by every plot: no logo, no cloud, PNG button kept, responsive. */
export const PLOT_CONFIG = {
  displaylogo: false, responsive: true, scrollZoom: false,
  modeBarButtonsToRemove: ['select2d', 'lasso2d', 'autoScale2d', 'toggleSpikelines'],
  toImageButtonOptions: { format: 'png', scale: 2 },
};

/**
 * Min/max decimation for long time histories: keeps each bucket's extremes so peaks survive, at most
 * about `maxPoints` points. x must be increasing. Returns the input when it is short enough.
 */
export function decimateMinMax(x, y, maxPoints = 4000) {
  const n = Math.min(x.length, y.length);
  if (n <= maxPoints) return { x: Array.from(x).slice(0, n), y: Array.from(y).slice(0, n) };
  const buckets = Math.max(1, Math.floor(maxPoints / 2));
  const size = n / buckets;
  const ox = [];
  const oy = [];
  for (let b = 0; b < buckets; b++) {
    const i0 = Math.floor(b * size);
    const i1 = Math.min(n, Math.floor((b + 1) * size));
    if (i1 <= i0) continue;
    let imin = i0;
    let imax = i0;
    for (let i = i0 + 1; i < i1; i++) {
      if (y[i] < y[imin]) imin = i;
      if (y[i] > y[imax]) imax = i;
    }
    const [a, c] = imin <= imax ? [imin, imax] : [imax, imin];
    ox.push(x[a]); oy.push(y[a]);
    if (c !== a) { ox.push(x[c]); oy.push(y[c]); }
  }
  if (ox[ox.length - 1] !== x[n - 1]) { ox.push(x[n - 1]); oy.push(y[n - 1]); }
  return { x: ox, y: oy };
}

/** A placeholder figure: empty axes with a centred note (no data yet, or not available). */
export function emptyFigure(note, { x = '', y = '', uirevision = 'empty' } = {}) {
  const layout = baseLayout({ uirevision, x, y });
  layout.annotations = [{ text: note, showarrow: false, xref: 'paper', yref: 'paper', x: 0.5, y: 0.5, font: { size: 14, color: '#6b7280' } }];
  layout.xaxis = { ...(layout.xaxis || axis(x)), showticklabels: false };
  layout.yaxis = { ...(layout.yaxis || axis(y)), showticklabels: false };
  return { data: [], layout };
}

/** Vertically stacked subplots sharing x: domains from top to bottom with a small gap. */
export function stackedDomains(n, gap = 0.06) {
  const h = (1 - gap * (n - 1)) / n;
  const out = [];
  for (let i = 0; i < n; i++) {
    const top = 1 - i * (h + gap);
    out.push([Math.max(0, top - h), Math.min(1, top)]);
  }
  return out;
}

export function finiteOnly(values) {
  return Array.from(values, (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null));
}

/** 'log' when the positive values of `values` span more than `decades` decades (order tracks, stiffness
 *  near a resonance), else 'linear'. Non-positive values cannot be drawn on a log axis: then 'linear'. */
export function autoAxisType(values, decades = 2) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    if (typeof v !== 'number' || !Number.isFinite(v)) continue;
    if (v <= 0) return 'linear';
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  return hi > lo && Math.log10(hi / lo) > decades ? 'log' : 'linear';
}

const AXIS_KEY = /^([xy])axis(\d*)$/;

/** The trace attribute an axis scales ('x' or 'y') and the axis id a trace names ("x2" for xaxis2). */
function axisId(key) { const m = AXIS_KEY.exec(key); return m ? { letter: m[1], id: `${m[1]}${m[2]}` } : null; }

function scaled(arr, f) {
  if (!arr || f === 1) return arr;
  return Array.from(arr, (v) => (typeof v === 'number' ? v * f : v));
}

/**
 * What every plot goes through before it is drawn (pure; the dashboard's PlotPanel calls it):
 *  - units: axes whose title ends in a unit governed by the units switch (°, N·m/°, rpm …) are converted —
 *    the traces' data on that axis, the axis range and the title (`convert(unit)` -> {unit, factor});
 *  - legend outside the data: a legend inside the plot area moves to the right of it (Plotly widens the
 *    margin for it), or is hidden when `showLegend` is false;
 *  - a constant signal gets a range around its value instead of ticks that repeat one number;
 *  - log axes tick once per decade with plain numbers (1, 10, 100), not Plotly's ambiguous 2 and 5 between.
 * `overlay` traces (pinned results) are appended before the conversion so they follow the same units.
 */
export function prepareFigure(fig, { convert = null, showLegend = true, overlay = [] } = {}) {
  const layout = { ...(fig.layout || {}) };
  let data = [...(fig.data || []), ...overlay];
  for (const key of Object.keys(layout)) {
    const ax = axisId(key);
    if (!ax || !layout[key] || typeof layout[key] !== 'object') continue;
    const a = { ...layout[key] };
    layout[key] = a;
    const onAxis = (t) => (t[`${ax.letter}axis`] || ax.letter) === ax.id;
    const titleText = a.title && typeof a.title === 'object' ? a.title.text : a.title;
    if (convert && titleText) {
      const { label, unit } = splitTitle(titleText);
      const c = unit ? convert(unit) : null;
      if (c && (c.factor !== 1 || c.unit !== unit)) {
        const text = `${label} [${c.unit}]`;
        a.title = typeof a.title === 'object' ? { ...a.title, text } : { text };
        data = data.map((t) => (onAxis(t) ? { ...t, [ax.letter]: scaled(t[ax.letter], c.factor), hovertemplate: undefined } : t));
        if (Array.isArray(a.range) && c.factor !== 1) {
          a.range = a.type === 'log' ? a.range.map((r) => r + Math.log10(c.factor)) : a.range.map((r) => r * c.factor);
        }
        if (Array.isArray(layout.shapes) && c.factor !== 1) {
          layout.shapes = layout.shapes.map((s) => (s[`${ax.letter}ref`] === ax.id
            ? { ...s, [`${ax.letter}0`]: s[`${ax.letter}0`] * c.factor, [`${ax.letter}1`]: s[`${ax.letter}1`] * c.factor } : s));
        }
      }
    }
    if (a.type === 'log' && a.dtick === undefined) { a.dtick = 1; a.exponentformat = a.exponentformat || 'none'; }
    if (!a.range && a.type !== 'log' && a.type !== 'category') {
      let lo = Infinity; let hi = -Infinity; let n = 0;
      for (const t of data) {
        if (!onAxis(t) || t.visible === false) continue;
        for (const v of t[ax.letter] || []) { if (typeof v === 'number' && Number.isFinite(v)) { n++; if (v < lo) lo = v; if (v > hi) hi = v; } }
      }
      // a signal constant to display precision: Plotly would zoom into its rounding noise
      if (n > 1 && hi - lo <= 1e-6 * Math.max(Math.abs(hi), Math.abs(lo), 1e-12)) {
        const mid = (hi + lo) / 2;
        const d = Math.abs(mid) > 0 ? Math.abs(mid) * 0.05 : 1;
        a.range = [mid - d, mid + d];
        a.autorange = false;
      }
    }
  }
  const lg = layout.legend || {};
  const inside = (lg.x === undefined || (lg.x >= 0 && lg.x <= 1)) && (lg.y === undefined || (lg.y >= 0 && lg.y <= 1));
  if (inside) layout.legend = { ...lg, x: 1.02, xanchor: 'left', y: 1, yanchor: 'top', orientation: 'v' };
  if (!showLegend) layout.showlegend = false;
  return { ...fig, data, layout };
}

function splitTitle(text) {
  const m = /^(.*)\s\[([^\]]*)\]\s*$/.exec(String(text));
  return m ? { label: m[1], unit: m[2] } : { label: String(text), unit: '' };
}
