"""DMF Lab — dual mass flywheel torsional dynamics: models, compiled simulation, analyses.

    import dmflab
    model = dmflab.build_preset("arc-spring-5-mass", {"speed": 2000})
    result = dmflab.simulate(model, duration=0.5)
    result.speed("secondary")          # [rad/s]

Units are SI throughout (rad, rad/s, N·m, kg·m²); preset parameters are given in the units of the
papers' tables (see `dmflab.get_preset(name).parameters`).
"""

from __future__ import annotations

from . import solvers  # noqa: F401  (configures the numba cache before any kernel is compiled)
from .errors import (
    Cancelled,
    DMFLabError,
    MeasurementError,
    ModelError,
    ParameterError,
    SimulationDiverged,
    SimulationError,
)
from .models import PRESETS, Inertia, Model, build_preset, get_preset
from .solvers.assembly import assemble
from .solvers.simulate import SimulationResult, simulate

__version__ = "0.1.0"

__all__ = [
    "PRESETS",
    "Inertia",
    "Model",
    "build_preset",
    "get_preset",
    "simulate",
    "SimulationResult",
    "assemble",
    "warmup",
    "DMFLabError",
    "ParameterError",
    "ModelError",
    "SimulationError",
    "SimulationDiverged",
    "MeasurementError",
    "Cancelled",
    "__version__",
]


def warmup() -> float:
    """Load (or compile, the first time) every compiled kernel by running tiny models through both
    integrators; returns the seconds it took. Call at server start so the first request is fast."""
    import time

    from .models import ConstantTorque, ContactSpring, CoulombFriction, PrescribedMotion, Spring

    start = time.perf_counter()
    m = Model(
        name="warmup",
        inertias=(Inertia(name="a", inertia=1.0), Inertia(name="b", inertia=0.5), Inertia(name="c", inertia=0.1)),
        elements=(
            Spring(name="k", a="a", b="b", stiffness=100.0),
            CoulombFriction.constant_torque(name="f", a="b", b="a", torque=1.0),
            ContactSpring(name="g", a="b", b="c", stiffness=1e12, gap=0.0),
        ),
        torques=(ConstantTorque(node="a", torque=1.0),),
    )
    for method in ("dopri5", "rodas4"):
        simulate(m, duration=0.01, method=method, n_output=3)
    simulate(m.with_motions(PrescribedMotion(node="a")), duration=0.01, n_output=3)
    return time.perf_counter() - start
