// The pinned plotly.js bundle, loaded on demand. The file name carries the version (the server gives
// versioned names a long cache lifetime); index.html preloads the same file.

export const PLOTLY_SRC = 'vendor/plotly-cartesian-4.1.1.min.js';

let promise = null;
let openGate = null;
const gate = new Promise((resolve) => { openGate = resolve; });
const GATE_FALLBACK_MS = 1500;

/**
 * Let the script run. The app calls this once its first requests are out and the controls are built;
 * until then (at most GATE_FALLBACK_MS after the first ask) plots wait, since evaluating the bundle
 * blocks the page.
 */
export function allowPlotly() { openGate(); }

/** Resolves with window.Plotly, inserting the script the first time it is asked for (after the gate). */
export function loadPlotly() {
  if (globalThis.Plotly) return Promise.resolve(globalThis.Plotly);
  if (promise) return promise;
  setTimeout(openGate, GATE_FALLBACK_MS);
  promise = gate.then(() => new Promise((resolve, reject) => {
    if (globalThis.Plotly) { resolve(globalThis.Plotly); return; }
    const s = document.createElement('script');
    s.src = PLOTLY_SRC;
    s.async = true;
    s.dataset.plotly = '4.1.1';
    s.onload = () => (globalThis.Plotly ? resolve(globalThis.Plotly) : reject(new Error('plotly.js loaded but defined no Plotly')));
    s.onerror = () => { promise = null; reject(new Error(`could not load ${PLOTLY_SRC}`)); };
    document.head.append(s);
  }));
  return promise;
}
