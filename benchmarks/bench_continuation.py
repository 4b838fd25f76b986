"""Nonlinear frequency response: a 200-point harmonic-balance branch of the `duffing` preset (target ≤ 1 s
on one core), medians of repeated warm runs (numba kernels compiled by a first, untimed run).

    python benchmarks/bench_continuation.py [--repeat 7] [--json benchmarks/results/continuation.json]

1. the Duffing branch 25–45 Hz with 5 harmonics, at most 200 points
   (step_max 0.03: the whole branch is then 200 points; continuation with Hill stability at every point
   and fold location);
2. the same with 1 and 9 harmonics (the cost of the harmonics);
3. a plain 200-point up-sweep (Newton per frequency, warm-started; Hill stability per point);
4. the heavy-duty 2nd-order resonance (speed continuation 300–700 rpm): harmonic balance refuses the
   friction / contact model (non-smooth), so this script reports the refusal instead of a time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

sys.path.insert(0, os.path.dirname(__file__))

from _timing import timed  # noqa: E402

from dmflab.analyses.frequency_response import frequency_response  # noqa: E402
from dmflab.errors import ModelError  # noqa: E402
from dmflab.models import build_preset  # noqa: E402


def _branch(model, H, step_max=0.03):
    return frequency_response(model, signal="rotor.angle", from_hz=25, to_hz=45, n_harmonics=H, max_points=200,
                              step_max=step_max)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    model = build_preset("duffing")
    out = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(), "repeat": args.repeat}
    _branch(model, 5)   # compile and warm

    for H in (5, 1, 9):
        t, r = timed(lambda H=H: _branch(model, H), args.repeat)
        b = r.branches[0]
        out[f"branch_H{H}"] = {"median_s": t, "points": int(b.values.size), "stop_reason": b.stop_reason,
                               "last_Hz": float(b.values[-1]), "folds_Hz": [f.frequency_Hz for f in b.folds]}
        print(f"duffing branch, H = {H}: {b.values.size} points in {t * 1e3:.0f} ms (median of {args.repeat}); "
              f"ends at {b.values[-1]:.2f} Hz ({b.stop_reason}); folds at "
              + ", ".join(f"{f.frequency_Hz:.3f} Hz" for f in b.folds))

    t, r = timed(lambda: frequency_response(model, signal="rotor.angle", from_hz=25, to_hz=45, continuation=False,
                                            n_sweep=200), args.repeat)
    out["sweep_200"] = {"median_s": t}
    print(f"duffing plain up-sweep, 200 points, H = 5: {t * 1e3:.0f} ms (median of {args.repeat})")

    try:
        frequency_response(build_preset("heavy-duty-sliding-shoe"), signal="secondary.speed", from_hz=10, to_hz=23)
        out["heavy_duty"] = "ran"
    except ModelError as exc:
        out["heavy_duty"] = f"refused: {exc}"
        print(f"heavy-duty speed continuation: refused — {exc}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
