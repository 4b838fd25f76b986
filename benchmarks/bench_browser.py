"""Issue 7 performance, measured in the real browser (Debian's chromium via Playwright) against the real
server on 127.0.0.1 (started here with a temporary data dir):

1. first page load: navigation start -> the dashboard ready (presets loaded, sliders built) and -> the
   first hysteresis plot drawn with data, each load in a fresh browser context (empty cache);
2. slider move -> updated hysteresis plot of `arc-spring-5-mass` with the view's default loops (±40° at
   0.5 Hz, at 0 and 2000 rpm; `--speeds 0` for one loop): a key press on the c_spring slider
   (one step of 20 N·m/rad up from the preset's 500, or with --start top down from 3000, always to a
   value not seen before, so nothing comes from the view's answer cache) until
   the plot has been redrawn with the new loop and a frame painted. Measured inside the page
   (performance.now() at the keydown, then at the first animation frame after Plotly.react); the next
   move waits until the previous one is drawn.

    python benchmarks/bench_browser.py [--moves 40] [--loads 5] [--speeds 0,2000] [--start preset|top] [--json out.json]

Prints medians and 95th percentiles [ms], and the HTTP round trip of each move's request (what the server
costs; the rest is the page's own work); targets: issue 7 p95 <= 200 ms and first load <= 2 s, issue 17
p95 <= 100 ms and ready <= 500 ms. DMFLAB_BROWSER_BACKEND=<dir> serves another checkout's backend.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "browser"))

from conftest import CHROMIUM, start_server, stop_server  # noqa: E402

PLOT = ".view-hysteresis .plot-hysteresis .plot"

# installed once per page: times every keydown on a slider and the redraw that follows it
PROBE = (
    """() => {
  const plot = document.querySelector('PLOT_SELECTOR');
  window.__bench = { t0: null, samples: [] };
  document.addEventListener('keydown', (ev) => {
    if (ev.target && ev.target.type === 'range') window.__bench.t0 = performance.now();
  }, true);
  new MutationObserver(() => {
    const t0 = window.__bench.t0;
    if (t0 === null) return;
    requestAnimationFrame(() => { window.__bench.samples.push(performance.now() - t0); window.__bench.t0 = null; });
  }).observe(plot, { attributes: true, attributeFilter: ['data-revision'] });
}"""
).replace("PLOT_SELECTOR", PLOT)


def percentile(values, q):
    s = sorted(values)
    if not s:
        return float("nan")
    k = (len(s) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def summary(values):
    return {
        "n": len(values),
        "median_ms": round(statistics.median(values), 1),
        "p95_ms": round(percentile(values, 0.95), 1),
        "min_ms": round(min(values), 1),
        "max_ms": round(max(values), 1),
    }


# what a first load waits for (Resource and Navigation Timing, ms from navigation start): the HTML, the
# module graph (main.js and the last module to arrive), the sign-in check and the presets, plotly.js
BREAKDOWN = """() => {
  const nav = performance.getEntriesByType('navigation')[0];
  const res = performance.getEntriesByType('resource');
  const end = (re) => { const e = res.filter(r => re.test(r.name)); return e.length ? Math.max(...e.map(r => r.responseEnd)) : null; };
  const start = (re) => { const e = res.filter(r => re.test(r.name)); return e.length ? Math.min(...e.map(r => r.startTime)) : null; };
  return { html: nav.responseEnd, dom_content_loaded: nav.domContentLoadedEventEnd,
           modules_done: end(/\/js\/.*\.js$/), presets_sent: start(/\/api\/presets$/), presets_done: end(/\/api\/presets$/),
           whoami_done: end(/\/api\/whoami$/), plotly_done: end(/plotly.*\.js$/),
           first_hysteresis_sent: start(/\/api\/hysteresis$/), first_hysteresis_done: end(/\/api\/hysteresis$/) };
}"""


def measure_loads(browser, url, n):
    ready, first_plot, load_event = [], [], []
    parts = {}
    for _ in range(n):
        ctx = browser.new_context(viewport={"width": 1366, "height": 768})
        page = ctx.new_page()
        page.goto(url + "/#/hysteresis?speeds=0")
        page.wait_for_function("() => window.__dmf && window.__dmf.marks['first-hysteresis']", timeout=60_000)
        page.wait_for_function("(s) => (document.querySelector(s).data || []).length > 0", arg=PLOT)
        marks = page.evaluate("() => window.__dmf.marks")
        nav = page.evaluate("() => performance.getEntriesByType('navigation')[0].toJSON()")
        ready.append(marks["ready"])
        first_plot.append(marks["first-hysteresis"])
        load_event.append(nav["loadEventEnd"])
        for k, v in page.evaluate(BREAKDOWN).items():
            if v is not None:
                parts.setdefault(k, []).append(v)
        ctx.close()
    return {
        "ready": summary(ready),
        "first_hysteresis_plot": summary(first_plot),
        "load_event": summary(load_event),
        "breakdown_median_ms": {k: round(statistics.median(v), 1) for k, v in parts.items()},
    }


def measure_moves(browser, url, moves, speeds, start="preset"):
    ctx = browser.new_context(viewport={"width": 1366, "height": 768})
    page = ctx.new_page()
    page.goto(f"{url}/#/hysteresis?speeds={speeds}")
    page.wait_for_function("(s) => (document.querySelector(s).data || []).length > 0", arg=PLOT, timeout=60_000)
    page.evaluate(PROBE)
    slider = page.locator('.model-panel .param[data-param="c_spring"] input[type=range]')
    slider.focus()
    # walk one way only, so that every value is new to the server and to the page's answer cache:
    # "preset" walks up from the preset value (500 N·m/rad, what a user starts from), "top" walks down
    # from the top of the range (3000 N·m/rad: six times stiffer springs, the costliest loops)
    key = "ArrowRight" if start == "preset" else "ArrowLeft"
    if start == "top":
        page.keyboard.press("End")
        page.wait_for_function("() => window.__bench.samples.length >= 1", timeout=60_000)
    for _ in range(3):  # warm-up moves (worker processes, plotly code paths)
        n = page.evaluate("() => window.__bench.samples.length")
        page.keyboard.press(key)
        page.wait_for_function("(n) => window.__bench.samples.length > n", arg=n, timeout=60_000)
    page.evaluate("() => { window.__bench.samples = []; }")
    for i in range(moves):
        page.keyboard.press(key)
        page.wait_for_function("(n) => window.__bench.samples.length > n", arg=i, timeout=60_000)
        page.wait_for_timeout(120)  # a quiet hand between moves, past the debounce window
    samples = page.evaluate("() => window.__bench.samples")
    value = page.locator('.model-panel .param[data-param="c_spring"] input[type=number]').input_value()
    server_times = page.evaluate(
        "(n) => window.__dmf.timings.filter(t => t.name === 'hysteresis').slice(-n).map(t => t.ms)", moves
    )
    # the HTTP round trip of each move's request (Resource Timing: request start -> last byte): what the
    # server and the loopback cost; the rest of move_to_plot is the page's own work (event, URL, Plotly)
    round_trips = page.evaluate(
        "(n) => performance.getEntriesByType('resource').filter(e => e.name.endsWith('/api/hysteresis'))"
        ".slice(-n).map(e => e.responseEnd - e.startTime)",
        moves,
    )
    ctx.close()
    return {
        "move_to_plot": summary(samples),
        "request_and_render": summary(server_times),
        "http_round_trip": summary(round_trips) if round_trips else None,
        "final_c_spring": float(value),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--moves", type=int, default=40)
    ap.add_argument("--loads", type=int, default=5)
    ap.add_argument(
        "--speeds", default="0,2000", help="speeds_rpm of the hysteresis view: the view's default 0,2000, or e.g. 0"
    )
    ap.add_argument(
        "--start",
        choices=["preset", "top"],
        default="preset",
        help="walk the c_spring slider up from the preset value or down from the top of its range",
    )
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    from playwright.sync_api import sync_playwright

    load_start = [round(x, 2) for x in os.getloadavg()]
    t = time.perf_counter()
    server = start_server()
    startup = time.perf_counter() - t
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=CHROMIUM,
                headless=True,
                args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"],
            )
            loads = measure_loads(browser, server.url, args.loads)
            moves = measure_moves(browser, server.url, args.moves, args.speeds, args.start)
            version = browser.version
            browser.close()
    finally:
        stop_server(server)
    load_avg = [round(x, 2) for x in os.getloadavg()]
    out = {
        "benchmark": "browser",
        "chromium": version,
        "python": platform.python_version(),
        "server_start_s": round(startup, 1),
        "cpus": os.cpu_count(),
        "load_average_1_5_15": load_avg,
        "load_average_at_start": load_start,
        "speeds_rpm": args.speeds,
        "slider_start": args.start,
        "first_load": loads,
        "slider_move": moves,
        # issue 7 set 200 ms and 2 s; issue 17 item 10 tightened them to 100 ms and 500 ms (ready)
        "targets": {"slider_move_p95_ms": 100, "first_load_ready_ms": 500},
    }
    print(
        f"chromium {version}; server up in {startup:.1f} s; load average {load_start} at the start, {load_avg} at "
        f"the end, on {os.cpu_count()} cores"
    )
    print(
        f"first load (fresh context, n={args.loads}): ready {loads['ready']['median_ms']} ms median / {loads['ready']['max_ms']} max; "
        f"first hysteresis plot {loads['first_hysteresis_plot']['median_ms']} ms median / {loads['first_hysteresis_plot']['max_ms']} max; "
        f"load event {loads['load_event']['median_ms']} ms"
    )
    print(
        "  first load, what it waits for (medians, ms from navigation start): "
        + ", ".join(f"{k} {v}" for k, v in loads["breakdown_median_ms"].items())
    )
    m = moves["move_to_plot"]
    r = moves["request_and_render"]
    print(
        f"slider move -> updated hysteresis plot (arc-spring-5-mass, speeds {args.speeds} rpm, n={m['n']}): "
        f"median {m['median_ms']} ms, p95 {m['p95_ms']} ms (request + render alone: median {r['median_ms']} ms, p95 {r['p95_ms']} ms)"
    )
    rt = moves.get("http_round_trip")
    if rt:
        print(
            f"  of which the HTTP round trip of /api/hysteresis: median {rt['median_ms']} ms, p95 {rt['p95_ms']} ms "
            f"(the page's own share: median {round(m['median_ms'] - rt['median_ms'], 1)} ms)"
        )
    if args.json:
        pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
