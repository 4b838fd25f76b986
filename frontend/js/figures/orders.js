// Order tracks against engine speed (job kind `order-track`) and the Campbell diagram (POST /api/campbell).

import { axisTitle, formatNumber, signalDisplay, signalLabel } from '../units.js';
import { autoAxisType, axis, baseLayout, color, emptyFigure, finiteOnly, MEASURED, stackedDomains } from './common.js';

function amplitudeKey(t) {
  return Object.keys(t).find((k) => /^amplitude/.test(k) && Array.isArray(t[k]));
}

/**
 * Normalise an order-track result to [{signal, order, load, speed_rpm[], amplitude[], unit}] with amplitudes in
 * the signal's SI unit (as the API gives simulation signals); a shared `speed_rpm` at the top is used for
 * tracks without their own.
 */
export function normalizeOrderTracks(result) {
  if (!result) return [];
  const shared = result.speed_rpm || result.speeds_rpm;
  if (!result.tracks && result.amplitudes && typeof result.amplitudes === 'object' && !Array.isArray(result.amplitudes)) {
    // the core's OrderTrack shape: amplitudes[signal][speed][order]
    const orders = result.orders || [];
    const out = [];
    for (const [signal, m] of Object.entries(result.amplitudes)) {
      orders.forEach((order, k) => out.push({ signal, order, load: null, speed_rpm: shared || [], amplitude: m.map((row) => (Array.isArray(row) ? row[k] : row)), unit: result.units ? result.units[signal] : undefined }));
    }
    return out;
  }
  const tracks = result.tracks || result.order_tracks || [];
  return tracks.map((t) => {
    const ak = amplitudeKey(t);
    let unit = t.unit ?? (result.units && result.units[t.signal]);
    if (unit === undefined && ak) {
      const m = /^amplitude_(.+)$/.exec(ak);
      unit = m ? { rpm: 'rpm', deg: '°', Nm: 'N·m', rad_s: 'rad/s', rad: 'rad' }[m[1]] ?? m[1] : undefined;
    }
    return {
      signal: t.signal, order: t.order, load: t.load ?? t.load_Nm ?? null,
      speed_rpm: t.speed_rpm || shared || [], amplitude: ak ? t[ak] : [], unit,
    };
  });
}

/** Identity of a track across analyses: the same signal, order and load are overlaid in one colour. */
export function trackKey(t) { return `${t.signal}|${Number(t.order)}|${t.load ?? ''}`; }

/**
 * orderTrackFigure(tracks, {measured, runUp}) -> one panel per display unit; traces named
 * "S6 torque · order 2". `runUp` tracks (the run-up job, angle domain, window mean speeds) are drawn
 * dashed in the colour of the stepped track of the same signal and order, named "… · run-up".
 */
