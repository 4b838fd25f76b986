// Pin and compare: keep a view's current result (its plots' traces, its first table, the parameters and
// options that made it), overlay it on later results and list what differs. Pins live in this browser
// (localStorage) and survive a reload; getPins()/setPins() are the interface a saved workspace uses.

import { clear, h } from './dom.js';
import { formatNumber } from './units.js';

const KEY = 'dmflab.pins.v1';
/** At most this many pins, and points per pinned trace: localStorage holds a few MB per origin. */
export const MAX_PINS = 12;
export const MAX_POINTS = 2000;

let pins = load();
const listeners = new Set();

function load() {
  try {
    const raw = JSON.parse(globalThis.localStorage?.getItem(KEY) || '[]');
    return Array.isArray(raw) ? raw.filter(validPin) : [];
  } catch { return []; }
}

function validPin(p) {
  return p && typeof p === 'object' && typeof p.id === 'string' && typeof p.view === 'string' && Array.isArray(p.figures);
}

function save() {
  try { globalThis.localStorage?.setItem(KEY, JSON.stringify(pins)); } catch (err) {
    // quota: keep the newest pins that fit
    while (pins.length > 1) {
      pins.shift();
      try { globalThis.localStorage?.setItem(KEY, JSON.stringify(pins)); return; } catch { /* still too big */ }
    }
    console.warn('pins not kept:', err);
  }
}

function changed() { save(); for (const fn of listeners) { try { fn(getPins()); } catch (err) { console.error(err); } } }

/** All pins (a copy), oldest first. */
export function getPins() { return JSON.parse(JSON.stringify(pins)); }

/** Replace all pins (e.g. from a saved workspace); malformed entries are dropped. */
export function setPins(list) {
  if (!Array.isArray(list)) throw new Error('pins must be a list');
  pins = list.filter(validPin).slice(-MAX_PINS).map((p) => JSON.parse(JSON.stringify(p)));
  changed();
}

export function onPinsChange(fn) { listeners.add(fn); return () => listeners.delete(fn); }

export function pinsOf(view) { return pins.filter((p) => p.view === view); }

export function removePin(id) { pins = pins.filter((p) => p.id !== id); changed(); }

export function updatePin(id, patch) { pins = pins.map((p) => (p.id === id ? { ...p, ...patch } : p)); changed(); }

/** Every n-th point so that a trace keeps at most MAX_POINTS (pins are for comparing shapes, not raw data). */
function thin(arr, step) {
  if (!arr || step <= 1) return arr ? Array.from(arr) : arr;
  const out = [];
  for (let i = 0; i < arr.length; i += step) out.push(arr[i]);
  if ((arr.length - 1) % step) out.push(arr[arr.length - 1]);
  return out;
}

/** The plotted part of a figure a pin keeps: data traces (no pinned overlays), thinned. */
export function pinnableTraces(fig) {
  return (fig?.data || []).filter((t) => !(t.meta && t.meta.pin) && Array.isArray(t.y || t.x)).map((t) => {
    const n = Math.max((t.x || []).length, (t.y || []).length);
    const step = Math.ceil(n / MAX_POINTS);
    const out = { type: t.type || 'scatter', mode: t.mode || 'lines', name: t.name || '', x: thin(t.x, step), y: thin(t.y, step) };
    if (t.xaxis) out.xaxis = t.xaxis;
    if (t.yaxis) out.yaxis = t.yaxis;
    return out;
  });
}

/**
 * A pin of `view`: {id, view, label, created, preset, values (every parameter), units (of the parameters),
 * options, figures: [{title, traces}] in the order of the view's plots, table: {caption, columns, rows} | null}.
 */
export function makePin({ view, label, preset, values, units = {}, options, figures, table }) {
  const id = `pin-${Date.now().toString(36)}-${Math.random().toString(36).slice(2, 6)}`;
  return { id, view, label, created: new Date().toISOString(), preset, values: { ...values }, units: { ...units }, options: JSON.parse(JSON.stringify(options || {})), figures, table, overlay: true };
}

export function addPin(pin) {
  pins = [...pins, pin].slice(-MAX_PINS);
  changed();
  return pin;
}

const PIN_DASH = ['dash', 'dot', 'dashdot', 'longdash'];

/** Overlay traces of the pins of `view` for its plot number `index`: dashed, grey-toned, named after the pin. */
export function overlayTraces(view, index) {
  const out = [];
  pinsOf(view).filter((p) => p.overlay).forEach((p, k) => {
    const f = p.figures[index];
    if (!f) return;
    for (const t of f.traces) {
      out.push({ ...t, name: `${p.label}: ${t.name}`, legendgroup: p.id, opacity: 0.75, meta: { pin: p.id },
        line: { width: 1.5, dash: PIN_DASH[k % PIN_DASH.length], color: '#6b7280' }, marker: { size: 4, color: '#6b7280' } });
    }
  });
  return out;
}

