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