export function orderTrackFigure(tracks, { measured = [], runUp = [], uirevision = 'orders', logY = 'auto', load = null } = {}) {
  const x = axisTitle('engine speed', 'rpm');
  tracks = tracks || [];
  runUp = runUp || [];
  measured = measured || [];
  if (tracks.length === 0 && runUp.length === 0 && measured.length === 0) return emptyFigure('no order track computed yet', { x, y: 'amplitude', uirevision });
  const item = (t, kind) => {
    const { unit, factor } = signalDisplay(t.signal, t.unit);
    return { t, kind, unit, values: t.amplitude.map((v) => (typeof v === 'number' ? v * factor : v)) };
  };
  const items = [...tracks.map((t) => item(t, 'stepped')), ...runUp.map((t) => item(t, 'run-up'))];
  // a measured track in a unit no computed track has gets a panel of its own
  const units = [...new Set([...items.map((i) => i.unit), ...measured.map((m) => m.unit)])];
  const keys = [...new Set(items.map((i) => trackKey(i.t)))];
  const domains = stackedDomains(units.length);
  const layout = baseLayout({ uirevision });
  units.forEach((u, i) => {
    // 'auto': a log axis when a panel's amplitudes span more than two decades (the gearbox tracks of 003
    // are two to three decades below the primary's and sat on the zero line of a linear axis)
    const type = logY === 'auto' ? autoAxisType([...items.filter((it) => it.unit === u).flatMap((it) => it.values), ...measured.filter((m) => m.unit === u).flatMap((m) => m.values)]) : (logY === true || logY === 'log' ? 'log' : 'linear');
    layout[i === 0 ? 'yaxis' : `yaxis${i + 1}`] = axis(axisTitle('order amplitude', u), { domain: domains[i], type, anchor: 'x' });
  });
  layout.xaxis = axis(x, { anchor: units.length === 1 ? 'y' : `y${units.length}` });
  const loads = new Set(items.map((i) => i.t.load));
  const data = items.map((it) => {
    const gi = units.indexOf(it.unit);
    const k = keys.indexOf(trackKey(it.t));
    // the load is a value of the load parameter in that parameter's own unit (throttle: a fraction)
    const loadUnit = load && load.unit && load.unit !== '-' ? ` ${load.unit}` : '';
    const loadText = load && load.name ? `${load.name} ${formatNumber(it.t.load, 4)}${loadUnit}` : `load ${formatNumber(it.t.load, 4)}`;
    const load_ = loads.size > 1 && it.t.load !== null && it.t.load !== undefined ? ` · ${loadText}` : '';
    const base = `${signalLabel(it.t.signal)} · order ${formatNumber(it.t.order, 3)}${load_}`;
    const runUpTrace = it.kind === 'run-up';
    return {
      type: 'scatter', mode: 'lines', name: runUpTrace ? `${base} · run-up` : base, legendgroup: trackKey(it.t),
      x: it.t.speed_rpm, y: finiteOnly(it.values), yaxis: gi === 0 ? 'y' : `y${gi + 1}`,
      line: runUpTrace ? { color: color(k), width: 1.5, dash: 'dot' } : { color: color(k), width: 2 },
    };
  });
  measured.forEach((m, j) => {
    const gi = Math.max(0, units.indexOf(m.unit));
    data.push({ type: 'scatter', mode: 'markers', name: `measured: ${m.name}`, x: m.speed_rpm, y: finiteOnly(m.values), yaxis: gi === 0 ? 'y' : `y${gi + 1}`, marker: { color: MEASURED, size: 5, symbol: ['circle', 'x', 'diamond', 'square'][j % 4] }, meta: { measured: true } });
  });
  return { data, layout };
}

/**
 * Normalise a Campbell answer: {speed_rpm[], modes: [{name, frequency_Hz[]}], orders: [k]}. A track's
 * frequency_Hz is the modal frequency |λ|/2π (the server's modal_frequencies_Hz; a bare frequencies_Hz
 * of older servers was the same quantity), damped_frequency_Hz[] Im λ/2π when given.
 */
export function normalizeCampbell(result, orders = []) {
  if (!result) return { speed_rpm: [], modes: [], orders };
  const speed = result.speed_rpm || result.speeds_rpm || [];
  const grid = result.modal_frequencies_Hz || result.frequencies_Hz;
  if (!result.modes && Array.isArray(grid) && Array.isArray(grid[0])) {
    // the core's CampbellDiagram shape: modal_frequencies_Hz[speed][mode], null where a mode was lost
    const nModes = grid[0].length;
    const labels = result.mode_labels || [];
    const col = (g, k) => (Array.isArray(g) ? g.map((row) => (row[k] === null ? NaN : row[k])) : null);
    const modes = Array.from({ length: nModes }, (_, k) => ({
      name: labels[k] || `mode ${k + 1}`, frequency_Hz: col(grid, k), damped_frequency_Hz: col(result.damped_frequencies_Hz, k),
    }));
    const ord = (result.orders || orders).map((o) => (typeof o === 'object' ? o.order : o));
    const crossings = Array.isArray(result.crossings) ? result.crossings.map((c) => ({ ...c, frequency_Hz: c.modal_frequency_Hz ?? c.frequency_Hz, mode: typeof c.mode === 'number' ? (labels[c.mode] || `mode ${c.mode + 1}`) : c.mode })) : undefined;
    return { speed_rpm: speed, modes, orders: ord, crossings, friction: result.friction ?? null };
  }
  const modes = (result.modes || result.natural_frequencies || []).map((m, i) => {
    if (Array.isArray(m)) return { name: `mode ${i + 1}`, frequency_Hz: m };
    const f = m.frequency_Hz || m.frequencies_Hz;
    return { name: m.name || (m.index !== undefined ? `mode ${m.index}` : `mode ${i + 1}`), frequency_Hz: Array.isArray(f) ? f : speed.map(() => f) };
  });
  const ord = (result.orders || orders).map((o) => (typeof o === 'object' ? o.order : o));
  return { speed_rpm: speed, modes, orders: ord, crossings: result.crossings };
}

