"""Shared by the benchmark scripts: medians of repeated runs (these machines are noisy)."""

from __future__ import annotations

import statistics
import time


def timed(fn, repeat):
    """(median wall time [s] over `repeat` calls of fn, fn's last result)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out
