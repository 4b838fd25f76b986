"""Test rigs as model transformations.

torsion_rig — the torsion test of 002 §4.1 and 001 §III: one side driven with θ = Θ + θ0·sin ωt, the
other held, while the whole DMF spins at a given speed (001 §III B); the torque is read at the held
side. universal_joint_speed — the output speed of a Cardan joint (000 §3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


@dataclass(frozen=True)
class RigBackCalculation:
    """000 §3.1, eqs 2–8: rig displacements from the measured torque-meter torque and primary speed.

    Angles are deviations [rad], torques [N·m], over one period of the samples given."""

    time: np.ndarray
    phi_fw1: np.ndarray     # primary (from its measured speed)
    phi_tm: np.ndarray      # eq 5
    phi_prop: np.ndarray    # eq 6
    phi_joint: np.ndarray   # eq 7
    tau_prop: np.ndarray    # eq 8
    tau_tm: np.ndarray      # the measured torque, as reconstructed by its series
    n_harmonics: int

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def rig_back_calculation(time, torque_meter, primary_speed, *, mean_speed: float, j_tm: float, k_fw1: float,
                         k_tm: float, j_prop: float, k_prop: float, n_harmonics: int = 8) -> RigBackCalculation:
    """Back-calculate the rig of 000 (Fig 4, Table 3) from steady-state measurements.

    time [s] uniform samples covering whole periods of the rotation at `mean_speed` ω [rad/s];
    torque_meter τ_tm [N·m] (positive when it drives the DMF side); primary_speed φ̇_fw1 [rad/s].
    With complex series φ_tm = Σ A_q e^{iqωt}, φ_fw = Σ B_q e^{iqωt}, τ_tm = Σ T_q e^{iqωt} (eq 2, n terms):
        A_q = (T_q + k_fw1·B_q)/(k_fw1 − ω²q²·j_tm)                          (eq 5)
        φ_prop = (τ_tm + k_tm·φ_tm)/k_tm                                     (eq 6)
        φ_joint = (j_prop·φ̈_prop + τ_tm + k_prop·φ_prop)/k_prop              (eq 7)
        τ_prop = −k_prop·(φ_prop − φ_joint)                                  (eq 8)
    The mean (q = 0) of the angles is set by the mean torque (B_0 := 0). Linear rig, no damping, as
    000 states."""
    t = np.asarray(time, float)
    tau = np.asarray(torque_meter, float)
    w = np.asarray(primary_speed, float)
    if not (t.shape == tau.shape == w.shape) or t.size < 4 * n_harmonics + 2:
        raise ParameterError("time", f"time, torque_meter and primary_speed need the same length ≥ {4 * n_harmonics + 2}")
    for name, v in (("j_tm", j_tm), ("k_fw1", k_fw1), ("k_tm", k_tm), ("j_prop", j_prop), ("k_prop", k_prop),
                    ("mean_speed", mean_speed)):
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(name, "must be > 0", v)
    T_total = t[-1] - t[0] + (t[1] - t[0])
    periods = T_total * mean_speed / (2 * math.pi)
    p_int = int(round(periods))
    if p_int < 1 or abs(periods - p_int) > 1e-3 * max(1, p_int):
        raise ParameterError("time", f"must cover whole revolutions at mean_speed (covers {periods:.4f})")
    n = t.size
    om = mean_speed
    q = np.arange(n_harmonics + 1)
    k = q * p_int                  # DFT bins of the orders 0..n
    Tq = np.fft.rfft(tau)[k] / n
    Wq = np.fft.rfft(w - np.mean(w))[k] / n
    Bq = np.zeros_like(Wq)
    Bq[1:] = Wq[1:] / (1j * q[1:] * om)          # φ_fw from its speed
    Aq = (Tq + k_fw1 * Bq) / (k_fw1 - (om * q) ** 2 * j_tm)
    Pq = (Tq + k_tm * Aq) / k_tm
    Jq = (-(om * q) ** 2 * j_prop * Pq + Tq + k_prop * Pq) / k_prop

    def synth(X):
        e = np.exp(1j * np.outer(om * (t - t[0]), q))
        return (e[:, :1] @ X[:1]).real + 2 * (e[:, 1:] @ X[1:]).real

    phi_fw1, phi_tm, phi_prop, phi_joint = synth(Bq), synth(Aq), synth(Pq), synth(Jq)
    tau_prop = -k_prop * (phi_prop - phi_joint)
    return RigBackCalculation(time=t, phi_fw1=phi_fw1, phi_tm=phi_tm, phi_prop=phi_prop, phi_joint=phi_joint,
                              tau_prop=tau_prop, tau_tm=synth(Tq), n_harmonics=n_harmonics)
