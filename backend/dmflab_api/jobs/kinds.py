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
from ..schemas.calibration import CalibrationRequest
from ..schemas.diagnosis import DiagnoseRequest
from ..schemas.engine_start import EngineStartRequest
from ..schemas.hysteresis import HysteresisJobRequest, HysteresisRequest
from ..schemas.linear import CampbellRequest, ModesRequest
from ..schemas.rig import BackCalculationRequest
from ..schemas.study import ParameterStudyRequest
from ..schemas.simulate import SimulateJobRequest, SimulateRequest
from ..schemas.sweeps import DynamicStiffnessRequest, ObserverRequest, OrderTrackRequest, RunUpRequest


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
register_kind("dynamic-stiffness", DynamicStiffnessRequest, operations.run_dynamic_stiffness,
              "dynamic stiffness and lag angle sweeps, ≤ 400 frequencies × 40 amplitude × pretwist series")
register_kind("order-track", OrderTrackRequest, operations.run_order_track,
              "stepped-speed order tracks, ≤ 400 speeds, ≤ 8 loads, ≤ 800 steady states")
register_kind("run-up", RunUpRequest, operations.run_run_up,
              "order tracks of a simulated run-up (≤ 600 s simulated), angle domain")
register_kind("observer", ObserverRequest, operations.run_observer,
              "torque observer on a simulated engine launch (≤ 60 s)")

register_kind("engine-start", EngineStartRequest, operations.run_engine_start,
              "engine start (cranking → idle) or stop (fuel cut → rest) through the DMF resonance (≤ 10 s simulated)")

register_kind("calibration", CalibrationRequest, operations.run_calibration,
              "identify ≤ 6 preset parameters from ≤ 8 measured loops or stiffness tables, with uncertainty")
register_kind("diagnose", DiagnoseRequest, operations.run_diagnose,
              "discrepancy workflow on a measured dataset: where the model disagrees, the missing effect, "
              "the gap before and after")

register_kind("parameter-study", ParameterStudyRequest, operations.run_parameter_study,
              "designed runs over preset parameters (2^(k−p), one-at-a-time, grid; ≤ 256 runs) with main effects")

register_sync("simulate", SimulateRequest, operations.run_simulate, "time simulation (≤ 5 s, ≤ 20 000 samples)")
register_sync("hysteresis", HysteresisRequest, operations.run_hysteresis, "torsion-rig loops (≤ 12)")
register_sync("modes", ModesRequest, operations.run_modes, "linearised modes at one speed")
register_sync("campbell", CampbellRequest, operations.run_campbell, "Campbell diagram, ≤ 60 speeds")
register_sync("back-calculation", BackCalculationRequest, operations.run_back_calculation,
              "rig back-calculation, ≤ 20 000 samples")

from . import frequency_response as _frequency_response  # noqa: E402,F401  registers its kind
from . import coexisting_loops as _coexisting_loops  # noqa: E402,F401  registers its kind
