"""The registry of job kinds and of the synchronous analyses.

A job kind is one entry: name → request schema → function(request, progress, cancel) → JSON-able dict.
The app generates `POST /api/jobs/<name>` (body: the schema) for every entry, lists it in
`GET /api/jobs/kinds`, and runs the function in a worker process with

    progress(fraction: float in [0, 1], message: str)   # cheap; throttled to the job's progress file
    cancel() -> bool                                    # True once DELETE, the timeout or a dead server asks to stop

Pass both straight to the core (its loops poll `cancel` between chunks/periods and raise
dmflab.Cancelled). To add a kind once the core function exists:

    # schemas/order_track.py:   class OrderTrackJobRequest(Schema): model: ModelSpec; ...
    # mappers.py:               order_track_inputs(req) / order_track_response(track)
    # operations.py:            def run_order_track(req, progress=None, cancel=None):
    #                               args = mappers.order_track_inputs(req)
    #                               return mappers.order_track_response(order_track(**args, progress=progress, cancel=cancel))
    register_kind("order-track", OrderTrackJobRequest, operations.run_order_track, "order tracks over a run-up")

Errors raised by the function (ParameterError, SimulationDiverged, ...) become the job's `error`
problem; the result is stored as JSON under the job's directory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from pydantic import BaseModel

from .. import operations
from ..schemas.hysteresis import HysteresisJobRequest, HysteresisRequest
from ..schemas.simulate import SimulateJobRequest, SimulateRequest


@dataclass(frozen=True)
class Operation:
    name: str
    request: type[BaseModel]
    run: Callable[..., dict]
    summary: str


#: job kinds: POST /api/jobs/<name>
KINDS: dict[str, Operation] = {}
#: synchronous analyses: routed by hand in routes/analyses.py, run in the analysis pool
SYNC: dict[str, Operation] = {}


def register_kind(name: str, request: type[BaseModel], run: Callable[..., dict], summary: str) -> Operation:
    if name in KINDS:
        raise ValueError(f"job kind {name!r} is already registered")
    op = Operation(name, request, run, summary)
    KINDS[name] = op
    return op


def register_sync(name: str, request: type[BaseModel], run: Callable[..., dict], summary: str) -> Operation:
    op = Operation(name, request, run, summary)
    SYNC[name] = op
    return op


register_kind("simulate", SimulateJobRequest, operations.run_simulate_long,
              "time simulation of a preset (≤ 600 s simulated, ≤ 500 000 samples)")
register_kind("hysteresis", HysteresisJobRequest, operations.run_hysteresis,
              "torsion-rig hysteresis loops, ≤ 60 speed × amplitude pairs")

register_sync("simulate", SimulateRequest, operations.run_simulate, "time simulation (≤ 5 s, ≤ 20 000 samples)")
register_sync("hysteresis", HysteresisRequest, operations.run_hysteresis, "torsion-rig loops (≤ 12)")