/**
 * Speeds where the order line f = k·n/60 meets a natural-frequency curve (linear interpolation between
 * speed samples). Returns [{order, mode, speed_rpm, frequency_Hz}].
 */
export function campbellCrossings({ speed_rpm: n, modes, orders }) {
  const out = [];
  for (const k of orders) {
    for (const m of modes) {
      for (let i = 0; i + 1 < n.length; i++) {
        const d0 = m.frequency_Hz[i] - (k * n[i]) / 60;
        const d1 = m.frequency_Hz[i + 1] - (k * n[i + 1]) / 60;
        if (!Number.isFinite(d0) || !Number.isFinite(d1)) continue;
        if (d0 === 0 || d0 * d1 < 0 || (d1 === 0 && i + 2 === n.length)) {
          const t = d0 === d1 ? 0 : d0 / (d0 - d1);
          const s = n[i] + t * (n[i + 1] - n[i]);
          out.push({ order: k, mode: m.name, speed_rpm: s, frequency_Hz: (k * s) / 60 });
        }
      }
    }
  }
  return out;
}

/** campbellFigure(campbell) -> modal frequencies |λ|/2π against speed, order lines dashed, crossings marked. */
export function campbellFigure(campbell, { uirevision = 'campbell' } = {}) {
  const x = axisTitle('engine speed', 'rpm');
  const y = axisTitle('modal frequency |λ|/2π', 'Hz');
  if (!campbell || campbell.speed_rpm.length === 0) return emptyFigure('no Campbell diagram computed yet', { x, y, uirevision });
  const n = campbell.speed_rpm;
  const data = campbell.modes.map((m, i) => ({ type: 'scatter', mode: 'lines', name: m.name, x: n, y: finiteOnly(m.frequency_Hz), line: { color: color(i), width: 2.5 } }));
  const top = Math.max(...campbell.modes.flatMap((m) => m.frequency_Hz.filter(Number.isFinite)), 1) * 1.15;
  const nMax = n[n.length - 1];
  for (const k of campbell.orders) {
    // order lines clipped to the frequency range of the modes so the plot stays readable
    const sEnd = Math.min(nMax, (top * 60) / k);
    data.push({ type: 'scatter', mode: 'lines+text', name: `order ${formatNumber(k, 3)}`, x: [n[0], sEnd], y: [(k * n[0]) / 60, (k * sEnd) / 60],
      line: { color: '#8a8f98', width: 1, dash: 'dash' }, text: ['', `${formatNumber(k, 3)}.`], textposition: 'top left', showlegend: false, meta: { export: true } });
  }
  const crossings = campbell.crossings || campbellCrossings(campbell);
  if (crossings.length) {
    data.push({ type: 'scatter', mode: 'markers', name: 'resonance (order × mode)', x: crossings.map((c) => c.speed_rpm), y: crossings.map((c) => c.frequency_Hz),
      marker: { color: '#c0392b', size: 9, symbol: 'circle-open', line: { width: 2 } },
      text: crossings.map((c) => `order ${c.order} × ${c.mode}`), hovertemplate: '%{text}<br>%{x:.0f} rpm, %{y:.1f} Hz<extra></extra>' });
  }
  const layout = baseLayout({ uirevision, x, y });
  layout.yaxis.range = [0, top];
  return { data, layout };
}
