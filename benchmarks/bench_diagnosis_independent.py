"""Issue 14 item 6: the discrepancy workflow on torsion-rig data from an independent generator.

    python benchmarks/bench_diagnosis_independent.py [--workers 2] [--cases a,b] [--noise 0.25]
        [--json benchmarks/results/diagnosis_independent.json] [--floor-only]

Datasets: tests/diagnosis/independent_rig.py (shares no code with dmflab: its own Jenkins / Dahl /
LuGre friction with presliding compliance, fractional steady state, an out-of-vocabulary
frequency-dependent spring rate, torque offset/drift, angle offset, noise, outliers, dropped rows), every
case of its CASES catalogue at torque noise σ = 0.25 and 0.5 N·m (32 datasets). Each dataset is
generated (not timed), then `diagnose(text, baseline=truth["baseline"])` is timed — reading the CSV and
the whole workflow with the whole vocabulary as candidates — in a single process (no executor);
--workers N runs N datasets at once in a ProcessPoolExecutor (the wall time per dataset then includes
sharing the cores).

"Named right" (independent_rig.named_right): set(effects_added) == set(hidden); "none" for the null
cases; for the out-of-vocabulary case a verdict that is not "explained". Summary: named right k/n,
worst gap_after/gap_before over datasets with something hidden (target ≤ 0.5), median and max wall
time per dataset (target ≤ 30 s on one core). Each row also has misfit_above_noise_before/after =
sqrt(max(0, gap² − gap_noise²)), the misfit the noise floor does not account for. --floor-only diagnoses
nothing and prints each dataset's realised noise floor: the gap a perfect model (the generator's own
noise-free torque) shows on it, against gap_noise, its expectation.
"""

from __future__ import annotations

import os

# one core per dataset: BLAS threads would spin on the second core (CPU time 34 s for 26 s of wall on
# the slowest dataset) and two datasets at a time would contend for both cores
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse
import json
import pathlib
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "diagnosis"))

import independent_rig as rig  # noqa: E402


def _status(verdict):
    if isinstance(verdict, dict):
        return verdict.get("status")
    return verdict


def _above(gap: float, noise: float) -> float:
    """sqrt(max(0, gap² − noise²)): the part of a gap the noise floor does not account for."""
    return max(0.0, gap * gap - noise * noise) ** 0.5


def realised_floor(name: str, noise: float) -> dict:
    """The gap a perfect model shows on this very dataset: the generator's file without the torque
    noise (same rows, angles, offsets, drift, spikes; independent_rig.rig_csv noise_free) read like the
    measurement, against the measurement's bins, each test's offset projected out as in the workflow.
    gap_noise is its expectation from the estimated σ; the two differ by the noise's own scatter.
    Tests whose bins hold different samples (a spike found in one file only) are left out."""
    import numpy as np

    from dmflab.diagnosis.measurements import read_rig_tests
    from dmflab.diagnosis.rig import RigProblem, noise_gap

    text, truth = rig.rig_case(name, noise_Nm=noise, noise_free=True)
    meas = RigProblem(read_rig_tests(text))
    quiet = read_rig_tests(truth["noise_free_csv"])
    same = np.array([np.array_equal(q.counts, c) for q, c in zip(quiet.tests, meas.counts)])
    c = meas.counts[same]
    d = np.array([q.torque_bins for q in quiet.tests])[same] - meas.T[same]
    d = d - (np.sum(c * d, axis=1) / np.sum(c, axis=1))[:, None]
    g = np.sqrt(np.sum(c * d * d, axis=1) / np.sum(c, axis=1)) / meas.half[same]
    gn = noise_gap(meas)[1][same]
    return dict(
        case=name,
        noise_Nm=noise,
        tests_compared=int(same.sum()),
        gap_noise_realised=float(np.sqrt(np.mean(g * g))),
        gap_noise_expected=float(np.sqrt(np.mean(gn * gn))),
    )


