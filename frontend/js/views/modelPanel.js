// The model panel (left side, always visible): parameter sliders generated from the preset's metadata —
// label, unit, range, source, "assumed" flag — with a number box for exact values and reset to preset.

import { clear, h, nextId } from '../dom.js';
import { checkValue, groupParameters, sliderScale } from '../sliders.js';
import { formatNumber, onUnitsChange, preferredUnit, toSourceUnit } from '../units.js';

export function mountModelPanel(root, ctx) {
  const list = h('div.param-groups');
  const filter = h('input.input.param-filter', { type: 'search', placeholder: 'filter parameters', 'aria-label': 'filter parameters' });
  const resetAll = h('button.btn.btn-small', { type: 'button', title: 'all parameters back to the preset values' }, 'Reset to preset');
  const changed = h('span.changed-count', { 'aria-live': 'polite' });
  const header = h('div.panel-head', {}, h('h2.panel-title', { text: 'Parameters' }), changed, resetAll);
  root.append(header, filter, list);
  const rows = new Map();
  const altUpdaters = new Set();
  onUnitsChange(() => { for (const f of altUpdaters) f(); });

  function updateChanged() {
    const n = Object.keys(ctx.overrides()).length;
    changed.textContent = n ? `${n} changed` : '';
    resetAll.disabled = n === 0;
  }

  function valueText(p, v) { return `${formatNumber(v, 4)} ${p.unit}`; }

  function buildRow(p) {
    const scale = sliderScale(p);
    const id = nextId(`param-${p.name}`);
    const errId = `${id}-err`;
    const descId = `${id}-desc`;
    const value = ctx.value(p.name);
    const range = h('input.slider', {
      id, type: 'range', min: scale.min, max: scale.max, step: scale.step, value: scale.toPosition(value),
      'aria-describedby': `${descId} ${errId}`, 'aria-valuetext': valueText(p, value), dataset: { param: p.name },
    });
    const num = h('input.input.param-number', { type: 'number', step: 'any', value: value, 'aria-label': `${p.name} value [${p.unit}]`, 'aria-describedby': errId, dataset: { param: p.name } });
    const reset = h('button.btn-icon.param-reset', { type: 'button', title: `reset ${p.name} to the preset value ${valueText(p, p.value)}`, 'aria-label': `reset ${p.name}` }, '↺');
    const err = h('div.field-error', { id: errId, 'aria-live': 'polite' });
    const outside = h('div.field-warn', { hidden: true });
    // the parameter keeps the unit of its source (a paper's table); under the units switch its value is
    // also shown, and can be typed, in the switch's unit (c_spring 500 N·m/rad = 8.727 N·m/°): a typed
    // value goes back to the source's unit (units.js toSourceUnit) before it reaches the request
    const altInput = h('input.input.param-alt-input', { type: 'text', inputmode: 'decimal', size: 7, dataset: { param: p.name } });
    const altUnit = h('span.param-alt-unit');
    const alt = h('span.param-alt', { hidden: true }, '= ', altInput, ' ', altUnit);
    let current = value;
    const showAlt = () => {
      const c = preferredUnit(p.unit);
      const on = c.unit !== p.unit && c.factor !== 1;
      alt.hidden = !on;
      if (!on) return;
      altUnit.textContent = c.unit;
      altInput.setAttribute('aria-label', `${p.name} value [${c.unit}]`);
      if (document.activeElement !== altInput) altInput.value = formatNumber(current * c.factor, 6);
    };
    const typedAlt = () => {
      const c = preferredUnit(p.unit);
      const x = Number(String(altInput.value).trim().replace(',', '.'));
      if (altInput.value.trim() === '' || !Number.isFinite(x)) { showError(`must be a finite number [${c.unit}]`); return; }
      setValue(toSourceUnit(x, c.unit, p.unit));
      altInput.value = formatNumber(current * c.factor, 6);
    };
    altInput.addEventListener('change', typedAlt);
    altInput.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') { ev.preventDefault(); typedAlt(); } });
    showAlt();
    altUpdaters.add(showAlt);
    const row = h('div.param', { dataset: { param: p.name } },
      h('div.param-head', {},
        h('label.param-name', { for: id, title: p.description }, p.name),
        p.assumed ? h('span.badge.badge-assumed', { title: `assumed value, not from a paper: ${p.source}` }, 'assumed') : null,
        h('span.param-unit', { text: p.unit }), alt,
        reset),
      h('div.param-controls', {}, range, num),
      h('div.param-desc', { id: descId }, h('span', { text: p.description }),
        h('span.param-meta', { text: ` · ${formatNumber(p.low, 3)}…${formatNumber(p.high, 3)} ${p.unit}${scale.kind === 'log' ? ' (log)' : ''} · ${p.source}` })),
      outside, err);

    function setValue(v, { fromSlider = false, commit = true } = {}) {
      const c = checkValue(p, v);
      if (!c.ok) { showError(c.rule); return; }
      showError('');
      if (!fromSlider) range.value = scale.toPosition(c.value);
      if (document.activeElement !== num || fromSlider) num.value = c.value;
      range.setAttribute('aria-valuetext', valueText(p, c.value));
      outside.hidden = !c.outside;
      outside.textContent = c.outside ? `outside the plausible range ${formatNumber(p.low, 3)}…${formatNumber(p.high, 3)} ${p.unit}` : '';
      row.classList.toggle('is-changed', c.value !== p.value);
      current = c.value;
      showAlt();
      if (commit) ctx.setParameter(p.name, c.value);
      updateChanged();
    }
    function showError(text) {
      err.textContent = text;
      row.classList.toggle('has-error', !!text);
      if (text) { num.setAttribute('aria-invalid', 'true'); range.setAttribute('aria-invalid', 'true'); } else { num.removeAttribute('aria-invalid'); range.removeAttribute('aria-invalid'); }
    }
    range.addEventListener('input', () => setValue(scale.toValue(range.value), { fromSlider: true }));
    num.addEventListener('change', () => setValue(num.value));
    num.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') setValue(num.value); });
    reset.addEventListener('click', () => setValue(p.value));
    row.classList.toggle('is-changed', value !== p.value);
    rows.set(p.name, { row, setValue, showError, param: p });
    return row;
  }

  function render() {
    clear(list);
    rows.clear();
    altUpdaters.clear();
    const preset = ctx.preset();
    if (!preset) { list.append(h('p.muted', { text: 'loading presets…' })); return; }
    for (const g of groupParameters(preset.parameters)) {
      const body = h('div.param-group-body', {}, g.items.map(buildRow));
      list.append(h('details.param-group', { open: true }, h('summary', {}, g.name, h('span.muted', { text: ` (${g.items.length})` })), body));
    }
    updateChanged();
  }

  filter.addEventListener('input', () => {
    const q = filter.value.trim().toLowerCase();
    for (const { row, param } of rows.values()) {
      row.hidden = q !== '' && !(`${param.name} ${param.description} ${param.group}`.toLowerCase().includes(q));
    }
  });
  resetAll.addEventListener('click', () => {
    ctx.resetParameters();
    for (const { row, setValue, param } of rows.values()) { setValue(param.value, { commit: false }); row.classList.remove('is-changed'); }
    updateChanged();
  });

  return {
    render,
    /** errors: {paramName: [rule, ...]} from a problem+json answer; clears the others. */
    showErrors(errors) {
      for (const [name, r] of rows) r.showError(errors && errors[name] ? errors[name].join('; ') : '');
      const first = errors && Object.keys(errors)[0];
      if (first && rows.has(first)) rows.get(first).row.scrollIntoView({ block: 'nearest' });
    },
    clearErrors() { for (const r of rows.values()) r.showError(''); },
    /** Dim the parameters the shown view does not use (moving them recomputes nothing there). */
    markIgnored(names, viewLabel) {
      for (const [name, { row }] of rows) {
        const on = names.has(name);
        row.classList.toggle('is-ignored', on);
        if (on) row.title = `${viewLabel} does not use ${name}: changing it leaves that result as it is`; else row.removeAttribute('title');
      }
    },
    sync() { for (const { setValue, param } of rows.values()) setValue(ctx.value(param.name), { commit: false }); },
  };
}
