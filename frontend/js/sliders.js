// Slider scales generated from the server's parameter metadata (name, value, unit, low, high, rule).
// Pure: the DOM side lives in views/model.js.

const LOG_SPAN = 50;        // a range wider than this ratio moves logarithmically
const LOG_POSITIONS = 240;  // positions of a logarithmic slider (arrow key = one position)
const LINEAR_STEPS = 200;   // a linear slider moves in about this many steps

/** Round `x` to a 1-2-5 step: niceStep(0.37) = 0.5. */
export function niceStep(x) {
  if (!(x > 0) || !Number.isFinite(x)) return 1;
  const e = Math.floor(Math.log10(x));
  const m = x / 10 ** e;
  const n = m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10;
  return roundSig(n * 10 ** e, 12);
}

/** `x` rounded to `sig` significant digits (and free of float noise such as 0.30000000000000004). */
export function roundSig(x, sig = 4) {
  if (x === 0 || !Number.isFinite(x)) return x;
  return Number(x.toPrecision(sig));
}

function decimalsOf(step) {
  const s = String(step);
  if (s.includes('e-')) return Number(s.split('e-')[1]);
  const i = s.indexOf('.');
  return i < 0 ? 0 : s.length - i - 1;
}

/**
 * The scale of one parameter's slider.
 * Linear: the range input works in the parameter's own unit (min=low, max=high, step=nice step), so
 * its native aria-valuenow is the value. Logarithmic (positive ranges wider than 50×): the input works
 * in positions 0..240 and aria-valuetext carries the value with its unit.
 */
export function sliderScale(param) {
  const low = Number(param.low);
  const high = Number(param.high);
  if (!(Number.isFinite(low) && Number.isFinite(high) && high > low)) {
    throw new Error(`parameter ${param.name}: needs a finite range low < high`);
  }
  const log = low > 0 && high / low >= LOG_SPAN;
  if (log) {
    const l0 = Math.log10(low);
    const l1 = Math.log10(high);
    return {
      kind: 'log', min: 0, max: LOG_POSITIONS, step: 1,
      toPosition(v) {
        const c = Math.min(high, Math.max(low, v));
        return Math.round(((Math.log10(c) - l0) / (l1 - l0)) * LOG_POSITIONS);
      },
      toValue(pos) {
        const p = Math.min(LOG_POSITIONS, Math.max(0, Number(pos)));
        if (p === 0) return low;
        if (p === LOG_POSITIONS) return high;
        return roundSig(10 ** (l0 + (p / LOG_POSITIONS) * (l1 - l0)), 3);
      },
    };
  }
  const step = niceStep((high - low) / LINEAR_STEPS);
  const dec = decimalsOf(step);
  return {
    kind: 'linear', min: low, max: high, step,
    toPosition(v) { return Math.min(high, Math.max(low, v)); },
    toValue(pos) {
      const p = Math.min(high, Math.max(low, Number(pos)));
      return Number(p.toFixed(Math.min(dec + 1, 12)));
    },
  };
}

/** Client-side check of a typed value against the parameter's rule, the same rules as the server. */
export function checkValue(param, raw) {
  if (raw === '' || raw === null || raw === undefined) return { ok: false, rule: `needs a value [${param.unit}]` };
  const v = typeof raw === 'number' ? raw : Number(String(raw).replace(',', '.'));
  if (!Number.isFinite(v)) return { ok: false, rule: `must be a finite number [${param.unit}]` };
  const rule = param.rule || 'positive';
  if (rule === 'positive' && !(v > 0)) return { ok: false, rule: `must be > 0 [${param.unit}]` };
  if (rule === 'nonnegative' && v < 0) return { ok: false, rule: `must be >= 0 [${param.unit}]` };
  if (rule === 'fraction' && !(v >= 0 && v <= 1)) return { ok: false, rule: 'must lie in [0, 1]' };
  const outside = v < param.low || v > param.high;
  return { ok: true, value: v, outside };
}

/** Parameters grouped for display, in the order the preset lists them (group order = first use). */
export function groupParameters(params) {
  const groups = new Map();
  for (const p of params) {
    const g = p.group || 'model';
    if (!groups.has(g)) groups.set(g, []);
    groups.get(g).push(p);
  }
  return [...groups.entries()].map(([name, items]) => ({ name, items }));
}

/** Only the values that differ from the preset: what goes into a request and into the URL. */
export function overridesOf(params, values) {
  const out = {};
  for (const p of params) {
    if (p.name in values && values[p.name] !== p.value) out[p.name] = values[p.name];
  }
  return out;
}
