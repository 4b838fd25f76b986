// Units at the edge of the dashboard: the API answers simulation signals in SI (rad, rad/s, N·m);
// engineers read rpm, degrees and N·m/°. Every conversion the UI makes goes through this module.

const RAD_PER_S_TO_RPM = 30 / Math.PI;
const RAD_TO_DEG = 180 / Math.PI;

// SI unit (as the server spells it) -> [display unit, factor]
const DISPLAY = {
  'rad/s': ['rpm', RAD_PER_S_TO_RPM],
  'rad': ['°', RAD_TO_DEG],
  'rad/s²': ['rad/s²', 1],
  'rad/s^2': ['rad/s²', 1],
  'N·m': ['N·m', 1],
  'Nm': ['N·m', 1],
  'N·m/rad': ['N·m/°', 1 / RAD_TO_DEG],
  'J': ['J', 1],
  's': ['s', 1],
  'Hz': ['Hz', 1],
  '': ['', 1],
  '-': ['–', 1],
};

/** Normalise the many spellings of a unit the server or a CSV header may use. */
export function canonicalUnit(unit) {
  if (unit == null) return '';
  const u = String(unit).trim();
  const head = u.split(/\s+\(/)[0].trim(); // "rad (deviation from the mean rotation)" -> "rad"
  const table = {
    'rad/s': 'rad/s', 'rad/sec': 'rad/s', 'rad s^-1': 'rad/s',
    'rad': 'rad', 'deg': '°', '°': '°', 'degree': '°', 'degrees': '°',
    'rpm': 'rpm', '1/min': 'rpm', 'min^-1': 'rpm', 'min-1': 'rpm', 'u/min': 'rpm',
    'nm': 'N·m', 'n·m': 'N·m', 'n m': 'N·m', 'n*m': 'N·m', 'n.m': 'N·m',
    'nm/rad': 'N·m/rad', 'n·m/rad': 'N·m/rad', 'nm/deg': 'N·m/°', 'n·m/°': 'N·m/°', 'nm/°': 'N·m/°',
    'rad/s²': 'rad/s²', 'rad/s^2': 'rad/s²', 'rad/s2': 'rad/s²',
    's': 's', 'sec': 's', 'ms': 'ms', 'hz': 'Hz', 'j': 'J', '': '',
  };
  const key = head.toLowerCase();
  return key in table ? table[key] : head;
}

/** Display unit and factor for a quantity the API gives in `siUnit`. */
export function displayUnit(siUnit) {
  const u = canonicalUnit(siUnit);
  if (u in DISPLAY) return { unit: DISPLAY[u][0], factor: DISPLAY[u][1] };
  return { unit: u, factor: 1 };
}

/** Factor from one unit to another for the pairs the dashboard meets; throws for incompatible units. */
export function conversionFactor(from, to) {
  const a = canonicalUnit(from);
  const b = canonicalUnit(to);
  if (a === b) return 1;
  const pairs = {
    'rad>°': RAD_TO_DEG, '°>rad': 1 / RAD_TO_DEG,
    'rad/s>rpm': RAD_PER_S_TO_RPM, 'rpm>rad/s': 1 / RAD_PER_S_TO_RPM,
    'N·m/rad>N·m/°': 1 / RAD_TO_DEG, 'N·m/°>N·m/rad': RAD_TO_DEG,
    'ms>s': 1e-3, 's>ms': 1e3,
  };
  const f = pairs[`${a}>${b}`];
  if (f === undefined) throw new Error(`cannot convert ${from || '(no unit)'} to ${to || '(no unit)'}`);
  return f;
}

export function convertArray(values, from, to) {
  const f = conversionFactor(from, to);
  if (f === 1) return Array.from(values);
  return Array.from(values, (v) => v * f);
}

export const rpmToRadPerS = (rpm) => rpm / RAD_PER_S_TO_RPM;
export const radPerSToRpm = (w) => w * RAD_PER_S_TO_RPM;
export const degToRad = (d) => d / RAD_TO_DEG;
export const radToDeg = (r) => r * RAD_TO_DEG;

/** Quantity of a simulation signal from its name: "<node>.speed" -> "speed". */
export function signalQuantity(name) {
  const i = String(name).lastIndexOf('.');
  return i < 0 ? String(name) : String(name).slice(i + 1);
}

/** Display unit of a signal: speeds and twist rates in rpm, angles and twists in degrees. */
export function signalDisplay(name, siUnit) {
  const q = signalQuantity(name);
  const fallback = { angle: 'rad', speed: 'rad/s', twist_rate: 'rad/s', acceleration: 'rad/s²',
    torque: 'N·m', twist: 'rad', capacity: 'N·m', state: '' }[q];
  const unit = siUnit === undefined || siUnit === null ? fallback : siUnit;
  return displayUnit(unit ?? '');
}

const QUANTITY_LABEL = {
  angle: 'angle', speed: 'speed', acceleration: 'acceleration', torque: 'torque', twist: 'twist',
  twist_rate: 'twist rate', capacity: 'friction capacity', state: 'state',
};

/** Human label of a signal: "S6.torque" -> "S6 torque". */
export function signalLabel(name) {
  const s = String(name);
  const i = s.lastIndexOf('.');
  if (i < 0) return s;
  return `${s.slice(0, i)} ${QUANTITY_LABEL[s.slice(i + 1)] || s.slice(i + 1)}`;
}

/** Axis title with its unit in brackets, the engineering convention used on every axis. */
export function axisTitle(label, unit) {
  return unit ? `${label} [${unit}]` : label;
}

/** A number for a table or a slider readout: `sig` significant digits, no exponent for usual sizes. */
export function formatNumber(v, sig = 4) {
  if (v === null || v === undefined || Number.isNaN(v)) return '–';
  if (!Number.isFinite(v)) return v > 0 ? '∞' : '−∞';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) {
    const s = v.toExponential(sig - 1);
    return s.replace(/\.?0+e/, 'e').replace('e+', 'e');
  }
  const digits = Math.max(0, sig - 1 - Math.floor(Math.log10(a)));
  const s = v.toFixed(Math.min(digits, 10));
  return s.includes('.') ? s.replace(/\.?0+$/, '') : s;
}

