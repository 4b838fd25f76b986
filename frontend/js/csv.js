// CSV export of what a figure plots: every trace's x and y as columns named with trace and unit.

import { axisTitle } from './units.js';

const NUMBER = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/;
const FORMULA = /^[=+\-@\t\r]/;

/**
 * Text that a spreadsheet would run as a formula (= + - @, tab, CR first: CSV injection) gets a
 * leading apostrophe, as OWASP recommends; numbers — and texts that are plain numbers, such as
 * "-1.5" — stay numbers.
 */
export function neutralise(s) {
  return FORMULA.test(s) && !NUMBER.test(s) ? `'${s}` : s;
}

function cell(v) {
  if (v === null || v === undefined) return '';
  if (typeof v === 'number') return Number.isFinite(v) ? String(v) : '';
  const s = neutralise(String(v));
  return /[",\n\r;\t]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

function axisName(layout, axisRef, letter) {
  const key = !axisRef || axisRef === letter ? `${letter}axis` : `${letter}axis${axisRef.slice(1)}`;
  const ax = layout && layout[key];
  const t = ax && ax.title;
  return (typeof t === 'string' ? t : t && t.text) || letter;
}

/**
 * figure = {data, layout} as the figure builders return it -> CSV text.
 * Columns: "<trace> | <x axis title>", "<trace> | <y axis title>" per trace; traces of different
 * lengths leave empty cells. Traces marked meta.export === false (guides, markers) are skipped.
 */
export function figureToCSV(figure, { delimiter = ',' } = {}) {
  const traces = (figure.data || []).filter((t) => !(t.meta && t.meta.export === false) && t.x && t.y);
  const header = [];
  const cols = [];
  for (const t of traces) {
    const name = t.name || t.type || 'trace';
    header.push(`${name} | ${axisName(figure.layout, t.xaxis, 'x')}`);
    header.push(`${name} | ${axisName(figure.layout, t.yaxis, 'y')}`);
    cols.push(Array.from(t.x));
    cols.push(Array.from(t.y));
  }
  const rows = Math.max(0, ...cols.map((c) => c.length));
  const lines = [header.map(cell).join(delimiter)];
  for (let i = 0; i < rows; i++) lines.push(cols.map((c) => cell(c[i])).join(delimiter));
  return `${lines.join('\n')}\n`;
}

/** A table (rows of objects) -> CSV with a header of column labels [unit]. */
export function tableToCSV(columns, rows) {
  const head = columns.map((c) => cell(axisTitle(c.label, c.unit))).join(',');
  const body = rows.map((r) => columns.map((c) => cell(r[c.key])).join(','));
  return `${[head, ...body].join('\n')}\n`;
}

/** File name for an export: "dmflab-hysteresis-arc-spring-5-mass.csv". */
export function exportName(view, preset, ext) {
  const safe = (s) => String(s || '').replace(/[^A-Za-z0-9_-]+/g, '-').replace(/^-+|-+$/g, '');
  return ['dmflab', safe(view), safe(preset)].filter(Boolean).join('-') + `.${ext}`;
}
