"""Elements of a torsional network: what joins the inertias of a DMF or a driveline.

Conventions used by every element (and by the compiled kernel, solvers/kernel.py):

* A two-node element joins node ``a`` to node ``b`` (``b`` may be ``"ground"``). Its twist is
  ``δ = θ_a / r − θ_b`` with the transmission ratio ``r`` (1 for a shaft, the gear ratio for a mesh),
  its twist rate ``δ̇`` accordingly. Its torque ``T`` acts ``+T`` on ``b`` and ``−T/r`` on ``a``:
  a positive torque is one that ``a`` transmits to ``b``.
* Angles [rad], speeds [rad/s], torques [N·m], stiffness [N·m/rad], damping [N·m·s/rad].
* Elements are immutable data. Elements with memory (LuGre bristle, Jenkins slip, fractional
  history) declare their extra states (``n_states``); the states live in the state vector.

The equations are written once here, in the docstrings; solvers/kernel.py evaluates them compiled and
solvers/reference.py evaluates them in plain Python for cross-checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from ..errors import ParameterError
from . import validation as v

GROUND = "ground"


@dataclass(frozen=True, kw_only=True)
class Element:
    """Base of all elements: a unique `name` within its model."""

    name: str
    kind: ClassVar[str] = "element"
    n_states: ClassVar[int] = 0
    is_friction: ClassVar[bool] = False

    def __post_init__(self):
        v.name_ok("element.name", self.name)
        self._validate()

    def _validate(self):  # overridden
        pass

    def nodes(self) -> tuple[str, ...]:
        raise NotImplementedError

    def state_names(self) -> tuple[str, ...]:
        return ()

    def _p(self, attr: str) -> str:
        """Dotted parameter name used in error messages."""
        return f"{self.name}.{attr}"

    def _set(self, attr, value):
        object.__setattr__(self, attr, value)


@dataclass(frozen=True, kw_only=True)
class TwoNode(Element):
    """An element between node `a` and node `b` with transmission ratio `ratio` (θ_b = θ_a / r)."""

    a: str
    b: str
    ratio: float = 1.0

    def __post_init__(self):
        v.name_ok(f"{self.name}.a", self.a)
        v.name_ok(f"{self.name}.b", self.b)
        if self.a == self.b:
            raise ParameterError(self._p("b"), "must differ from node a", self.b)
        if self.a == GROUND:
            raise ParameterError(self._p("a"), "node a cannot be ground; put ground as node b", self.a)
        r = v.finite(self._p("ratio"), self.ratio)
        if r == 0.0:
            raise ParameterError(self._p("ratio"), "must be non-zero", self.ratio)
        self._set("ratio", r)
        super().__post_init__()

    def nodes(self):
        return (self.a, self.b)


# --------------------------------------------------------------------------------------------- springs


@dataclass(frozen=True, kw_only=True)
class Spring(TwoNode):
    """Linear torsional spring.

    T = k·(δ − δ0)  [N·m], with δ0 the twist at which the spring is free (a preload offset).
    Used for shafts (003 Table 2), rig shafts (000 Table 3) and arc-spring segments (001 eq 6, where
    δ0 = −Φ_nom,i so that T = c_i·(Φ_nom,i − span)).
    """

    kind: ClassVar[str] = "spring"
    stiffness: float          # k [N·m/rad]
    offset: float = 0.0       # δ0 [rad]

    def _validate(self):
        self._set("stiffness", v.nonnegative(self._p("stiffness"), self.stiffness))
        self._set("offset", v.finite(self._p("offset"), self.offset))


@dataclass(frozen=True, kw_only=True)
class PolynomialSpring(TwoNode):
    """Polynomial (hardening/softening) torsional spring, the Duffing oscillator's restoring torque.

    T = k1·δ + k2·δ² + k3·δ³  [N·m]
    k_t = dT/dδ = k1 + 2·k2·δ + 3·k3·δ²  [N·m/rad]   (tangent stiffness)
    V = k1·δ²/2 + k2·δ³/3 + k3·δ⁴/4  [J]             (potential energy, T = dV/dδ)
    with k1 [N·m/rad], k2 [N·m/rad²], k3 [N·m/rad³] (Nayfeh & Mook, *Nonlinear Oscillations*, 1979,
    ch. 4: the Duffing equation J·φ̈ + c·φ̇ + k1·φ + k3·φ³ = F·cos ωt). Smooth, so harmonic balance
    applies; k1 may be zero (a purely cubic spring) and k3 negative (softening) — then the spring has
    no restoring torque beyond |δ| = sqrt(−k1/k3) and a response can escape.
    """

    kind: ClassVar[str] = "polynomial_spring"
    k1: float = 0.0   # [N·m/rad]
    k2: float = 0.0   # [N·m/rad²]
    k3: float = 0.0   # [N·m/rad³]

    def _validate(self):
        self._set("k1", v.nonnegative(self._p("k1"), self.k1))
        self._set("k2", v.finite(self._p("k2"), self.k2))
        self._set("k3", v.finite(self._p("k3"), self.k3))

    def torque(self, d: float) -> float:
        """T(δ) [N·m]."""
        return self.k1 * d + self.k2 * d * d + self.k3 * d * d * d

    def tangent_stiffness(self, d: float) -> float:
        """dT/dδ [N·m/rad]."""
        return self.k1 + 2.0 * self.k2 * d + 3.0 * self.k3 * d * d

    def potential_energy(self, d: float) -> float:
        """V(δ) [J] with V(0) = 0."""
        return self.k1 * d * d / 2.0 + self.k2 * d ** 3 / 3.0 + self.k3 * d ** 4 / 4.0


@dataclass(frozen=True, kw_only=True)
class StagedSpring(TwoNode):
    """Spring package whose springs engage one after another after their clearances (000 Table 1).

    compression-only (the springs of a package are not attached to the shoes/caps, 000 §2):
        T = Σ_j k_j · max(0, δ − g_j)
    symmetric (a clearance-staged damper acting both ways):
        T = sign(δ) · Σ_j k_j · max(0, |δ| − g_j)
    with stage stiffnesses k_j [N·m/rad] and clearances g_j [rad] (k2a with θ2a = 0, k2b with θ2b).
    """

    kind: ClassVar[str] = "staged_spring"
    stiffnesses: tuple[float, ...]
    gaps: tuple[float, ...]
    compression_only: bool = True

    def _validate(self):
        ks = tuple(self.stiffnesses)
        gs = tuple(self.gaps)
        if len(ks) == 0 or len(ks) != len(gs):
            raise ParameterError(self._p("stiffnesses"), "needs one clearance per stage and at least one stage")
        self._set("stiffnesses", tuple(v.nonnegative(self._p(f"stiffnesses[{i}]"), k) for i, k in enumerate(ks)))
        self._set("gaps", tuple(v.nonnegative(self._p(f"gaps[{i}]"), g) for i, g in enumerate(gs)))


@dataclass(frozen=True, kw_only=True)
class ContactSpring(TwoNode):
    """One-sided, gap-activated contact (000: b1 and b5 with the gap angles θ1p, θ1s, θ5p, θ5s).

    Node a pushes node b forward once the gap g [rad] is closed (δ > g); contacts never pull.

    Compliant contact (rigid=False):  T = max(0, b·(δ − g) + c·δ̇) for δ > g, else 0  [N·m].
    Rigid contact (rigid=True, or rigid=None and the contact mode sqrt(b/J) above 10 kHz): the contact
    is a unilateral constraint, as 000 §4.1 treats it (a complementarity problem per step): while
    δ ≥ g − ε the contact torque is whatever keeps the relative acceleration zero, provided it pushes
    (T ≥ 0), else the contact opens; a closing impact restitutes with the coefficient e(ζ) of this
    compliant law (ζ = c/(2·sqrt(b·J_eff)), assembly.contact_restitution), so both regimes are one
    contact law and c acts in both (docs/numerics.md). Drift is removed by the
    critically damped stabilisation J_eff·(2·δ̇/τ + (δ − g)/τ²) with τ = `settle_time`, so closing
    at speed v costs a penetration of about v·τ. b then enters only through ζ; the 50–70 kHz
    contact mode of 000's b = 3e9 N·m/rad disappears and the step follows the dynamics of interest.
    """

    kind: ClassVar[str] = "contact"
    stiffness: float          # b [N·m/rad]
    gap: float = 0.0          # g [rad]
    damping: float = 0.0      # c [N·m·s/rad]
    rigid: bool | None = None
    settle_time: float = 5e-4  # τ [s] (rigid contacts)
    capture: float = 1e-6      # ε [rad] (rigid contacts)

    def _validate(self):
        self._set("stiffness", v.nonnegative(self._p("stiffness"), self.stiffness))
        self._set("gap", v.nonnegative(self._p("gap"), self.gap))
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))
        if self.rigid not in (None, True, False):
            raise ParameterError(self._p("rigid"), "must be true, false or null (automatic)", self.rigid)
        self._set("settle_time", v.positive(self._p("settle_time"), self.settle_time))
        self._set("capture", v.positive(self._p("capture"), self.capture))
        if self.ratio != 1.0 and self.rigid:
            raise ParameterError(self._p("ratio"), "rigid contacts join nodes of the same speed", self.ratio)


@dataclass(frozen=True, kw_only=True)
class EndStop(TwoNode):
    """Symmetric end stops at ±θ_stop: a stiff spring that acts only beyond the stop angle.

    T = k_s·(δ − θ_s) + c_s·δ̇  for δ > θ_s;   T = k_s·(δ + θ_s) + c_s·δ̇  for δ < −θ_s;  else 0
    (contacts never pull: the torque is clipped to the pushing sign).
    """

    kind: ClassVar[str] = "end_stop"
    stop_angle: float          # θ_s [rad]
    stiffness: float           # k_s [N·m/rad]
    damping: float = 0.0       # c_s [N·m·s/rad]

    def _validate(self):
        self._set("stop_angle", v.nonnegative(self._p("stop_angle"), self.stop_angle))
        self._set("stiffness", v.nonnegative(self._p("stiffness"), self.stiffness))
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))


@dataclass(frozen=True, kw_only=True)
class Backlash(TwoNode):
    """Backlash smoothed with an arctangent sharpness factor (003 §2, Fig 2b).

    With the smooth ramp  ρ(x) = x·(1/2 + atan(s·x/g)/π)  (→ max(0, x) as s → ∞):
        T = k·[ρ(δ − g) − ρ(−δ − g)] + c·δ̇·(1/2 + atan(s·(|δ| − g)/g)/π)
    k is the asymptotic mesh stiffness [N·m/rad], g the half lash [rad], s the sharpness factor [-].
    T is odd in δ, zero at δ = 0, and tends to k·(δ ∓ g) outside the lash.
    """

    kind: ClassVar[str] = "backlash"
    stiffness: float
    half_gap: float
    sharpness: float = 50.0
    damping: float = 0.0

    def _validate(self):
        self._set("stiffness", v.nonnegative(self._p("stiffness"), self.stiffness))
        self._set("half_gap", v.positive(self._p("half_gap"), self.half_gap))
        self._set("sharpness", v.positive(self._p("sharpness"), self.sharpness))
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))


@dataclass(frozen=True, kw_only=True)
class TabulatedSpring(TwoNode):
    """Torque–twist characteristic given as a table (two-stage arc spring of 003 Fig 2a).

    T = interp(δ; twist_j, torque_j), piecewise linear, extended beyond the table with the end slopes.
    twist_j [rad] strictly increasing, torque_j [N·m].
    """

    kind: ClassVar[str] = "tabulated_spring"
    twist: tuple[float, ...]
    torque: tuple[float, ...]

    def _validate(self):
        x = tuple(v.finite(self._p(f"twist[{i}]"), t) for i, t in enumerate(self.twist))
        y = tuple(v.finite(self._p(f"torque[{i}]"), t) for i, t in enumerate(self.torque))
        if len(x) < 2 or len(x) != len(y):
            raise ParameterError(self._p("twist"), "needs at least two points and one torque per twist")
        for i in range(1, len(x)):
            if not x[i] > x[i - 1]:
                raise ParameterError(self._p(f"twist[{i}]"), "twist values must be strictly increasing", x[i])
        self._set("twist", x)
        self._set("torque", y)

    @staticmethod
    def two_stage(*, name, a, b, k1, k2, knee, max_twist, ratio=1.0):
        """Symmetric two-stage characteristic: k1 up to |δ| = knee, k2 beyond (003 Fig 2a) [N·m/rad, rad]."""
        if not max_twist > knee > 0:
            raise ParameterError(f"{name}.knee", "must satisfy 0 < knee < max_twist", knee)
        tk = k1 * knee
        tm = tk + k2 * (max_twist - knee)
        return TabulatedSpring(name=name, a=a, b=b, ratio=ratio,
                               twist=(-max_twist, -knee, 0.0, knee, max_twist),
                               torque=(-tm, -tk, 0.0, tk, tm))


@dataclass(frozen=True, kw_only=True)
class ArcSpringEnd(Element):
    """End segment of an arc spring held by the stoppers of two bodies (001 eqs 6–8, switching σ).

    The massless spring end sits at the stopper that pushes hardest, or idles:
        left end  (side = +1): e = max(θ_A + s_A, θ_B + s_B, θ_m − L)
        right end (side = −1): e = min(θ_A + s_A, θ_B + s_B, θ_m + L)
        T = c·(L − side·(θ_m − e)) ≥ 0
    The torque pushes the mass m away from the stopper (+T on m for side = +1), the reaction goes
    to the body whose stopper is active (σ^P or σ^S = 1); an idle end transmits nothing (σ = 0).
    A: primary (stopper edge s_A = Φ_PS or π − Φ_PS), B: secondary (s_B = Φ_SS or π − Φ_SS).
    """

    kind: ClassVar[str] = "arc_spring_end"
    mass: str
    body_a: str
    body_b: str
    stiffness: float          # c_i [N·m/rad]
    free_length: float        # Φ_nom,i [rad]
    side: int                 # +1 left end (stoppers below the mass), −1 right end
    stop_a: float             # stopper edge of body A, relative to its angle [rad]
    stop_b: float             # stopper edge of body B [rad]

    def _validate(self):
        for attr in ("mass", "body_a", "body_b"):
            v.name_ok(self._p(attr), getattr(self, attr))
        if len({self.mass, self.body_a, self.body_b}) != 3:
            raise ParameterError(self._p("mass"), "mass, body_a and body_b must be three different nodes")
        if GROUND in (self.mass,):
            raise ParameterError(self._p("mass"), "cannot be ground")
        if self.side not in (1, -1):
            raise ParameterError(self._p("side"), "must be +1 (left end) or -1 (right end)", self.side)
        self._set("stiffness", v.nonnegative(self._p("stiffness"), self.stiffness))
        self._set("free_length", v.positive(self._p("free_length"), self.free_length))
        self._set("stop_a", v.finite(self._p("stop_a"), self.stop_a))
        self._set("stop_b", v.finite(self._p("stop_b"), self.stop_b))

    def nodes(self):
        return (self.mass, self.body_a, self.body_b)


# -------------------------------------------------------------------------------------------- dampers


@dataclass(frozen=True, kw_only=True)
class ViscousDamper(TwoNode):
    """Viscous damper, relative (b a node) or to ground (b = "ground").

    T = c·δ̇  [N·m] — 000: f_ps = 5 N·m·s/rad between the flywheels, viscous spring caps.
    """

    kind: ClassVar[str] = "viscous"
    damping: float            # c [N·m·s/rad]

    def _validate(self):
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))


@dataclass(frozen=True, kw_only=True)
class FractionalDamper(TwoNode):
    """Fractional-derivative damper T = b·D^β(δ) (002 eq 18), 0 < β < 2.

    Realised with a diffusive (sum-of-exponentials) representation fitted to (iω)^α on a band:
        D^α u ≈ Σ_k w_k·(u − p_k·x_k),   ẋ_k = u − p_k·x_k
    with u = δ and α = β for β ≤ 1, u = δ̇ and α = β − 1 for β > 1 (so D^β δ = D^(β−1) δ̇).
    The N poles p_k are log-spaced over [band_low/30, band_high·300]·2π; the weights w_k ≥ 0 are a
    least-squares fit of (iω)^α over [band_low, band_high]. The memory length is ~1/(2π·band_low/30)
    (≈ 100 s for the default band): history older than that is forgotten (D^α of a constant tends to
    0 as it should). The fitted accuracy is reported by `fractional_fit_error` (solvers/assembly.py):
    for the defaults below 0.1 % in magnitude and 0.05° in phase on the band for 0.2 ≤ β ≤ 1.95.
    The fastest poles make the model stiff; method="auto" then integrates it with rodas4.
    b [N·m·s^β/rad], β [-], band [Hz].
    """

    kind: ClassVar[str] = "fractional"
    coefficient: float        # b
    order: float              # β
    band_low: float = 0.05    # [Hz]
    band_high: float = 500.0  # [Hz]
    n_terms: int = 24

    @property
    def n_states(self) -> int:  # type: ignore[override]
        return int(self.n_terms)

    def state_names(self):
        return tuple(f"{self.name}.x{k}" for k in range(self.n_terms))

    def _validate(self):
        self._set("coefficient", v.nonnegative(self._p("coefficient"), self.coefficient))
        self._set("order", v.in_range(self._p("order"), self.order, 0.0, 2.0, lo_open=True, hi_open=True))
        lo = v.positive(self._p("band_low"), self.band_low)
        hi = v.positive(self._p("band_high"), self.band_high)
        if not hi > 10 * lo:
            raise ParameterError(self._p("band_high"), "must exceed 10 × band_low", hi)
        self._set("band_low", lo)
        self._set("band_high", hi)
        if isinstance(self.n_terms, bool) or int(self.n_terms) != self.n_terms or not 2 <= int(self.n_terms) <= 40:
            raise ParameterError(self._p("n_terms"), "must be an integer in [2, 40]", self.n_terms)
        self._set("n_terms", int(self.n_terms))


# ---------------------------------------------------------------------------------- normal-force laws


@dataclass(frozen=True, kw_only=True)
class SpringTap:
    """A contribution of a spring's torque to a normal force.

    kind "linear":      F += weight · factor · T_k                           (000 §2.2: shoes between
                        straight springs, factor = tan(α/2)/r [1/m])
    kind "redirection": F += weight · (T_k / r) · 2·n_W · sin(span_k / (2·n_W))  (001 eq 11, with
                        factor = r [m] the spring radius, n_W the coils of the segment, span_k the
                        segment's current angular length = −δ_k; weight ½ or 1 per eqs 12–14)
    """

    element: str
    kind: str = "linear"
    factor: float = 1.0
    weight: float = 1.0
    coils: float = 1.0

    def __post_init__(self):
        if self.kind not in ("linear", "redirection"):
            raise ParameterError(f"tap[{self.element}].kind", "must be 'linear' or 'redirection'", self.kind)
        v.finite(f"tap[{self.element}].factor", self.factor)
        v.finite(f"tap[{self.element}].weight", self.weight)
        v.positive(f"tap[{self.element}].coils", self.coils)
        if self.kind == "redirection":
            v.positive(f"tap[{self.element}].factor (spring radius)", self.factor)


@dataclass(frozen=True, kw_only=True)
class NormalForce:
    """Normal force feeding a friction element (001 eqs 9–15, 000 §2.2, 002 eq 9).

    F_n = | F_0 + m·r_c·Ω² + Σ taps |   [N]
    F_0: constant/bias force (001 eq 15: F_bias0 on the outer spring masses);
    m·r_c·Ω²: centrifugal force of mass m [kg] at radius r_c [m] (001 eq 10), with Ω the DMF's mean
    speed (the reference speed times the node's ratio) [rad/s];
    taps: spring redirection (001 eqs 11–14) or spring compression (000 §2.2), see SpringTap.
    """

    bias: float = 0.0
    mass: float = 0.0
    radius: float = 0.0
    taps: tuple[SpringTap, ...] = ()

    def __post_init__(self):
        v.finite("normal_force.bias", self.bias)
        v.nonnegative("normal_force.mass", self.mass)
        v.nonnegative("normal_force.radius", self.radius)
        object.__setattr__(self, "taps", tuple(self.taps))

    @staticmethod
    def constant(force: float) -> "NormalForce":
        return NormalForce(bias=force)


@dataclass(frozen=True, kw_only=True)
class _FrictionBase(TwoNode):
    is_friction: ClassVar[bool] = True
    normal: NormalForce = field(default_factory=NormalForce)

    def _check_ratio(self):
        if self.ratio != 1.0:
            raise ParameterError(self._p("ratio"), "friction elements join nodes of the same speed (ratio 1)", self.ratio)


@dataclass(frozen=True, kw_only=True)
class CoulombFriction(_FrictionBase):
    """Coulomb friction with Karnopp stick (001 eqs 16–17).

    Capacity T_max = μ·r·F_n [N·m]. With the relative speed v = δ̇ and T_need the friction torque that
    keeps a and b at equal acceleration (from all other torques on a and b):
        |v| ≥ Φ̇_min                    : T = T_max·sign(v)                      (sliding)
        |v| < Φ̇_min, |T_need| > T_max  : T = T_max·sign(T_need)                 (breakaway)
        |v| < Φ̇_min, |T_need| ≤ T_max  : T = clip(T_need + J_eff·v/τ, ±T_max)   (stuck)
    001 sets φ̇ = 0 inside the band; an ODE cannot reset a state, so the stuck branch adds the term
    J_eff·v/τ that drives the residual slip speed to zero with time constant τ (stick_time) — the
    velocity reset of 001 in continuous form. J_eff is the reduced inertia of the pair.
    """

    kind: ClassVar[str] = "coulomb"
    mu: float                     # μ [-]
    radius: float                 # r [m] (use 1 with a torque-valued normal force for a torque capacity)
    v_min: float = 0.5            # Φ̇_min [rad/s] (001 §V)
    stick_time: float = 5e-4      # τ [s]

    def _validate(self):
        self._check_ratio()
        self._set("mu", v.nonnegative(self._p("mu"), self.mu))
        self._set("radius", v.positive(self._p("radius"), self.radius))
        self._set("v_min", v.positive(self._p("v_min"), self.v_min))
        self._set("stick_time", v.positive(self._p("stick_time"), self.stick_time))

    @staticmethod
    def constant_torque(*, name, a, b, torque, v_min=0.5, stick_time=5e-4):
        """Friction of constant capacity `torque` [N·m] (001: sealing friction T_seal)."""
        return CoulombFriction(name=name, a=a, b=b, mu=1.0, radius=1.0, v_min=v_min, stick_time=stick_time,
                               normal=NormalForce(bias=v.nonnegative(f"{name}.torque", torque)))


@dataclass(frozen=True, kw_only=True)
class LuGreFriction(_FrictionBase):
    """LuGre friction of a sliding shoe on the primary flywheel (000 eq 1, Table 2).

    Translational at the friction radius r_f: v = r_f·δ̇ [m/s], torque T = r_f·F.
        F = σ0·z + σ1·ż + σ2·v,   ż = v − σ0·|v|·z / g(v),
        g(v) = F_c + (F_s − F_c)·exp(−(v/v_s)²),  F_c = μ_c·F_n,  F_s = min(μ_s·F_n, F_t)
    F_t is the tangential force the contact must carry to stay stuck, |T_need|/r_f (when both sides
    are prescribed F_t is undefined and F_s = μ_s·F_n). g is floored at
    1e-3·F_c + σ0·1 µm so that the bristle equation stays finite when F_t → 0.
    State z [m] (bristle deflection).
    """

    kind: ClassVar[str] = "lugre"
    n_states: ClassVar[int] = 1
    sigma0: float      # [N/m]
    sigma1: float      # [N·s/m]
    sigma2: float      # [N·s/m]
    mu_c: float        # [-]
    mu_s: float        # [-]
    v_s: float         # [m/s]
    radius: float      # r_f [m]

    def state_names(self):
        return (f"{self.name}.z",)

    def _validate(self):
        self._check_ratio()
        for attr in ("sigma0", "sigma1", "sigma2", "mu_c", "mu_s"):
            self._set(attr, v.nonnegative(self._p(attr), getattr(self, attr)))
        self._set("v_s", v.positive(self._p("v_s"), self.v_s))
        self._set("radius", v.positive(self._p("radius"), self.radius))


@dataclass(frozen=True, kw_only=True)
class JenkinsFriction(_FrictionBase):
    """Elasto-plastic (Jenkins) friction: a spring k_j in series with a Coulomb slider.

    State e [rad], the elastic deflection of the spring; T = k_j·e, |T| ≤ T_max = μ·r·F_n.
        ė = δ̇                      while |k_j·e| < T_max or e·δ̇ < 0   (elastic, sticking)
        ė = 0                      while |k_j·e| ≥ T_max and e·δ̇ ≥ 0  (slipping)
    If the capacity drops below |k_j·e| the excess relaxes with time constant τ (stick_time).
    """

    kind: ClassVar[str] = "jenkins"
    n_states: ClassVar[int] = 1
    stiffness: float           # k_j [N·m/rad]
    mu: float
    radius: float
    stick_time: float = 1e-4   # τ [s]

    def state_names(self):
        return (f"{self.name}.e",)

    def _validate(self):
        self._check_ratio()
        self._set("stiffness", v.positive(self._p("stiffness"), self.stiffness))
        self._set("mu", v.nonnegative(self._p("mu"), self.mu))
        self._set("radius", v.positive(self._p("radius"), self.radius))
        self._set("stick_time", v.positive(self._p("stick_time"), self.stick_time))


# ----------------------------------------------------------------------------- kinematic couplings


@dataclass(frozen=True, kw_only=True)
class CardanJoint(TwoNode):
    """Compliant universal (Cardan) joint with joint angle β (000 §3, the rig's propeller shaft).

    The output of a rigid joint follows θ_out = θ_in + e(θ_in),
        e(θ) = atan2(sin θ·cos θ·(1 − cos β), cos β·cos²θ + sin²θ)   (tan θ_out = tan θ_in / cos β)
    which makes a 2nd-order speed fluctuation of amplitude ≈ β²/2·Ω. The compliant joint transmits
        T = k·(θ_a + e(θ_a + φ0) − θ_b) + c·(d/dt)(…)
    with +T on b and −T·(1 + e′) on a (power-consistent). φ0 is the joint's angular position [rad].
    """

    kind: ClassVar[str] = "cardan"
    stiffness: float
    joint_angle: float
    phase: float = 0.0
    damping: float = 0.0

    def _validate(self):
        if self.ratio != 1.0:
            raise ParameterError(self._p("ratio"), "a Cardan joint has mean ratio 1", self.ratio)
        self._set("stiffness", v.positive(self._p("stiffness"), self.stiffness))
        self._set("joint_angle", v.in_range(self._p("joint_angle"), self.joint_angle, 0.0, math.radians(60.0)))
        self._set("phase", v.finite(self._p("phase"), self.phase))
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))


@dataclass(frozen=True, kw_only=True)
class PendulumAbsorber(TwoNode):
    """Centrifugal pendulum vibration absorber tuned to order n (003 §2), linearised in its path: the
    small-swing limit of `CentrifugalPendulum`.

    a = carrier (the secondary flywheel), b = the absorber's equivalent inertia J_b. Its restoring
    stiffness is centrifugal, k = J_b·n²·ω_a², so its natural frequency is n times the carrier speed
    ω_a [rad/s] at every speed. T = k·δ + c·δ̇.
    A `CentrifugalPendulum` of mass m, vertex radius r0 and order n reduces to this element with
    J_b = m·r0² (node b) and δ = −s/r0 for swings small enough that the order does not change; it has
    no travel limit and its order does not fall with swing amplitude, so at large swings (tens of
    degrees of pendulum angle) it is no longer a model of a real absorber.
    """

    kind: ClassVar[str] = "pendulum_absorber"
    order: float
    damping: float = 0.0

    def _validate(self):
        if self.ratio != 1.0:
            raise ParameterError(self._p("ratio"), "must be 1", self.ratio)
        if self.b == GROUND:
            raise ParameterError(self._p("b"), "the absorber node cannot be ground", self.b)
        self._set("order", v.positive(self._p("order"), self.order))
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))


PENDULUM_PATHS = ("circular", "epicycloid")


@dataclass(frozen=True, kw_only=True)
class CentrifugalPendulum(TwoNode):
    """Centrifugal pendulum vibration absorber with its exact path kinematics (003 §2: pendulums
    "parametrically modelled as hinged rigid rods whose centre-of-gravity position is constrained to
    follow a specified curve-type"), end stops and damping.

    a = carrier (the DMF secondary), b = "ground" (the element has no second node: the pendulum's
    motion is the element's own state). The pendulums are lumped into one point mass m [kg] (identical
    pendulums swinging in phase act as one with their total mass); their centre of gravity (CG) moves on
    a path fixed in the carrier, parametrised by its arc length s [m] from the vertex, the point of the
    path farthest from the rotation axis. G(s) = r(s)² [m²] is the squared distance of the CG from the
    axis, θ the carrier's absolute angle [rad]. With the polar angle β(s) of the CG in the carrier,
    r²β' = h(s) = sqrt(G − G'²/4) [m] (from r'² + r²β'² = 1 on an arc-length parameter), and
        KE = ½·m·(ṡ² + G·θ̇² + 2·h·θ̇·ṡ)                                     [J]
    Lagrange's equations (the pendulum's rotary inertia about its CG, for a bifilar pendulum that
    translates in the carrier, turns with the carrier and belongs in the carrier's inertia J_a):
        path:     m·s̈ + m·h·θ̈ − ½·m·G'·θ̇² = Q,   Q = −c·ṡ − F_c·tanh(ṡ/v_c) − F_stop       [N]
        carrier:  J_a·θ̈ = T_ext − dH/dt,   H = m·(G·θ̇ + h·ṡ)                               [N·m]
    Eliminating s̈ (G − h² = G'²/4):
        (J_a + m·G'²/4)·θ̈ = T_ext − T,   T = m·G'·ṡ·θ̇ + m·h'·ṡ² + ½·m·h·G'·θ̇² + h·Q
    so the carrier carries a state-dependent added inertia m·G'²/4 (m·R²·sin²φ on the circular path)
    which the kernel adds to node a where it turns torques into accelerations (also in the constraint
    solver's cluster inertias and the impact momenta; through an impact the pendulum's momentum
    m·(ṡ + h·θ̇) is kept, so ṡ jumps by −h·Δθ̇); s̈ then follows from θ̈. The element's recorded torque
    is the whole torque the pendulum exerts on the carrier, T + m·G'²/4·θ̈ (sign as for any element:
    −T on a). Angular momentum J_a·θ̇ + H and, without damping and external torque, the energy
    ½·J_a·θ̇² + KE are conserved.

    Paths, both given by the vertex radius r0 [m] and the small-swing tuning order n [-]
    (natural frequency n·θ̇ for small swings at constant speed):
    * "circular" (the classic hinged rod / bifilar pendulum with circular tracks): the CG moves on a
      circle of radius ℓ about a point at R from the axis, R + ℓ = r0, R/ℓ = n² (order n = sqrt(R/ℓ)),
      pendulum angle φ = s/ℓ:  G = R² + ℓ² + 2·R·ℓ·cos φ,  h = ℓ + R·cos φ.
      Its order falls with amplitude (the circular pendulum is softening, like a plain pendulum in a
      gravity field R·Ω²).
    * "epicycloid" (tautochronic): G = r0² − n²·s², h = sqrt(r0² − n²(1 + n²)·s²); the path equation
      at constant speed is m·s̈ = −m·n²·Ω²·s exactly: order n at every amplitude as long as
      G − G'²/4 ≥ 0, i.e. |s| < r0/(n·sqrt(1 + n²)).
    Pendulum angle: φ = s/ℓ with ℓ = r0/(1 + n²) for both paths (exact for the circular path; for the
    epicycloid the angle on its osculating circle at the vertex, which has the same ℓ).

    Damping: viscous c [N·s/m] along the path and Coulomb friction F_c [N], regularised as
    F_c·tanh(ṡ/v_c) with the velocity scale v_c [m/s] (within 1 % of F_c·sign(ṡ) for |ṡ| > 2.65·v_c;
    with the default 0.01 m/s a pendulum swinging 10° at 1000 rpm moves at ~1 m/s, so it acts as
    Coulomb friction except within ~0.03 m/s of its reversals, where it is a viscous c = F_c/v_c).
    End stops: at |φ| > φ_max (arc s_max = φ_max·ℓ) a Kelvin–Voigt contact
    F_stop = k_stop·(s ∓ s_max) + c_stop·ṡ, compressive only, c_stop = 2·ζ_stop·sqrt(k_stop·m).
    Signals: <name>.twist = φ [rad], .twist_rate = φ̇ [rad/s], .capacity = s [m], .state = ±1 at a
    stop, 0 in free swing; .torque as above [N·m].
    """

    kind: ClassVar[str] = "centrifugal_pendulum"
    n_states: ClassVar[int] = 2
    b: str = GROUND
    mass: float                      # m, all pendulums together [kg]
    radius: float                    # r0, CG radius at the vertex [m]
    order: float                     # n, small-swing tuning order [-]
    path: str = "circular"           # "circular" | "epicycloid"
    travel: float = math.radians(45.0)   # φ_max, pendulum angle at the stops [rad]
    damping: float = 0.0             # c [N·s/m]
    friction: float = 0.0            # F_c [N]
    friction_velocity: float = 0.01  # v_c [m/s]
    stop_stiffness: float = 1e6      # k_stop [N/m]
    stop_damping_ratio: float = 0.3  # ζ_stop [-]

    @classmethod
    def circular(cls, *, name: str, a: str, mass: float, pivot_radius: float, length: float, **kw):
        """The circular path from its pivot radius R [m] and pendulum length ℓ [m]."""
        R = v.positive(f"{name}.pivot_radius", pivot_radius)
        ell = v.positive(f"{name}.length", length)
        return cls(name=name, a=a, mass=mass, radius=R + ell, order=math.sqrt(R / ell), path="circular", **kw)

    @property
    def length(self) -> float:
        """ℓ = r0/(1 + n²) [m]."""
        return self.radius / (1.0 + self.order ** 2)

    @property
    def pivot_radius(self) -> float:
        """R = r0 − ℓ [m] (the circular path's centre)."""
        return self.radius - self.length

    @property
    def stop_arc(self) -> float:
        """s_max = φ_max·ℓ [m]."""
        return self.travel * self.length

    @property
    def equivalent_inertia(self) -> float:
        """m·r0² [kg·m²]: the absorber inertia J_b of the small-swing limit (PendulumAbsorber)."""
        return self.mass * self.radius ** 2

    def state_names(self):
        return (f"{self.name}.arc", f"{self.name}.arc_rate")

    def path_terms(self, s: float) -> tuple[float, float, float, float]:
        """(G [m²], G' [m], h [m], h' [-]) at the arc s [m]."""
        r0, n = self.radius, self.order
        if self.path == "circular":
            ell = self.length
            R = r0 - ell
            phi = s / ell
            c, sn = math.cos(phi), math.sin(phi)
            return R * R + ell * ell + 2 * R * ell * c, -2 * R * sn, ell + R * c, -R / ell * sn
        q = n * n * (1 + n * n)
        h2 = max(r0 * r0 - q * s * s, 0.0)
        h = math.sqrt(h2)
        return r0 * r0 - n * n * s * s, -2 * n * n * s, h, (-q * s / h if h > 0 else 0.0)

    def _validate(self):
        if self.b != GROUND:
            raise ParameterError(self._p("b"), "a centrifugal pendulum has no second node; leave b as ground", self.b)
        if self.ratio != 1.0:
            raise ParameterError(self._p("ratio"), "must be 1", self.ratio)
        if self.path not in PENDULUM_PATHS:
            raise ParameterError(self._p("path"), f"must be one of {', '.join(PENDULUM_PATHS)}", self.path)
        self._set("mass", v.positive(self._p("mass"), self.mass))
        self._set("radius", v.positive(self._p("radius"), self.radius))
        self._set("order", v.in_range(self._p("order"), self.order, 0.0, 10.0, lo_open=True))
        hi = math.pi * 0.95
        if self.path == "epicycloid":
            # the path exists while G − G'²/4 ≥ 0: φ < sqrt(1 + n²)/n; keep 5 % for the stop's penetration
            hi = 0.95 * math.sqrt(1 + self.order ** 2) / self.order
        self._set("travel", v.in_range(self._p("travel"), self.travel, 0.0, hi, lo_open=True))
        self._set("damping", v.nonnegative(self._p("damping"), self.damping))
        self._set("friction", v.nonnegative(self._p("friction"), self.friction))
        self._set("friction_velocity", v.positive(self._p("friction_velocity"), self.friction_velocity))
        self._set("stop_stiffness", v.positive(self._p("stop_stiffness"), self.stop_stiffness))
        self._set("stop_damping_ratio", v.nonnegative(self._p("stop_damping_ratio"), self.stop_damping_ratio))


ELEMENT_TYPES: dict[str, type[Element]] = {
    cls.kind: cls
    for cls in (Spring, PolynomialSpring, StagedSpring, ContactSpring, EndStop, Backlash, TabulatedSpring, ArcSpringEnd,
                ViscousDamper, FractionalDamper, CoulombFriction, LuGreFriction, JenkinsFriction,
                CardanJoint, PendulumAbsorber, CentrifugalPendulum)
}
