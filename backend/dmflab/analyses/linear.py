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
  each mode at its own frequency (fixed point ω = |λ|), LuGre with its full law at that ω (Stribeck rise
  and σ1 included, `_lugre_first_harmonic`). Rigid (constraint) contacts and arc-spring end segments keep
  their operating-point state. The amplitudes can come from the operating point's periodic steady state
  instead (`steady_state_amplitudes`, `modes_at_steady_state`, campbell(amplitude_source="steady-state")):
  each element at its own half peak-to-peak twist (or largest harmonic), mean twist, friction capacity
  and frequency there; a Coulomb element that never leaves its Karnopp band is held stuck.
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
import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.optimize import least_squares, root

from ..errors import ModelError, ParameterError
from ..models.elements import (
    GROUND,
    Backlash,
    CardanJoint,
    ContactSpring,
    CoulombFriction,
    EndStop,
    FractionalDamper,
    JenkinsFriction,
    LuGreFriction,
    Spring,
    StagedSpring,
    TabulatedSpring,
    ViscousDamper,
)
from ..models.excitations import (
    CardanMotion,
    ConstantTorque,
    EngineTorque,
    Harmonic,
    HarmonicTorque,
    MotionSeries,
    OrderMotion,
    OrderTorque,
    PrescribedMotion,
    TorqueSeries,
)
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
            g0, m0 = _engine_mean_parts(t)
            w = model.speed_ratios()[t.node] * model.speed
            torques.append(ConstantTorque(node=t.node, torque=g0 + w * w * m0))
        elif isinstance(t, TorqueSeries):
            torques.append(ConstantTorque(node=t.node, torque=float(np.mean(t.torque))))
        elif isinstance(t, HarmonicTorque):
            torques.append(ConstantTorque(node=t.node, torque=t.mean))
        else:
            torques.append(t)
    motions = [PrescribedMotion(node=m.node, offset=m.offset) for m in model.motions]
    return model.replace(torques=tuple(torques), motions=tuple(motions), speed_ramp=0.0)


@functools.lru_cache(maxsize=64)
def _engine_mean_parts(t: EngineTorque) -> tuple[float, float]:
    """Mean gas torque [N·m] and mean mass-torque coefficient [N·m·s²/rad²] of an engine excitation (the
    0th coefficients of its Fourier series, T̄ = g0 + ω²·m0). Cached: the series costs ~0.1 s (2880 crank
    angles per cylinder curve) and a Campbell diagram linearises the same engine at every speed."""
    ks, ga, gb, ma, mb = t.fourier_series()
    return float(ga[0]), float(ma[0])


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
        y[nf : 2 * nf] = 0.0
        rhs(0.0, y, asm.ip, asm.fp, work, dy)
        J = np.array([asm.model.inertia(n).inertia for n in asm.free_nodes])
        return dy[nf : 2 * nf] * J  # torques [N·m]

    # Powell's hybrid method first (MINPACK: a few residuals for these nearly linear balances, ~0.2 ms);
    # bounded least squares when it stalls (driveline-4cyl's staged springs)
    limit = 1e-6 * (1 + np.max(np.abs(resid(np.zeros(nf)))))
    sol = root(resid, y[:nf].copy(), method="hybr", tol=1e-14)
    if not np.all(np.isfinite(sol.fun)) or np.max(np.abs(sol.fun)) > limit:
        sol = least_squares(resid, y[:nf].copy(), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    if np.max(np.abs(sol.fun)) > limit:
        raise ModelError(
            "no static equilibrium under the mean loads (an unrestrained rigid-body mode?); "
            f"residual torque {np.max(np.abs(sol.fun)):.3g} N·m"
        )
    y[:nf] = sol.x
    y[nf : 2 * nf] = 0.0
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
            out.append(
                Spring(
                    name=e.name,
                    a=e.a,
                    b=e.b,
                    ratio=e.ratio,
                    stiffness=max(k, 0.0),
                    offset=d - _element_torque(e, d) / k if k > 0 else d,
                )
            )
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
    a stiffness proportional to ω, and the Stribeck rise F_s > F_c at low slip speed are left out here
    (`_lugre_first_harmonic` includes both, at a given frequency).
    Limits: a → 0 gives the presliding spring k0 with damping c1; a → ∞ Coulomb, k_loss → 4C/(πA)."""
    if capacity <= 0.0:
        return 0.0, 0.0, 0.0
    from scipy.special import ive

    a = k0 * amplitude / capacity
    if a < 1e-6:
        return k0, c1, 0.0
    s = 2.0 * float(ive(1, a)) * 2.0 / (1.0 + math.exp(-2 * a)) / a  # 2·I1(a)/(a·cosh a) without overflow
    return k0 * s, c1 * s, 4 * capacity / (math.pi * amplitude) * (1 - math.tanh(a) / a)


#: steps per period of the LuGre quadrature (`_lugre_first_harmonic`): the exponential midpoint rule is
#: second order; 2048 steps put it within 1e-4 of the kernel's first harmonic on the test elements
LUGRE_STEPS = 2048
#: inside the modes' fixed point (tens of evaluations per mode): 512 steps, 16× the error of 2048
#: (second order), still ~1e-3 of the element's stiffness
LUGRE_STEPS_FIXED_POINT = 512


@njit(cache=True)
def _lugre_harmonics(r, s0, s1, s2, fc, fs, vs, gmin, amplitude, w, n):  # pragma: no cover - compiled
    """(k1, k2) of `_lugre_first_harmonic`, compiled: it runs inside the modes' fixed point, once per
    LuGre element and iteration."""
    h = 2 * math.pi / n
    decay = np.empty(n)
    gain = np.empty(n)
    log_p = 0.0
    for k in range(n):
        v = r * amplitude * w * math.cos((k + 0.5) * h)
        g = max(fc + (fs - fc) * math.exp(-((v / vs) ** 2)), gmin)
        q = s0 * abs(v) / (w * g)  # dz/dθ = p − q·z on the step, p = v/ω
        d = math.exp(-q * h)
        decay[k] = d
        gain[k] = v / w * (1 - d) / q if q * h > 1e-12 else v / w * h
        log_p += -q * h
    z = 0.0
    for k in range(n):
        z = decay[k] * z + gain[k]
    p_map = math.exp(log_p)
    z = z / (1.0 - p_map) if p_map < 1.0 else z  # the periodic start: z_N = P·z_0 + Q
    k1 = 0.0
    k2 = 0.0
    for k in range(n):
        th = k * h
        v = r * amplitude * w * math.cos(th)
        g = max(fc + (fs - fc) * math.exp(-((v / vs) ** 2)), gmin)
        zdot = v - s0 * abs(v) * z / g
        tq = r * (s0 * z + s1 * zdot + s2 * v)
        k1 += tq * math.sin(th)
        k2 += tq * math.cos(th)
        z = decay[k] * z + gain[k]
    return k1 * h / (math.pi * amplitude), k2 * h / (math.pi * amplitude)


def _lugre_first_harmonic(
    e: LuGreFriction, capacity: float, amplitude: float, frequency: float, n: int = LUGRE_STEPS
) -> tuple[float, float]:
    """In-phase and quadrature first harmonic (k1, k2) [N·m/rad] of the kernel's own LuGre law (000 eq 1,
    `models.elements.LuGreFriction`) under the twist δ = A·sin θ, θ = ωt, ω = 2π·frequency, over its
    periodic bristle cycle:

        v = r·A·ω·cos θ,  dz/dθ = (v − σ0·|v|·z/g(v))/ω,  g(v) = F_c + (F_s − F_c)·exp(−(v/v_s)²)
        T = r·(σ0·z + σ1·ż + σ2·v),  k1 = (1/πA)·∮T·sin θ dθ,  k2 = (1/πA)·∮T·cos θ dθ

    with F_c = capacity/r, F_s = (μ_s/μ_c)·F_c (the kernel's cap F_s ≤ F_t, the tangential force a stuck
    contact needs, is left out: it only acts near sticking) and g floored as the kernel floors it. The
    bristle equation is linear in z: each step is solved exactly with v and g frozen at the step's
    midpoint (exponential midpoint rule, stable for any σ0), and the periodic z(0) follows from one
    period's map z_N = P·z_0 + Q as Q/(1 − P)."""
    fc = capacity / e.radius
    fs = fc * (e.mu_s / e.mu_c) if e.mu_c > 0 else fc
    k1, k2 = _lugre_harmonics(
        e.radius,
        e.sigma0,
        e.sigma1,
        e.sigma2,
        fc,
        fs,
        e.v_s,
        1e-3 * fc + e.sigma0 * 1e-6,
        float(amplitude),
        2 * math.pi * float(frequency),
        int(n),
    )
    return float(k1), float(k2)


