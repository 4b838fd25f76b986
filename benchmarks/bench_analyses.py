"""Issue 3 performance, each figure next to its reference in one run (medians; machines are noisy).

    python benchmarks/bench_analyses.py [--repeat 5] [--json benchmarks/results/analyses.json] [--only loop,...]

1. one steady-state hysteresis loop of arc-spring-5-mass (rig at standstill, ±40° at 0.5 Hz as 001 Fig 5), cold
   start — target ≤ 50 ms; interleaved with a yardstick for this noisy machine: integrating 3
   periods of the same rig (what a loop cost before 2026-12-17);
2. a dynamic-stiffness sweep of equivalent-fractional (002), 30 frequencies × 3 amplitudes (1–30 Hz;
   2.5, 3.5, 5° at 20° pretwist, 002 Table 2), method "auto" (harmonic balance: the model is smooth)
   — target ≤ 2 s. (arc-spring-5-mass at standstill with amplitudes inside its 5° free play is
   irregular — stick/slip of the floating spring masses — and is not a sweep to time;)
   the periods per point of a warm-started sweep (target ≤ 5) are those of item 3's tracks;
3. the heavy-duty-sliding-shoe 2nd-order track of the relative displacement, 50 speeds × 5 joint
   angles (150–1200 rpm; 3, 6, 9, 12, 15°) at tol 1e-4 on a 2-process pool, one joint angle per
   task — target ≤ 5 s on 2 cores; the serial time is the reference; periods per point (target
   ≤ 5) per joint angle, and the same tracks at tol 1e-3 with the largest change of an amplitude;
4. harmonic balance against integration until settled at the same accuracy (tol 1e-4) on
   equivalent-fractional, 10 frequencies at 3.5° and 20° pretwist — target ratio ≥ 10.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from _timing import timed

import dmflab
from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
from dmflab.analyses.hysteresis import hysteresis_loop
from dmflab.analyses.order_tracking import order_track
from dmflab.models import build_preset

DEG = math.pi / 180
RPM = math.pi / 30
REL = "primary.angle - secondary.angle"


def _three_periods(model):
    """The yardstick, timed in the same run: integrating 3 periods of the same rig at rtol 1e-5 from
    the linearised start, what a loop cost before 2026-12-17 (3 periods; 111 ms on 2026-12-15)."""
    from dmflab.analyses.rig import rig_sides, torsion_rig
    from dmflab.analyses.steady_state import linear_harmonic_start
    from dmflab.solvers.assembly import assemble
    from dmflab.solvers.simulate import integrate

    driven, held = rig_sides(model, None, None)
    asm = assemble(torsion_rig(model, amplitude=40 * DEG, frequency=0.5, speed=0.0, driven=driven, held=held))
    y = linear_harmonic_start(asm, 2.0)
    t_out = np.linspace(0.0, 2.0, 361)
    for _ in range(3):
        _, y, _, _ = integrate(asm, y, 0.0, 2.0, t_out, rtol=1e-5)
    return y


def bench_loop(repeat):
    model = build_preset("arc-spring-5-mass")
    ts, tb = [], []
    for _ in range(repeat):  # interleaved, so that both see the same machine
        t1, loop = timed(lambda: hysteresis_loop(model, amplitude=40 * DEG, frequency=0.5, speed=0.0, samples=360), 1)
        t2, _ = timed(lambda: _three_periods(model), 1)
        ts.append(t1)
        tb.append(t2)
    t, t_before = float(np.median(ts)), float(np.median(tb))
    return dict(
        median_s=t,
        target_s=0.05,
        periods=loop.periods,
        kind=loop.steady_kind,
        loop_area_J=loop.metrics.loop_area,
        yardstick_3_periods=dict(median_s=t_before, ratio_to_loop=t_before / t),
    )


def bench_sweep(repeat):
    model = build_preset("equivalent-fractional")
    f = np.linspace(1, 30, 30)
    kw = dict(frequencies=f, amplitudes=np.array([2.5, 3.5, 5.0]) * DEG, pretwists=(20 * DEG,), speed=0.0)
    t, sw = timed(lambda: dynamic_stiffness_sweep(model, **kw), repeat)
    # the same 90 points by warm-started integration, for reference (one run)
    t_int, sw_int = timed(lambda: dynamic_stiffness_sweep(model, method="integration", **kw), 1)
    return dict(
        median_s=t,
        target_s=2.0,
        method=sw.method,
        kinds=sorted(set(sw.kinds.ravel().tolist())),
        integration_s=t_int,
        integration_periods_per_point=sw_int.mean_periods_per_point,
    )


def _track(joint, tol=1e-4):
    model = build_preset("heavy-duty-sliding-shoe", {"joint_angle": joint})
    tr = order_track(model, speeds=np.linspace(150, 1200, 50) * RPM, orders=(2.0,), signals=(REL,), tol=tol)
    return tr.amplitude(REL, 2.0), float(np.mean(tr.periods))


def _track_coarse(joint):
    return _track(joint, 1e-3)


def bench_tracks(repeat):
    joints = [3.0, 6.0, 9.0, 12.0, 15.0]
    t_serial, serial = timed(lambda: [_track(j) for j in joints], 1)
    with ProcessPoolExecutor(2, initializer=dmflab.warmup) as ex:
        list(ex.map(_track, [3.0, 3.0]))  # workers warm (kernels loaded) before timing
        t_par, par = timed(lambda: list(ex.map(_track, joints)), repeat)
        # the same tracks at tol 1e-3: periods per point, and how far the amplitudes move
        t_coarse, coarse = timed(lambda: list(ex.map(_track_coarse, joints)), 1)
    same = all(np.allclose(a[0], b[0], rtol=1e-6, atol=1e-9) for a, b in zip(serial, par))
    dev = max(float(np.max(np.abs(c[0] - a[0]) / np.max(a[0]))) for a, c in zip(par, coarse))
    return dict(
        median_s_2_workers=t_par,
        serial_s=t_serial,
        speedup=t_serial / t_par,
        target_s=5.0,
        same_result=bool(same),
        mean_periods_per_point=float(np.mean([p for _, p in par])),
        periods_per_point_by_joint=[round(p, 2) for _, p in par],
        target_periods_per_point=5,
        tol_1e3=dict(
            s_2_workers=t_coarse,
            mean_periods_per_point=float(np.mean([p for _, p in coarse])),
            max_relative_amplitude_change=dev,
        ),
    )


def bench_hb(repeat):
    model = build_preset("equivalent-fractional")
    f = np.linspace(3, 30, 10)
    kw = dict(frequencies=f, amplitudes=[3.5 * DEG], pretwists=[20 * DEG], tol=1e-4, speed=0.0)
    # interleaved, so that both see the same machine: per round the median of 5 harmonic-balance
    # sweeps (~10 ms each) and one integrated sweep (~120 ms); the ratio is of the rounds' medians
    t_hbs, t_ints = [], []
    for _ in range(repeat):
        t, hb = timed(lambda: dynamic_stiffness_sweep(model, method="harmonic-balance", **kw), 5)
        t_hbs.append(t)
        t, it = timed(lambda: dynamic_stiffness_sweep(model, method="integration", **kw), 1)
        t_ints.append(t)
    t_hb, t_int = float(np.median(t_hbs)), float(np.median(t_ints))
    ratios = [b / a for a, b in zip(t_hbs, t_ints)]
    dev = float(np.max(np.abs(hb.dynamic_stiffness - it.dynamic_stiffness) / np.max(np.abs(it.dynamic_stiffness))))
    return dict(
        harmonic_balance_s=t_hb,
        integration_s=t_int,
        ratio=t_int / t_hb,
        target_ratio=10.0,
        ratio_per_round_min_max=[min(ratios), max(ratios)],
        max_relative_difference_k_d=dev,
        integration_periods_per_point=it.mean_periods_per_point,
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", default=None)
    ap.add_argument("--only", default=None, help="comma-separated subset of loop,sweep,tracks,harmonic_balance")
    args = ap.parse_args()
    benches = (("loop", bench_loop), ("sweep", bench_sweep), ("tracks", bench_tracks), ("harmonic_balance", bench_hb))
    wanted = set(args.only.split(",")) if args.only else {n for n, _ in benches}
    dmflab.warmup()
    out = dict(machine=dict(cpus=os.cpu_count(), python=platform.python_version(), load=os.getloadavg()))
    for name, fn in benches:
        if name not in wanted:
            continue
        out[name] = fn(args.repeat)
        print(name, json.dumps(out[name]), flush=True)
    out["machine"]["load_after"] = os.getloadavg()
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
