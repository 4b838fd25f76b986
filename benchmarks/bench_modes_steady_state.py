"""What the amplitudes from the operating point's steady state cost (analyses/linear.py): per preset,
timed interleaved (each round times every variant once; medians over the rounds after a warm-up round):

    static      modes(linearize(friction="equivalent", amplitude=1°)) — one global amplitude, no integration
    steady      modes_at_steady_state: the periodic steady state (cold start), then the linearisation
                at each element's own amplitude
    campbell    the dashboard's Campbell request: 24 speeds 800–3000 rpm, steady states solved at
                `--solved` speeds (the API default 3), amplitudes interpolated between them
    campbell-all  the same with a steady state at every one of the 24 speeds (warm-started)

    .venv/bin/python benchmarks/bench_modes_steady_state.py [--rounds 3] [--solved 3]
"""

import argparse
import os
import statistics
import time

import numpy as np

from dmflab.analyses.linear import campbell, linearize, modes, modes_at_steady_state
from dmflab.models.presets import build_preset
from dmflab.units import DEG, RPM

PRESETS = (("arc-spring-5-mass", 2000.0), ("driveline-4cyl", 1200.0), ("heavy-duty-sliding-shoe", 800.0))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--solved", type=int, default=3)
    ap.add_argument("--all", action="store_true", help="also time campbell-all (slow: a steady state per speed)")
    args = ap.parse_args(argv)
    speeds = np.linspace(800.0, 3000.0, 24) * RPM
    variants = {}
    for name, rpm in PRESETS:
        m = build_preset(name).with_speed(rpm * RPM)
        base = build_preset(name)
        variants[(name, "static")] = lambda m=m: modes(
            linearize(m, friction="equivalent", amplitude=1 * DEG), f_max=300
        )
        variants[(name, "steady")] = lambda m=m: modes_at_steady_state(m, f_max=300)
        variants[(name, "campbell")] = lambda b=base: campbell(
            b,
            speeds,
            orders=(2.0,),
            friction="equivalent",
            amplitude_source="steady-state",
            steady_state_speeds=args.solved,
            f_max=200,
        )
        if args.all:
            variants[(name, "campbell-all")] = lambda b=base: campbell(
                b, speeds, orders=(2.0,), friction="equivalent", amplitude_source="steady-state", f_max=200
            )
    times = {k: [] for k in variants}
    for r in range(args.rounds + 1):
        for k, f in variants.items():
            t0 = time.perf_counter()
            f()
            if r > 0:
                times[k].append(time.perf_counter() - t0)
    load = os.getloadavg()[0]
    print(f"load average {load:.1f}, {args.rounds} rounds, Campbell: 24 speeds, {args.solved} solved")
    for name, _ in PRESETS:
        ref = statistics.median(times[(name, "static")])
        row = [f"{name:26s}"]
        for v in ("static", "steady", "campbell", "campbell-all"):
            if (name, v) in times:
                t = statistics.median(times[(name, v)])
                row.append(f"{v} {t:7.3f} s ({t / ref:5.0f}×)")
        print("  ".join(row))


if __name__ == "__main__":
    main()
