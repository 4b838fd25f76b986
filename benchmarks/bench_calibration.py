"""Issue 4 performance (medians; machines are noisy).

    python benchmarks/bench_calibration.py [--repeat 3] [--json benchmarks/results/calibration.json]

1. the 003 nominal sweep of driveline-4cyl: 2 loads (20, 40 % throttle) × 65 speeds (800–4000 rpm),
   2nd order at the three pickups, on a 2-process pool — target ≤ 30 s on 2 cores; the serial
   sweep is the reference;
2. the 002 identification of [b, β, c_eq, c_e] (differential evolution + least squares on eq 27)
   from the noisy harmonic-balance sweep — target ≤ 30 s; the generation of the synthetic
   measurement is timed separately.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from concurrent.futures import ProcessPoolExecutor

from _timing import timed

import dmflab
from dmflab.calibration.driveline import driveline_tracks
from dmflab.calibration.fractional import NAMES, SweepResiduals, measured_sweep
from dmflab.calibration.identification import identify
from dmflab.models import get_preset


def bench_sweep(repeat):
    with ProcessPoolExecutor(2, initializer=dmflab.warmup) as ex:
        list(ex.map(abs, [1, 2]))
        t_par, tr = timed(lambda: driveline_tracks(executor=ex), repeat)
    t_ser, _ = timed(lambda: driveline_tracks(), 1)
    kinds = [k for v in tr.kinds.values() for k in v]
    return dict(
        median_s_2_workers=t_par,
        serial_s=t_ser,
        speedup=t_ser / t_par,
        target_s=30.0,
        points=len(kinds),
        not_periodic=sum(k != "periodic" for k in kinds),
    )


def bench_identification(repeat):
    t_meas, (f, k, psi, how) = timed(lambda: measured_sweep(frequencies=None, noise=0.02, seed=1), 1)
    preset = get_preset("equivalent-fractional")
    bounds = {n: (preset.parameter(n).low, preset.parameter(n).high) for n in NAMES}
    bounds["b"] = (1e-3, bounds["b"][1])
    t_id, ident = timed(
        lambda: identify(SweepResiduals(f, k, psi), bounds=bounds, global_search="de", maxiter=40, seed=1), repeat
    )
    truth = {n: preset.parameter(n).value for n in NAMES}
    return dict(
        identification_median_s=t_id,
        target_s=30.0,
        measurement_generation_s=t_meas,
        points=int(f.size),
        evaluations=ident.nfev,
        relative_errors={n: abs(ident.values[n] - truth[n]) / truth[n] for n in NAMES},
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    dmflab.warmup()
    out = dict(machine=dict(cpus=os.cpu_count(), python=platform.python_version(), load=os.getloadavg()))
    for name, fn in (("identification_002", bench_identification), ("sweep_003", bench_sweep)):
        out[name] = fn(args.repeat)
        print(name, json.dumps(out[name]), flush=True)
    out["machine"]["load_after"] = os.getloadavg()
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
