// "Warming up": while the server loads its compiled kernels (/api/health status "starting", kernels_warm
// false) the page says so in a banner, instead of the analyses looking stuck; the banner goes when the
// server is ready. Runs on its own (a module script): it needs nothing from the app.

const POLL_MS = 1000;

/** The banner's text for a health answer, or '' when nothing is to be said (pure). */
export function warmupText(health, seconds) {
  if (!health || health.status !== 'starting') return '';
  const s = Number.isFinite(seconds) && seconds >= 1 ? ` (${Math.round(seconds)} s so far)` : '';
  return `The server is warming up: it is loading its compiled kernels${s}. The first start after an install compiles them and takes about two minutes; results appear as soon as it is ready.`;
}

export function watchWarmup({ fetchImpl = (...a) => globalThis.fetch(...a), doc = globalThis.document, pollMs = POLL_MS } = {}) {
  const t0 = Date.now();
  let banner = null;
  const show = (text) => {
    if (!text) { if (banner) { banner.hidden = true; banner.dataset.state = 'ready'; } return; }
    if (!banner) {
      banner = doc.createElement('div');
      banner.className = 'js-warming warming-banner';
      banner.setAttribute('role', 'status');
      banner.style.cssText = 'background:#fff8c5;border-bottom:1px solid #d4a72c;padding:6px 16px;font-size:14px';
      doc.body.prepend(banner);
    }
    banner.hidden = false;
    banner.dataset.state = 'warming';
    banner.textContent = text;
  };
  return new Promise((resolve) => {
    const tick = async () => {
      let hl = null;
      try {
        const r = await fetchImpl('api/health', { headers: { Accept: 'application/json' }, cache: 'no-store' });
        hl = await r.json();
      } catch { hl = null; }
      const text = warmupText(hl, (Date.now() - t0) / 1000);
      show(text);
      if (hl && hl.status !== 'starting') { resolve(hl); return; }
      setTimeout(tick, pollMs);
    };
    tick();
  });
}

if (globalThis.document && !globalThis.__dmfNoAutoWarmup) watchWarmup();
