"""Linearisation, modes, Campbell diagram and analytic complex stiffness.

Linearising a DMF is not unique (003 §4): it depends on the friction state and on which stiffness of
the non-linear springs is used. `linearize` states both:
* friction="stuck":  every Karnopp contact is held stuck (the two bodies move as one), LuGre shoes
  act through their bristles (σ0·r_f² in series with the damping σ1, σ2); rigid contacts that are
  closed at the operating point are held closed;
  friction="sliding": Coulomb friction contributes a constant torque only (no stiffness or damping),
  LuGre contributes its viscous part σ2·r_f²;
  friction="equivalent": every friction and clearance element is replaced by its describing function
  (first-harmonic equivalent linearisation) at a twist amplitude A across the element, one global
  amplitude or one per element (`describing_function`): friction becomes an equivalent (hysteretic)
  damper, 4·F/(π·A) as loss stiffness, i.e. c_eq = 4·F/(π·ω·A) at the mode's own frequency ω, plus for
  Jenkins and LuGre presliding an equivalent stiffness; backlash, compliant contacts, end stops, staged
  and tabulated springs their first-harmonic stiffness about the operating twist. `modes` then solves
  each mode at its own frequency (fixed point ω = |λ|). Rigid (constraint) contacts and arc-spring end
  segments keep their operating-point state.
* stiffness="tangent": dT/dδ of every spring at the operating twist; "secant": T(δ)/δ measured from
  zero twist (for a spring with its free length offset, from its free length).
The operating point is the static equilibrium under the mean loads (excitations replaced by their
means, friction ignored), or a state the caller gives.

Frequencies of a mode with eigenvalue λ = −ζ·ω_n ± i·ω_d of the state matrix (`ModalResult`):
  modal frequency   |λ|/2π = ω_n/2π          (the undamped natural frequency of that damped mode)
  damped frequency  Im λ/2π = ω_n·√(1−ζ²)/2π (the frequency its free decay rings at)
  damping ratio     ζ = −Re λ/|λ|
and the undamped frequencies √μ/2π of the generalised eigenproblem K·φ = μ·M·φ (damping left out).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, root

from ..errors import ModelError, ParameterError
from ..models.elements import (
    GROUND, ArcSpringEnd, Backlash, CardanJoint, ContactSpring, CoulombFriction, EndStop, FractionalDamper,
    JenkinsFriction, LuGreFriction, PendulumAbsorber, Spring, StagedSpring, TabulatedSpring, ViscousDamper,
)
from ..models.excitations import (CardanMotion, ConstantTorque, EngineTorque, Harmonic, HarmonicTorque, MotionSeries,
                                  OrderMotion,
                                  OrderTorque, PrescribedMotion, SpeedControl, SpeedLoad, TorqueSeries,
                                  engine_mean_torque)
from ..models.network import Model
from ..solvers.assembly import AssembledModel, assemble
from ..solvers.kernel import rhs


# ------------------------------------------------------------------ operating point


def mean_load_model(model: Model) -> Model:
    """The model with every excitation replaced by its mean (the static operating point's loads):
    order and engine torques by their mean, motions by their offset, measured series by their mean."""
    torques = []
    for t in model.torques:
        if isinstance(t, OrderTorque):
            torques.append(ConstantTorque(node=t.node, torque=t.mean))
        elif isinstance(t, EngineTorque):
            ks, ga, gb, ma, mb = t.fourier_series()
            w = model.speed_ratios()[t.node] * model.speed
            torques.append(ConstantTorque(node=t.node, torque=float(ga[0] + w * w * ma[0])))
        elif isinstance(t, TorqueSeries):
            torques.append(ConstantTorque(node=t.node, torque=float(np.mean(t.torque))))
        elif isinstance(t, HarmonicTorque):
            torques.append(ConstantTorque(node=t.node, torque=t.mean))
        else:
            torques.append(t)
    motions = [PrescribedMotion(node=m.node, offset=m.offset) for m in model.motions]
    return model.replace(torques=tuple(torques), motions=tuple(motions), speed_ramp=0.0)


def _without_friction(model: Model) -> Model:
    return model.replace(elements=tuple(e for e in model.elements if not e.is_friction))


def operating_point(model: Model, *, include_friction: bool = False) -> np.ndarray:
    """Static equilibrium state under the mean loads [rad, rad/s, extra states].

    Solves for the free nodes' angles with every speed deviation zero, so that all accelerations
    vanish. Friction is left out (its static torque is undetermined) unless include_friction."""
    base = mean_load_model(model)
    if not include_friction:
        base = _without_friction(base)
    asm = assemble(base)
    nf = asm.n_free
    work = asm.work()
    dy = np.zeros(asm.n_state)
    y = asm.y0.copy()
    if nf == 0:
        return _map_state(asm, y, assemble(model))

    def resid(phi):
        y[:nf] = phi
        y[nf:2 * nf] = 0.0
        rhs(0.0, y, asm.ip, asm.fp, work, dy)
        J = np.array([asm.model.inertia(n).inertia for n in asm.free_nodes])
        return dy[nf:2 * nf] * J   # torques [N·m]

    # Powell's hybrid method first (MINPACK: a few residuals for these nearly linear balances, ~0.2 ms);
    # bounded least squares when it stalls (driveline-4cyl's staged springs)
    limit = 1e-6 * (1 + np.max(np.abs(resid(np.zeros(nf)))))
    sol = root(resid, y[:nf].copy(), method="hybr", tol=1e-14)
    if not np.all(np.isfinite(sol.fun)) or np.max(np.abs(sol.fun)) > limit:
        sol = least_squares(resid, y[:nf].copy(), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    if np.max(np.abs(sol.fun)) > limit:
        raise ModelError("no static equilibrium under the mean loads (an unrestrained rigid-body mode?); "
                         f"residual torque {np.max(np.abs(sol.fun)):.3g} N·m")
    y[:nf] = sol.x
    y[nf:2 * nf] = 0.0
    return _map_state(asm, y, assemble(model))


def _map_state(src: AssembledModel, y: np.ndarray, dst: AssembledModel) -> np.ndarray:
    """Copy node states of `src` into the layout of `dst` (extra states zero)."""
    out = dst.y0.copy()
    for i, name in enumerate(dst.state_names):
        if name in src.state_names:
            out[i] = y[src.state_names.index(name)]
    return out


# ------------------------------------------------------------------ linear models


def _element_torque(e, d: float) -> float:
    """Static torque of a spring-like element at twist d (equations of models/elements.py)."""
    if isinstance(e, Spring):
        return e.stiffness * (d - e.offset)
    if isinstance(e, StagedSpring):
        if e.compression_only:
            return sum(k * max(0.0, d - g) for k, g in zip(e.stiffnesses, e.gaps))
        return math.copysign(sum(k * max(0.0, abs(d) - g) for k, g in zip(e.stiffnesses, e.gaps)), d)
    if isinstance(e, ContactSpring):
        return e.stiffness * max(0.0, d - e.gap)
    if isinstance(e, EndStop):
        if d > e.stop_angle:
            return e.stiffness * (d - e.stop_angle)
        if d < -e.stop_angle:
            return e.stiffness * (d + e.stop_angle)
        return 0.0
    if isinstance(e, Backlash):
        g, s = e.half_gap, e.sharpness
        rho = lambda x: x * (0.5 + math.atan(s * x / g) / math.pi)  # noqa: E731
        return e.stiffness * (rho(d - g) - rho(-d - g))
    if isinstance(e, TabulatedSpring):
        x, y = e.twist, e.torque
        if d <= x[0]:
            return y[0] + (y[1] - y[0]) / (x[1] - x[0]) * (d - x[0])
        if d >= x[-1]:
            return y[-1] + (y[-1] - y[-2]) / (x[-1] - x[-2]) * (d - x[-1])
        return float(np.interp(d, x, y))
    raise TypeError(type(e).__name__)


SPRING_TYPES = (Spring, StagedSpring, ContactSpring, EndStop, Backlash, TabulatedSpring)


def _secant_model(model: Model, y_op: np.ndarray, asm: AssembledModel) -> Model:
    """Replace every spring-like element by a linear spring of its secant stiffness at y_op."""
    sig = _signals_at(asm, y_op)
    cols = asm.signal_columns()
    out = []
    for e in model.elements:
        if isinstance(e, SPRING_TYPES) and not (isinstance(e, ContactSpring) and _is_constraint(asm, e.name)):
            d = sig[cols.index(f"{e.name}.twist")]
            ref = e.offset if isinstance(e, Spring) else 0.0
            if abs(d - ref) > 1e-9:
                k = (_element_torque(e, d) - _element_torque(e, ref)) / (d - ref)
            else:
                h = 1e-7
                k = (_element_torque(e, ref + h) - _element_torque(e, ref - h)) / (2 * h)
            out.append(Spring(name=e.name, a=e.a, b=e.b, ratio=e.ratio, stiffness=max(k, 0.0),
                              offset=d - _element_torque(e, d) / k if k > 0 else d))
        else:
            out.append(e)
    return model.replace(elements=tuple(out))


def _is_constraint(asm: AssembledModel, name: str) -> bool:
    from ..solvers import layout as L
    k = asm.element_index(name)
    return int(asm.ip[asm.ip[L.H_ELEM_OFF] + L.ELEM_ISTRIDE * k]) == L.ET_RIGID


def _signals_at(asm: AssembledModel, y: np.ndarray) -> np.ndarray:
    from ..solvers.simulate import sample_signals
    return sample_signals(asm, np.array([0.0]), y[None, :])[0]


# ------------------------------------------------------------------ describing functions


FRICTION_STATES = ("stuck", "sliding", "equivalent")


@dataclass(frozen=True)
class EquivalentLinear:
    """First-harmonic equivalent of an element under the twist δ(t) = δ0 + A·sin(ωt):

        T(t) ≈ T0 + A·[k_eq·sin ωt + (k_loss + ω·c_eq)·cos ωt]

    i.e. a spring k_eq [N·m/rad] in parallel with a viscous damper c_eq [N·m·s/rad] and a hysteretic
    (rate-independent) damper of loss stiffness k_loss [N·m/rad], which acts as c = k_loss/ω at ω."""

    stiffness: float
    damping: float
    loss_stiffness: float


def ramp_fraction(s: float) -> float:
    """First-harmonic stiffness fraction of a ramp max(0, x − g) under x = δ0 + A·sin θ [-]:

        h(s) = 1/2 − (α + sin(2α)/2)/π,  α = asin(clip(s, −1, 1)),  s = (g − δ0)/A

    Derivation: the contact is closed on θ ∈ (α, π − α); (1/πA)·∫ (δ0 + A sin θ − g)·sin θ dθ over that
    arc gives h. h = 1 when it never opens (s ≤ −1), 0 when it never closes (s ≥ 1), 1/2 at s = 0. The
    same fraction weights a damper c·ẋ that acts only while the contact is closed."""
    a = math.asin(min(1.0, max(-1.0, s)))
    return 0.5 - (a + 0.5 * math.sin(2 * a)) / math.pi


def _slip_describing(k: float, capacity: float, amplitude: float) -> tuple[float, float, float]:
    """Jenkins element (spring k in series with a slider of capacity F) under a twist amplitude A:
    (k_eq, k_loss, s) with x_y = F/k and, for A > x_y, cos φ = 1 − 2·x_y/A (φ: the elastic arc of each
    half period, measured from the turning point):

        k_eq = k·s,  s = (φ − sin(2φ)/2)/π,   k_loss = 4·F·(1 − x_y/A)/(π·A)

    (k_loss·π·A² is the parallelogram loop area 4·F·(A − x_y)); for A ≤ x_y it never slips: k_eq = k,
    k_loss = 0, s = 1. k → ∞ gives Coulomb friction: k_eq → 0, k_loss → 4F/(πA)."""
    if capacity <= 0.0:
        return 0.0, 0.0, 0.0
    if not math.isfinite(k):
        return 0.0, 4 * capacity / (math.pi * amplitude), 0.0
    xy = capacity / k
    if amplitude <= xy:
        return k, 0.0, 1.0
    phi = math.acos(1.0 - 2.0 * xy / amplitude)
    s = (phi - 0.5 * math.sin(2 * phi)) / math.pi
    return k * s, 4 * capacity * (1 - xy / amplitude) / (math.pi * amplitude), s


def _lugre_describing(k0: float, c1: float, capacity: float, amplitude: float) -> tuple[float, float, float]:
    """LuGre bristles at twist amplitude A (torque units: k0 = σ0·r², c1 = σ1·r², C = F_c·r):
    (k_eq, c_eq, k_loss) with a = k0·A/C,

        k_eq = k0·s(a),  c_eq = c1·s(a),  s(a) = 2·I1(a)/(a·cosh a),   k_loss = 4C/(πA)·(1 − tanh(a)/a)

    Derivation: with g = F_c (no Stribeck rise) the bristle law is rate-independent in the slip x = r·δ:
    on the falling half period dz/dx = 1 + σ0·z/g, so σ0·z/g = (1 + ξm)·e^{a(cos u − 1)} − 1 with
    x = X·cos u and the turning value ξm = tanh a; the first-harmonic integrals are ∫₀^π e^{a cos u}·cos u du
    = π·I1(a) and ∫₀^π e^{a cos u}·sin u du = 2·sinh(a)/a. The σ1·ż term's quadrature part gives c_eq
    (∫₀^π e^{a cos u}·sin²u du = π·I1(a)/a); its small in-phase part −(4σ1·r²·ω/(πa))·(1 − tanh(a)/a),
    a stiffness proportional to ω, and the Stribeck rise F_s > F_c at low slip speed are left out.
    Limits: a → 0 gives the presliding spring k0 with damping c1; a → ∞ Coulomb, k_loss → 4C/(πA)."""
    if capacity <= 0.0:
        return 0.0, 0.0, 0.0
    from scipy.special import ive
    a = k0 * amplitude / capacity
    if a < 1e-6:
        return k0, c1, 0.0
    s = 2.0 * float(ive(1, a)) * 2.0 / (1.0 + math.exp(-2 * a)) / a    # 2·I1(a)/(a·cosh a) without overflow
    return k0 * s, c1 * s, 4 * capacity / (math.pi * amplitude) * (1 - math.tanh(a) / a)


def _table_first_harmonic(e, d0: float, amplitude: float, n: int = 512) -> float:
    """(1/πA)·∫₀^{2π} T(δ0 + A·sin θ)·sin θ dθ by the periodic trapezoidal rule (spectrally accurate
    for the periodic integrand; the table's kinks cost O(1/n²))."""
    th = (np.arange(n) + 0.5) * (2 * np.pi / n)
    tq = np.array([_element_torque(e, d0 + amplitude * math.sin(t)) for t in th])
    return float(np.sum(tq * np.sin(th)) * (2 / n) / amplitude)


def describing_function(e, *, amplitude: float, twist: float = 0.0, capacity: float | None = None) -> EquivalentLinear:
    """Describing function of a friction or clearance element at twist amplitude `amplitude` [rad]
    about the mean twist `twist` [rad]; `capacity` [N·m] the friction torque capacity at the operating
    point (μ·r·F_n; for LuGre F_c·r_f). Closed forms (`EquivalentLinear` states the convention):

    CoulombFriction   k_eq = 0,  k_loss = 4F/(πA)   (c_eq = 4F/(π·ω·A); the Karnopp band is ignored)
    JenkinsFriction   `_slip_describing`(k_j, F, A)
    LuGreFriction     `_lugre_describing`(σ0·r_f², σ1·r_f², F_c·r_f, A) plus the viscous σ2·r_f²
    ContactSpring     k_eq = b·h((g − δ0)/A), c_eq = c·h(...)          (`ramp_fraction` h)
    EndStop           k_eq = k_s·[h((θ_s − δ0)/A) + h((θ_s + δ0)/A)], c_eq likewise with c_s
    Backlash          its sharp limit: k·[h((g − δ0)/A) + h((g + δ0)/A)] (the arctangent rounding of
                      width ~g/s is left out), damping likewise
    StagedSpring      Σ_j k_j·h((g_j − δ0)/A)  (+ Σ_j k_j·h((g_j + δ0)/A) when symmetric)
    TabulatedSpring   the first harmonic of the table by quadrature
    Spring            k (linear already)
    """
    A = float(amplitude)
    if not (A > 0.0 and math.isfinite(A)):
        raise ParameterError("amplitude", "must be a finite twist amplitude > 0 [rad]", amplitude)
    d0 = float(twist)
    h = ramp_fraction
    if isinstance(e, CoulombFriction):
        F = float(capacity or 0.0)
        return EquivalentLinear(0.0, 0.0, 4 * F / (math.pi * A))
    if isinstance(e, JenkinsFriction):
        k, kl, _ = _slip_describing(e.stiffness, float(capacity or 0.0), A)
        return EquivalentLinear(k, 0.0, kl)
    if isinstance(e, LuGreFriction):
        k, c, kl = _lugre_describing(e.sigma0 * e.radius ** 2, e.sigma1 * e.radius ** 2, float(capacity or 0.0), A)
        return EquivalentLinear(k, c + e.sigma2 * e.radius ** 2, kl)
    if isinstance(e, ContactSpring):
        f = h((e.gap - d0) / A)
        return EquivalentLinear(e.stiffness * f, e.damping * f, 0.0)
    if isinstance(e, EndStop):
        f = h((e.stop_angle - d0) / A) + h((e.stop_angle + d0) / A)
        return EquivalentLinear(e.stiffness * f, e.damping * f, 0.0)
    if isinstance(e, Backlash):
        f = h((e.half_gap - d0) / A) + h((e.half_gap + d0) / A)
        return EquivalentLinear(e.stiffness * f, e.damping * f, 0.0)
    if isinstance(e, StagedSpring):
        k = sum(kj * h((g - d0) / A) for kj, g in zip(e.stiffnesses, e.gaps))
        if not e.compression_only:
            k += sum(kj * h((g + d0) / A) for kj, g in zip(e.stiffnesses, e.gaps))
        return EquivalentLinear(k, 0.0, 0.0)
    if isinstance(e, TabulatedSpring):
        return EquivalentLinear(_table_first_harmonic(e, d0, A), 0.0, 0.0)
    if isinstance(e, Spring):
        return EquivalentLinear(e.stiffness, 0.0, 0.0)
    raise ModelError(f"element {e.name} ({type(e).__name__}) has no describing function")


FRICTION_TYPES = (CoulombFriction, JenkinsFriction, LuGreFriction)
CLEARANCE_TYPES = (ContactSpring, EndStop, Backlash, StagedSpring, TabulatedSpring)


def equivalent_elements(model: Model) -> tuple[str, ...]:
    """Names of the elements that friction="equivalent" replaces by their describing function."""
    return tuple(e.name for e in model.elements if isinstance(e, FRICTION_TYPES + CLEARANCE_TYPES))


def _amplitude_for(name: str, amplitude, amplitudes) -> float:
    if amplitudes and name in amplitudes:
        return float(amplitudes[name])
    if amplitude is None:
        raise ParameterError("amplitude", f"friction='equivalent' needs a twist amplitude for element {name!r} "
                             "(one global amplitude or one per element)")
    return float(amplitude)


def _equivalent_model(model: Model, y_full: np.ndarray, asm_full: AssembledModel, amplitude, amplitudes):
    """The model with friction and clearance elements replaced by their describing functions at the
    operating point: (model, [(a, b, k_loss)], {name: amplitude [rad]})."""
    names = set(equivalent_elements(model))
    for n in (amplitudes or {}):
        if n not in names:
            raise ParameterError(f"amplitudes.{n}", "names no friction or clearance element of the model "
                                 f"(those are: {', '.join(sorted(names)) or 'none'})", n)
    for n, a in (amplitudes or {}).items():
        if not (math.isfinite(float(a)) and float(a) > 0):
            raise ParameterError(f"amplitudes.{n}", "must be a finite twist amplitude > 0 [rad]", a)
    if amplitude is not None and not (math.isfinite(float(amplitude)) and float(amplitude) > 0):
        raise ParameterError("amplitude", "must be a finite twist amplitude > 0 [rad]", amplitude)
    sig = _signals_at(asm_full, y_full)
    cols = asm_full.signal_columns()
    out, losses, used = [], [], {}
    for e in model.elements:
        if e.name not in names or (isinstance(e, ContactSpring) and _is_constraint(asm_full, e.name)):
            out.append(e)
            continue
        A = _amplitude_for(e.name, amplitude, amplitudes)
        used[e.name] = A
        d0 = float(sig[cols.index(f"{e.name}.twist")])
        cap = float(sig[cols.index(f"{e.name}.capacity")]) if isinstance(e, FRICTION_TYPES) else None
        eq = describing_function(e, amplitude=A, twist=d0, capacity=cap)
        out.append(Spring(name=e.name, a=e.a, b=e.b, ratio=e.ratio, stiffness=max(eq.stiffness, 0.0), offset=d0))
        if eq.damping > 0:
            out.append(ViscousDamper(name=e.name + ".equivalent_damping", a=e.a, b=e.b, ratio=e.ratio, damping=eq.damping))
        if eq.loss_stiffness > 0:
            losses.append((e.a, e.b, e.ratio, eq.loss_stiffness))
    return model.replace(elements=tuple(out)), losses, used


def _loss_matrix(losses, free_nodes) -> np.ndarray:
    """Loss-stiffness matrix H of the free nodes' angles [N·m/rad]: T_loss = (H/ω)·θ̇ at ω.
    Twist δ = θ_a/r − θ_b (r the element's ratio; friction has r = 1); prescribed and ground nodes
    do not move."""
    idx = {n: i for i, n in enumerate(free_nodes)}
    H = np.zeros((len(free_nodes), len(free_nodes)))
    for a, b, r, kl in losses:
        g = np.zeros(len(free_nodes))
        if a in idx:
            g[idx[a]] += 1.0 / r
        if b in idx:
            g[idx[b]] -= 1.0
        H += kl * np.outer(g, g)
    return H


@dataclass(frozen=True)
class LinearModel:
    """ẏ = A·(y − y_op) + …  about the operating point y_op; M, K, C the second-order matrices of the
    free nodes (K and C include the constraint stabilisation of stuck contacts), states as in the
    assembled model. friction="equivalent" adds H, the friction's loss-stiffness matrix [N·m/rad]
    (damping H/ω at the frequency ω, not in A, C), and the twist amplitudes used per element [rad]."""

    A: np.ndarray
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    y_op: np.ndarray
    state_names: tuple[str, ...]
    free_nodes: tuple[str, ...]
    friction: str
    stiffness: str
    speed: float
    H: np.ndarray | None = None
    amplitudes: dict | None = None

    def as_dict(self):
        out = dict(friction=self.friction, stiffness=self.stiffness, speed_rad_s=self.speed,
                   free_nodes=list(self.free_nodes), M=self.M, K=self.K, C=self.C)
        if self.H is not None:
            out.update(H=self.H, amplitudes_rad=dict(self.amplitudes or {}))
        return out


def _jacobian(asm: AssembledModel, y: np.ndarray, statuses: np.ndarray | None) -> np.ndarray:
    """Central-difference Jacobian of the kernel RHS with the constraint modes frozen."""
    from ..solvers import layout as L
    n = asm.n_state
    work = asm.work()
    f0 = np.zeros(n)
    nn, ne = len(asm.node_names), len(asm.element_names)
    o_st = L.status_offset(nn, ne)
    rhs(0.0, y, asm.ip, asm.fp, work, f0)
    if statuses is not None:
        work[o_st:o_st + ne] = statuses
    work[L.freeze_offset(nn, ne)] = 1.0   # freeze the constraint modes
    J = np.zeros((n, n))
    fp_, fm = np.zeros(n), np.zeros(n)
    for j in range(n):
        h = 1e-6 * max(abs(y[j]), asm.state_scale[j])
        yp = y.copy()
        yp[j] += h
        ym = y.copy()
        ym[j] -= h
        rhs(0.0, yp, asm.ip, asm.fp, work, fp_)
        rhs(0.0, ym, asm.ip, asm.fp, work, fm)
        J[:, j] = (fp_ - fm) / (2 * h)
    return J


def _friction_as_linear(model: Model, friction: str) -> Model:
    """Replace friction elements by their linear equivalent for the chosen friction state."""
    out = []
    for e in model.elements:
        if isinstance(e, LuGreFriction):
            if friction == "stuck":
                k = e.sigma0 * e.radius ** 2
                out.append(Spring(name=e.name, a=e.a, b=e.b, stiffness=k))
                out.append(ViscousDamper(name=e.name + ".damping", a=e.a, b=e.b,
                                         damping=(e.sigma1 + e.sigma2) * e.radius ** 2))
            else:
                out.append(ViscousDamper(name=e.name, a=e.a, b=e.b, damping=e.sigma2 * e.radius ** 2))
        elif isinstance(e, JenkinsFriction):
            if friction == "stuck":
                out.append(Spring(name=e.name, a=e.a, b=e.b, stiffness=e.stiffness))
        elif isinstance(e, CoulombFriction):
            if friction == "stuck":
                out.append(e)   # kept: held stuck through the frozen constraint mode
        else:
            out.append(e)
    return model.replace(elements=tuple(out))


def linearize(model: Model, *, y_op: np.ndarray | None = None, friction: str = "stuck",
              stiffness: str = "tangent", amplitude: float | None = None,
              amplitudes: dict[str, float] | None = None) -> LinearModel:
    """Linear model about an operating point (see the module docstring for the choices).

    friction: "stuck", "sliding" or "equivalent"; for "equivalent" the twist amplitude across each
    friction and clearance element [rad]: `amplitudes` per element name, `amplitude` for the others."""
    if friction not in FRICTION_STATES:
        raise ParameterError("friction", "must be 'stuck', 'sliding' or 'equivalent'", friction)
    if stiffness not in ("tangent", "secant"):
        raise ParameterError("stiffness", "must be 'tangent' or 'secant'", stiffness)
    if friction != "equivalent" and (amplitude is not None or amplitudes):
        raise ParameterError("amplitude", "a twist amplitude only applies to friction='equivalent'", amplitude)
    asm_full = assemble(model)
    y_model = operating_point(model) if y_op is None else np.asarray(y_op, float)
    losses, used = [], None
    if friction == "equivalent":
        lin_model, losses, used = _equivalent_model(mean_load_model(model), y_model, asm_full, amplitude, amplitudes)
    else:
        lin_model = _friction_as_linear(mean_load_model(model), friction)
    asm = assemble(lin_model)
    y = _map_state(asm_full, y_model, asm)
    if stiffness == "secant":
        lin_model = _secant_model(lin_model, y, asm)
        asm = assemble(lin_model)
    statuses = _constraint_statuses(asm, y, friction)
    A = _jacobian(asm, y, statuses)
    nf = asm.n_free
    M = np.diag([lin_model.inertia(n).inertia for n in asm.free_nodes])
    K = -M @ A[nf:2 * nf, :nf]
    C = -M @ A[nf:2 * nf, nf:2 * nf]
    H = _loss_matrix(losses, asm.free_nodes) if friction == "equivalent" else None
    return LinearModel(A=A, M=M, K=K, C=C, y_op=y, state_names=asm.state_names, free_nodes=asm.free_nodes,
                       friction=friction, stiffness=stiffness, speed=model.speed, H=H, amplitudes=used)


def _constraint_statuses(asm: AssembledModel, y: np.ndarray, friction: str) -> np.ndarray:
    """Constraint modes for the linearisation: Karnopp contacts stuck (candidates) or sliding; rigid
    contacts as the operating point has them (closed within the capture band → held)."""
    from ..solvers import layout as L
    ne = len(asm.element_names)
    st = np.zeros(ne)
    work = asm.work()
    dy = np.zeros(asm.n_state)
    rhs(0.0, y, asm.ip, asm.fp, work, dy)
    nn = len(asm.node_names)
    o_ed = 4 * nn + ne
    for k in range(ne):
        rec = asm.ip[L.H_ELEM_OFF] + L.ELEM_ISTRIDE * k
        typ = asm.ip[rec]
        off = asm.ip[rec + 4]
        if typ == L.ET_COULOMB:
            st[k] = 1.0 if friction == "stuck" else 0.0
        elif typ == L.ET_RIGID:
            st[k] = 1.0 if work[o_ed + k] - asm.fp[off + 1] >= -asm.fp[off + 3] else 0.0
    return st


# ------------------------------------------------------------------ modes


@dataclass(frozen=True)
class ModalResult:
    """Modes of a linear model, ascending modal frequency.

    For the eigenvalue λ = −ζ·ω_n + i·ω_d (Im λ > 0) of the state matrix of mode k:
        modal_frequencies   |λ|/2π            [Hz]  (ω_n: the undamped natural frequency of the damped mode)
        damped_frequencies  Im λ/2π           [Hz]  (ω_d = ω_n·√(1 − ζ²): what its free decay rings at;
                                                      it would be 0 for an overdamped mode)
        damping_ratios      ζ = −Re λ/|λ|     [-]
        eigenvalues         λ                 [1/s]
        shapes              complex shapes of the free nodes' angles, [n_modes, n_free], normalised to
                            unit largest magnitude with the largest entry's phase zero
    and, from the generalised eigenproblem K·φ = μ·M·φ (damping left out),
        undamped_frequencies  √μ/2π           [Hz], with the real normal modes `undamped_shapes`.
    Only oscillatory modes are listed (real eigenvalues — overdamped pairs, a stuck contact's drift/decay
    stabilisation — and rigid-body modes are dropped), so a listed mode has damped_frequencies > 0.
    friction="equivalent": each mode's λ is solved at its own frequency, `amplitudes` the twist
    amplitudes used per element [rad]."""

    modal_frequencies: np.ndarray
    damped_frequencies: np.ndarray
    damping_ratios: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    undamped_frequencies: np.ndarray
    undamped_shapes: np.ndarray
    nodes: tuple[str, ...]
    friction: str
    stiffness: str
    amplitudes: dict | None = None

    @property
    def frequencies(self) -> np.ndarray:
        """Deprecated: the modal frequencies |λ|/2π [Hz] (use `modal_frequencies` or `damped_frequencies`)."""
        import warnings
        warnings.warn("ModalResult.frequencies is |λ|/2π: use modal_frequencies (or damped_frequencies, "
                      "undamped_frequencies)", DeprecationWarning, stacklevel=2)
        return self.modal_frequencies

    def as_dict(self):
        out = dict(modal_frequencies_Hz=self.modal_frequencies, damped_frequencies_Hz=self.damped_frequencies,
                   damping_ratios=self.damping_ratios, shapes_real=self.shapes.real, shapes_imag=self.shapes.imag,
                   undamped_frequencies_Hz=self.undamped_frequencies, undamped_shapes=self.undamped_shapes,
                   nodes=list(self.nodes), friction=self.friction, stiffness=self.stiffness)
        if self.amplitudes is not None:
            out["amplitudes_deg"] = {k: math.degrees(v) for k, v in self.amplitudes.items()}
        return out


def _normalise(v):
    k = int(np.argmax(np.abs(v)))
    return v / v[k] if abs(v[k]) > 0 else v


def _oscillatory(A: np.ndarray):
    """Eigenpairs of A with Im λ > 0, |λ| > 1e-3 rad/s and ζ < 0.999, ascending |λ|."""
    lam, vec = np.linalg.eig(A)
    keep = (lam.imag > 1e-6 * np.maximum(1.0, np.abs(lam))) & (np.abs(lam) > 1e-3)
    zeta = -lam.real / np.maximum(np.abs(lam), 1e-300)
    keep &= zeta < 0.999
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam))
    return lam[order], vec[:, order]


