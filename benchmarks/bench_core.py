"""Issue 2 performance: compiled kernel vs the scipy reference, side by side in one run.

    python benchmarks/bench_core.py [--repeat 7] [--json out.json]

1. arc-spring-5-mass at 6000 rpm with a 2nd-order torque fluctuation: wall time of one simulated
   second on one core after warm-up, at the accuracy of solve_ivp with rtol = 1e-6 (errors measured
   against a tight compiled run, rtol 1e-11), and the speed ratio to the reference path.
2. heavy-duty-sliding-shoe: wall time of one simulated second (rtol 1e-6), its accuracy against a
   tight run, and the ratio to the reference path.
Accuracy: the largest difference of the model's main signals (speeds, a spring torque, a twist)
relative to their range over the second.
Medians over --repeat runs (these machines are noisy).
"""

from __future__ import annotations

import argparse
import json
import os
import platform

import numpy as np
from _timing import timed

import dmflab
from dmflab.models import build_preset
from dmflab.solvers.reference import simulate_reference
from dmflab.solvers.simulate import simulate


def pin_one_core():
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass


def rel_error(result, truth, names):
    """Largest difference of the named signals relative to their range over the run."""
    return max(
        float(np.max(np.abs(result.signal(n) - truth.signal(n))) / max(np.ptp(truth.signal(n)), 1e-12)) for n in names
    )


def bench_model(name, signals, repeat, ref_repeat, duration=1.0):
    from dmflab.solvers.assembly import assemble
    from dmflab.solvers.simulate import SimulationResult, sample_signals

    model = build_preset(name)
    asm = assemble(model)
    t = np.linspace(0, duration, 2001)
    simulate(model, duration=0.01)  # warm-up: load the cached kernels
    truth = simulate(model, duration=duration, n_output=t.size, rtol=1e-11)
    ref_time, (t_ref, y_ref, info) = timed(
        lambda: simulate_reference(model, duration=duration, t_eval=t, rtol=1e-6, method="RK45"), ref_repeat
    )
    ref_res = SimulationResult(
        model_name=name,
        time=t_ref,
        states=y_ref,
        state_names=asm.state_names,
        signals=sample_signals(asm, t_ref, y_ref),
        signal_names=tuple(asm.signal_columns()),
        stats=truth.stats,
        final_state=y_ref[-1],
    )
    ref_err = rel_error(ref_res, truth, signals)
    rows = []
    for rtol in (1e-5, 3e-6, 1e-6, 1e-7):
        tk, res = timed(lambda: simulate(model, duration=duration, n_output=t.size, rtol=rtol), repeat)  # noqa: B023
        err = rel_error(res, truth, signals)
        rows.append(
            dict(
                rtol=rtol,
                wall_ms=tk * 1e3,
                error=err,
                steps=res.stats.steps,
                rejected=res.stats.rejected,
                impacts=res.stats.events,
                method=res.stats.method,
                integrator_ms=res.stats.wall_time * 1e3,
            )
        )
    # the loosest compiled tolerance at least as accurate as solve_ivp(rtol=1e-6)
    matched = next((r for r in rows if r["error"] <= ref_err), rows[-1])
    same = next(r for r in rows if r["rtol"] == 1e-6)
    return dict(
        model=name,
        duration_s=duration,
        signals=signals,
        reference=dict(
            method="solve_ivp RK45, plain-Python RHS",
            rtol=1e-6,
            wall_ms=ref_time * 1e3,
            error=ref_err,
            nfev=info["nfev"],
        ),
        compiled=rows,
        matched_accuracy=matched,
        ratio_matched=ref_time / (matched["wall_ms"] / 1e3),
        ratio_same_rtol=ref_time / (same["wall_ms"] / 1e3),
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--ref-repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    ap.add_argument(
        "--duration",
        type=float,
        default=1.0,
        help="simulated seconds per run (1.0 for the quoted figures; run_all --quick uses 0.05 to check it runs)",
    )
    args = ap.parse_args()
    pin_one_core()
    warm = dmflab.warmup()
    results = dict(
        machine=dict(python=platform.python_version(), cpu=platform.processor() or platform.machine(), cores_used=1),
        warmup_s=warm,
        benchmarks=[],
    )
    specs = [
        ("arc-spring-5-mass", ["primary.speed", "secondary.speed", "S6.torque", "m3.angle"]),
        ("heavy-duty-sliding-shoe", ["secondary.speed", "secondary.angle", "k3.torque", "k2.twist"]),
    ]
    for name, states in specs:
        r = bench_model(name, states, args.repeat, args.ref_repeat, duration=args.duration)
        results["benchmarks"].append(r)
        print(f"\n{name}: {args.duration:g} simulated s (medians of {args.repeat} runs, 1 core)")
        print(
            f"  reference  solve_ivp RK45 rtol 1e-6: {r['reference']['wall_ms']:9.1f} ms   error {r['reference']['error']:.2e}"
        )
        for row in r["compiled"]:
            print(
                f"  compiled   {row['method']} rtol {row['rtol']:.0e}:   {row['wall_ms']:9.2f} ms   error {row['error']:.2e}  "
                f"steps {row['steps']} (rejected {row['rejected']}, impacts {row['impacts']})"
            )
        m = r["matched_accuracy"]
        print(
            f"  at solve_ivp's accuracy: rtol {m['rtol']:.0e}, {m['wall_ms']:.2f} ms  → {r['ratio_matched']:.0f}× faster; "
            f"same rtol: {r['ratio_same_rtol']:.0f}×"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
