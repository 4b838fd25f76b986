"""Test rigs as model transformations.

torsion_rig — the torsion test of 002 §4.1 and 001 §III: one side driven with θ = Θ + θ0·sin ωt, the
other held, while the whole DMF spins at a given speed (001 §III B); the torque is read at the held
side. universal_joint_speed — the output speed of a Cardan joint (000 §3).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..models.excitations import Harmonic, PrescribedMotion
from ..models.network import Model
from ..solvers.kernel import cardan_error

#: default (driven, held) sides per preset: 001 drives the secondary with the primary fixed (§III A);
#: 002 drives the first mass and clamps the second (§4.1).
RIG_SIDES = {
    "arc-spring-5-mass": ("secondary", "primary"),
    "equivalent-fractional": ("primary", "secondary"),
    "heavy-duty-sliding-shoe": ("primary", "secondary"),
    "heavy-duty-rig": ("primary", "secondary"),
    "driveline-4cyl": ("primary", "secondary"),
}


def rig_sides(model: Model, driven: str | None = None, held: str | None = None) -> tuple[str, str]:
    d, h = RIG_SIDES.get(model.name, ("primary", "secondary"))
    driven = driven or d
    held = held or h
    for role, n in (("driven", driven), ("held", held)):
        if n not in model.node_names:
            raise ParameterError(role, f"unknown node {n!r}; the model has {', '.join(model.node_names)}", n)
    if driven == held:
        raise ParameterError("held", "driven and held side must differ", held)
    return driven, held


def torsion_rig(model: Model, *, amplitude: float, frequency: float, pretwist: float = 0.0,
                speed: float | None = None, driven: str | None = None, held: str | None = None) -> Model:
    """`model` on a torsion rig [rad, Hz, rad, rad/s].

    The driven node follows Θ + θ0·sin(2πft) about its mean rotation, the held node turns at exactly
    the mean speed (fixed at standstill); every other prescribed motion and applied torque of the model
    (engine, load, rig joint) is removed — the rig replaces them. The transmitted torque is the held
    node's `<held>.torque` signal.
    """
    for name, val in (("amplitude", amplitude), ("frequency", frequency), ("pretwist", pretwist)):
        if not (isinstance(val, (int, float)) and not isinstance(val, bool) and math.isfinite(val)):
            raise ParameterError(name, "must be a finite number", val)
    if amplitude < 0:
        raise ParameterError("amplitude", "must be >= 0", amplitude)
    if frequency <= 0:
        raise ParameterError("frequency", "must be > 0", frequency)
    driven, held = rig_sides(model, driven, held)
    comps = (Harmonic(amplitude=amplitude, frequency=frequency),) if amplitude > 0 else ()
    motions = (PrescribedMotion(node=driven, offset=pretwist, components=comps), PrescribedMotion(node=held))
    out = model.replace(motions=motions, torques=(), speed=model.speed if speed is None else speed, speed_ramp=0.0)
    return out


def universal_joint_speed(input_speed, joint_angle: float, joint_phase: float = 0.0, input_angle=None):
    """Output speed of a rigid Cardan joint [rad/s]: ω_out = ω_in·cos β / (1 − sin²β·cos²θ_in).

    input_speed [rad/s] (array or scalar), input_angle θ_in [rad] (default: integrated input speed).
    000 §3: a constant input speed gives a 2nd-order output fluctuation.
    """
    w = np.asarray(input_speed, dtype=float)
    if input_angle is None:
        raise ParameterError("input_angle", "the input shaft angle is needed (θ_in over time)")
    th = np.asarray(input_angle, dtype=float) + joint_phase
    factor = np.array([1.0 + cardan_error(float(x), joint_angle)[1] for x in np.ravel(th)]).reshape(th.shape)
    return w * factor
