"""Linear fast path: DMF Lab's receptance solve against its old steady-state path and against the
independent `opentorsion` package, same chain, in one run (medians; these machines are noisy).

    python benchmarks/bench_linear_fast_path.py [--repeat 5] [--frequencies 500] [--old-every 10]
                                                [--json benchmarks/results/linear_fast_path.json]

Chain of n = 3 and 10 inertias (J 0.05…0.2 kg·m²), springs 400…1500 N·m/rad and dampers
0.2…1 N·m·s/rad between neighbours, the last node held by a PI speed controller (k_p = 2 N·m·s/rad,
k_i = 40 N·m/rad; in opentorsion a disk damper and stiffness to ground), a unit torque at the first
node, 500 frequencies 1–100 Hz. Timed:
  receptance   dmflab.analyses.receptance.frequency_response (assembling the matrices included);
  opentorsion  Assembly.ss_response on the same matrices (assembly excluded: built once);
  old path     order_track(method="integration") at speeds 2πf (order 1 of an OrderTorque of
               1 mN·m), DMF Lab's warm-started periodic steady states — timed on every
               `--old-every`-th frequency (cost per frequency × 500 for the ratio: integrating all
               500 five times would occupy the shared machine for many minutes).
Also reported: the largest relative difference of the complex responses between the three.
"""

from __future__ import annotations

import argparse
import json
import os
import platform

import numpy as np
from _timing import timed

from dmflab.analyses.order_tracking import order_track
from dmflab.analyses.receptance import frequency_response, linear_network
from dmflab.models.elements import Spring, ViscousDamper
from dmflab.models.excitations import OrderTorque, SpeedControl
from dmflab.models.network import Inertia, Model

KP, KI = 2.0, 40.0


def chain(n: int, *, forcing: float = 0.0, speed: float = 0.0) -> Model:
    J = np.linspace(0.05, 0.2, n)
    k = np.linspace(400.0, 1500.0, n - 1)
    c = np.linspace(0.2, 1.0, n - 1)
    names = [f"n{i}" for i in range(n)]
    els = []
    for i in range(n - 1):
        els += [Spring(name=f"k{i}", a=names[i], b=names[i + 1], stiffness=float(k[i])),
                ViscousDamper(name=f"c{i}", a=names[i], b=names[i + 1], damping=float(c[i]))]
    torques = [SpeedControl(node=names[-1], kp=KP, ki=KI)]
    if forcing:
        torques.append(OrderTorque(node="n0", orders=(1.0,), amplitudes=(forcing,)))
    return Model(name=f"chain{n}", inertias=tuple(Inertia(name=x, inertia=float(j)) for x, j in zip(names, J)),
                 elements=tuple(els), torques=tuple(torques), speed=speed)


def opentorsion_chain(n: int):
    import opentorsion as ot
    J = np.linspace(0.05, 0.2, n)
    k = np.linspace(400.0, 1500.0, n - 1)
    c = np.linspace(0.2, 1.0, n - 1)
    disks = [ot.Disk(i, I=float(J[i])) for i in range(n - 1)] + [ot.Disk(n - 1, I=float(J[-1]), c=KP, k=KI)]
    shafts = [ot.Shaft(i, i + 1, k=float(k[i]), c=float(c[i]), I=0.0) for i in range(n - 1)]
    return ot.Assembly(shafts, disk_elements=disks)


def run(n: int, f: np.ndarray, repeat: int, old_every: int) -> dict:
    w = 2 * np.pi * f
    model = chain(n)
    signals = tuple(f"n{i}.angle" for i in range(n))
    t_rec, fr = timed(lambda: frequency_response(model, frequencies=f, node="n0", signals=signals), repeat)
    X = np.array([fr.responses[s] for s in signals])
    net = linear_network(model)
    t_solve, _ = timed(lambda: net.solve(w, np.pad(np.ones((w.size, 1), complex), ((0, 0), (0, n - 1)))), repeat)

    asm = opentorsion_chain(n)
    U = np.zeros((n, f.size), complex)
    U[0] = 1.0
    t_ot, (q, _) = timed(lambda: asm.ss_response(U, w), repeat)
    d_ot = float(np.max(np.abs(X - q) / np.max(np.abs(q), axis=0)))

    # old path: order 1 of a small order torque, one steady state per speed Ω = ω
    sub = f[::old_every]
    amp = 1e-3   # N·m: keeps the order torque's phase modulation (its angle dependence) ~1e-9
    forced = chain(n, forcing=amp, speed=float(2 * np.pi * sub[0]))
    t_old, tr = timed(lambda: order_track(forced, speeds=2 * np.pi * sub, orders=(1.0,), signals=signals,
                                          method="integration"), repeat)
    X_sub = X[:, ::old_every]
    d_old = float(np.max(np.abs(np.array([tr.amplitudes[s][:, 0] for s in signals]) / amp - np.abs(X_sub))
                         / np.max(np.abs(X_sub), axis=0)))
    t_old_full = t_old * f.size / sub.size
    return dict(n=n, frequencies=int(f.size), receptance_s=t_rec, receptance_solve_only_s=t_solve,
                opentorsion_s=t_ot, old_path_s_measured=t_old, old_path_frequencies=int(sub.size),
                old_path_s_for_all=t_old_full, periods_per_point=float(np.mean(tr.periods)),
                ratio_opentorsion_over_receptance=t_ot / t_rec, ratio_old_over_receptance=t_old_full / t_rec,
                max_rel_diff_opentorsion=d_ot, max_rel_diff_old_amplitude=d_old)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--frequencies", type=int, default=500)
    ap.add_argument("--old-every", type=int, default=10)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    f = np.linspace(1.0, 100.0, a.frequencies)
    # warm the numba kernels and LAPACK before timing
    run(3, f[:20], 1, 10)
    rows = [run(n, f, a.repeat, a.old_every) for n in (3, 10)]
    for r in rows:
        print(f"n={r['n']:2d}, {r['frequencies']} frequencies: receptance {1e3 * r['receptance_s']:.2f} ms "
              f"(solve only {1e3 * r['receptance_solve_only_s']:.2f} ms), opentorsion {1e3 * r['opentorsion_s']:.2f} ms "
              f"→ opentorsion/receptance {r['ratio_opentorsion_over_receptance']:.1f}×; old path "
              f"{r['old_path_s_measured']:.2f} s for {r['old_path_frequencies']} frequencies "
              f"({r['periods_per_point']:.1f} periods/point) ≈ {r['old_path_s_for_all']:.1f} s for all "
              f"→ old/receptance {r['ratio_old_over_receptance']:.0f}×; max rel diff vs opentorsion "
              f"{r['max_rel_diff_opentorsion']:.1e}, vs old path (amplitude) {r['max_rel_diff_old_amplitude']:.1e}")
    if a.json:
        os.makedirs(os.path.dirname(a.json) or ".", exist_ok=True)
        with open(a.json, "w") as fh:
            json.dump(dict(machine=platform.platform(), cpus=os.cpu_count(), repeat=a.repeat, rows=rows), fh, indent=1)


if __name__ == "__main__":
    main()