def run_one(name: str, noise: float) -> dict:
    """Generate one dataset, diagnose it (timed), return the benchmark row."""
    from dmflab.diagnosis import diagnose

    text, truth = rig.rig_case(name, noise_Nm=noise)
    t0 = time.perf_counter()
    c0 = time.process_time()  # this process's CPU: the one-core cost, whatever else the machine runs
    try:
        d = diagnose(text, baseline=truth["baseline"]).as_dict()
    except Exception as exc:  # one failing dataset is a row of the table, not the end of the run
        return dict(
            case=name,
            noise_Nm=noise,
            hidden=truth["hidden"],
            baseline=truth["baseline"],
            friction_law=truth["friction_law"],
            out_of_vocabulary=truth["out_of_vocabulary"],
            named="error",
            effects_added=[],
            verdict=None,
            right=False,
            gap_before=float("nan"),
            gap_after=float("nan"),
            gap_noise=float("nan"),
            ratio=float("nan"),
            wall_s=time.perf_counter() - t0,
            rows=text.count("\n") - 1,
            error=f"{type(exc).__name__}: {exc}",
        )
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    gb, ga = float(d["gap_before"]), float(d["gap_after"])
    return dict(
        case=name,
        noise_Nm=noise,
        hidden=truth["hidden"],
        baseline=truth["baseline"],
        friction_law=truth["friction_law"],
        out_of_vocabulary=truth["out_of_vocabulary"],
        named=d["missing_effect"],
        effects_added=list(d["effects_added"]),
        verdict=_status(d.get("verdict")),
        right=rig.named_right(d, truth),
        gap_before=gb,
        gap_after=ga,
        gap_noise=float(d["gap_noise"]),
        ratio=ga / gb if gb > 0 else float("nan"),
        # the misfit above the noise floor, sqrt(gap² − gap_noise²) (0 at or below it), next to the raw
        # ratio: a model that reaches the noise floor cannot bring the raw ratio below gap_noise/gap_before
        misfit_above_noise_before=_above(gb, float(d["gap_noise"])),
        misfit_above_noise_after=_above(ga, float(d["gap_noise"])),
        wall_s=wall,
        cpu_s=cpu,
        rows=text.count("\n") - 1,
        parameters={k: v.get("value") for k, v in d["parameters"].items()},
        truth_values=truth["values"],
        nuisance=truth["nuisance"],
        ranking=[dict(name=r["name"], significance=r["significance"], threshold=r["threshold"]) for r in d["ranking"]],
    )


def line(r: dict) -> str:
    if "error" in r:
        return f"{r['case']:42s} σ {r['noise_Nm']:.2f}  ERROR {r['error']}  {r['wall_s']:6.1f} s"
    hidden = "+".join(r["hidden"]) or ("(out of vocabulary)" if r["out_of_vocabulary"] else "none")
    named = "+".join(r["effects_added"]) or "none"
    return (
        f"{r['case']:42s} σ {r['noise_Nm']:.2f}  hidden {hidden:40s} named {named:40s} "
        f"{'ok ' if r['right'] else 'BAD'} verdict {str(r['verdict']):16s} gap {r['gap_before']:6.2%} -> "
        f"{r['gap_after']:6.2%} (noise {r['gap_noise']:6.3%}, above it {r['misfit_above_noise_after']:6.3%})  "
        f"ratio {r['ratio']:.2f}  {r['wall_s']:6.1f} s wall {r['cpu_s']:6.1f} s CPU"
    )


