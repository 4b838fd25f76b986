"""`dmflab coexisting`: every distinct steady loop of a DMF on the torsion rig at one amplitude and
frequency (analyses/coexisting.py, hysteresis.coexisting_loops), with stability and basin hits."""

from __future__ import annotations

import numpy as np

from ..cli import add_model_args, model_from_args, register
from ..units import DEG, RPM


def _args(p):
    add_model_args(p)
    p.add_argument("--amplitude-deg", type=float, required=True, help="rig amplitude θ0 [°]")
    p.add_argument("--frequency-hz", type=float, required=True, help="rig frequency [Hz]")
    p.add_argument("--pretwist-deg", type=float, default=0.0, help="rig pretwist Θ [°]")
    p.add_argument("--speed-rpm", type=float, default=0.0, help="DMF speed during the test [rpm] (default standstill)")
    p.add_argument("--free-angle-deg", type=float, default=5.0, help="spread of the starts over the free angle [°]")
    p.add_argument("--loops", action="store_true", help="include each loop's twist [°] and torque [N·m] samples")


def _run(args):
    from .hysteresis import coexisting_loops

    _, _, model = model_from_args(args)
    loops = coexisting_loops(model, amplitude=args.amplitude_deg * DEG, frequency=args.frequency_hz,
                             pretwist=args.pretwist_deg * DEG, speed=args.speed_rpm * RPM,
                             free_angle=args.free_angle_deg * DEG)
    out = []
    for lp in loops:
        m = lp.metrics
        row = dict(k_dyn_Nm_per_deg=m.dynamic_stiffness * DEG, lag_deg=m.lag_angle / DEG,
                   torque_amplitude_Nm=m.torque_amplitude, loop_area_J=m.loop_area, stable=lp.stable,
                   neutral_multipliers=lp.neutral, basin_hits=lp.basin_hits, starts=list(lp.starts), method=lp.method)
        if args.loops:
            row.update(twist_deg=(np.asarray(lp.twist) / DEG).tolist(), torque_Nm=np.asarray(lp.torque).tolist())
        out.append(row)
    return dict(model=model.name, amplitude_deg=args.amplitude_deg, frequency_Hz=args.frequency_hz,
                pretwist_deg=args.pretwist_deg, speed_rpm=args.speed_rpm, n_solutions=len(out),
                family=any(r["neutral_multipliers"] > 0 for r in out), solutions=out)


register("coexisting", "every distinct steady rig loop at one amplitude and frequency (multi-start search: "
         "free angle, friction stuck/sliding, amplitudes), with Floquet stability and basin hits", _args, _run)
