"""Is angle-dependent friction identifiable on order tracks next to a stiffening stage? The exact profile.

Tracks of driveline-4cyl with a hidden stage (40 N·m/° beyond 13°) and angle-dependent friction
(p1 = 0.3 N·m/°), 2 % noise, seed 7 — the data of
tests/diagnosis/test_order_diagnosis_evidence.py::test_two_hidden_effects_are_both_named. For each p1
the stage's stiffness and the DMF damping (c_dmf, T_hyst) are refitted on the core (no response
surface) with dmflab.calibration.identify; printed: the in-sample χ² = Σ((ln A − ln A_meas)/σ)² of
the fit. A χ² rise of 3.84 from the minimum bounds the 95 % profile-likelihood interval of p1.

    .venv/bin/python benchmarks/bench_diagnosis_orders_profile.py [--p1 0,0.3] [--loads 0.2,0.4] [--noise 0.02]

Each point is one bounded least-squares fit of three parameters on the core (~12 evaluations of 16
order amplitudes: ~30 s on an idle machine).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dmflab.calibration import identify
from dmflab.diagnosis.orders import OrderModel, read_order_data, simulate_order_tracks

STAGE = {"stiffening_stage.stiffness_Nm_per_deg": 40.0, "stiffening_stage.knee_deg": 13.0}


class Residuals:
    """(ln A − ln A_meas)/σ of the preset + stage (+ angle-dependent friction p1) at damping (c_dmf, T_hyst)."""

    def __init__(self, om, y, sigma, p1):
        self.om, self.y, self.sigma, self.p1 = om, y, sigma, p1

    def __call__(self, v):
        effects = ("stiffening_stage",) + (("angle_dependent_friction",) if self.p1 > 0 else ())
        p = {
            "stiffening_stage.stiffness_Nm_per_deg": v["k2"],
            "stiffening_stage.knee_deg": STAGE["stiffening_stage.knee_deg"],
            "angle_dependent_friction.p1_Nm_per_deg": self.p1,
        }
        A = self.om.amplitudes(effects, p, base={"c_dmf": v["c_dmf"], "T_hyst": v["T_hyst"]})
        return (np.log(A) - self.y) / self.sigma


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--p1", default="0,0.3", help="p1 values [N·m/°], comma-separated")
    ap.add_argument("--loads", default="0.2,0.4")
    ap.add_argument("--noise", type=float, default=0.02)
    args = ap.parse_args()
    loads = tuple(float(x) for x in args.loads.split(","))
    hidden = {"stiffening_stage": STAGE, "angle_dependent_friction": {"angle_dependent_friction.p1_Nm_per_deg": 0.3}}
    data = read_order_data(simulate_order_tracks(hidden=hidden, seed=7, loads=loads, noise=args.noise))
    om = OrderModel(data, "driveline-4cyl")
    y = np.log(data.amplitude)
    print(f"{data.amplitude.size} amplitudes, σ = {data.sigma:.4f} ({data.noise_source})")
    for p1 in (float(x) for x in args.p1.split(",")):
        t0 = time.perf_counter()
        # start T_hyst where the friction's mean level would put it (p1·|θ| ≈ p1·12° on average)
        x0 = {"k2": 40.0, "c_dmf": 3.0, "T_hyst": max(1.0, 8.0 + (0.3 - p1) * 12.0)}
        ident = identify(
            Residuals(om, y, data.sigma, p1),
            bounds={"k2": (0.0, 150.0), "c_dmf": (0.5, 10.0), "T_hyst": (0.0, 30.0)},
            x0=x0,
            global_search=None,
            max_nfev=12,
            diff_step=0.01,
        )
        r = Residuals(om, y, data.sigma, p1)(ident.values)
        fitted = ", ".join(f"{k} {v:.3g}" for k, v in ident.values.items())
        print(f"p1 = {p1:g} N·m/°: χ² = {float(r @ r):.2f} ({fitted}; {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
