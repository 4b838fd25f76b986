// The view's state in the URL, so a link reproduces what the engineer sees:
//   #/hysteresis?preset=arc-spring-5-mass&p.c_spring=600&speeds=0,2000&amplitudes=40
// `p.<name>` are parameter overrides in the parameter's own unit; the other keys are the current view's
// options, typed by the view's option schema. Values equal to their default are left out.

/** Option types: how a value is written to and read from the URL. */
const CODECS = {
  num: {
    enc: (v) => String(v),
    dec: (s) => { const v = Number(s); if (!Number.isFinite(v)) throw new Error('not a number'); return v; },
  },
  nums: {
    enc: (v) => v.map(String).join(','),
    dec: (s) => (s === '' ? [] : s.split(',').map((x) => {
      const v = Number(x); if (!Number.isFinite(v)) throw new Error('not a number'); return v;
    })),
  },
  str: { enc: (v) => String(v), dec: (s) => s },
  strs: { enc: (v) => v.join(','), dec: (s) => (s === '' ? [] : s.split(',')) },
  bool: { enc: (v) => (v ? '1' : '0'), dec: (s) => s === '1' || s === 'true' },
};

function same(a, b) {
  if (Array.isArray(a) || Array.isArray(b)) {
    return Array.isArray(a) && Array.isArray(b) && a.length === b.length && a.every((x, i) => x === b[i]);
  }
  return a === b;
}

/** Default options of a view from its schema. */
export function defaultOptions(schema) {
  const out = {};
  for (const [k, spec] of Object.entries(schema || {})) {
    out[k] = Array.isArray(spec.default) ? [...spec.default] : spec.default;
  }
  return out;
}

/**
 * State -> URL hash.
 * state = {view, preset, params: {name: value}, options: {key: value}}; schema = the view's options.
 */
export function encodeState(state, schema = {}) {
  const q = new URLSearchParams();
  if (state.preset) q.set('preset', state.preset);
  for (const name of Object.keys(state.params || {}).sort()) {
    const v = state.params[name];
    if (Number.isFinite(v)) q.set(`p.${name}`, String(v));
  }
  for (const [k, spec] of Object.entries(schema)) {
    const v = state.options ? state.options[k] : undefined;
    if (v === undefined || same(v, spec.default)) continue;
    q.set(k, CODECS[spec.type].enc(v));
  }
  const qs = q.toString().replace(/%2C/g, ',');
  return `#/${state.view || ''}${qs ? `?${qs}` : ''}`;
}

/**
 * URL hash -> state. Unknown keys and malformed values are dropped (a hand-edited link still opens);
 * `schemas` maps each view to its option schema and `fallbackView` is used for unknown views.
 */
export function decodeState(hash, schemas = {}, fallbackView = 'model') {
  const raw = String(hash || '').replace(/^#\/?/, '');
  const [path, query = ''] = raw.split('?', 2);
  const view = Object.prototype.hasOwnProperty.call(schemas, path) ? path : fallbackView;
  const schema = schemas[view] || {};
  const q = new URLSearchParams(query);
  const state = { view, preset: q.get('preset') || null, params: {}, options: defaultOptions(schema), dropped: [] };
  for (const [k, v] of q.entries()) {
    if (k === 'preset') continue;
    if (k.startsWith('p.')) {
      const x = Number(v);
      if (Number.isFinite(x) && v.trim() !== '') state.params[k.slice(2)] = x;
      else state.dropped.push(k);
      continue;
    }
    const spec = schema[k];
    if (!spec) { state.dropped.push(k); continue; }
    try {
      state.options[k] = CODECS[spec.type].dec(v);
    } catch {
      state.dropped.push(k);
    }
  }
  return state;
}

// what a stored option must be to be taken back (a workspace saved by an older dashboard may differ)
const VALID = {
  num: (v) => typeof v === 'number' && Number.isFinite(v),
  nums: (v) => Array.isArray(v) && v.every((x) => typeof x === 'number' && Number.isFinite(x)),
  str: (v) => typeof v === 'string',
  strs: (v) => Array.isArray(v) && v.every((x) => typeof x === 'string'),
  bool: (v) => typeof v === 'boolean',
};

/**
 * A view's options from stored ones (a saved workspace): the schema's defaults, overwritten by every stored
 * value of the right type; unknown keys and values of another type are dropped.
 */
export function optionsFrom(stored, schema = {}) {
  const out = defaultOptions(schema);
  if (!stored || typeof stored !== 'object') return out;
  for (const [k, spec] of Object.entries(schema)) {
    const v = stored[k];
    if (v !== undefined && VALID[spec.type] && VALID[spec.type](v)) out[k] = Array.isArray(v) ? [...v] : v;
  }
  return out;
}
