// Debounce for sliders: recompute once the hand rests, not on every pixel of a drag.

/**
 * debounce(fn, wait, {maxWait, leading}) -> wrapped function with .cancel() and .flush().
 * Calls fn with the latest arguments `wait` ms after the last call; with `maxWait`, also at least that
 * often during a continuous drag so the plot follows the hand. With `leading`, a call after a quiet
 * period runs at once (a single key press answers without waiting) and the calls that follow within
 * `wait` collapse into one trailing call. `timers` is injectable for tests.
 */
export function debounce(fn, wait, { maxWait = null, leading = false, timers = globalThis } = {}) {
  let timer = null;
  let maxTimer = null;
  let lastArgs = null;
  let quietTimer = null;
  const clear = () => {
    if (timer !== null) timers.clearTimeout(timer);
    if (maxTimer !== null) timers.clearTimeout(maxTimer);
    timer = null;
    maxTimer = null;
  };
  const invoke = () => {
    const args = lastArgs;
    lastArgs = null;
    clear();
    if (args) fn(...args);
  };
  const wrapped = (...args) => {
    if (leading && quietTimer === null && timer === null) {
      // first call after a quiet period: run now, and treat the next `wait` ms as busy
      quietTimer = timers.setTimeout(() => { quietTimer = null; }, wait);
      fn(...args);
      return;
    }
    if (leading && quietTimer !== null) {
      timers.clearTimeout(quietTimer);
      quietTimer = timers.setTimeout(() => { quietTimer = null; }, wait);
    }
    lastArgs = args;
    if (timer !== null) timers.clearTimeout(timer);
    timer = timers.setTimeout(invoke, wait);
    if (maxWait !== null && maxTimer === null) maxTimer = timers.setTimeout(invoke, maxWait);
  };
  wrapped.cancel = () => { lastArgs = null; clear(); if (quietTimer !== null) timers.clearTimeout(quietTimer); quietTimer = null; };
  wrapped.flush = () => { if (lastArgs) invoke(); };
  wrapped.pending = () => lastArgs !== null;
  return wrapped;
}
