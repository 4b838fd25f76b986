"""Issue 6 item 7: a bounded load test of the REST API on loopback.

Starts the real server (`dmflab serve`) on a free 127.0.0.1 port with a temporary data directory,
then runs N concurrent clients for D seconds. Each client loops over a mix of requests:

    GET  /api/health, GET /api/presets                         (cheap)
    POST /api/modes       arc-spring-5-mass                     (sync analysis, ~ms)
    POST /api/simulate    arc-spring-5-mass, 0.05 s             (sync analysis in the worker pool)
    POST /api/hysteresis  arc-spring-5-mass, ±40° at 0.5 Hz     (sync analysis, ~0.1-0.3 s)
    POST /api/jobs/simulate 0.1 s, then GET its record until it ends (a job)

A 429 (queue full, with Retry-After) is the server's documented back-pressure and is counted apart;
any other non-2xx answer or transport error is an error. Only 127.0.0.1 is contacted.

    python benchmarks/bench_load.py [--clients 50] [--seconds 30] [--json benchmarks/results/load.json]

Prints per request kind: count, errors, median and p95 latency [ms]; the target is no errors.

Issue 18 item 4, mixed heavy + cheap load (`--heavy-clients N`): N more clients loop over the
heaviest valid POST /api/hysteresis (12 loops at 0.05 Hz, 4096 samples: about a minute of computation,
expected 422 too-much-work naming the job route at once) and a heavy-lane one (one loop at 0.2 Hz,
~2 s: 200, or 429 with Retry-After when its lane is full — honoured by the client); the cheap
clients meanwhile ask for health and modes. Targets: health p99 <= 200 ms, 0 5xx, no cheap request
slowed by the heavy ones; 429 counted apart.

    python benchmarks/bench_load.py --clients 8 --heavy-clients 24 --seconds 60

Health is also timed by a separate prober process (`health-probe`: GET /api/health every 50 ms, one
connection): the mixed clients share one Python process whose event loop is busy with 32 clients'
answers, so their health latency includes time the answer waited in the client; the prober's does
not. Both are printed; the target applies to both.

Issue 18 item 6: `--database-url postgresql+psycopg://USER@127.0.0.1:PORT/DB` runs the server on that
database (DMFLAB_DATABASE_URL; default: SQLite in the temporary data directory). The JSON records which.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time

import httpx

MODEL = {"preset": "arc-spring-5-mass"}
REQUESTS = [
    ("health", "GET", "/api/health", None),
    ("presets", "GET", "/api/presets", None),
    ("modes", "POST", "/api/modes", {"model": MODEL, "speed_rpm": 2000}),
    ("simulate", "POST", "/api/simulate", {"model": MODEL, "duration_s": 0.05, "signals": ["primary.speed"]}),
    (
        "hysteresis",
        "POST",
        "/api/hysteresis",
        {"model": MODEL, "amplitudes_deg": [40], "frequency_Hz": 0.5, "samples": 180},
    ),
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pct(values, q):
    if not values:
        return None
    v = sorted(values)
    return v[min(len(v) - 1, int(round(q * (len(v) - 1))))]


HEAVIEST = {
    "model": MODEL,
    "amplitudes_deg": [90, 80, 70, 60],
    "frequency_Hz": 0.05,
    "speeds_rpm": [10000, 9000, 8000],
    "samples": 4096,
}
HEAVY_LANE = {"model": MODEL, "amplitudes_deg": [10], "frequency_Hz": 0.2}
CHEAP = [("health", "GET", "/api/health", None), ("modes", "POST", "/api/modes", {"model": MODEL, "speed_rpm": 2000})]


def _record(stats, name, code, dt, *, expected=()):
    st = stats.setdefault(name, {"ms": [], "errors": 0, "throttled": 0, "codes": {}})
    st["codes"][str(code)] = st["codes"].get(str(code), 0) + 1
    if code == 429:
        st["throttled"] += 1
    elif 200 <= code < 300 or code in expected:
        st["ms"].append(dt)
    else:
        st["errors"] += 1


async def heavy_client(cx: httpx.AsyncClient, k: int, until: float, stats: dict):
    i = k
    while time.perf_counter() < until:
        name, body = ("heaviest", HEAVIEST) if i % 2 else ("heavy-lane", HEAVY_LANE)
        t0 = time.perf_counter()
        retry = 0.2
        try:
            r = await cx.post("/api/hysteresis", json=body)
            code = r.status_code
            if code == 429:
                retry = float(r.headers.get("retry-after", 1))
        except Exception:  # noqa: BLE001
            code = -1
        _record(stats, name, code, (time.perf_counter() - t0) * 1e3, expected=(422,) if name == "heaviest" else ())
        if code == 429:
            await asyncio.sleep(retry)
        i += 1


async def cheap_client(cx: httpx.AsyncClient, k: int, until: float, stats: dict):
    i = k
    while time.perf_counter() < until:
        name, method, path, body = CHEAP[i % 2]
        t0 = time.perf_counter()
        try:
            r = await (cx.get(path) if method == "GET" else cx.post(path, json=body))
            code = r.status_code
        except Exception:  # noqa: BLE001
            code = -1
        _record(stats, name, code, (time.perf_counter() - t0) * 1e3)
        if code == 429:
            await asyncio.sleep(0.2)
        await asyncio.sleep(0.05)
        i += 1


async def client(cx: httpx.AsyncClient, k: int, until: float, stats: dict):
    i = k
    while time.perf_counter() < until:
        if i % 6 == 5:
            name = "job"
            t0 = time.perf_counter()
            try:
                r = await cx.post("/api/jobs/simulate", json={"model": MODEL, "duration_s": 0.1})
                if r.status_code == 202:
                    url = r.headers["location"]
                    while True:
                        s = await cx.get(url)
                        if s.status_code != 200:
                            raise RuntimeError(f"job status {s.status_code}")
                        if s.json()["status"] in ("succeeded", "failed", "cancelled"):
                            ok = s.json()["status"] == "succeeded"
                            break
                        await asyncio.sleep(0.05)
                    code = 200 if ok else 500
                else:
                    code = r.status_code
            except Exception:  # noqa: BLE001 - any transport error is an error of the run
                code = -1
        else:
            name, method, path, body = REQUESTS[i % 6]
            t0 = time.perf_counter()
            try:
                r = await (cx.get(path) if method == "GET" else cx.post(path, json=body))
                code = r.status_code
            except Exception:  # noqa: BLE001
                code = -1
        dt = (time.perf_counter() - t0) * 1e3
        st = stats.setdefault(name, {"ms": [], "errors": 0, "throttled": 0, "codes": {}})
        st["codes"][str(code)] = st["codes"].get(str(code), 0) + 1
        if code == 429:
            st["throttled"] += 1
            await asyncio.sleep(0.2)
        elif 200 <= code < 300:
            st["ms"].append(dt)
        else:
            st["errors"] += 1
        i += 1


async def run(url, clients, seconds, heavy=0):
    stats: dict = {}
    n = clients + heavy
    limits = httpx.Limits(max_connections=n, max_keepalive_connections=n)
    async with httpx.AsyncClient(base_url=url, timeout=120.0, limits=limits) as cx:
        until = time.perf_counter() + seconds
        if heavy:
            await asyncio.gather(
                *(heavy_client(cx, k, until, stats) for k in range(heavy)),
                *(cheap_client(cx, k, until, stats) for k in range(clients)),
            )
        else:
            await asyncio.gather(*(client(cx, k, until, stats) for k in range(clients)))
    return stats


PROBE = """
import json, sys, time, httpx
url, until = sys.argv[1], float(sys.argv[2])
ms = []
with httpx.Client(base_url=url, timeout=30.0) as cx:
    while time.time() < until:
        t0 = time.perf_counter()
        try:
            code = cx.get("/api/health").status_code
        except Exception:
            code = -1
        ms.append(((time.perf_counter() - t0) * 1e3, code))
        time.sleep(0.05)
