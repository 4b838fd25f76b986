// Debounce for sliders: recompute once the hand rests, not on every pixel of a drag.

/**
 * debounce(fn, wait, {maxWait}) -> wrapped function with .cancel() and .flush().
 * Calls fn with the latest arguments `wait` ms after the last call; with `maxWait`, also at least that
 * often during a continuous drag so the plot follows the hand. `timers` is injectable for tests.
 */
export function debounce(fn, wait, { maxWait = null, timers = globalThis } = {}) {
  let timer = null;
  let maxTimer = null;
  let lastArgs = null;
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
    lastArgs = args;
    if (timer !== null) timers.clearTimeout(timer);
    timer = timers.setTimeout(invoke, wait);
    if (maxWait !== null && maxTimer === null) maxTimer = timers.setTimeout(invoke, maxWait);
  };
  wrapped.cancel = () => { lastArgs = null; clear(); };
  wrapped.flush = () => { if (lastArgs) invoke(); };
  wrapped.pending = () => lastArgs !== null;
  return wrapped;
}