/** Parameters that differ: [{name, unit, pinned, current}] (presets differing: every parameter of either). */
export function parameterDifferences(pin, current) {
  const names = [...new Set([...Object.keys(pin.values || {}), ...Object.keys(current.values || {})])];
  const out = [];
  for (const n of names) {
    const a = pin.values ? pin.values[n] : undefined;
    const b = current.values[n];
    if (a !== b) out.push({ name: n, unit: (current.units || {})[n] ?? (pin.units || {})[n] ?? '', pinned: a, current: b });
  }
  return out;
}

/** View options that differ: [{name, pinned, current}] (lists compared by value). */
export function optionDifferences(pin, current) {
  const keys = [...new Set([...Object.keys(pin.options || {}), ...Object.keys(current.options || {})])];
  const s = (v) => (Array.isArray(v) ? v.join(', ') : v === undefined || v === null ? '–' : String(v));
  return keys.filter((k) => s(pin.options[k]) !== s(current.options[k])).map((k) => ({ name: k, pinned: s(pin.options[k]), current: s(current.options[k]) }));
}

/**
 * Key metrics that differ between a pinned table and the current one: rows matched by position, each
 * numeric column → {row, metric, unit, pinned, current, delta, relative} (relative: Δ/|pinned|, null at 0).
 */
export function metricDifferences(pinTable, curTable, { maxRows = 8 } = {}) {
  if (!pinTable || !curTable) return [];
  const out = [];
  // a row is named by its first two columns (the table's inputs: speed and amplitude of a loop, a mode's number)
  const named = curTable.columns.slice(0, 2);
  const n = Math.min(pinTable.rows.length, curTable.rows.length, maxRows);
  for (let i = 0; i < n; i++) {
    const a = pinTable.rows[i];
    const b = curTable.rows[i];
    const row = named.map((c) => `${c.label} ${typeof b[c.key] === 'number' ? formatNumber(b[c.key], 4) : b[c.key] ?? '–'}${c.unit ? ` ${c.unit}` : ''}`).join(' · ') || `row ${i + 1}`;
    for (const c of curTable.columns) {
      if (typeof a[c.key] !== 'number' || typeof b[c.key] !== 'number') continue;
      const delta = b[c.key] - a[c.key];
      // an unchanged metric is no difference (the comparison lists what moved)
      if (delta === 0) continue;
      out.push({ row, metric: c.label, unit: c.unit || '', pinned: a[c.key], current: b[c.key], delta,
        relative: a[c.key] !== 0 ? delta / Math.abs(a[c.key]) : null });
    }
  }
  return out;
}

/** The comparison of one pin against the current state, as DOM. */
export function comparisonElement(pin, current, curTable) {
  const f = (v) => (typeof v === 'number' ? formatNumber(v, 4) : v ?? '–');
  const params = parameterDifferences(pin, current);
  const opts = optionDifferences(pin, current);
  const metrics = metricDifferences(pin.table, curTable);
  const tbl = (head, rows) => h('table.data-table.pin-diff', {}, h('thead', {}, h('tr', {}, head.map((x) => h('th', { scope: 'col' }, x)))),
    h('tbody', {}, rows.map((r) => h('tr', {}, r.map((x) => h(typeof x === 'number' ? 'td.num' : 'td', {}, f(x)))))));
  const parts = [h('h4.pin-diff-title', { text: `${pin.label} against the current result` })];
  if (pin.preset !== current.preset) parts.push(h('p', { text: `model: ${pin.preset} (pinned) → ${current.preset} (current)` }));
  parts.push(params.length ? tbl(['parameter', 'unit', 'pinned', 'current'], params.map((d) => [d.name, d.unit, d.pinned, d.current]))
    : h('p.muted', { text: 'same parameters' }));
  if (opts.length) parts.push(tbl(['view option', 'pinned', 'current'], opts.map((d) => [d.name, d.pinned, d.current])));
  if (metrics.length) {
    parts.push(tbl([`${curTable.caption || 'metrics'}: changed`, 'metric', 'unit', 'pinned', 'current', 'Δ', 'Δ [%]'],
      metrics.map((m) => [m.row, m.metric, m.unit, m.pinned, m.current, m.delta, m.relative === null ? '–' : m.relative * 100])));
  } else if (pin.table) parts.push(h('p.muted', { text: 'the key metrics are the same' }));
  const el = h('div.pin-compare');
  clear(el);
  el.append(...parts);
  return el;
}
