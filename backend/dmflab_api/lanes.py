"""Bounded synchronous work: a cost estimate per request and two lanes of analysis workers.

Every synchronous request gets an estimated compute time before it is queued:

    estimate [s] = units(request) × seconds per unit of (analysis, preset)

`units` is what the request asks for (loops and their periods, simulated seconds, speeds); the
seconds per unit start from a prior measured on this machine kind (BENCHMARKS.md) and follow what
the server observes (an exponential average of measured time / units, per analysis and preset). Then

    estimate <= sync_cheap_cost_s                 cheap lane (its own workers: never behind heavy work)
    estimate <= sync_max_cost_s                   heavy lane
    estimate >  sync_max_cost_s                   422 too-much-work naming the job route (POST /api/jobs/<kind>)

Each lane admits at most workers + sync_queue requests (running or waiting); beyond that the answer
is 429 with Retry-After. A request that still has not started after its lane's backlog allowance is
dropped from the queue with 503 (Retry-After) — no worker is ever killed for waiting; only a
computation running past its own limit loses its own worker (routes/common.run_sync).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

from .problems import ApiProblem

#: the job kind that takes a too-heavy synchronous request of this analysis (None: none does)
JOB_ROUTE = {"simulate": "/api/jobs/simulate", "hysteresis": "/api/jobs/hysteresis", "campbell": None,
             "modes": None, "back-calculation": None}

#: relative cost of one simulated second of each preset (measured: benchmarks/bench_load.py --costs;
#: a 5 s simulate took 0.22 s on arc-spring-5-mass and 3.4–5.9 s on the heavy-duty presets)
PRESET_FACTOR = {"arc-spring-5-mass": 1.0, "equivalent-fractional": 2.0, "driveline-4cyl": 2.0,
                 "heavy-duty-sliding-shoe": 16.0, "heavy-duty-rig": 24.0}
#: prior seconds per unit on arc-spring-5-mass, per analysis (2 cores, numba kernels warm)
# hysteresis 0.1: measured on a quiet machine, arc-spring 0.05 Hz loops 1.3 s each (19 units) and
# heavy-duty at 0 rpm, 10°, 1 Hz 0.6 s (3.3 units × 16): 0.2, taken at load 7–8, refused the dashboard's
# own heavy-duty and slow arc-spring loops as too heavy (10.6 and 12 s estimated), and a refused request
# never runs, so the average could not learn it back
PRIOR_S_PER_UNIT = {"hysteresis": 0.1, "simulate": 0.05, "campbell": 0.05, "modes": 0.1, "back-calculation": 0.2}
#: a hysteresis loop without the energy balance, relative to one with it
HYSTERESIS_NO_ENERGY = 0.5
#: weight of a new observation in the learned seconds per unit
LEARN = 0.3


def _preset(req) -> str | None:
    model = getattr(req, "model", None)
    return getattr(model, "preset", None)


def units(name: str, req) -> float:
    """What the request asks for, in units whose cost is roughly constant for one preset."""
    if name == "hysteresis":
        per_loop = 0.0
        for a in req.amplitudes_deg:
            # settling to a steady loop takes a few periods; a period is 1/f long; large amplitudes
            # and many samples per period cost a little more (measured: f 1 → 0.05 Hz: 0.4 → 3.0 s)
            per_loop += (1.0 + 2.0 * req.frequency_Hz ** -0.7) * (1.0 + a / 180.0) * (1.0 + req.samples / 8192.0)
        # without the energy balance a loop is about half the work (benchmarks/bench_loop_energy_share.py:
        # the balance period made the dashboard's two loops 2.1× dearer); the prior was taken with it
        if not getattr(req, "energy_balance", True):
            per_loop *= HYSTERESIS_NO_ENERGY
        return per_loop * len(req.speeds_rpm)
    if name == "simulate":
        step = req.output_step_s if req.output_step_s is not None else req.duration_s / 1000
        n = req.duration_s / step
        return req.duration_s * (1.0 + n / 100_000.0) + 0.05
    if name == "campbell":
        return float(len(req.speeds_rpm))
    if name == "back-calculation":
        m = getattr(req, "measurement", None)
        return 1.0 + len(getattr(m, "time_s", None) or ()) / 20_000.0
    return 1.0


@dataclass
class CostModel:
    """Seconds per unit per (analysis, preset): the prior, then an exponential average of what was measured."""

    learned: dict = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def seconds_per_unit(self, name: str, preset: str | None) -> float:
        with self.lock:
            got = self.learned.get((name, preset))
        if got is not None:
            return got
        # the preset factor is the cost of a simulated second (stiff contacts, small steps); a Campbell
        # diagram integrates nothing — one linearisation and eigen-solve per speed, 24 speeds 0.04 s on
        # the heavy-duty presets against 0.33 s on arc-spring-5-mass — so scaling it refused every
        # heavy-duty Campbell (24 speeds estimated at 29 s)
        factor = 1.0 if name == "campbell" else PRESET_FACTOR.get(preset or "", 4.0)
        return PRIOR_S_PER_UNIT.get(name, 0.2) * factor

    def estimate(self, name: str, req) -> tuple[float, float]:
        """(units, estimated seconds) of a request."""
        u = units(name, req)
        return u, u * self.seconds_per_unit(name, _preset(req))

    def observe(self, name: str, req, u: float, seconds: float) -> None:
        if not (u > 0 and math.isfinite(seconds) and seconds >= 0):
            return
        key = (name, _preset(req))
        prior = self.seconds_per_unit(*key)
        # one observation moves the estimate at most ×4 either way: a cached fast path or a cold
        # worker must not swing the routing of the next requests
        obs = min(max(seconds / u, prior / 4.0), prior * 4.0)
        with self.lock:
            self.learned[key] = (1 - LEARN) * prior + LEARN * obs


class Lane:
    """A pool of analysis workers with an admission bound (running + waiting <= capacity)."""

    def __init__(self, name: str, pool, *, workers: int, queue: int):
        self.name = name
        self.pool = pool
        self.workers = int(workers)
        self.capacity = int(workers) + int(queue)
        self.in_flight = 0
        self.backlog_s = 0.0       # estimated seconds of the admitted requests
        self.rejected = 0

    def admit(self, estimate_s: float) -> None:
        """Take a place in the lane or raise 429 with a Retry-After from the backlog's estimate."""
        if self.in_flight >= self.capacity:
            self.rejected += 1
            ra = int(min(60, max(1, math.ceil(self.backlog_s / max(1, self.workers)))))
            raise ApiProblem(429, "too-busy", "Too many synchronous requests",
                             f"the {self.name} lane has {self.in_flight} requests running or waiting (capacity "
                             f"{self.capacity}); retry in about {ra} s", headers={"Retry-After": str(ra)},
                             lane=self.name)
        self.in_flight += 1
        self.backlog_s += estimate_s

    def release(self, estimate_s: float) -> None:
        self.in_flight = max(0, self.in_flight - 1)
        self.backlog_s = max(0.0, self.backlog_s - estimate_s)

    def wait_allowance(self, limit_s: float) -> float:
        """How long an admitted request may wait for a worker: the requests ahead of it, each within
        its compute limit, plus a margin for a worker's restart."""
        ahead = max(0, self.capacity - self.workers)
        return limit_s * (1 + math.ceil(ahead / max(1, self.workers))) + 5.0

    def report(self) -> dict:
        return {"workers": self.workers, "in_flight": self.in_flight, "capacity": self.capacity}


def too_heavy(name: str, estimate_s: float, max_s: float) -> ApiProblem:
    route = JOB_ROUTE.get(name)
    where = f"submit it as a job: POST {route}" if route else "ask for less (fewer speeds, a smaller range)"
    extra = {"job_route": route} if route else {}
    return ApiProblem(422, "too-much-work", "Analysis too heavy for a synchronous answer",
                      f"estimated {estimate_s:.3g} s of computation; synchronous answers take at most "
                      f"{max_s:g} s; {where}", estimated_s=round(estimate_s, 3), max_s=max_s, **extra)
