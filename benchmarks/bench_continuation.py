"""Nonlinear frequency response: a 200-point harmonic-balance branch of the `duffing` preset (target ≤ 1 s
on one core), medians of repeated warm runs (numba kernels compiled by a first, untimed run).

    python benchmarks/bench_continuation.py [--repeat 7] [--json benchmarks/results/continuation.json]

1. the Duffing branch 25–45 Hz with 5 harmonics, at most 200 points
   (step_max 0.03: the whole branch is then 200 points; continuation with Hill stability at every point
   and fold location);
2. the same with 1 and 9 harmonics (the cost of the harmonics);
3. a plain 200-point up-sweep (Newton per frequency, warm-started; Hill stability per point);
4. the heavy-duty 2nd-order resonance (speed continuation 300–700 rpm): harmonic balance refuses the
   friction / contact model (non-smooth), so this script reports the refusal instead of a time;
5. a Jenkins-element (friction) oscillator, Caughey's bilinear hysteresis (tests/analyses/
   test_continuation_jenkins.py), 20–40 Hz with 1 and 5 harmonics: AFT with the slider's return map
   on 512 samples and a differenced Jacobian, against the Duffing 1-harmonic branch of the same run.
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
    return frequency_response(
        model, signal="rotor.angle", from_hz=25, to_hz=45, n_harmonics=H, max_points=200, step_max=step_max
    )


def caughey_model():
    """Caughey's bilinear hysteretic oscillator: J = 0.01 kg·m², k_p = 200 N·m/rad ∥ Jenkins k_j = 200 N·m/rad,
    T_y = 2 N·m, c = 0.1 N·m·s/rad, F = 1 N·m (the test's case)."""
    from dmflab.models.elements import JenkinsFriction, NormalForce, Spring, ViscousDamper
    from dmflab.models.excitations import HarmonicTorque
    from dmflab.models.network import Inertia, Model

    return Model(
        name="caughey",
        inertias=(Inertia(name="mass", inertia=0.01),),
        elements=(
            Spring(name="spring", a="mass", b="ground", stiffness=200.0),
            JenkinsFriction(
                name="slider", a="mass", b="ground", stiffness=200.0, mu=1.0, radius=1.0, normal=NormalForce(bias=2.0)
            ),
            ViscousDamper(name="damper", a="mass", b="ground", damping=0.1),
        ),
        torques=(HarmonicTorque(node="mass", amplitude=1.0, frequency=20.0),),
        speed=0.0,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    model = build_preset("duffing")
    out = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(), "repeat": args.repeat}
    _branch(model, 5)  # compile and warm

    for H in (5, 1, 9):
        t, r = timed(lambda H=H: _branch(model, H), args.repeat)
        b = r.branches[0]
        out[f"branch_H{H}"] = {
            "median_s": t,
            "points": int(b.values.size),
            "stop_reason": b.stop_reason,
            "last_Hz": float(b.values[-1]),
            "folds_Hz": [f.frequency_Hz for f in b.folds],
        }
        print(
            f"duffing branch, H = {H}: {b.values.size} points in {t * 1e3:.0f} ms (median of {args.repeat}); "
            f"ends at {b.values[-1]:.2f} Hz ({b.stop_reason}); folds at "
            + ", ".join(f"{f.frequency_Hz:.3f} Hz" for f in b.folds)
        )

    t, r = timed(
        lambda: frequency_response(model, signal="rotor.angle", from_hz=25, to_hz=45, continuation=False, n_sweep=200),
        args.repeat,
    )
    out["sweep_200"] = {"median_s": t}
    print(f"duffing plain up-sweep, 200 points, H = 5: {t * 1e3:.0f} ms (median of {args.repeat})")

    try:
        frequency_response(build_preset("heavy-duty-sliding-shoe"), signal="secondary.speed", from_hz=10, to_hz=23)
        out["heavy_duty"] = "ran"
    except ModelError as exc:
        out["heavy_duty"] = f"refused: {exc}"
        print(f"heavy-duty speed continuation: refused — {exc}")
    jm = caughey_model()
    frequency_response(jm, signal="mass.angle", from_hz=20, to_hz=40, n_harmonics=1, max_points=5)  # compile
    for H in (1, 5):
        t, r = timed(
            lambda H=H: frequency_response(
                jm, signal="mass.angle", from_hz=20, to_hz=40, n_harmonics=H, max_points=200
            ),
            args.repeat,
        )
        b = r.branches[0]
        out[f"jenkins_H{H}"] = {
            "median_s": t,
            "points": int(b.values.size),
            "ratio_to_duffing_H1": t / out["branch_H1"]["median_s"],
        }
        print(
            f"Jenkins (Caughey) branch 20–40 Hz, H = {H}: {b.values.size} points in {t * 1e3:.0f} ms "
            f"(median of {args.repeat}); {t / out['branch_H1']['median_s']:.1f}× the duffing H = 1 branch"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