/** Parse a comma- or space-separated list of numbers ("0, 2000 4000"); throws naming the bad item. */
export function parseNumberList(text) {
  const items = String(text).split(/[\s,;]+/).filter((s) => s.length > 0);
  return items.map((s) => {
    const v = Number(s);
    if (!Number.isFinite(v)) throw new Error(`"${s}" is not a number`);
    return v;
  });
}

// ----- the units switch: how the dashboard shows angles, stiffnesses and speeds
// The figure builders, tables and option fields speak the engineering units (°, N·m/°, rpm); the
// switch converts at the edge (plots, tables, exports, inputs) so one setting governs every view.

const PREFS_KEY = 'dmflab.units';
/** angle: '°' or 'rad' (stiffnesses follow: N·m/° or N·m/rad); speed: 'rpm' or 'Hz' (revolutions per second). */
export const UNIT_CHOICES = { angle: ['°', 'rad'], speed: ['rpm', 'Hz'] };
const prefs = { angle: '°', speed: 'rpm' };
const listeners = new Set();
try {
  const saved = JSON.parse(globalThis.localStorage?.getItem(PREFS_KEY) || 'null');
  if (saved && UNIT_CHOICES.angle.includes(saved.angle)) prefs.angle = saved.angle;
  if (saved && UNIT_CHOICES.speed.includes(saved.speed)) prefs.speed = saved.speed;
} catch { /* no storage: the defaults */ }

export function unitPrefs() { return { ...prefs }; }

/** Change the switch ({angle, speed}); every registered listener redraws in the new units. */
export function setUnitPrefs(next) {
  let changed = false;
  for (const k of Object.keys(UNIT_CHOICES)) {
    if (next && next[k] !== undefined && next[k] !== prefs[k]) {
      if (!UNIT_CHOICES[k].includes(next[k])) throw new Error(`${k} unit must be one of ${UNIT_CHOICES[k].join(', ')}`);
      prefs[k] = next[k];
      changed = true;
    }
  }
  if (!changed) return;
  try { globalThis.localStorage?.setItem(PREFS_KEY, JSON.stringify(prefs)); } catch { /* not kept */ }
  for (const fn of listeners) { try { fn(unitPrefs()); } catch (err) { console.error(err); } }
}

export function onUnitsChange(fn) { listeners.add(fn); return () => listeners.delete(fn); }

/**
 * The unit an engineering unit is shown in under the switch, and the factor to multiply by:
 * ° → rad (π/180), N·m/° → N·m/rad (180/π), rpm → Hz (1/60 rev/s per rev/min), rpm/s → Hz/s.
 * Units the switch does not govern come back unchanged with factor 1.
 */
export function preferredUnit(unit, p = prefs) {
  const u = canonicalUnit(unit);
  if (p.angle === 'rad') {
    if (u === '°') return { unit: 'rad', factor: 1 / RAD_TO_DEG };
    if (u === 'N·m/°') return { unit: 'N·m/rad', factor: RAD_TO_DEG };
    if (u === 'rad') return { unit: 'rad', factor: 1 };
    if (u === 'N·m/rad') return { unit: 'N·m/rad', factor: 1 };
  } else {
    if (u === 'rad') return { unit: '°', factor: RAD_TO_DEG };
    if (u === 'N·m/rad') return { unit: 'N·m/°', factor: 1 / RAD_TO_DEG };
  }
  if (p.speed === 'Hz') {
    if (u === 'rpm') return { unit: 'Hz', factor: 1 / 60 };
    if (u === 'rpm/s') return { unit: 'Hz/s', factor: 1 / 60 };
  }
  return { unit: unit ?? '', factor: 1 };
}

/** "engine speed [rpm]" -> {label: "engine speed", unit: "rpm"}; no brackets: unit ''. */
export function splitAxisTitle(text) {
  const m = /^(.*)\s\[([^\]]*)\]\s*$/.exec(String(text ?? ''));
  return m ? { label: m[1], unit: m[2] } : { label: String(text ?? ''), unit: '' };
}

/**
 * A value typed in the switch's unit `from`, taken back to the parameter's unit `to`: ° ↔ rad (π/180),
 * N·m/° ↔ N·m/rad (180/π), Hz (rev/s) → rpm (×60). The product is rounded to 12 significant digits so
 * that the float noise of the factor (25 Hz → 1500.0000000000002) does not reach the request.
 */
export function toSourceUnit(x, from, to) {
  const a = canonicalUnit(from);
  const b = canonicalUnit(to);
  let f;
  if (a === b) f = 1;
  else if (a === 'Hz' && b === 'rpm') f = 60;
  else if (a === 'Hz/s' && b === 'rpm/s') f = 60;
  else f = conversionFactor(a, b);
  const v = x * f;
  return v === 0 || !Number.isFinite(v) ? v : Number(v.toPrecision(12));
}
