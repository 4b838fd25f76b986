// Pin and compare: keep a view's current result (its plots' traces, its tables, the parameters and
// options that made it), overlay it on later results and list what differs. Pins live in this browser
// (localStorage) and survive a reload; getPins()/setPins() are the interface a saved workspace uses.
// Pins keep engineering units (°, N·m/°, rpm, as the views build them); the comparison is shown in the
// units switch's units.

import { clear, h } from './dom.js';
import { formatNumber, preferredUnit } from './units.js';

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
 * options, figures: [{title, traces}] in the order of the view's plots, tables: [{caption, columns, rows}]
 * in the order of the view's tables, table: the first of them or null (what older pins kept)}.
 */
export function makePin({ view, label, preset, values, units = {}, options, figures, table = null, tables = null }) {
  const id = `pin-${Date.now().toString(36)}-${Math.random().toString(36).slice(2, 6)}`;
  const all = JSON.parse(JSON.stringify(tables || (table ? [table] : [])));
  return { id, view, label, created: new Date().toISOString(), preset, values: { ...values }, units: { ...units }, options: JSON.parse(JSON.stringify(options || {})), figures, tables: all, table: all[0] || null, overlay: true };
}

/** The tables a pin kept: every table (newer pins) or the first one (older pins). */
export function pinTables(pin) {
  if (Array.isArray(pin.tables)) return pin.tables;
  return pin.table ? [pin.table] : [];
}

/**
 * Pairs of [pinned, current] tables to compare: matched by caption, else by position; a current table
 * the pin has no counterpart for pairs with null.
 */
export function tablePairs(pinned, current) {
  const used = new Set();
  const take = (j) => { used.add(j); return pinned[j]; };
  return current.map((c, i) => {
    const j = pinned.findIndex((p, k) => !used.has(k) && p && p.caption === c.caption);
    if (j >= 0) return [take(j), c];
    return [i < pinned.length && !used.has(i) ? take(i) : null, c];
  });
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
export function metricDifferences(pinTable, curTable, { maxRows = 8, convert = (u) => ({ unit: u, factor: 1 }) } = {}) {
  if (!pinTable || !curTable) return [];
  const out = [];
  // values in the unit `convert` gives (the units switch): tables are kept in engineering units
  const conv = (c) => (c.unit ? convert(c.unit) : { unit: '', factor: 1 });
  // a row is named by its first two columns (the table's inputs: speed and amplitude of a loop, a mode's number)
  const named = curTable.columns.slice(0, 2);
  const n = Math.min(pinTable.rows.length, curTable.rows.length, maxRows);
  for (let i = 0; i < n; i++) {
    const a = pinTable.rows[i];
    const b = curTable.rows[i];
    const row = named.map((c) => { const k = conv(c); return `${c.label} ${typeof b[c.key] === 'number' ? formatNumber(b[c.key] * k.factor, 4) : b[c.key] ?? '–'}${k.unit ? ` ${k.unit}` : ''}`; }).join(' · ') || `row ${i + 1}`;
    for (const c of curTable.columns) {
      if (typeof a[c.key] !== 'number' || typeof b[c.key] !== 'number') continue;
      const delta = b[c.key] - a[c.key];
      // an unchanged metric is no difference (the comparison lists what moved)
      if (delta === 0) continue;
      const k = conv(c);
      out.push({ row, metric: c.label, unit: k.unit || '', pinned: a[c.key] * k.factor, current: b[c.key] * k.factor, delta: delta * k.factor,
        relative: a[c.key] !== 0 ? delta / Math.abs(a[c.key]) : null });
    }
  }
  return out;
}

/**
 * The comparison of one pin against the current state, as DOM: the parameters and view options that
 * differ, and the changed metrics of every table of the view (`curTables`, engineering units; one
 * table or a list), all in the units switch's units (`convert`, default units.js preferredUnit).
 */
export function comparisonElement(pin, current, curTables, { convert = (u) => preferredUnit(u) } = {}) {
  const f = (v) => (typeof v === 'number' ? formatNumber(v, 4) : v ?? '–');
  const params = parameterDifferences(pin, current);
  const opts = optionDifferences(pin, current);
  const tbl = (head, rows) => h('table.data-table.pin-diff', {}, h('thead', {}, h('tr', {}, head.map((x) => h('th', { scope: 'col' }, x)))),
    h('tbody', {}, rows.map((r) => h('tr', {}, r.map((x) => h(typeof x === 'number' ? 'td.num' : 'td', {}, f(x)))))));
  // a parameter keeps its source's unit (as in the panel); where the switch shows it in another, that too
  const both = (v, unit) => {
    const k = convert(unit || '');
    return typeof v === 'number' && k.unit !== unit && k.factor !== 1 ? `${f(v)} (${f(v * k.factor)} ${k.unit})` : v;
  };
  const parts = [h('h4.pin-diff-title', { text: `${pin.label} against the current result` })];
  if (pin.preset !== current.preset) parts.push(h('p', { text: `model: ${pin.preset} (pinned) → ${current.preset} (current)` }));
  parts.push(params.length ? tbl(['parameter', 'unit', 'pinned', 'current'], params.map((d) => [d.name, d.unit, both(d.pinned, d.unit), both(d.current, d.unit)]))
    : h('p.muted', { text: 'same parameters' }));
  if (opts.length) parts.push(tbl(['view option', 'pinned', 'current'], opts.map((d) => [d.name, d.pinned, d.current])));
  const list = Array.isArray(curTables) ? curTables.filter(Boolean) : curTables ? [curTables] : [];
  for (const [pt, ct] of tablePairs(pinTables(pin), list)) {
    const caption = ct.caption || 'metrics';
    if (!pt) { parts.push(h('p.muted.pin-table-note', { text: `${caption}: the pin has no such table` })); continue; }
    const metrics = metricDifferences(pt, ct, { convert });
    parts.push(metrics.length
      ? h('div.pin-table', { dataset: { caption } }, tbl([`${caption}: changed`, 'metric', 'unit', 'pinned', 'current', 'Δ', 'Δ [%]'],
        metrics.map((m) => [m.row, m.metric, m.unit, m.pinned, m.current, m.delta, m.relative === null ? '–' : m.relative * 100])))
      : h('p.muted.pin-table-note', { dataset: { caption }, text: `${caption}: the key metrics are the same` }));
  }
  const el = h('div.pin-compare');
  clear(el);
  el.append(...parts);
  return el;
}