def _undamped(M: np.ndarray, K: np.ndarray):
    """Generalised eigenproblem K·φ = μ·M·φ: (ω [rad/s] ascending, real shapes as columns)."""
    import scipy.linalg as sl
    mu, v = sl.eig(K, M)
    mu = mu.real
    ok = np.isfinite(mu) & (mu > 1e-6)
    mu, v = mu[ok], v[:, ok].real
    o = np.argsort(mu)
    return np.sqrt(mu[o]), v[:, o]


def _equivalent_eigen(lin: LinearModel, *, tol: float = 1e-9, max_iter: int = 60):
    """Eigenpairs with the hysteretic friction H/ω evaluated at each mode's own modal frequency
    ω = |λ| (fixed point, started from the undamped frequencies of K, M; the mode is followed by MAC)."""
    nf = len(lin.free_nodes)
    MinvH = np.linalg.solve(lin.M, lin.H)
    w_guess, v_guess = _undamped(lin.M, lin.K)
    found_l, found_v = [], []
    for k in range(w_guess.size):
        w, ref = float(w_guess[k]), v_guess[:, k].astype(complex)
        lam_k = None
        for _ in range(max_iter):
            A = lin.A.copy()
            A[nf:2 * nf, nf:2 * nf] -= MinvH / w
            lam, vec = _oscillatory(A)
            if lam.size == 0:
                lam_k = None
                break
            score = [mac(ref, vec[:nf, j]) - 0.05 * abs(math.log(abs(lam[j]) / w)) for j in range(lam.size)]
            j = int(np.argmax(score))
            lam_k, vec_k = lam[j], vec[:, j]
            w_new = abs(lam_k)
            ref = vec_k[:nf]
            if abs(w_new - w) <= tol * w:
                break
            w = 0.5 * (w + w_new)   # relaxed: the loss term 1/ω pulls the mode towards lower ω
        if lam_k is None:
            continue   # the friction damps this mode out (overdamped at its own frequency)
        if any(abs(lam_k - l) <= 1e-6 * abs(l) for l in found_l):
            continue
        found_l.append(lam_k)
        found_v.append(vec_k)
    if not found_l:
        return np.zeros(0, complex), np.zeros((lin.A.shape[0], 0), complex)
    lam = np.array(found_l)
    vec = np.array(found_v).T
    o = np.argsort(np.abs(lam))
    return lam[o], vec[:, o]


