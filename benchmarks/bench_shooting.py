"""Shooting, Floquet multipliers, coexisting solutions and the sweeps' path check: medians of warm runs
(numba kernels compiled by a first, untimed run).

    python benchmarks/bench_shooting.py [--repeat 3] [--skip-heavy]

1. the `duffing` preset's shooting branch 25–45 Hz (pseudo-arclength on the period map, monodromy by
   forward differences, Floquet multipliers at every point): points, folds, wall time;
2. one shooting solve of the heavy-duty DMF at 450 rpm (the cost of one point of a speed continuation
   by shooting: n + 1 period maps per Newton iteration);
3. the coexisting-solution search on the arc-spring DMF at ±5°, 20 Hz (11 starts);
4. the path check of a warm-started sweep (dynamic_stiffness_sweep with and without path_check;
   arc-spring, 10 points 2–20 Hz, ±5°) and of an order track (heavy-duty DMF, 300–700 rpm in 25 rpm):
   the added time in per cent.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from _timing import timed  # noqa: E402

from dmflab.models.presets import build_preset  # noqa: E402
from dmflab.solvers.assembly import assemble  # noqa: E402

DEG = math.pi / 180
RPM = 2 * math.pi / 60


def duffing_branch():
    from dmflab.analyses.shooting import shooting_branch
    return shooting_branch(lambda f: assemble(build_preset("duffing", {"frequency": f})), lambda f: 1 / f, None, 25.0,
                           lam_range=(25.0, 45.0), signal="rotor.angle", tol=1e-8, step=0.05, step_max=0.2,
                           max_points=200, workers=1)


def heavy_shoot():
    from dmflab.analyses.order_tracking import _fundamental_period
    from dmflab.analyses.shooting import shoot
    from dmflab.analyses.steady_state import periodic_steady_state
    m = build_preset("heavy-duty-sliding-shoe").with_speed(450 * RPM)
    asm = assemble(m)
    T, _ = _fundamental_period(m, 450 * RPM, (2.0,))
    ss = periodic_steady_state(asm, T, tol=1e-4, method="integration")   # a start near the orbit
    return shoot(asm, T, ss.states[0], tol=1e-6, central=True, fd_step=1e-5, max_iter=4, workers=1)


def arc_coexisting():
    from dmflab.analyses.coexisting import coexisting_solutions
    from dmflab.analyses.rig import torsion_rig
    rig = torsion_rig(build_preset("arc-spring-5-mass"), amplitude=5 * DEG, frequency=20.0, speed=0.0,
                      driven="secondary", held="primary")
    return coexisting_solutions(assemble(rig), 1 / 20.0, signal="primary.torque")


def ds_sweep(check):
    from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
    return dynamic_stiffness_sweep(build_preset("arc-spring-5-mass"), frequencies=np.linspace(2, 20, 10),
                                   amplitudes=[5 * DEG], speed=0.0, method="integration", path_check=check)


def track(check):
    from dmflab.analyses.order_tracking import order_track
    return order_track(build_preset("heavy-duty-sliding-shoe"), speeds=np.arange(300, 701, 25) * RPM, orders=(2.0,),
                       signals=("k3.twist",), method="integration", path_check=check)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-heavy", action="store_true")
    a = ap.parse_args()
    duffing_branch()   # compile
    t, br = timed(duffing_branch, a.repeat)
    print(f"duffing shooting branch 25–45 Hz: {br.lam.size} points, folds at "
          f"{', '.join(f'{f:.3f} Hz' for f, _ in br.folds)}, median {t:.2f} s ({t / br.lam.size * 1e3:.1f} ms/point)")
    t, cs = timed(arc_coexisting, a.repeat)
    print(f"arc-spring ±5°, 20 Hz coexisting search: {cs.n_starts} starts, {len(cs.orbits)} distinct orbits, "
          f"family={cs.family}, median {t:.2f} s")
    t0, _ = timed(lambda: ds_sweep(False), a.repeat)
    t1, sw = timed(lambda: ds_sweep(True), a.repeat)
    print(f"dynamic stiffness sweep (arc-spring, 10 points): {t0:.2f} s without, {t1:.2f} s with the path check "
          f"(+{(t1 / t0 - 1) * 100:.0f} %); flagged points: {int(np.sum(sw.path_dependent))}")
    if a.skip_heavy:
        return
    t, orb = timed(heavy_shoot, 1)
    print(f"heavy-duty 450 rpm: integration start + shooting polish {t:.2f} s, converged={orb.converged}, "
          f"{orb.periods_integrated:.0f} periods, max|μ| {orb.spectral_radius:.3f}")
    t0, _ = timed(lambda: track(False), 1)
    t1, tr = timed(lambda: track(True), 1)
    print(f"order track (heavy-duty, 17 speeds): {t0:.2f} s without, {t1:.2f} s with the path check "
          f"(+{(t1 / t0 - 1) * 100:.0f} %); flagged speeds: {int(np.sum(tr.path_dependent))}")


if __name__ == "__main__":
    main()