json.dump(ms, sys.stdout)
"""


def start_probe(url: str, seconds: float) -> subprocess.Popen:
    """The health prober: a process of its own, so that its timings hold no client-side waiting."""
    return subprocess.Popen(
        [sys.executable, "-c", PROBE, url, str(time.time() + seconds)], stdout=subprocess.PIPE, text=True
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--heavy-clients", type=int, default=0, help="clients sending heavy hysteresis")
    ap.add_argument("--database-url", default=None, help="server database (DMFLAB_DATABASE_URL); default SQLite")
    args = ap.parse_args()
    load_before = os.getloadavg()  # other work on the machine, before the server starts
    port = free_port()
    data = tempfile.mkdtemp(prefix="dmflab-load-")
    env = dict(os.environ, DMFLAB_DATA_DIR=data)
    if args.database_url:
        env["DMFLAB_DATABASE_URL"] = args.database_url
    proc = subprocess.Popen(
        [sys.executable, "-m", "dmflab", "serve", "--host", "127.0.0.1", "--port", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(240):
            try:
                if httpx.get(url + "/api/health", timeout=1.0).json().get("kernels_warm"):
                    break
            except Exception:  # noqa: BLE001 - not up yet
                pass
            time.sleep(0.5)
        else:
            raise SystemExit(f"the server at {url} did not become ready (kernels warm) within 120 s")
        probe = start_probe(url, args.seconds)
        stats = asyncio.run(run(url, args.clients, args.seconds, args.heavy_clients))
        probed = json.loads(probe.communicate(timeout=120)[0] or "[]")
        for ms, code in probed:
            _record(stats, "health-probe", code, ms)
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    out = {
        "clients": args.clients,
        "heavy_clients": args.heavy_clients,
        "seconds": args.seconds,
        "cpus": os.cpu_count(),
        "load": os.getloadavg(),
        "load_before": load_before,
        "database": (args.database_url or "sqlite").split(":", 1)[0].split("+", 1)[0],
        "kinds": {},
    }
    total_err = 0
    for name, st in sorted(stats.items()):
        ms = st["ms"]
        out["kinds"][name] = dict(
            ok=len(ms),
            errors=st["errors"],
            throttled_429=st["throttled"],
            codes=st["codes"],
            median_ms=statistics.median(ms) if ms else None,
            p95_ms=pct(ms, 0.95),
            p99_ms=pct(ms, 0.99),
            max_ms=max(ms) if ms else None,
        )
        total_err += st["errors"]
        print(
            f"{name:11s} ok {len(ms):5d}  errors {st['errors']:3d}  429 {st['throttled']:4d}  "
            f"median {out['kinds'][name]['median_ms'] or 0:8.1f} ms  p95 {out['kinds'][name]['p95_ms'] or 0:8.1f} ms  "
            f"p99 {out['kinds'][name]['p99_ms'] or 0:8.1f} ms  codes {st['codes']}"
        )
    allms = [m for st in stats.values() for m in st["ms"]]
    out["all"] = dict(ok=len(allms), errors=total_err, p95_ms=pct(allms, 0.95), median_ms=statistics.median(allms))
    print(f"all         ok {len(allms):5d}  errors {total_err:3d}  p95 {out['all']['p95_ms']:.1f} ms")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