def summary(rows: list) -> dict:
    hid = [r for r in rows if r["hidden"] and "error" not in r]
    walls = [r["wall_s"] for r in rows]
    cpus = [r["cpu_s"] for r in rows if "cpu_s" in r]
    worst = max(hid, key=lambda r: r["ratio"]) if hid else None
    return dict(
        named_right=sum(r["right"] for r in rows),
        datasets=len(rows),
        worst_ratio=worst["ratio"] if worst else None,
        worst_ratio_case=worst and f"{worst['case']} σ {worst['noise_Nm']}",
        median_wall_s=statistics.median(walls) if walls else None,
        max_wall_s=max(walls) if walls else None,
        median_cpu_s=statistics.median(cpus) if cpus else None,
        max_cpu_s=max(cpus) if cpus else None,
        wrong=[
            f"{r['case']} σ {r['noise_Nm']}: named {'+'.join(r['effects_added']) or 'none'}"
            f" (verdict {r['verdict']})" + (f" error {r['error']}" if "error" in r else "")
            for r in rows
            if not r["right"]
        ],
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--cases", default=None, help="comma-separated case names (default: all of CASES)")
    ap.add_argument("--noise", default=None, help="comma-separated torque noise levels [N·m] (default 0.25,0.5)")
    ap.add_argument("--json", default=None)
    ap.add_argument(
        "--floor-only",
        action="store_true",
        help="no diagnosis: print each dataset's realised noise floor (the gap of a perfect model) and gap_noise",
    )
    args = ap.parse_args()
    names = args.cases.split(",") if args.cases else list(rig.CASES)
    unknown = [n for n in names if n not in rig.CASES]
    if unknown:
        ap.error(f"unknown case(s) {unknown}; known: {', '.join(rig.CASES)}")
    noises = [float(x) for x in args.noise.split(",")] if args.noise else list(rig.NOISE_LEVELS)
    jobs = [(n, s) for n in names for s in noises]
    if args.floor_only:
        for n, s in jobs:
            f = realised_floor(n, s)
            print(
                f"{n:42s} σ {s:.2f}  realised noise floor {f['gap_noise_realised']:7.4%}  gap_noise "
                f"{f['gap_noise_expected']:7.4%}  ({f['tests_compared']} tests)",
                flush=True,
            )
        return
    t_all = time.perf_counter()
    rows = []
    order = {j: i for i, j in enumerate(jobs)}

    def write(final: bool):
        # written after every dataset too: a run that is stopped keeps what it measured
        if not args.json:
            return
        rows.sort(key=lambda r: order[(r["case"], r["noise_Nm"])])
        out = dict(
            benchmark="diagnosis_independent",
            workers=args.workers,
            complete=final,
            total_s=time.perf_counter() - t_all,
            machine=dict(cpus=os.cpu_count(), python=platform.python_version(), load_average=os.getloadavg()),
            summary=summary(rows),
            results=rows,
        )
        pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        pathlib.Path(args.json).write_text(json.dumps(out, indent=2, default=float) + "\n")

    if args.workers > 1:
        with ProcessPoolExecutor(max_workers=args.workers) as ex:
            futs = {ex.submit(run_one, n, s): (n, s) for n, s in jobs}
            for fut in as_completed(futs):
                rows.append(fut.result())
                print(line(rows[-1]), flush=True)
                write(False)
    else:
        for n, s in jobs:
            rows.append(run_one(n, s))
            print(line(rows[-1]), flush=True)
            write(False)
    rows.sort(key=lambda r: order[(r["case"], r["noise_Nm"])])
    s = summary(rows)
    total = time.perf_counter() - t_all
    print(
        f"named right {s['named_right']}/{s['datasets']}; worst gap_after/gap_before with something hidden "
        + (f"{s['worst_ratio']:.2f} ({s['worst_ratio_case']})" if s["worst_ratio"] is not None else "-")
        + " (target <= 0.5); wall per dataset median "
        f"{s['median_wall_s']:.1f} s, max {s['max_wall_s']:.1f} s (workers {args.workers}); CPU per dataset median "
        f"{s['median_cpu_s']:.1f} s, max {s['max_cpu_s']:.1f} s (target <= 30 s on one core); total {total:.0f} s"
    )
    for w in s["wrong"]:
        print("  not right:", w)
    write(True)


if __name__ == "__main__":
    main()
