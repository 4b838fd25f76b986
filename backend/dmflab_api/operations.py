"""The analyses behind the routes and job kinds: each is map → call → map, taking a validated request
schema, an optional `progress(fraction, message)` and `cancel()` and returning a JSON-able dict.
They run in worker processes (never on the event loop)."""

from __future__ import annotations

import math

import numpy as np

from dmflab.analyses.hysteresis import hysteresis_loop
from dmflab.errors import Cancelled
from dmflab.solvers.simulate import simulate

from . import mappers

#: simulated time per simulate() call of a long run: the core checks `cancel` 40 times per call, so
#: this keeps a cancel request answered within a fraction of a second on every preset
SEGMENT_S = 5.0


def _scaled(progress, lo: float, hi: float):
    if progress is None:
        return None
    return lambda f, msg="": progress(lo + (hi - lo) * float(f), msg)


def run_simulate(req, progress=None, cancel=None) -> dict:
    """POST /api/simulate: one simulate() call."""
    asm, names, kw, values = mappers.simulate_inputs(req)
    res = simulate(asm, progress=progress, cancel=cancel, **kw)
    return mappers.simulate_response(res, names, values)


def run_simulate_long(req, progress=None, cancel=None) -> dict:
    """The `simulate` job: the run in segments of SEGMENT_S, each starting from the previous final state,
    so that progress and cancel stay fine-grained for long runs; outputs land on one grid."""
    asm, names, kw, values = mappers.simulate_inputs(req)
    duration, step = kw.pop("duration"), kw.pop("output_step")
    n_total = math.floor(duration / step + 1e-9) + 1
    per_seg = max(1, int(SEGMENT_S / step))
    if n_total <= per_seg + 1:
        res = simulate(asm, duration=duration, output_step=step, progress=progress, cancel=cancel, **kw)
        return mappers.simulate_response(res, names, values)
    times, cols = [], {n: [] for n in names}
    total = None
    y, done, res = None, 0, None
    while done < n_total - 1:
        m = min(per_seg, n_total - 1 - done)
        t0 = done * step
        sub = None if progress is None else (
            lambda f, _msg="", lo=done, m=m: progress((lo + f * m) / (n_total - 1),
                                                      f"simulated {(lo + f * m) * step:.4g} of {duration:.4g} s"))
        res = simulate(asm, duration=m * step, t_start=t0, initial_state=y, n_output=m + 1, progress=sub,
                       cancel=cancel, **kw)
        first = 0 if done == 0 else 1  # the segment's first sample is the previous one's last
        times.append(res.time[first:])
        for n in names:
            cols[n].append(res.signal(n)[first:])
        st = mappers.stats_dict(res.stats)
        if total is None:
            total = st
        else:
            for k in ("steps", "rejected", "impacts", "wall_time_s"):
                total[k] += st[k]
        y = res.final_state
        done += m
    return mappers.simulate_response(res, names, values, time=np.concatenate(times),
                                     columns={n: np.concatenate(v) for n, v in cols.items()}, stats=total)


def run_hysteresis(req, progress=None, cancel=None) -> dict:
    """POST /api/hysteresis and the `hysteresis` job: one steady-state rig loop per speed × amplitude."""
    preset, model, cases = mappers.hysteresis_cases(req)
    loops = []
    n = len(cases)
    for i, (kw, echo) in enumerate(cases):
        if cancel is not None and cancel():
            raise Cancelled("hysteresis cancelled")
        sub = _scaled(progress, i / n, (i + 1) / n)
        loop = hysteresis_loop(model, progress=sub, cancel=cancel, **kw)
        loops.append(mappers.loop_response(loop, echo))
        if progress is not None:
            progress((i + 1) / n, f"loop {i + 1} of {n} done")
    return {"model": preset.name, "loops": loops}