def modes(lin: LinearModel, *, f_max: float | None = None) -> ModalResult:
    """Modal, damped and undamped natural frequencies [Hz], damping ratios and mode shapes of a linear
    model (the definitions in `ModalResult`); f_max [Hz] drops modes whose modal (or undamped)
    frequency is above it."""
    nf = len(lin.free_nodes)
    if lin.H is not None and np.any(lin.H):
        lam, vec = _equivalent_eigen(lin)
    else:
        lam, vec = _oscillatory(lin.A)
    modal = np.abs(lam) / (2 * np.pi)
    damped = np.maximum(lam.imag, 0.0) / (2 * np.pi)
    zeta = -lam.real / np.maximum(np.abs(lam), 1e-300)
    shapes = np.array([_normalise(vec[:nf, k]) for k in range(vec.shape[1])]).reshape(-1, nf)
    w_u, v_u = _undamped(lin.M, lin.K)
    uf = w_u / (2 * np.pi)
    us = np.array([_normalise(v_u[:, k]) for k in range(v_u.shape[1])]).reshape(-1, nf).real
    if f_max is not None:
        sel = modal <= f_max
        modal, damped, zeta, lam, shapes = modal[sel], damped[sel], zeta[sel], lam[sel], shapes[sel]
        sel = uf <= f_max
        uf, us = uf[sel], us[sel]
    return ModalResult(modal_frequencies=modal, damped_frequencies=damped, damping_ratios=zeta, eigenvalues=lam,
                       shapes=shapes, undamped_frequencies=uf, undamped_shapes=us, nodes=lin.free_nodes,
                       friction=lin.friction, stiffness=lin.stiffness, amplitudes=lin.amplitudes)


def mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion |aᴴb|² / (aᴴa·bᴴb) ∈ [0, 1]."""
    num = abs(np.vdot(a, b)) ** 2
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(num / den) if den > 0 else 0.0


@dataclass(frozen=True)
class CampbellDiagram:
    """Mode frequencies against engine speed, tracked across speed by MAC, with engine-order lines.

    modal_frequencies[i, k]: |λ|/2π of mode k at speed i [Hz] — the tracks, and what the crossings
    use (the undamped natural frequency of each damped mode, the resonance of an order excitation for
    light damping); damped_frequencies[i, k]: Im λ/2π [Hz]; NaN where the mode was lost. crossings:
    (order, mode, speed [rpm], modal frequency [Hz]) where an order line meets a track."""

    speeds: np.ndarray              # [rad/s]
    modal_frequencies: np.ndarray   # [n_speeds, n_modes] [Hz]
    damped_frequencies: np.ndarray  # [n_speeds, n_modes] [Hz]
    damping_ratios: np.ndarray      # [n_speeds, n_modes] [-]
    mac_min: np.ndarray             # smallest MAC along each track
    orders: tuple[float, ...]
    crossings: list                 # [(order, mode, speed_rpm, frequency_Hz)]
    mode_labels: tuple[str, ...]
    friction: str
    stiffness: str
    amplitudes: dict | None = None

    @property
    def frequencies(self) -> np.ndarray:
        """Deprecated: the modal frequencies |λ|/2π [Hz] (use `modal_frequencies`)."""
        import warnings
        warnings.warn("CampbellDiagram.frequencies is |λ|/2π: use modal_frequencies", DeprecationWarning, stacklevel=2)
        return self.modal_frequencies

    def as_dict(self):
        out = dict(speeds_rpm=self.speeds * 30 / np.pi, modal_frequencies_Hz=self.modal_frequencies,
                   damped_frequencies_Hz=self.damped_frequencies,
                   damping_ratios=self.damping_ratios, mac_min=self.mac_min, orders=list(self.orders),
                   crossings=[dict(order=o, mode=m, speed_rpm=s, modal_frequency_Hz=f) for o, m, s, f in self.crossings],
                   mode_labels=list(self.mode_labels), friction=self.friction, stiffness=self.stiffness)
        if self.amplitudes is not None:
            out["amplitudes_deg"] = {k: math.degrees(v) for k, v in self.amplitudes.items()}
        return out


def campbell(model: Model, speeds: np.ndarray, *, orders=(0.5, 1.0, 1.5, 2.0, 4.0), friction: str = "stuck",
             stiffness: str = "tangent", f_max: float = 200.0, n_modes: int | None = None,
             amplitude: float | None = None, amplitudes: dict[str, float] | None = None) -> CampbellDiagram:
    """Campbell diagram: linearise at each speed [rad/s] (operating point: static equilibrium under
    the mean loads at that speed; friction state and twist amplitudes [rad] as in `linearize`), compute
    the modes, follow each mode from speed to speed by the best MAC match, and intersect the engine
    orders (frequency = order·speed/2π) with the modal-frequency tracks."""
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(speeds < 0) or not np.all(np.isfinite(speeds)):
        raise ParameterError("speeds", "needs at least two finite non-negative speeds")
    lin_kw = dict(friction=friction, stiffness=stiffness)
    if friction == "equivalent" or amplitude is not None or amplitudes:
        lin_kw.update(amplitude=amplitude, amplitudes=amplitudes)
    per_speed = [modes(linearize(model.with_speed(float(w)), **lin_kw), f_max=f_max) for w in speeds]
    n = n_modes or max(len(r.modal_frequencies) for r in per_speed)
    freqs = np.full((speeds.size, n), np.nan)
    dfreqs = np.full((speeds.size, n), np.nan)
    damp = np.full((speeds.size, n), np.nan)
    macs = np.ones(n)
    ref = per_speed[0]
    shapes = [ref.shapes[k] if k < len(ref.modal_frequencies) else None for k in range(n)]
    for k in range(min(n, len(ref.modal_frequencies))):
        freqs[0, k] = ref.modal_frequencies[k]
        dfreqs[0, k] = ref.damped_frequencies[k]
        damp[0, k] = ref.damping_ratios[k]
    for i in range(1, speeds.size):
        cur = per_speed[i]
        used = set()
        for k in range(n):
            if shapes[k] is None:
                continue
            best, best_j = -1.0, None
            for j in range(len(cur.modal_frequencies)):
                if j in used:
                    continue
                m = mac(shapes[k], cur.shapes[j])
                # prefer the nearby frequency among shapes that match about equally well
                score = m - 0.05 * abs(math.log(cur.modal_frequencies[j] / freqs[i - 1, k])) if np.isfinite(freqs[i - 1, k]) else m
                if score > best:
                    best, best_j = score, j
            if best_j is not None:
                used.add(best_j)
                freqs[i, k] = cur.modal_frequencies[best_j]
                dfreqs[i, k] = cur.damped_frequencies[best_j]
                damp[i, k] = cur.damping_ratios[best_j]
                macs[k] = min(macs[k], mac(shapes[k], cur.shapes[best_j]))
                shapes[k] = cur.shapes[best_j]
    crossings = []
    for q in orders:
        line = q * speeds / (2 * np.pi)
        for k in range(n):
            diff = freqs[:, k] - line
            for i in range(speeds.size - 1):
                if np.isfinite(diff[i]) and np.isfinite(diff[i + 1]) and diff[i] * diff[i + 1] <= 0 and diff[i] != diff[i + 1]:
                    w = speeds[i] + (speeds[i + 1] - speeds[i]) * diff[i] / (diff[i] - diff[i + 1])
                    crossings.append((float(q), k, float(w * 30 / np.pi), float(q * w / (2 * np.pi))))
    labels = tuple(mode_label(ref.shapes[k], ref.nodes) if k < len(ref.modal_frequencies) else f"mode {k + 1}"
                   for k in range(n))
    return CampbellDiagram(speeds=speeds, modal_frequencies=freqs, damped_frequencies=dfreqs, damping_ratios=damp,
                           mac_min=macs, orders=tuple(orders), crossings=crossings, mode_labels=labels,
                           friction=friction, stiffness=stiffness, amplitudes=ref.amplitudes)


def mode_label(shape, nodes) -> str:
    """Name a mode by the nodes that move most (in opposite phase)."""
    mag = np.abs(shape)
    order = np.argsort(mag)[::-1]
    top = [nodes[order[0]]]
    if len(order) > 1 and mag[order[1]] > 0.3 * mag[order[0]]:
        top.append(nodes[order[1]])
    return " / ".join(top)


# ------------------------------------------------------------------ analytic complex stiffness


def _element_dynamic_stiffness(e, s: complex) -> complex:
    """Frequency-domain stiffness of a linear element at s = iω [N·m/rad]."""
    if isinstance(e, Spring):
        return e.stiffness
    if isinstance(e, ViscousDamper):
        return e.damping * s
    if isinstance(e, FractionalDamper):
        return e.coefficient * s ** e.order   # exact (iω)^β, not the time-domain fit
    raise ModelError(f"element {e.name} ({type(e).__name__}) is not linear: no analytic complex stiffness")


def complex_stiffness(model: Model, frequencies, *, driven: str, held: str, side: str = "held") -> np.ndarray:
    """K*(iω) = T/θ of a linear model between a driven and a held node (002 eq 23 generalised):
    the driven node moves θ·e^{iωt}, the held node is fixed, every other node is free; T is the torque
    into the held node (side="held") or out of the driven node (side="driven"). [N·m/rad]"""
    if side not in ("held", "driven"):
        raise ParameterError("side", "must be 'held' or 'driven'", side)
    nodes = list(model.node_names)
    J = {i.name: i.inertia for i in model.inertias}
    free = [n for n in nodes if n not in (driven, held)]
    idx = {n: k for k, n in enumerate(free)}
    out = []
    for f in np.atleast_1d(np.asarray(frequencies, float)):
        s = 2j * np.pi * f
        Z = np.zeros((len(free), len(free)), dtype=complex)
        rhs_v = np.zeros(len(free), dtype=complex)
        for n in free:
            Z[idx[n], idx[n]] += J[n] * s * s
        edges = []
        for e in model.elements:
            if not isinstance(e, (Spring, ViscousDamper, FractionalDamper)):
                _element_dynamic_stiffness(e, s)  # raises
            if e.ratio != 1.0:
                raise ModelError(f"{e.name}: geared elements are not supported by complex_stiffness")
            k = _element_dynamic_stiffness(e, s)
            a, b = e.a, e.b
            edges.append((a, b, k))
            for p, q in ((a, b), (b, a)):
                if p in idx:
                    Z[idx[p], idx[p]] += k
                    if q in idx:
                        Z[idx[p], idx[q]] -= k
                    elif q == driven:
                        rhs_v[idx[p]] += k * 1.0
        x = np.linalg.solve(Z, rhs_v) if free else np.zeros(0, dtype=complex)
        theta = {n: x[idx[n]] for n in free}
        theta[driven] = 1.0
        theta[held] = 0.0
        theta[GROUND] = 0.0
        torque = 0.0
        for a, b, k in edges:
            tq = k * (theta[a] - theta[b])        # +T on b, −T on a
            if side == "held":
                torque += tq if b == held else (-tq if a == held else 0.0)
            else:
                torque += tq if a == driven else (-tq if b == driven else 0.0)
        out.append(torque)
    return np.array(out)


def complex_stiffness_002(frequencies, *, b, beta, c, c_eq, k_e, m_e, R, c_e, c_ef2=0.0, p1=0.0,
                          side: str = "driven") -> np.ndarray:
    """002 eq 23 in closed form [N·m/rad]:
        K* = b·s^β + (c + c_eq)·s + k_e·(1 − k_e/D),  D = m_e·R²·s² + (c_e + c_ef2)·s + 2k_e + p1
    (the torque into the driven side); side="held" gives the torque reaching the clamped side,
        b·s^β + (c + c_eq)·s + (k_e + (c_e + c_ef2)·s + p1)·k_e/D."""
    s = 2j * np.pi * np.atleast_1d(np.asarray(frequencies, float))
    D = m_e * R ** 2 * s ** 2 + (c_e + c_ef2) * s + 2 * k_e + p1
    common = b * s ** beta + (c + c_eq) * s
    if side == "driven":
        return common + k_e * (1 - k_e / D)
    return common + (k_e + (c_e + c_ef2) * s + p1) * k_e / D
