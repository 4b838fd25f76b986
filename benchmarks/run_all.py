"""Run every benchmark script in benchmarks/ (`make bench`; `make bench QUICK=1` for --quick).

    .venv/bin/python benchmarks/run_all.py              # every benchmark with its own defaults
    .venv/bin/python benchmarks/run_all.py --quick      # short settings: checks that each one runs
    .venv/bin/python benchmarks/run_all.py --only core,reader

Each bench_*.py runs in its own process, one after the other (the figures are wall times: never two
at once on this 2-core machine), with its output passed through; a script not listed in QUICK runs
with its defaults in both modes. The exit code is 1 if any benchmark failed. Figures quoted in
BENCHMARKS.md come from the full runs.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: arguments of the short run of each benchmark (seconds, not minutes: the figures are not quoted)
QUICK: dict[str, list[str]] = {
    "analyses": ["--repeat", "1"],
    "browser": ["--moves", "5", "--loads", "1"],
    "calibration": ["--repeat", "1"],
    "continuation": ["--repeat", "1"],
    "core": ["--repeat", "1", "--ref-repeat", "1", "--duration", "0.05"],
    "dask_sweep": ["--points", "40", "--repeats", "1"],
    "diagnosis": ["--repeat", "1", "--workers", "1"],
    "diagnosis_independent": ["--noise", "0.5", "--cases", "clearance"],
    "diagnosis_orders_profile": ["--p1", "0.3", "--loads", "0.2"],
    "linear_fast_path": ["--repeat", "1", "--frequencies", "50"],
    "load": ["--clients", "5", "--seconds", "3"],
    "loop_energy_share": ["--rounds", "1"],
    "modes_steady_state": ["--rounds", "1"],
    "reader": ["--quick"],
    "shooting": ["--repeat", "1", "--skip-heavy"],
}


def benchmarks() -> dict[str, Path]:
    return {p.stem.removeprefix("bench_"): p for p in sorted(HERE.glob("bench_*.py"))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short settings of every benchmark (QUICK)")
    ap.add_argument("--only", default=None, help="comma-separated names (core, reader, ...)")
    args = ap.parse_args()
    found = benchmarks()
    names = list(found) if not args.only else [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = [n for n in names if n not in found]
    if unknown:
        print(f"run_all: unknown benchmark(s) {unknown}; there are {sorted(found)}", file=sys.stderr)
        return 2
    results = []
    for name in names:
        extra = QUICK.get(name, []) if args.quick else []
        cmd = [sys.executable, str(found[name]), *extra]
        print(f"\n=== {name}: {' '.join(Path(c).name if i < 2 else c for i, c in enumerate(cmd))}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.run(cmd, cwd=HERE.parent).returncode
        results.append((name, rc, time.perf_counter() - t0))
    print("\n=== summary")
    for name, rc, secs in results:
        print(f"  {name:24s} {'ok' if rc == 0 else f'FAILED (exit {rc})':18s} {secs:7.1f} s")
    return 1 if any(rc for _, rc, _ in results) else 0


if __name__ == "__main__":
    raise SystemExit(main())
