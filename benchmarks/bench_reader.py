"""Measurement reader: the one reader (numpy fast path) against numpy.loadtxt and the former
pure-Python upload reader, on a 9.5 MB CSV of 8 numeric columns (medians of repeated reads).

    .venv/bin/python benchmarks/bench_reader.py            # 9.5 MB, 5 repeats
    .venv/bin/python benchmarks/bench_reader.py --quick    # 1 MB, 3 repeats

"former reader" is the upload reader of dmflab_api/datasets/readers.py before the one reader (read from
git at commit 212822e when the repository is there); "csv path" is the one reader's own slow path,
which runs only for files numpy refuses (empty cells, quotes, a bad row to name).
"""

from __future__ import annotations

import argparse
import io
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "backend"))

from dmflab.measurements import reader  # noqa: E402

FORMER = "212822e"  # last commit with the per-cell upload reader


def make_csv(megabytes: float, seed: int = 0) -> bytes:
    rng = np.random.default_rng(seed)
    cols = ["time_s", "angle_deg", "torque_Nm", "speed_rpm", "a", "b", "c", "d"]
    row_bytes = 108  # 8 cells of "%.6e" and their delimiters
    n = int(megabytes * 1e6 / row_bytes)
    data = rng.normal(size=(n, len(cols))) * np.array([1, 10, 100, 1000, 1, 1, 1, 1])
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    np.savetxt(buf, data, fmt="%.6e", delimiter=",")
    return buf.getvalue().encode()


def former_reader():
    """read_csv of the former upload reader, or None without the git history."""
    try:
        src = subprocess.run(
            ["git", "show", f"{FORMER}:backend/dmflab_api/datasets/readers.py"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    src = src.replace("from ..storage.files import", "from dmflab_api.storage.files import")
    ns: dict = {"__name__": "former_readers"}
    exec(compile(src, "former_readers.py", "exec"), ns)  # noqa: S102 - our own file from git history
    return ns["read_csv"]


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="1 MB file, 3 repeats")
    args = ap.parse_args()
    mb, repeat = (1.0, 3) if args.quick else (9.5, 5)
    data = make_csv(mb)
    text = data.decode()
    body = text.split("\n", 1)[1]
    print(f"file: {len(data) / 1e6:.2f} MB, {text.count(chr(10)) - 1} rows x 8 columns; median of {repeat}")
    limits = reader.Limits(rows=10_000_000)

    def one_reader():
        t = reader.read_delimited(data, limits=limits)
        assert t.fast
        return t

    def csv_path():
        names, units, rest, first = reader._header(text, reader.TextFormat(), limits, True)
        return reader._slow(names, units, rest, reader.TextFormat(), limits, frozenset(), first, True)

    rows = [
        ("one reader (numpy fast path)", one_reader),
        ("numpy.loadtxt", lambda: np.loadtxt(io.StringIO(body), delimiter=",", comments=None)),
        ("one reader, csv path (forced)", csv_path),
    ]
    old = former_reader()
    if old is not None:
        rows.append(("former upload reader", lambda: old(data, limits={"rows": 10_000_000})))
    ref = one_reader().columns
    medians = {}
    for name, fn in rows:
        medians[name] = median_time(fn, repeat)
    check = csv_path().columns
    assert all(np.array_equal(ref[k], check[k]) for k in ref), "fast and csv paths disagree"
    base = medians["one reader (numpy fast path)"]
    for name, s in medians.items():
        print(f"  {name:32s} {s:7.3f} s   {s / base:5.2f}x the one reader")


if __name__ == "__main__":
    main()
