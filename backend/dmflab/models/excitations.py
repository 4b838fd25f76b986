"""Excitations: prescribed motions of inertias and torques applied to them.

All motions are deviations from the node's steady rotation n·θ_ref(t), where θ_ref is the model's
reference angle (its mean speed, optionally ramped for run-ups) and n the node's speed ratio. A node
with a PrescribedMotion and no components is "held": it spins exactly at its mean speed (the held
side of a torsion rig, 002 §4.1; at zero speed, a fixed clamp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ..errors import ParameterError
from . import validation as v

Arr = npt.NDArray[np.floating[Any]]  # float64 arrays (numpy types arange·float as floating)

# ------------------------------------------------------------------------------- prescribed motion


@dataclass(frozen=True, kw_only=True)
class Harmonic:
    """φ(t) = A·sin(2π·f·t + p)  [rad, Hz, rad] — the driven side of a torsion rig (002 eq 24)."""

    amplitude: float
    frequency: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        v.finite("harmonic.amplitude", self.amplitude)
        v.positive("harmonic.frequency", self.frequency)
        v.finite("harmonic.phase", self.phase)


@dataclass(frozen=True, kw_only=True)
class OrderMotion:
    """φ = A·cos(q·θ_ref + p): an order-q angle fluctuation locked to the rotation [rad, -, rad]."""

    order: float
    amplitude: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        v.positive("order_motion.order", self.order)
        v.finite("order_motion.amplitude", self.amplitude)
        v.finite("order_motion.phase", self.phase)

    @staticmethod
    def from_speed_amplitude(
        *, order: float, speed_amplitude: float, mean_speed: float, phase: float = 0.0
    ) -> OrderMotion:
        """Order fluctuation given as a speed amplitude [rad/s] at mean speed Ω [rad/s]:
        ω = Ω + ω_q·sin(qΩt + p)  ⇔  φ = −ω_q/(qΩ)·cos(qΩt + p)."""
        if mean_speed <= 0:
            raise ParameterError("mean_speed", "must be > 0 for an order motion given as speed", mean_speed)
        return OrderMotion(order=order, amplitude=-speed_amplitude / (order * mean_speed), phase=phase)


@dataclass(frozen=True, kw_only=True)
class CardanMotion:
    """Output of a rigid universal joint driven at the reference speed (000 §3, §4.2).

    φ = e(n·θ_ref + φ0; β) with e from elements.CardanJoint: the 2nd-order motion the propeller shaft's
    joint at angle β imposes downstream when the rig flywheel turns at constant speed.
    """

    joint_angle: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        v.in_range("cardan.joint_angle", self.joint_angle, 0.0, math.radians(60.0))
        v.finite("cardan.phase", self.phase)


@dataclass(frozen=True, kw_only=True)
class MotionSeries:
    """Measured angle and speed deviations against time, interpolated by cubic Hermite.

    time [s] increasing, angle [rad] deviation, speed [rad/s] deviation (its derivative; if only a speed
    is measured, use `from_speed`). Outside the series the last speed is held.
    """

    time: tuple[float, ...]
    angle: tuple[float, ...]
    speed: tuple[float, ...]

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        a = np.asarray(self.angle, dtype=float)
        s = np.asarray(self.speed, dtype=float)
        if t.ndim != 1 or t.size < 2 or a.shape != t.shape or s.shape != t.shape:
            raise ParameterError("series.time", "time, angle and speed need the same length ≥ 2")
        for name, arr in (("series.time", t), ("series.angle", a), ("series.speed", s)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise ParameterError(f"{name}[{bad[0]}]", "must be finite", arr[bad[0]])
        steps = np.diff(t)
        bad = np.flatnonzero(steps <= 0)
        if bad.size:
            raise ParameterError(f"series.time[{bad[0] + 1}]", "time must be strictly increasing", t[bad[0] + 1])
        object.__setattr__(self, "time", tuple(t.tolist()))
        object.__setattr__(self, "angle", tuple(a.tolist()))
        object.__setattr__(self, "speed", tuple(s.tolist()))

    @staticmethod
    def from_speed(time: npt.ArrayLike, speed_deviation: npt.ArrayLike) -> MotionSeries:
        """Integrate a measured speed deviation [rad/s] (trapezoid rule) to the angle it implies."""
        t = np.asarray(time, dtype=float)
        w = np.asarray(speed_deviation, dtype=float)
        ang = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
        return MotionSeries(time=tuple(t), angle=tuple(ang), speed=tuple(w))


MotionComponent = Harmonic | OrderMotion | CardanMotion | MotionSeries


@dataclass(frozen=True, kw_only=True)
class PrescribedMotion:
    """Prescribed angle of one inertia: its mean rotation plus `offset` plus the sum of components.

    φ(t) = offset + Σ components(t)   [rad]   (a pretwist Θ is the offset, 002 eq 24)
    """

    node: str
    offset: float = 0.0
    components: tuple[MotionComponent, ...] = ()

    def __post_init__(self) -> None:
        v.name_ok("motion.node", self.node)
        v.finite(f"motion[{self.node}].offset", self.offset)
        object.__setattr__(self, "components", tuple(self.components))
        for c in self.components:
            if not isinstance(c, (Harmonic, OrderMotion, CardanMotion, MotionSeries)):
                raise ParameterError(f"motion[{self.node}].components", "unknown motion component", type(c).__name__)


# ------------------------------------------------------------------------------------------ torques


@dataclass(frozen=True, kw_only=True)
class TorqueExcitation:
    node: str
    kind: ClassVar[str] = "torque"

    def __post_init__(self) -> None:
        v.name_ok("torque.node", self.node)
        self._validate()

    def _validate(self) -> None:
        pass


@dataclass(frozen=True, kw_only=True)
class ConstantTorque(TorqueExcitation):
    """T = T0 [N·m] on a node (a brake or clutch torque, 001's T_clu held constant)."""

    kind: ClassVar[str] = "constant"
    torque: float

    def _validate(self) -> None:
        v.finite(f"torque[{self.node}].torque", self.torque)


@dataclass(frozen=True, kw_only=True)
class OrderTorque(TorqueExcitation):
    """T = T_mean + Σ_q A_q·cos(q·θ + p_q) on a node, θ its own angle [N·m, -, rad].

    The engine torque of 001 §II reduced to its mean and main orders (a 4-cylinder engine: order 2).
    """

    kind: ClassVar[str] = "orders"
    mean: float = 0.0
    orders: tuple[float, ...] = ()
    amplitudes: tuple[float, ...] = ()
    phases: tuple[float, ...] = ()

    def _validate(self) -> None:
        n = len(self.orders)
        if len(self.amplitudes) != n or (self.phases and len(self.phases) != n):
            raise ParameterError(f"torque[{self.node}].amplitudes", "one amplitude (and phase) per order")
        v.finite(f"torque[{self.node}].mean", self.mean)
        for i, q in enumerate(self.orders):
            v.positive(f"torque[{self.node}].orders[{i}]", q)
            v.finite(f"torque[{self.node}].amplitudes[{i}]", self.amplitudes[i])
        if not self.phases:
            object.__setattr__(self, "phases", tuple(0.0 for _ in self.orders))


@dataclass(frozen=True, kw_only=True)
class HarmonicTorque(TorqueExcitation):
    """T = T_mean + F·cos(2π·f·t + p) on a node, a torque harmonic in time [N·m, N·m, Hz, rad]:
    the forcing of the Duffing oscillator J·φ̈ + c·φ̇ + k·φ + k3·φ³ = F·cos ωt (Nayfeh & Mook 1979, ch. 4)
    and of a shaker on a rig. Unlike OrderTorque its phase does not follow the node's angle."""

    kind: ClassVar[str] = "harmonic"
    amplitude: float
    frequency: float
    phase: float = 0.0
    mean: float = 0.0

    def _validate(self) -> None:
        v.finite(f"torque[{self.node}].amplitude", self.amplitude)
        v.positive(f"torque[{self.node}].frequency", self.frequency)
        v.finite(f"torque[{self.node}].phase", self.phase)
        v.finite(f"torque[{self.node}].mean", self.mean)


@dataclass(frozen=True, kw_only=True)
class SpeedLoad(TorqueExcitation):
    """Load growing with speed: T = −(c0·sign ω + c1·ω + c2·ω·|ω|), ω the node's absolute speed.

    A brake or road load [N·m, N·m·s/rad, N·m·s²/rad²]."""

    kind: ClassVar[str] = "speed_load"
    c0: float = 0.0
    c1: float = 0.0
    c2: float = 0.0

    def _validate(self) -> None:
        for a in ("c0", "c1", "c2"):
            v.nonnegative(f"torque[{self.node}].{a}", getattr(self, a))


@dataclass(frozen=True, kw_only=True)
class SpeedControl(TorqueExcitation):
    """PI speed controller holding a node at its mean speed (a dynamometer, the rig's brake in 003).

    T = T_ff − k_p·(ω − n·Ω_ref) − k_i·∫(ω − n·Ω_ref)dt = T_ff − k_p·φ̇ − k_i·(φ − φ0)
    In the rotating frame the integral of the speed error is the angle deviation itself, so the
    controller needs no state of its own. [N·m, N·m·s/rad, N·m/rad]
    """

    kind: ClassVar[str] = "speed_control"
    kp: float
    ki: float = 0.0
    feedforward: float = 0.0

    def _validate(self) -> None:
        v.positive(f"torque[{self.node}].kp", self.kp)
        v.nonnegative(f"torque[{self.node}].ki", self.ki)
        v.finite(f"torque[{self.node}].feedforward", self.feedforward)


@dataclass(frozen=True, kw_only=True)
class TorqueSeries(TorqueExcitation):
    """Measured torque against time, linearly interpolated, held beyond its ends [s, N·m]."""

    kind: ClassVar[str] = "series"
    time: tuple[float, ...]
    torque: tuple[float, ...]

    def _validate(self) -> None:
        t = np.asarray(self.time, float)
        y = np.asarray(self.torque, float)
        if t.ndim != 1 or t.size < 2 or y.shape != t.shape:
            raise ParameterError(f"torque[{self.node}].time", "time and torque need the same length ≥ 2")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
            raise ParameterError(f"torque[{self.node}].torque", "must be finite")
        if np.any(np.diff(t) <= 0):
            raise ParameterError(f"torque[{self.node}].time", "must be strictly increasing")
        object.__setattr__(self, "time", tuple(t.tolist()))
        object.__setattr__(self, "torque", tuple(y.tolist()))


@dataclass(frozen=True, kw_only=True)
class EngineGeometry:
    """Slider-crank and combustion data of one cylinder of a 4-stroke engine.

    Defaults: a 1.6 L 4-cylinder Diesel (003's downsized engine; values assumed, not in the paper).
    """

    bore: float = 0.0795  # [m]
    stroke: float = 0.0805  # [m]
    conrod: float = 0.140  # [m]
    compression_ratio: float = 16.5  # [-]
    polytropic: float = 1.35  # κ [-]
    intake_pressure: float = 1.6e5  # p at inlet valve closing [Pa] (boosted)
    crankcase_pressure: float = 1.0e5  # [Pa]
    oscillating_mass: float = 0.55  # piston + ⅓ conrod [kg]
    full_load_imep: float = 20.0e5  # IMEP at 100 % throttle [Pa]
    start_of_combustion: float = math.radians(-4.0)  # [rad] crank angle from firing TDC
    combustion_duration: float = math.radians(55.0)  # [rad]
    wiebe_a: float = 6.9
    wiebe_m: float = 1.6

    def __post_init__(self) -> None:
        for a in (
            "bore",
            "stroke",
            "conrod",
            "compression_ratio",
            "polytropic",
            "intake_pressure",
            "oscillating_mass",
            "full_load_imep",
            "combustion_duration",
            "wiebe_a",
            "wiebe_m",
        ):
            v.positive(f"engine.{a}", getattr(self, a))
        v.nonnegative("engine.crankcase_pressure", self.crankcase_pressure)
        if self.conrod <= self.stroke / 2:
            raise ParameterError("engine.conrod", "must be longer than the crank radius", self.conrod)
        if self.compression_ratio <= 1:
            raise ParameterError("engine.compression_ratio", "must be > 1", self.compression_ratio)


@dataclass(frozen=True, kw_only=True)
class EngineTorque(TorqueExcitation):
    """Crankshaft torque of a multi-cylinder 4-stroke engine, by cylinder and firing order (001 §II,
    Fig 2; 003 §2).

    Each cylinder: gas torque T_g = −(p − p_cc)·A·dx/dψ and oscillating-mass torque
    T_m = −m·ω²·(d²x/dψ²)·(dx/dψ), with the piston position x(ψ) = r·cos ψ + √(l² − r²·sin²ψ) and the
    cylinder pressure p(ψ) from a single-zone closed cycle (polytropic compression and expansion,
    Wiebe heat release scaled by the throttle, so p = p_motored + throttle·p_combustion exactly).
    Cylinder c fires at crank angle 4π·k_c/N (k_c its place in the firing order), so the sum keeps the
    orders N/2, N, … for equal cylinders; `cylinder_factors` scale the heat released in single
    cylinders (IMEP variation; 0 = misfire) and `misfire` (a cylinder number 1..N, or None) cuts the
    fuel of one cylinder, which then only compresses and expands: orders 0.5, 1, 1.5, … appear.
    The result is kept as a half-order Fourier series up to `max_order`:
        T(θ, ω) = Σ_k [a_k + ω²·c_k]·cos(kθ/2) + [b_k + ω²·d_k]·sin(kθ/2) − T_friction
    [N·m], θ the crank angle of the node (0 = firing TDC of cylinder 1).
    """

    kind: ClassVar[str] = "engine"
    cylinders: int = 4
    firing_order: tuple[int, ...] = (1, 3, 4, 2)
    throttle: float = 0.4
    geometry: EngineGeometry = field(default_factory=EngineGeometry)
    cylinder_factors: tuple[float, ...] = ()
    friction_torque: float = 0.0
    max_order: float = 12.0
    misfire: int | None = None

    def _validate(self) -> None:
        if isinstance(self.cylinders, bool) or int(self.cylinders) != self.cylinders or not 1 <= self.cylinders <= 16:
            raise ParameterError(f"torque[{self.node}].cylinders", "must be an integer in [1, 16]", self.cylinders)
        fo = tuple(int(c) for c in self.firing_order)
        if sorted(fo) != list(range(1, self.cylinders + 1)):
            raise ParameterError(
                f"torque[{self.node}].firing_order",
                f"must list cylinders 1..{self.cylinders} once each",
                self.firing_order,
            )
        object.__setattr__(self, "firing_order", fo)
        v.in_range(f"torque[{self.node}].throttle", self.throttle, 0.0, 1.0)
        if self.cylinder_factors:
            if len(self.cylinder_factors) != self.cylinders:
                raise ParameterError(f"torque[{self.node}].cylinder_factors", "one factor per cylinder")
            for i, f in enumerate(self.cylinder_factors):
                v.nonnegative(f"torque[{self.node}].cylinder_factors[{i}]", f)
        v.nonnegative(f"torque[{self.node}].friction_torque", self.friction_torque)
        v.in_range(f"torque[{self.node}].max_order", self.max_order, 0.5, 48.0)
        if self.misfire is not None:
            if (
                isinstance(self.misfire, bool)
                or int(self.misfire) != self.misfire
                or not 1 <= self.misfire <= self.cylinders
            ):
                raise ParameterError(
                    f"torque[{self.node}].misfire",
                    f"must be a cylinder number 1..{self.cylinders} or None",
                    self.misfire,
                )
            object.__setattr__(self, "misfire", int(self.misfire))

    def combustion_factors(self) -> tuple[float, ...]:
        """Heat-release factor of each cylinder 1..N [-]: `cylinder_factors` (default 1), 0 if misfiring."""
        f = list(self.cylinder_factors or (1.0,) * self.cylinders)
        if self.misfire is not None:
            f[self.misfire - 1] = 0.0
        return tuple(float(x) for x in f)

    # The series is a pure function of the (immutable) parameters; computed on demand by assembly.
    def fourier_series(self, n_grid: int = 2880) -> tuple[Arr, Arr, Arr, Arr, Arr]:
        """Half-order coefficients (k, a_k, b_k, c_k, d_k) with T as in the class docstring."""
        return engine_fourier_series(self, n_grid)


def _cylinder_curves(g: EngineGeometry, n: int) -> tuple[Arr, Arr, Arr, Arr]:
    """Gas torque (motored, combustion per unit throttle) and unit-speed mass torque of one cylinder
    over one cycle ψ ∈ [0, 4π) on n points; ψ = 0 at firing TDC."""
    psi = np.arange(n) * (4 * np.pi / n)
    r = g.stroke / 2
    lam = r / g.conrod
    area = np.pi * g.bore**2 / 4
    s = np.sin(psi)
    c = np.cos(psi)
    root = np.sqrt(1 - lam**2 * s**2)
    x = r * c + g.conrod * root
    dx = -r * s - r * lam * s * c / root
    ddx = -r * c - r * lam * ((c**2 - s**2) / root + lam**2 * s**2 * c**2 / root**3)
    v_disp = area * g.stroke
    v_clear = v_disp / (g.compression_ratio - 1)
    vol = v_clear + area * (g.conrod + r - x)
    dvol = -area * dx
    # closed cycle from inlet closing (ψ = −π) to exhaust opening (ψ = +π), integrated in the
    # unwrapped angle; open strokes at intake/crankcase pressure.
    psi_u = np.where(psi > np.pi * 2, psi - 4 * np.pi, psi)  # (−2π, 2π]
    order = np.argsort(psi_u)
    pu, vu = psi_u[order], vol[order]
    closed = (pu >= -np.pi) & (pu <= np.pi)
    kappa = g.polytropic

    def pressure(q_total: float) -> Arr:
        p = np.full(n, g.intake_pressure)
        idx = np.flatnonzero(closed)
        dpsi = 4 * np.pi / n
        pc = g.intake_pressure
        theta0 = g.start_of_combustion
        dur = g.combustion_duration
        for j, i in enumerate(idx):
            if j > 0:
                ang = pu[i]
                y = np.clip((ang - theta0) / dur, 0.0, None)
                yp = np.clip((ang - dpsi - theta0) / dur, 0.0, None)
                xb = 1 - np.exp(-g.wiebe_a * y ** (g.wiebe_m + 1))
                xbp = 1 - np.exp(-g.wiebe_a * yp ** (g.wiebe_m + 1))
                dq = q_total * (xb - xbp)
                vm = 0.5 * (vu[i] + vu[idx[j - 1]])
                dv = vu[i] - vu[idx[j - 1]]
                # dp = ((κ−1)·dQ − κ·p·dV)/V, midpoint in p
                pc = (pc * (1 - 0.5 * kappa * dv / vm) + (kappa - 1) * dq / vm) / (1 + 0.5 * kappa * dv / vm)
            p[i] = pc
        out = np.empty(n)
        out[order] = p
        return out

    p_motored = pressure(0.0)
    p_unit = pressure(1.0) - p_motored  # linear in the heat released
    t_motored = -(p_motored - g.crankcase_pressure) * area * dx
    t_unit = -p_unit * area * dx
    # scale combustion so that throttle 1 gives the full-load IMEP
    work_unit = np.sum(p_unit * dvol) * (4 * np.pi / n)
    q_full = g.full_load_imep * v_disp / work_unit
    t_comb = t_unit * q_full
    t_mass = -g.oscillating_mass * ddx * dx  # × ω²
    return psi, t_motored, t_comb, t_mass


@dataclass(frozen=True)
class EngineSeriesParts:
    """Half-order Fourier coefficients of a multi-cylinder engine's torque, by part [N·m].

    T(θ, ω, u) = Σ_k [mot_a + u·comb_a + ω²·mass_a]_k·cos(kθ/2) + [mot_b + u·comb_b + ω²·mass_b]_k·sin(kθ/2)
    mot: gas torque of the motored engine (compression and expansion, no fuel); comb: the combustion
    part at throttle (fuel) u = 1 with the cylinders' factors; mass: oscillating-mass torque per ω²
    [N·m·s²/rad²]. θ: crank angle, 0 at firing TDC of cylinder 1.
    """

    k: np.ndarray
    mot_a: np.ndarray
    mot_b: np.ndarray
    comb_a: np.ndarray
    comb_b: np.ndarray
    mass_a: np.ndarray
    mass_b: np.ndarray


def engine_series_parts(e: EngineTorque, n_grid: int = 2880) -> EngineSeriesParts:
    """Motored, combustion (per unit throttle) and mass parts of the engine's half-order series."""
    psi, t_mot, t_comb, t_mass = _cylinder_curves(e.geometry, n_grid)
    factors = e.combustion_factors()
    kmax = int(round(2 * e.max_order))
    k = np.arange(kmax + 1)
    # single-cylinder half-order coefficients: T(ψ) = Σ A_k cos(kψ/2) + B_k sin(kψ/2)
    basis_c = np.cos(np.outer(k, psi) / 2)
    basis_s = np.sin(np.outer(k, psi) / 2)
    w = np.full(k.size, 2.0 / n_grid)
    w[0] = 1.0 / n_grid

    def coeffs(curve: Arr) -> tuple[Arr, Arr]:
        return w * (basis_c @ curve), w * (basis_s @ curve)

    out = {name: np.zeros(k.size) for name in ("mot_a", "mot_b", "comb_a", "comb_b", "mass_a", "mass_b")}
    ga_m, gb_m = coeffs(t_mot)
    ga_c, gb_c = coeffs(t_comb)
    ma, mb = coeffs(t_mass)
    n_cyl = e.cylinders
    for place, cyl in enumerate(e.firing_order):
        shift = 4 * np.pi * place / n_cyl  # this cylinder fires `shift` after cylinder 1
        f = factors[cyl - 1]
        cs, sn = np.cos(k * shift / 2), np.sin(k * shift / 2)
        # T_c(θ) = T_1(θ − shift): rotate the coefficients
        for name, (a, b) in (("mot", (ga_m, gb_m)), ("comb", (f * ga_c, f * gb_c)), ("mass", (ma, mb))):
            out[name + "_a"] += a * cs - b * sn
            out[name + "_b"] += a * sn + b * cs
    return EngineSeriesParts(k=k, **out)


def engine_fourier_series(e: EngineTorque, n_grid: int = 2880) -> tuple[Arr, Arr, Arr, Arr, Arr]:
    p = engine_series_parts(e, n_grid)
    gas_a = p.mot_a + e.throttle * p.comb_a
    gas_b = p.mot_b + e.throttle * p.comb_b
    gas_a[0] -= e.friction_torque
    return p.k, gas_a, gas_b, p.mass_a.copy(), p.mass_b.copy()


def cylinder_torque_curves(g: EngineGeometry, n: int = 2880) -> tuple[Arr, Arr, Arr, Arr]:
    """One cylinder over its cycle ψ ∈ [0, 4π) on n points (ψ = 0 at its firing TDC): returns ψ [rad],
    the motored gas torque [N·m], the combustion gas torque at full load [N·m] and the mass torque
    per ω² [N·m·s²/rad²]."""
    return _cylinder_curves(g, n)


def cylinder_pressure(g: EngineGeometry, n: int = 2880, *, throttle: float = 0.0) -> tuple[Arr, Arr, Arr]:
    """Cylinder pressure [Pa] over ψ ∈ [0, 4π) (ψ [rad], 0 at firing TDC) at a throttle [-], and the
    cylinder volume [m³]: the closed cycle of `_cylinder_curves` (polytropic, Wiebe heat release)."""
    psi, t_mot, t_comb, _ = _cylinder_curves(g, n)
    r = g.stroke / 2
    lam = r / g.conrod
    area = np.pi * g.bore**2 / 4
    s = np.sin(psi)
    root = np.sqrt(1 - lam**2 * s**2)
    dx = -r * s - r * lam * s * np.cos(psi) / root
    x = r * np.cos(psi) + g.conrod * root
    vol = area * g.stroke / (g.compression_ratio - 1) + area * (g.conrod + r - x)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(np.abs(dx) > 1e-9 * r, -(t_mot + throttle * t_comb) / (area * dx), np.nan) + g.crankcase_pressure
    # at the dead centres dx = 0: the torque carries no pressure information; interpolate
    bad = ~np.isfinite(p)
    if bad.any():
        p[bad] = np.interp(psi[bad], psi[~bad], p[~bad])
    return psi, p, vol


def engine_mean_torque(e: EngineTorque) -> float:
    """Mean crankshaft torque [N·m] of the engine at its throttle (after friction)."""
    _, a, _, _, _ = engine_fourier_series(e)
    return float(a[0])


@dataclass(frozen=True, kw_only=True)
class StartingEngine(TorqueExcitation):
    """The engine of `engine` at low speed: starter, fuel window with an idle-speed governor, friction.

    T = T_mot(θ) + u·T_comb(θ) + ω²·T_mass(θ) + T_st − T_fr     (series of `EngineSeriesParts`)
    u  = clip(u_ff + k_gov·(ω_idle − ω), 0, u_max)  for t_fuel_on ≤ t < t_fuel_off, else 0 (fuel cut)
    T_st = T_stall·max(0, 1 − ω/ω_free)·min(1, t/t_rise)  for t < t_starter_off, else 0
         (a series-wound DC starter's falling torque/speed line seen through the ring gear, rising over
          t_rise as the pinion engages and the current builds up; the pinion's overrunning clutch means
          it never brakes the engine)
    T_fr = T_f0·tanh(ω/ω_ε) + c_f·ω  (Coulomb part smoothed over ω_ε so the engine can come to rest
          and rock back against the last compression)
    ω: the node's absolute speed; θ its absolute angle (run the model with zero reference speed).
    u_ff defaults to the fuel that balances T_fr at idle (no steady governor error without load).
    The governor acts on the instantaneous speed (no state): a proportional idle-speed controller.
    Oscillating-mass torque at constant speed only (the θ̈-term of the variable inertia is omitted).
    Units: [N·m, rad/s, s, 1/(rad/s), N·m·s/rad].
    """

    kind: ClassVar[str] = "engine_start"
    engine: EngineTorque
    starter_stall_torque: float = 250.0
    starter_free_speed: float = 350.0 * 2 * math.pi / 60
    starter_off_time: float = 1.0
    starter_rise_time: float = 0.03
    fuel_on_time: float = 0.25
    fuel_off_time: float = 1e30
    idle_speed: float = 800.0 * 2 * math.pi / 60
    governor_gain: float = 0.005
    fuel_feedforward: float | None = None
    max_fuel: float = 0.35
    friction_torque: float = 12.0
    friction_viscous: float = 0.02
    friction_smoothing: float = 2.0

    def _validate(self) -> None:
        n = self.node
        if not isinstance(self.engine, EngineTorque):
            raise ParameterError(f"torque[{n}].engine", "must be an EngineTorque", type(self.engine).__name__)
        for a in (
            "starter_stall_torque",
            "starter_off_time",
            "fuel_on_time",
            "governor_gain",
            "friction_torque",
            "friction_viscous",
        ):
            v.nonnegative(f"torque[{n}].{a}", getattr(self, a))
        for a in ("starter_free_speed", "idle_speed", "friction_smoothing", "starter_rise_time"):
            v.positive(f"torque[{n}].{a}", getattr(self, a))
        v.in_range(f"torque[{n}].max_fuel", self.max_fuel, 0.0, 1.0)
        if not self.fuel_off_time > self.fuel_on_time:
            raise ParameterError(f"torque[{n}].fuel_off_time", "must be after fuel_on_time", self.fuel_off_time)
        if self.fuel_feedforward is not None:
            v.in_range(f"torque[{n}].fuel_feedforward", self.fuel_feedforward, 0.0, 1.0)

    def series(self) -> EngineSeriesParts:
        return engine_series_parts(self.engine)

    def friction(self, omega: npt.ArrayLike) -> Any:
        """Engine friction torque T_fr(ω) [N·m] (positive against positive ω)."""
        return self.friction_torque * np.tanh(
            np.asarray(omega) / self.friction_smoothing
        ) + self.friction_viscous * np.asarray(omega)

    def feedforward_fuel(self) -> float:
        """u_ff [-]: given, or the fuel whose mean combustion torque balances T_fr(ω_idle)."""
        if self.fuel_feedforward is not None:
            return float(self.fuel_feedforward)
        comb = float(self.series().comb_a[0])
        if comb <= 0:
            return 0.0
        return float(min(max(self.friction(self.idle_speed) / comb, 0.0), 1.0))

    def fuel(self, t: npt.ArrayLike, omega: npt.ArrayLike) -> Any:
        """Fuel (throttle) command u(t, ω) [-]."""
        t = np.asarray(t, float)
        u = np.clip(
            self.feedforward_fuel() + self.governor_gain * (self.idle_speed - np.asarray(omega)), 0.0, self.max_fuel
        )
        return np.where((t >= self.fuel_on_time) & (t < self.fuel_off_time), u, 0.0)

    def starter(self, t: npt.ArrayLike, omega: npt.ArrayLike) -> Any:
        """Starter torque at the crankshaft T_st(t, ω) [N·m]."""
        t = np.asarray(t, float)
        ts = (
            self.starter_stall_torque
            * np.maximum(0.0, 1.0 - np.asarray(omega) / self.starter_free_speed)
            * np.minimum(1.0, t / self.starter_rise_time)
        )
        return np.where(t < self.starter_off_time, ts, 0.0)

    def torque(self, t: npt.ArrayLike, theta: npt.ArrayLike, omega: npt.ArrayLike) -> Any:
        """T(t, θ, ω) [N·m] evaluated in numpy (the kernel evaluates the same expression)."""
        p = self.series()
        th = np.asarray(theta, float)[..., None]
        c = np.cos(p.k * th / 2)
        sn = np.sin(p.k * th / 2)
        w2 = np.asarray(omega, float) ** 2
        mot = c @ p.mot_a + sn @ p.mot_b
        comb = c @ p.comb_a + sn @ p.comb_b
        mass = c @ p.mass_a + sn @ p.mass_b
        return mot + self.fuel(t, omega) * comb + w2 * mass + self.starter(t, omega) - self.friction(omega)


TORQUE_TYPES = {
    c.kind: c
    for c in (ConstantTorque, OrderTorque, SpeedLoad, SpeedControl, TorqueSeries, EngineTorque, StartingEngine)
}
