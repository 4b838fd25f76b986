"""Quasi-static friction of an arc spring cut into discrete elements (002 §3.1.1, eqs 1–8).

The spring lies on a circle in its channel; n elements of stiffness k_i = n·k (002 eq 14, so that the
whole spring has k) join n − 1 masses. Compressed slowly from one end (centrifugal force left out, as
002 does), each mass is pressed on the channel by the radial components of its two neighbours' forces
and the friction μ·F_N it takes reduces the force passed on (002 eqs 2–4, 6):
    loading    T_{i+1} = T_i·(cos φ_i − μ·sin φ_i)/(cos φ_i + μ·sin φ_i)
    unloading  T_{i+1} = T_i·(cos φ_i + μ·sin φ_i)/(cos φ_i − μ·sin φ_i)        (002 eq 7)
with φ_i half the angle between neighbouring elements (the half-angle differences of eqs 1–3; eq 5
prints the element's whole angle α/n − δ_i), δ_i = T_i/(n·k) the element's compression and
θ = Σ δ_i the twist. The friction torque is half the difference of the loading and unloading torques
at the same twist; 002 eq 8 fits it with T_f1 = p1·θ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class ArcSpringFriction:
    twist: np.ndarray            # θ [rad]
    torque_loading: np.ndarray   # input torque while compressing [N·m]
    torque_unloading: np.ndarray  # input torque while releasing [N·m]
    friction: np.ndarray         # ½(loading − unloading) [N·m]
    p1: float                    # least-squares slope of friction = p1·θ through 0 [N·m/rad]
    r_squared: float             # of that fit

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _twist_of(t_in: float, *, k: float, n: int, alpha: float, mu: float, loading: bool) -> float:
    t = t_in
    theta = 0.0
    for _ in range(n):
        d = t / (n * k)
        theta += d
        phi = 0.5 * (alpha / n - d)
        c, s = math.cos(phi), math.sin(phi)
        t = t * ((c - mu * s) / (c + mu * s) if loading else (c + mu * s) / (c - mu * s))
    return theta


def arc_spring_friction(*, stiffness: float, elements: int, free_angle: float, mu: float, max_twist: float,
                        points: int = 61) -> ArcSpringFriction:
    """Quasi-static loading and unloading of the discrete arc spring [N·m/rad, -, rad, -, rad]."""
    for name, val in (("stiffness", stiffness), ("free_angle", free_angle), ("max_twist", max_twist)):
        if not (math.isfinite(val) and val > 0):
            raise ParameterError(name, "must be > 0", val)
    if not (0 <= mu < 1):
        raise ParameterError("mu", "must be in [0, 1)", mu)
    if int(elements) != elements or elements < 1:
        raise ParameterError("elements", "must be a positive integer", elements)
    if max_twist >= free_angle:
        raise ParameterError("max_twist", "must be below the spring's free angle", max_twist)
    n = int(elements)
    th = np.linspace(0.0, max_twist, points)

    def torque_at(theta, loading):
        if theta <= 0:
            return 0.0
        lo, hi = 0.0, stiffness * theta
        while _twist_of(hi, k=stiffness, n=n, alpha=free_angle, mu=mu, loading=loading) < theta:
            hi *= 2.0
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            if _twist_of(mid, k=stiffness, n=n, alpha=free_angle, mu=mu, loading=loading) < theta:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    up = np.array([torque_at(x, True) for x in th])
    down = np.array([torque_at(x, False) for x in th])
    fr = 0.5 * (up - down)
    p1 = float(np.dot(th, fr) / np.dot(th, th))
    ss_res = float(np.sum((fr - p1 * th) ** 2))
    ss_tot = float(np.sum((fr - fr.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return ArcSpringFriction(twist=th, torque_loading=up, torque_unloading=down, friction=fr, p1=p1, r_squared=r2)
