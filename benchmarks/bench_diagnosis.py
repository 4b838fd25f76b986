"""Issue 5 item 6: a 16-test torsion dataset of about 10,000 rows is diagnosed in at most 60 s on a
2-core machine.

    python benchmarks/bench_diagnosis.py [--repeat 1] [--workers 1,2] [--json benchmarks/results/diagnosis.json]

Datasets (dmflab.diagnosis.synthetic, generated first, not timed): the shipped example (hidden
centrifugal friction against spring + Coulomb friction) and the slowest case of the vocabulary, a
hidden stiction (every candidate of the second step then carries the LuGre state). Timed: reading
the CSV + the whole workflow (baseline fit, localisation, 4-fold cross-validation of every candidate,
second step, report), with the whole vocabulary as candidates; workers > 1 spreads the candidates
over a process pool (spawned before the clock starts).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import time

from dmflab.diagnosis import diagnose
from dmflab.diagnosis.synthetic import hidden_rig_dataset


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    cases = {
        "centrifugal_friction (example)": hidden_rig_dataset("centrifugal_friction", seed=2026),
        "stiction (slowest)": hidden_rig_dataset("stiction", seed=2026),
    }
    # compile / load the numba kernels once, outside the clock
    text, base, _ = hidden_rig_dataset("null-coulomb", seed=0, samples=300)
    diagnose(text, baseline=base, candidates=["stiction"], max_steps=1)
    rows = []
    for workers in [int(w) for w in args.workers.split(",")]:
        ex = None
        if workers > 1:
            from concurrent.futures import ProcessPoolExecutor

            ex = ProcessPoolExecutor(max_workers=workers)
            list(ex.map(abs, range(workers)))  # spawn the workers before timing
            ex.submit(diagnose, text, baseline=base, candidates=["stiction"], max_steps=1).result()
        for name, (csv_text, baseline, truth) in cases.items():
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                rep = diagnose(csv_text, baseline=baseline, executor=ex)
                times.append(time.perf_counter() - t0)
            n_rows = csv_text.count("\n") - 1
            row = dict(
                case=name,
                workers=workers,
                rows=n_rows,
                tests=16,
                seconds=statistics.median(times),
                named=rep.missing_effect,
                truth=truth["hidden"],
                gap_before=rep.gap_before,
                gap_after=rep.gap_after,
            )
            rows.append(row)
            print(
                f"{name:32s} workers {workers}  {n_rows} rows  {row['seconds']:6.1f} s  named {rep.missing_effect:22s} "
                f"gap {rep.gap_before:.2%} -> {rep.gap_after:.2%}  (target <= 60 s)",
                flush=True,
            )
        if ex is not None:
            ex.shutdown()
    out = dict(
        benchmark="diagnosis",
        machine=dict(cpus=os.cpu_count(), python=platform.python_version(), load_average=os.getloadavg()),
        results=rows,
    )
    if args.json:
        pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(args.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
