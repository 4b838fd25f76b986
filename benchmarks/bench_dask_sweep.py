"""Scale-out benchmark: a 500-point steady-state speed sweep on a Dask LocalCluster.

Each point is the periodic steady state of `arc-spring-5-mass` (001) at one engine speed under its
2nd-order engine torque (forcing period T = 60 / (2·n) [s]), found by dmflab's
`periodic_steady_state`; the point returns the peak-to-peak speed fluctuation of the secondary
flywheel and the peak-to-peak torque of the arc spring end S6 over one period. One task per point is
submitted through `client.get_executor()` (a concurrent.futures executor, the interface the core and
the server use), on a LocalCluster of 1 and then 2 single-threaded worker processes.

    parallel efficiency E = T1 / (2·T2)      (target ≥ 80 %)

T1, T2: wall time of the whole sweep (submit to last result) with 1 and 2 workers, after every worker
has loaded the compiled kernels (`dmflab.warmup()`, not timed). Also reported: the same sweep in
this process without Dask (T0), so T1/T0 is Dask's own overhead. Several repetitions, alternating
1 and 2 workers; the medians are quoted.

    python benchmarks/bench_dask_sweep.py --json benchmarks/results/dask_sweep.json
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import dmflab
from dmflab.analyses.steady_state import periodic_steady_state

PRESET = "arc-spring-5-mass"
ORDER = 2.0  # the preset's engine torque has one order, 2 (4-cylinder 4-stroke engine)
RPM = 2 * np.pi / 60


def steady_point(speed_rpm: float) -> dict:
    """Periodic steady state of the preset at `speed_rpm` [rpm]: secondary speed fluctuation [rpm]
    and S6 torque [N·m], peak to peak over one forcing period."""
    t, c = time.perf_counter(), time.thread_time()
    model = dmflab.build_preset(PRESET, {"speed": speed_rpm})
    asm = dmflab.assemble(model)
    # periodicity judged on the secondary's speed: the spring masses' stick-slip positions may creep
    ss = periodic_steady_state(asm, 60.0 / (ORDER * speed_rpm), observe=["secondary.speed"])
    return {
        "speed_rpm": float(speed_rpm),
        "secondary_speed_pp_rpm": float(np.ptp(ss.signal("secondary.speed")) / RPM),
        "S6_torque_pp_Nm": float(np.ptp(ss.signal("S6.torque"))),
        "kind": ss.kind,
        "converged": bool(ss.converged),
        "periods": int(ss.periods_integrated),
        "pid": os.getpid(),
        "seconds": time.perf_counter() - t,
        "cpu_seconds": time.thread_time() - c,
    }


def sweep(speeds, executor=None) -> tuple[float, list[dict]]:
    """Run the sweep (in this process when executor is None); returns (wall time [s], results in order)."""
    t = time.perf_counter()
    if executor is None:
        results = [steady_point(s) for s in speeds]
    else:
        futures = [executor.submit(steady_point, float(s)) for s in speeds]
        results = [f.result() for f in futures]
    return time.perf_counter() - t, results


def on_cluster(n_workers: int, speeds) -> tuple[float, list[dict]]:
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        client.wait_for_workers(n_workers)
        client.run(dmflab.warmup)  # kernels from numba's cache on every worker, outside the timing
        with client.get_executor(pure=False) as ex:
            return sweep(speeds, ex)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=500, help="sweep points (default 500)")
    ap.add_argument("--speed-min", type=float, default=1000.0, help="lowest engine speed [rpm]")
    ap.add_argument("--speed-max", type=float, default=6000.0, help="highest engine speed [rpm]")
    ap.add_argument("--repeats", type=int, default=3, help="repetitions of the 1- and 2-worker runs")
    ap.add_argument("--json", type=Path, default=None, help="write the figures to this JSON file")
    args = ap.parse_args(argv)

    speeds = np.linspace(args.speed_min, args.speed_max, args.points)
    print(
        f"dmflab {dmflab.__version__}: {args.points} steady-state points of {PRESET}, "
        f"{args.speed_min:.0f}-{args.speed_max:.0f} rpm; {os.cpu_count()} CPUs; kernels warm in {dmflab.warmup():.2f} s"
    )

    sweep(speeds[:4])
    t0, serial = sweep(speeds)
    print(
        f"T0 in-process, no Dask: {t0:.2f} s ({1e3 * t0 / args.points:.1f} ms per point, "
        f"{sum(r['cpu_seconds'] for r in serial):.1f} s CPU; load average {os.getloadavg()[0]:.1f})"
    )
    t1s, t2s = [], []
    for k in range(args.repeats):
        for n, store in ((1, t1s), (2, t2s)):
            t, results = on_cluster(n, speeds)
            for a, b in zip(results, serial):  # the cluster computes what this process computes
                assert a["speed_rpm"] == b["speed_rpm"] and a["kind"] == b["kind"]
                assert abs(a["secondary_speed_pp_rpm"] - b["secondary_speed_pp_rpm"]) <= 1e-9 * max(
                    1.0, b["secondary_speed_pp_rpm"]
                )
            store.append(t)
            used = len({r["pid"] for r in results})
            cpu = sum(r["cpu_seconds"] for r in results)
            print(
                f"  repeat {k + 1}: {n} worker{'s' if n > 1 else ''}: {t:.2f} s (points ran in {used} "
                f"process{'es' if used > 1 else ''}, {cpu:.1f} s CPU in the tasks; load average {os.getloadavg()[0]:.1f})"
            )
    t1, t2 = statistics.median(t1s), statistics.median(t2s)
    eff = t1 / (2 * t2)
    eff_best = min(t1s) / (2 * min(t2s))
    kinds = {k: sum(r["kind"] == k for r in serial) for k in ("periodic", "period-2", "irregular")}
    peak = max(serial, key=lambda r: r["secondary_speed_pp_rpm"])
    print(f"T1 = {t1:.2f} s, T2 = {t2:.2f} s (medians of {args.repeats}); Dask overhead T1/T0 = {t1 / t0:.3f}")
    print(
        f"parallel efficiency T1/(2·T2) = {100 * eff:.1f} % from the medians, {100 * eff_best:.1f} % from the "
        f"best runs (target >= 80 %)"
    )
    print(
        f"steady states: {kinds}; largest secondary speed fluctuation {peak['secondary_speed_pp_rpm']:.1f} rpm p-p "
        f"at {peak['speed_rpm']:.0f} rpm"
    )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps(
                {
                    "benchmark": "dask_sweep",
                    "preset": PRESET,
                    "points": args.points,
                    "speed_rpm": [args.speed_min, args.speed_max],
                    "repeats": args.repeats,
                    "T0_s": t0,
                    "T1_s": t1s,
                    "T2_s": t2s,
                    "T1_median_s": t1,
                    "T2_median_s": t2,
                    "efficiency": eff,
                    "efficiency_best": eff_best,
                    "dask_overhead_T1_over_T0": t1 / t0,
                    "kinds": kinds,
                    "cpus": os.cpu_count(),
                    "python": platform.python_version(),
                    "dmflab": dmflab.__version__,
                    "sweep": [{k: v for k, v in r.items() if k != "pid"} for r in serial],
                },
                indent=1,
            )
            + "\n"
        )
    return 0 if eff >= 0.8 else 1


if __name__ == "__main__":
    sys.exit(main())
