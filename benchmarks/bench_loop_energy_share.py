"""Where a dashboard Hysteresis move spends its time: the default two rig loops of arc-spring-5-mass
(±40°, 0.5 Hz, 360 samples, 0 and 2000 rpm), timed interleaved (this machine's speed drifts between
minutes; each round times every variant once, medians over the rounds after one warm-up round):

    steady      the two steady-state loops alone, serial (energy=False: drive work from the loop's samples)
    threads     the same two loops on two threads (hysteresis_loops, as the server runs them): the
                floor of a dashboard move before any HTTP
    adaptive    steady + the energy balance as the API computes it by default (energy.py: one more
                period at rtol <= 1e-6, trapezoid sums refined by step halving)
    fixed       steady + the balance evaluated on every output of the period, the sample count the
                former rule always used (min(max(4096, 32·T·k_max), 2**17))

    .venv/bin/python benchmarks/bench_loop_energy_share.py [--rounds 7]
"""

import argparse
import os
import statistics
import time

from dmflab.analyses import energy as E
from dmflab.analyses.hysteresis import _balance_rtol, hysteresis_loops
from dmflab.analyses.rig import torsion_rig
from dmflab.analyses.steady_state import periodic_steady_state
from dmflab.models.presets import build_preset
from dmflab.solvers.assembly import assemble
from dmflab.units import DEG, RPM

SPEEDS = (0.0, 2000.0)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args(argv)
    model = build_preset("arc-spring-5-mass")
    cases = [dict(amplitude=40 * DEG, frequency=0.5, speed=s * RPM, samples=360, energy=False) for s in SPEEDS]
    rigs = [assemble(torsion_rig(model, amplitude=40 * DEG, frequency=0.5, speed=s * RPM)) for s in SPEEDS]

    def steady():
        return hysteresis_loops(model, cases, threads=1)

    def threads():
        return hysteresis_loops(model, cases, threads=2)

    def with_balance(samples_rule):
        out = []
        for asm in rigs:
            ss = periodic_steady_state(
                asm,
                2.0,
                tol=1e-4,
                samples=360,
                observe=["primary.torque"],
                rtol=2e-5,
                preroll=0.5,
                start_friction="sliding",
            )
            n = None if samples_rule == "adaptive" else int(min(max(4096, 32 * 2.0 * asm.stiffness_estimate), 2**17))
            out.append(
                E.energy_balance(
                    asm,
                    ss.states[0],
                    float(ss.time[0]),
                    2.0,
                    driven="secondary",
                    samples=n,
                    rtol=_balance_rtol(ss, 2e-5),
                )
            )
        return out

    variants = {
        "steady": steady,
        "threads": threads,
        "adaptive": lambda: with_balance("adaptive"),
        "fixed": lambda: with_balance("fixed"),
    }
    times = {k: [] for k in variants}
    for r in range(args.rounds + 1):
        for k, fn in variants.items():
            t = time.perf_counter()
            res = fn()
            dt = time.perf_counter() - t
            if r:
                times[k].append(dt)
            if k in ("adaptive", "fixed") and r == 1:
                print(
                    f"  {k}: samples {[b.samples for b in res]}, closure {[f'{b.closure_error:.1e}' for b in res]}, "
                    f"drive work {[round(b.drive_work, 4) for b in res]} J"
                )
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"load average {[round(x, 2) for x in os.getloadavg()]}; medians of {args.rounds} interleaved rounds:")
    for k, v in med.items():
        print(f"  {k:9s} {v * 1000:7.1f} ms  ({v / med['steady']:.2f}× steady)")
    print(
        f"  energy balance share of a loop: adaptive {1 - med['steady'] / med['adaptive']:.0%}, "
        f"fixed {1 - med['steady'] / med['fixed']:.0%}"
    )


if __name__ == "__main__":
    main()