def _table_first_harmonic(e, d0: float, amplitude: float, n: int = 512) -> float:
    """(1/πA)·∫₀^{2π} T(δ0 + A·sin θ)·sin θ dθ by the periodic trapezoidal rule (spectrally accurate
    for the periodic integrand; the table's kinks cost O(1/n²))."""
    th = (np.arange(n) + 0.5) * (2 * np.pi / n)
    tq = np.array([_element_torque(e, d0 + amplitude * math.sin(t)) for t in th])
    return float(np.sum(tq * np.sin(th)) * (2 / n) / amplitude)


def describing_function(
    e, *, amplitude: float, twist: float = 0.0, capacity: float | None = None, frequency: float | None = None
) -> EquivalentLinear:
    """Describing function of a friction or clearance element at twist amplitude `amplitude` [rad]
    about the mean twist `twist` [rad]; `capacity` [N·m] the friction torque capacity at the operating
    point (μ·r·F_n; for LuGre F_c·r_f). Closed forms (`EquivalentLinear` states the convention):

    CoulombFriction   k_eq = 0,  k_loss = 4F/(πA)   (c_eq = 4F/(π·ω·A); the Karnopp band is ignored)
    JenkinsFriction   `_slip_describing`(k_j, F, A)
    LuGreFriction     `_lugre_describing`(σ0·r_f², σ1·r_f², F_c·r_f, A) plus the viscous σ2·r_f²;
                      with `frequency` [Hz] (the element's own, e.g. from the steady state) the first
                      harmonic of the full law, Stribeck rise F_s > F_c and the σ1 term's in-phase part
                      included (`_lugre_first_harmonic`): k_eq = k1, c_eq as the closed form's, and
                      k_loss = k2 − ω·c_eq, so that k_loss + ω·c_eq is exact at that frequency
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
        k, c, kl = _lugre_describing(e.sigma0 * e.radius**2, e.sigma1 * e.radius**2, float(capacity or 0.0), A)
        c += e.sigma2 * e.radius**2
        if frequency is not None and float(capacity or 0.0) > 0.0:
            if not (math.isfinite(frequency) and frequency > 0):
                raise ParameterError("frequency", "must be a finite frequency > 0 [Hz]", frequency)
            k1, k2 = _lugre_first_harmonic(e, float(capacity), A, float(frequency))
            return EquivalentLinear(k1, c, max(k2 - 2 * math.pi * frequency * c, 0.0))
        return EquivalentLinear(k, c, kl)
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
        raise ParameterError(
            "amplitude",
            f"friction='equivalent' needs a twist amplitude for element {name!r} "
            "(one global amplitude or one per element)",
        )
    return float(amplitude)


def _equivalent_model(
    model: Model,
    y_full: np.ndarray,
    asm_full: AssembledModel,
    amplitude,
    amplitudes,
    twists=None,
    capacities=None,
    stuck=(),
    frequencies=None,
):
    """The model with friction and clearance elements replaced by their describing functions at the
    operating point: (model, [(a, b, k_loss)], {name: amplitude [rad]}). `twists` [rad] and
    `capacities` [N·m] per element name replace the operating point's mean twist δ0 and friction
    capacity (the steady state's own, `steady_state_amplitudes`); `frequencies` [Hz] per element give
    the rate-dependent LuGre law its own frequency (`describing_function`); Coulomb elements named in `stuck` stay
    as they are and are held stuck (as friction="stuck" holds them): one that never leaves its Karnopp
    band has no slip amplitude, and its describing function's limit A → 0 is a rigid connection, which a
    loss stiffness 4F/(πA) → ∞ cannot represent."""
    names = set(equivalent_elements(model))
    for n in amplitudes or {}:
        if n not in names:
            raise ParameterError(
                f"amplitudes.{n}",
                "names no friction or clearance element of the model "
                f"(those are: {', '.join(sorted(names)) or 'none'})",
                n,
            )
    for n in stuck:
        if n not in names or not isinstance(model.element(n), CoulombFriction):
            raise ParameterError(f"stuck.{n}", "names no Coulomb friction element of the model", n)
    for n, a in (amplitudes or {}).items():
        if not (math.isfinite(float(a)) and float(a) > 0):
            raise ParameterError(f"amplitudes.{n}", "must be a finite twist amplitude > 0 [rad]", a)
    if amplitude is not None and not (math.isfinite(float(amplitude)) and float(amplitude) > 0):
        raise ParameterError("amplitude", "must be a finite twist amplitude > 0 [rad]", amplitude)
    sig = _signals_at(asm_full, y_full)
    cols = asm_full.signal_columns()
    out, losses, used, rate = [], [], {}, []
    for e in model.elements:
        if e.name not in names or (isinstance(e, ContactSpring) and _is_constraint(asm_full, e.name)):
            out.append(e)
            continue
        if e.name in stuck:
            out.append(e)  # held stuck by its frozen constraint mode (_constraint_statuses)
            used[e.name] = float((amplitudes or {}).get(e.name, AMPLITUDE_FLOOR))
            continue
        A = _amplitude_for(e.name, amplitude, amplitudes)
        used[e.name] = A
        d0 = float(sig[cols.index(f"{e.name}.twist")])
        if twists and e.name in twists:
            d0 = float(twists[e.name])
        cap = float(sig[cols.index(f"{e.name}.capacity")]) if isinstance(e, FRICTION_TYPES) else None
        if cap is not None and capacities and e.name in capacities:
            cap = float(capacities[e.name])
        f = (frequencies or {}).get(e.name)
        eq = describing_function(e, amplitude=A, twist=d0, capacity=cap, frequency=f if f else None)
        if isinstance(e, LuGreFriction) and not f and cap:
            # rate-dependent (Stribeck, σ1): `modes` re-evaluates it at each mode's own frequency
            rate.append((e.a, e.b, e.ratio, e, cap, A, eq))
        out.append(Spring(name=e.name, a=e.a, b=e.b, ratio=e.ratio, stiffness=max(eq.stiffness, 0.0), offset=d0))
        if eq.damping > 0:
            out.append(
                ViscousDamper(name=e.name + ".equivalent_damping", a=e.a, b=e.b, ratio=e.ratio, damping=eq.damping)
            )
        if eq.loss_stiffness > 0:
            losses.append((e.a, e.b, e.ratio, eq.loss_stiffness))
    return model.replace(elements=tuple(out)), losses, used, rate


def _twist_vector(a: str, b: str, r: float, free_nodes) -> np.ndarray:
    """∂δ/∂θ of an element's twist δ = θ_a/r − θ_b over the free nodes' angles (prescribed and ground
    nodes do not move)."""
    g = np.zeros(len(free_nodes))
    idx = {n: i for i, n in enumerate(free_nodes)}
    if a in idx:
        g[idx[a]] += 1.0 / r
    if b in idx:
        g[idx[b]] -= 1.0
    return g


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
    # friction="equivalent", LuGre without a frequency of its own: (twist vector g over the free nodes,
    # element, capacity [N·m], amplitude [rad], the closed form in A and H) — `_equivalent_eigen` adds
    # the full law's first harmonic at each mode's frequency (Stribeck rise, σ1's in-phase part)
    rate_terms: tuple = ()

    def as_dict(self):
        out = dict(
            friction=self.friction,
            stiffness=self.stiffness,
            speed_rad_s=self.speed,
            free_nodes=list(self.free_nodes),
            M=self.M,
            K=self.K,
            C=self.C,
        )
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
        work[o_st : o_st + ne] = statuses
    work[L.freeze_offset(nn, ne)] = 1.0  # freeze the constraint modes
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
                k = e.sigma0 * e.radius**2
                out.append(Spring(name=e.name, a=e.a, b=e.b, stiffness=k))
                out.append(
                    ViscousDamper(name=e.name + ".damping", a=e.a, b=e.b, damping=(e.sigma1 + e.sigma2) * e.radius**2)
                )
            else:
                out.append(ViscousDamper(name=e.name, a=e.a, b=e.b, damping=e.sigma2 * e.radius**2))
        elif isinstance(e, JenkinsFriction):
            if friction == "stuck":
                out.append(Spring(name=e.name, a=e.a, b=e.b, stiffness=e.stiffness))
        elif isinstance(e, CoulombFriction):
            if friction == "stuck":
                out.append(e)  # kept: held stuck through the frozen constraint mode
        else:
            out.append(e)
    return model.replace(elements=tuple(out))


def linearize(
    model: Model,
    *,
    y_op: np.ndarray | None = None,
    friction: str = "stuck",
    stiffness: str = "tangent",
    amplitude: float | None = None,
    amplitudes: dict[str, float] | None = None,
    twists: dict[str, float] | None = None,
    capacities: dict[str, float] | None = None,
    stuck=(),
    frequencies: dict[str, float] | None = None,
) -> LinearModel:
    """Linear model about an operating point (see the module docstring for the choices).

    friction: "stuck", "sliding" or "equivalent"; for "equivalent" the twist amplitude across each
    friction and clearance element [rad]: `amplitudes` per element name, `amplitude` for the others;
    `twists` [rad] and `capacities` [N·m] per element optionally replace the static operating point's
    mean twist and friction capacity in the describing function, and the Coulomb elements named in
    `stuck` are held stuck; `frequencies` [Hz] per element evaluate the LuGre law (Stribeck rise, σ1)
    at that frequency (`steady_state_amplitudes` gives all five from the periodic steady state)."""
    if friction not in FRICTION_STATES:
        raise ParameterError("friction", "must be 'stuck', 'sliding' or 'equivalent'", friction)
    if stiffness not in ("tangent", "secant"):
        raise ParameterError("stiffness", "must be 'tangent' or 'secant'", stiffness)
    if friction != "equivalent" and (
        amplitude is not None or amplitudes or twists or capacities or stuck or frequencies
    ):
        raise ParameterError("amplitude", "a twist amplitude only applies to friction='equivalent'", amplitude)
    asm_full = assemble(model)
    y_model = operating_point(model) if y_op is None else np.asarray(y_op, float)
    losses, used, rate = [], None, []
    if friction == "equivalent":
        lin_model, losses, used, rate = _equivalent_model(
            mean_load_model(model),
            y_model,
            asm_full,
            amplitude,
            amplitudes,
            twists,
            capacities,
            tuple(stuck),
            frequencies,
        )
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
    K = -M @ A[nf : 2 * nf, :nf]
    C = -M @ A[nf : 2 * nf, nf : 2 * nf]
    H = _loss_matrix(losses, asm.free_nodes) if friction == "equivalent" else None
    return LinearModel(
        A=A,
        M=M,
        K=K,
        C=C,
        y_op=y,
        state_names=asm.state_names,
        free_nodes=asm.free_nodes,
        friction=friction,
        stiffness=stiffness,
        speed=model.speed,
        H=H,
        amplitudes=used,
        rate_terms=tuple(
            (_twist_vector(a, b, r, asm.free_nodes), e, cap, amp, eq) for a, b, r, e, cap, amp, eq in rate
        ),
    )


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
            # friction="equivalent" keeps only the Coulomb elements it holds stuck (the others became
            # springs and dampers)
            st[k] = 1.0 if friction in ("stuck", "equivalent") else 0.0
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
    steady_state: OperatingAmplitudes | None = None  # where the amplitudes came from (modes_at_steady_state)

    @property
    def frequencies(self) -> np.ndarray:
        """Deprecated: the modal frequencies |λ|/2π [Hz] (use `modal_frequencies` or `damped_frequencies`)."""
        import warnings

        warnings.warn(
            "ModalResult.frequencies is |λ|/2π: use modal_frequencies (or damped_frequencies, undamped_frequencies)",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.modal_frequencies

    def as_dict(self):
        out = dict(
            modal_frequencies_Hz=self.modal_frequencies,
            damped_frequencies_Hz=self.damped_frequencies,
            damping_ratios=self.damping_ratios,
            shapes_real=self.shapes.real,
            shapes_imag=self.shapes.imag,
            undamped_frequencies_Hz=self.undamped_frequencies,
            undamped_shapes=self.undamped_shapes,
            nodes=list(self.nodes),
            friction=self.friction,
            stiffness=self.stiffness,
        )
        if self.amplitudes is not None:
            out["amplitudes_deg"] = {k: math.degrees(v) for k, v in self.amplitudes.items()}
        if self.steady_state is not None:
            out["steady_state"] = self.steady_state.as_dict()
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
            A[nf : 2 * nf, nf : 2 * nf] -= MinvH / w
            for g, e, cap, amp, eq in lin.rate_terms:
                # the full LuGre law at this ω minus the closed form already in A and H
                k1, k2 = _lugre_first_harmonic(e, cap, amp, w / (2 * math.pi), n=LUGRE_STEPS_FIXED_POINT)
                G = np.linalg.solve(lin.M, np.outer(g, g))
                A[nf : 2 * nf, :nf] -= (k1 - eq.stiffness) * G
                A[nf : 2 * nf, nf : 2 * nf] -= (k2 - eq.loss_stiffness - w * eq.damping) / w * G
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
            w = 0.5 * (w + w_new)  # relaxed: the loss term 1/ω pulls the mode towards lower ω
        if lam_k is None:
            continue  # the friction damps this mode out (overdamped at its own frequency)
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
    if (lin.H is not None and np.any(lin.H)) or lin.rate_terms:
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
    return ModalResult(
        modal_frequencies=modal,
        damped_frequencies=damped,
        damping_ratios=zeta,
        eigenvalues=lam,
        shapes=shapes,
        undamped_frequencies=uf,
        undamped_shapes=us,
        nodes=lin.free_nodes,
        friction=lin.friction,
        stiffness=lin.stiffness,
        amplitudes=lin.amplitudes,
    )


def mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion |aᴴb|² / (aᴴa·bᴴb) ∈ [0, 1]."""
    num = abs(np.vdot(a, b)) ** 2
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(num / den) if den > 0 else 0.0


# ------------------------------------------------------------------ amplitudes from the steady state


AMPLITUDE_MEASURES = ("half-range", "first-harmonic")
#: a measured twist amplitude below this [rad] is raised to it: the describing functions need A > 0, and
#: below it an element is stuck or closed for any purpose (1e-9 rad is ~6e-8°)
AMPLITUDE_FLOOR = 1e-9


@dataclass(frozen=True)
class ElementAmplitude:
    """The twist of one friction or clearance element over the periodic steady state [rad, Hz, N·m].

    half_range    (max δ − min δ)/2 over the period
    first_harmonic  amplitude of the twist's largest harmonic (k ≥ 1 of the period), at `frequency`
    mean / mid   the period's mean twist and the mid-range (max δ + min δ)/2
    amplitude, twist  what the describing function used (by the measure, floored at AMPLITUDE_FLOOR)
    capacity     the friction capacity averaged over the period (None for clearance elements)
    slip_speed   max |δ̇| over the period [rad/s]
    stuck        a Coulomb element whose slip speed never leaves its Karnopp band (|δ̇| < Φ̇_min): held
                 stuck in the linearisation instead of a describing function"""

    name: str
    amplitude: float
    twist: float
    half_range: float
    first_harmonic: float
    frequency: float
    mean: float
    mid: float
    capacity: float | None
    slip_speed: float = 0.0
    stuck: bool = False

    def as_dict(self):
        d = math.degrees
        return dict(
            amplitude_deg=d(self.amplitude),
            twist_deg=d(self.twist),
            half_range_deg=d(self.half_range),
            first_harmonic_deg=d(self.first_harmonic),
            frequency_Hz=self.frequency,
            mean_deg=d(self.mean),
            mid_deg=d(self.mid),
            capacity_Nm=self.capacity,
            slip_speed_deg_per_s=d(self.slip_speed),
            stuck=self.stuck,
        )


@dataclass(frozen=True)
class OperatingAmplitudes:
    """Per-element twist amplitudes of the model's periodic steady state at its operating point
    (`steady_state_amplitudes`); `amplitudes`, `twists`, `capacities` are what `linearize` takes."""

    speed: float  # [rad/s]
    period: float  # forcing period [s]
    measure: str  # half-range | first-harmonic
    kind: str  # the steady state's kind: periodic | period-2 | irregular
    converged: bool
    periods_integrated: float
    elements: dict  # name -> ElementAmplitude
    final_state: np.ndarray | None = None  # warm start of the next operating point

    @property
    def amplitudes(self) -> dict[str, float]:
        return {k: e.amplitude for k, e in self.elements.items()}

    @property
    def twists(self) -> dict[str, float]:
        return {k: e.twist for k, e in self.elements.items()}

    @property
    def capacities(self) -> dict[str, float]:
        return {k: e.capacity for k, e in self.elements.items() if e.capacity is not None}

    @property
    def frequencies(self) -> dict[str, float]:
        """The frequency of each element's largest twist harmonic [Hz] (0 for an element at rest: left out)."""
        return {k: e.frequency for k, e in self.elements.items() if e.frequency > 0}

    @property
    def stuck(self) -> tuple[str, ...]:
        return tuple(k for k, e in self.elements.items() if e.stuck)

    def as_dict(self):
        return dict(
            speed_rpm=self.speed * 30 / math.pi,
            period_s=self.period,
            measure=self.measure,
            kind=self.kind,
            converged=self.converged,
            periods_integrated=self.periods_integrated,
            elements={k: e.as_dict() for k, e in self.elements.items()},
        )


def _frequencies_of(model: Model) -> list[float]:
    """Frequencies [Hz] of every periodic excitation of the model at its speed (order q of a node
    turning at r·Ω: q·r·Ω/2π; an engine's half orders: its cycle of two turns)."""
    ratios = model.speed_ratios()
    out = []
    for t in model.torques:
        w = ratios.get(t.node, 1.0) * model.speed
        if isinstance(t, OrderTorque):
            out += [q * w / (2 * math.pi) for q, a in zip(t.orders, t.amplitudes) if a != 0.0]
        elif isinstance(t, EngineTorque):
            out.append(0.5 * w / (2 * math.pi))
        elif isinstance(t, HarmonicTorque):
            if t.amplitude != 0.0:
                out.append(t.frequency)
        elif isinstance(t, TorqueSeries):
            raise ParameterError(
                "model", "a measured torque series is not periodic: no steady state to take amplitudes from", t.node
            )
    for m in model.motions:
        w = ratios.get(m.node, 1.0) * model.speed
        for c in m.components:
            if isinstance(c, Harmonic):
                out.append(c.frequency)
            elif isinstance(c, OrderMotion):
                out.append(c.order * w / (2 * math.pi))
            elif isinstance(c, CardanMotion):
                out.append(2 * w / (2 * math.pi))
            elif isinstance(c, MotionSeries):
                raise ParameterError(
                    "model", "a measured motion series is not periodic: no steady state to take amplitudes from", m.node
                )
    for e in model.elements:
        if isinstance(e, CardanJoint) and e.joint_angle > 0:
            out.append(2 * ratios.get(e.a, 1.0) * model.speed / (2 * math.pi))
    return [f for f in out if f > 0]


def forcing_period(model: Model) -> float:
    """The common period [s] of the model's periodic excitations: the smallest T = k/f_min (k ≤ 12)
    with f·T whole for every forcing frequency f (`_frequencies_of`)."""
    freqs = _frequencies_of(model)
    if not freqs:
        raise ParameterError(
            "speed_rpm",
            "the model has no periodic excitation at this operating point (speed 0 "
            "or zero amplitudes): there is no steady-state amplitude",
        )
    f_min = min(freqs)
    for k in range(1, 13):
        T = k / f_min
        if all(abs(f * T - round(f * T)) < 1e-6 * max(1.0, f * T) for f in freqs):
            return T
    raise ParameterError(
        "model",
        "its excitation frequencies are not commensurate (no common period within "
        f"12 periods of the lowest, {f_min:.4g} Hz)",
        sorted(freqs),
    )


def steady_state_amplitudes(
    model: Model,
    *,
    measure: str = "half-range",
    tol: float = 1e-3,
    max_periods: int = 200,
    samples: int = 256,
    y0: np.ndarray | None = None,
    cancel=None,
) -> OperatingAmplitudes:
    """Twist amplitude of every friction and clearance element in the periodic steady state of `model`
    at its operating point (its speed and its excitations: engine throttle or order torques, a rig's drive
    amplitude and frequency) [rad].

    The steady state is `steady_state.periodic_steady_state` over the forcing period (`forcing_period`),
    converged on the elements' twists (tol relative to their range: 1e-3 moves an amplitude by about
    0.1 % — driveline-4cyl at 1200 rpm: 2.2397° at 1e-3 against 2.2377° at 1e-4, in a fifth of the
    time), cold-started from the linearised
    harmonic response with half a period of pre-roll (or warm from `y0`). Per element:

    measure="half-range":     A = (max δ − min δ)/2, δ0 = (max δ + min δ)/2 (the default)
    measure="first-harmonic": A = |δ_k| of the twist's largest harmonic k ≥ 1, δ0 = mean δ

    Why half-range by default: the describing functions are derived for δ = δ0 + A·sin ωt, for which
    both measures agree. For a distorted waveform with one reversal per half period, Coulomb friction
    dissipates ∮T dδ = 2F·(max δ − min δ) = 4F·A per period exactly when A is the half range — the
    energy of the equivalent loss stiffness 4F/(πA), π·k_loss·A² = 4F·A — and a Jenkins slider, a
    contact or a stop engages at the extreme twists, which the equivalent sinusoid then reaches. The
    first harmonic understates both by the harmonics' share (and overstates for several reversals per
    period, where half range misses the inner sub-loops); both are reported (`ElementAmplitude`)."""
    if measure not in AMPLITUDE_MEASURES:
        raise ParameterError("measure", "must be 'half-range' or 'first-harmonic'", measure)
    from .steady_state import periodic_steady_state

    names = equivalent_elements(model)
    if not names:
        raise ParameterError(
            "model", "has no friction or clearance element: nothing to take a steady-state amplitude for", model.name
        )
    period = forcing_period(model)
    asm = assemble(model)
    constraint = {n for n in names if isinstance(model.element(n), ContactSpring) and _is_constraint(asm, n)}
    watch = [f"{n}.twist" for n in names if n not in constraint]
    ss = periodic_steady_state(
        asm,
        period,
        y0=y0,
        tol=tol,
        max_periods=max_periods,
        samples=samples,
        observe=watch or None,
        preroll=0.5 if y0 is None else 0.0,
        start_friction="sliding",
        cancel=cancel,
    )
    out = {}
    for n in names:
        if n in constraint:
            continue
        e = model.element(n)
        x = np.asarray(ss.signal(f"{n}.twist"))[:-1]  # the record's last sample repeats its first
        hi, lo = float(np.max(x)), float(np.min(x))
        spec = np.fft.rfft(x) / x.size
        k = 1 + int(np.argmax(np.abs(spec[1:]))) if spec.size > 1 else 0
        first = 2 * float(abs(spec[k])) if k else 0.0
        freq = k / (ss.n_periods * period) if k else 0.0
        half = 0.5 * (hi - lo)
        mean, mid = float(np.mean(x)), 0.5 * (hi + lo)
        amp, twist = (half, mid) if measure == "half-range" else (first, mean)
        cap = float(np.mean(np.asarray(ss.signal(f"{n}.capacity"))[:-1])) if isinstance(e, FRICTION_TYPES) else None
        slip = float(np.max(np.abs(np.asarray(ss.signal(f"{n}.twist_rate")))))
        out[n] = ElementAmplitude(
            name=n,
            amplitude=max(amp, AMPLITUDE_FLOOR),
            twist=twist,
            half_range=half,
            first_harmonic=first,
            frequency=freq,
            mean=mean,
            mid=mid,
            capacity=cap,
            slip_speed=slip,
            stuck=isinstance(e, CoulombFriction) and slip < e.v_min,
        )
    return OperatingAmplitudes(
        speed=model.speed,
        period=period,
        measure=measure,
        kind=ss.kind,
        converged=ss.converged,
        periods_integrated=float(ss.periods_integrated),
        elements=out,
        final_state=ss.final_state,
    )


def modes_at_steady_state(
    model: Model,
    *,
    stiffness: str = "tangent",
    measure: str = "half-range",
    f_max: float | None = None,
    tol: float = 1e-3,
    y0: np.ndarray | None = None,
    cancel=None,
) -> ModalResult:
    """Modes with every friction and clearance element linearised by its describing function at its own
    twist amplitude in the periodic steady state of the operating point (`steady_state_amplitudes`):
    friction="equivalent" with per-element amplitudes, mean twists and friction capacities of that
    steady state. The result's `steady_state` reports the amplitudes used and how they were found."""
    # the static operating point first: a model without one (a free rigid-body mode under a net mean
    # torque) is refused before the integration, not after it
    y_op = operating_point(model)
    op = steady_state_amplitudes(model, measure=measure, tol=tol, y0=y0, cancel=cancel)
    lin = linearize(
        model,
        y_op=y_op,
        friction="equivalent",
        stiffness=stiffness,
        amplitudes=op.amplitudes,
        twists=op.twists,
        capacities=op.capacities,
        stuck=op.stuck,
        frequencies=op.frequencies,
    )
    return dataclasses.replace(modes(lin, f_max=f_max), steady_state=op)


def _interpolated_operating(ops, speed: float) -> dict:
    """linearize keywords (amplitudes, twists, capacities, stuck) at `speed` [rad/s] from the operating
    amplitudes solved at other speeds: linear in speed between the two neighbours, constant beyond."""
    sp = np.array([op.speed for op in ops])
    out = dict(amplitudes={}, twists={}, capacities={}, stuck=(), frequencies={})
    nearest = ops[int(np.argmin(np.abs(sp - speed)))]
    stuck = []
    for n in ops[0].elements:
        amp = [op.elements[n].amplitude for op in ops]
        out["amplitudes"][n] = max(float(np.interp(speed, sp, amp)), AMPLITUDE_FLOOR)
        out["twists"][n] = float(np.interp(speed, sp, [op.elements[n].twist for op in ops]))
        if ops[0].elements[n].capacity is not None:
            out["capacities"][n] = float(np.interp(speed, sp, [op.elements[n].capacity for op in ops]))
        if nearest.elements[n].stuck:
            stuck.append(n)
        f = float(np.interp(speed, sp, [op.elements[n].frequency for op in ops]))
        if f > 0:
            out["frequencies"][n] = f
    out["stuck"] = tuple(stuck)
    return out


@dataclass(frozen=True)
class CampbellDiagram:
    """Mode frequencies against engine speed, tracked across speed by MAC, with engine-order lines.

    modal_frequencies[i, k]: |λ|/2π of mode k at speed i [Hz] — the tracks, and what the crossings
    use (the undamped natural frequency of each damped mode, the resonance of an order excitation for
    light damping); damped_frequencies[i, k]: Im λ/2π [Hz]; NaN where the mode was lost. crossings:
    (order, mode, speed [rpm], modal frequency [Hz]) where an order line meets a track."""

    speeds: np.ndarray  # [rad/s]
    modal_frequencies: np.ndarray  # [n_speeds, n_modes] [Hz]
    damped_frequencies: np.ndarray  # [n_speeds, n_modes] [Hz]
    damping_ratios: np.ndarray  # [n_speeds, n_modes] [-]
    mac_min: np.ndarray  # smallest MAC along each track
    orders: tuple[float, ...]
    crossings: list  # [(order, mode, speed_rpm, frequency_Hz)]
    mode_labels: tuple[str, ...]
    friction: str
    stiffness: str
    amplitudes: dict | None = None
    # amplitude_source="steady-state": the operating amplitudes at each speed (OperatingAmplitudes)
    steady_states: tuple | None = None

    @property
    def frequencies(self) -> np.ndarray:
        """Deprecated: the modal frequencies |λ|/2π [Hz] (use `modal_frequencies`)."""
        import warnings

        warnings.warn("CampbellDiagram.frequencies is |λ|/2π: use modal_frequencies", DeprecationWarning, stacklevel=2)
        return self.modal_frequencies

    def as_dict(self):
        out = dict(
            speeds_rpm=self.speeds * 30 / np.pi,
            modal_frequencies_Hz=self.modal_frequencies,
            damped_frequencies_Hz=self.damped_frequencies,
            damping_ratios=self.damping_ratios,
            mac_min=self.mac_min,
            orders=list(self.orders),
            crossings=[dict(order=o, mode=m, speed_rpm=s, modal_frequency_Hz=f) for o, m, s, f in self.crossings],
            mode_labels=list(self.mode_labels),
            friction=self.friction,
            stiffness=self.stiffness,
        )
        if self.amplitudes is not None:
            out["amplitudes_deg"] = {k: math.degrees(v) for k, v in self.amplitudes.items()}
        if self.steady_states is not None:
            out["steady_states"] = [op.as_dict() for op in self.steady_states]
        return out


def campbell(
    model: Model,
    speeds: np.ndarray,
    *,
    orders=(0.5, 1.0, 1.5, 2.0, 4.0),
    friction: str = "stuck",
    stiffness: str = "tangent",
    f_max: float = 200.0,
    n_modes: int | None = None,
    amplitude: float | None = None,
    amplitudes: dict[str, float] | None = None,
    amplitude_source: str = "given",
    measure: str = "half-range",
    steady_state_speeds: int | None = None,
    progress=None,
    cancel=None,
) -> CampbellDiagram:
    """Campbell diagram: linearise at each speed [rad/s] (operating point: static equilibrium under
    the mean loads at that speed; friction state and twist amplitudes [rad] as in `linearize`), compute
    the modes, follow each mode from speed to speed by the best MAC match, and intersect the engine
    orders (frequency = order·speed/2π) with the modal-frequency tracks.

    amplitude_source="steady-state" (friction="equivalent" only, no amplitude given): at each speed the
    elements' own amplitudes of that speed's periodic steady state (`modes_at_steady_state`, `measure`),
    each speed warm-started from the previous one's cycle; `steady_states` keeps them. It integrates
    the model at every speed (0.3–2 s per speed on the presets), so `steady_state_speeds` = n solves
    the steady state at n speeds spread evenly over the list (ends included) and interpolates each
    element's amplitude, mean twist and capacity linearly in speed between them (a Coulomb element is
    held stuck where the nearer solved speed has it stuck)."""
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(speeds < 0) or not np.all(np.isfinite(speeds)):
        raise ParameterError("speeds", "needs at least two finite non-negative speeds")
    if amplitude_source not in ("given", "steady-state"):
        raise ParameterError("amplitude_source", "must be 'given' or 'steady-state'", amplitude_source)
    ops = None
    if amplitude_source == "steady-state":
        if friction != "equivalent":
            raise ParameterError(
                "amplitude_source", "steady-state amplitudes only apply to friction='equivalent'", friction
            )
        if amplitude is not None or amplitudes:
            raise ParameterError(
                "amplitude", "give either a twist amplitude or amplitude_source='steady-state', not both", amplitude
            )
        n_ss = speeds.size if steady_state_speeds is None else int(steady_state_speeds)
        if not 1 <= n_ss <= speeds.size:
            raise ParameterError(
                "steady_state_speeds", f"must lie in 1 … {speeds.size} (the number of speeds)", steady_state_speeds
            )
        solved = np.unique(np.round(np.linspace(0, speeds.size - 1, n_ss)).astype(int))
        ops, y0 = [], None
        for i, j in enumerate(solved):
            try:
                op = steady_state_amplitudes(model.with_speed(float(speeds[j])), measure=measure, y0=y0, cancel=cancel)
            except ParameterError as exc:
                if exc.parameter != "speed_rpm":
                    raise
                raise ParameterError("speeds", f"at {speeds[j] * 30 / np.pi:.4g} rpm: {exc.rule}", speeds[j]) from None
            y0 = op.final_state if op.kind == "periodic" else None
            ops.append(op)
            if progress is not None:
                progress((i + 1) / solved.size, f"{speeds[j] * 30 / np.pi:.0f} rpm: steady state {op.kind}")
        per_speed = []
        for w in speeds:
            kw = _interpolated_operating(ops, float(w))
            lin = linearize(model.with_speed(float(w)), friction="equivalent", stiffness=stiffness, **kw)
            per_speed.append(modes(lin, f_max=f_max))
    else:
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
                score = (
                    m - 0.05 * abs(math.log(cur.modal_frequencies[j] / freqs[i - 1, k]))
                    if np.isfinite(freqs[i - 1, k])
                    else m
                )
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
                if (
                    np.isfinite(diff[i])
                    and np.isfinite(diff[i + 1])
                    and diff[i] * diff[i + 1] <= 0
                    and diff[i] != diff[i + 1]
                ):
                    w = speeds[i] + (speeds[i + 1] - speeds[i]) * diff[i] / (diff[i] - diff[i + 1])
                    crossings.append((float(q), k, float(w * 30 / np.pi), float(q * w / (2 * np.pi))))
    labels = tuple(
        mode_label(ref.shapes[k], ref.nodes) if k < len(ref.modal_frequencies) else f"mode {k + 1}" for k in range(n)
    )
    return CampbellDiagram(
        speeds=speeds,
        modal_frequencies=freqs,
        damped_frequencies=dfreqs,
        damping_ratios=damp,
        mac_min=macs,
        orders=tuple(orders),
        crossings=crossings,
        mode_labels=labels,
        friction=friction,
        stiffness=stiffness,
        amplitudes=ref.amplitudes,
        steady_states=None if ops is None else tuple(ops),
    )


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
        return e.coefficient * s**e.order  # exact (iω)^β, not the time-domain fit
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
            tq = k * (theta[a] - theta[b])  # +T on b, −T on a
            if side == "held":
                torque += tq if b == held else (-tq if a == held else 0.0)
            else:
                torque += tq if a == driven else (-tq if b == driven else 0.0)
        out.append(torque)
    return np.array(out)


def complex_stiffness_002(
    frequencies, *, b, beta, c, c_eq, k_e, m_e, R, c_e, c_ef2=0.0, p1=0.0, side: str = "driven"
) -> np.ndarray:
    """002 eq 23 in closed form [N·m/rad]:
        K* = b·s^β + (c + c_eq)·s + k_e·(1 − k_e/D),  D = m_e·R²·s² + (c_e + c_ef2)·s + 2k_e + p1
    (the torque into the driven side); side="held" gives the torque reaching the clamped side,
        b·s^β + (c + c_eq)·s + (k_e + (c_e + c_ef2)·s + p1)·k_e/D."""
    s = 2j * np.pi * np.atleast_1d(np.asarray(frequencies, float))
    D = m_e * R**2 * s**2 + (c_e + c_ef2) * s + 2 * k_e + p1
    common = b * s**beta + (c + c_eq) * s
    if side == "driven":
        return common + k_e * (1 - k_e / D)
    return common + (k_e + (c_e + c_ef2) * s + p1) * k_e / D
