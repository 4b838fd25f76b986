"""Assembly: compile a Model into the flat arrays the kernel integrates (docs/architecture.md, "The flat program contract").

The result, an AssembledModel, knows the state layout (names, scales for the error tolerances,
divergence limits), the element order the kernel uses (springs first, then friction, which needs the
spring torques for its normal force and the other torques for its stick test) and the names of every
signal the kernel can record.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from ..errors import ModelError
from ..models.elements import (
    GROUND,
    ArcSpringEnd,
    Backlash,
    CardanJoint,
    CentrifugalPendulum,
    ContactSpring,
    CoulombFriction,
    EndStop,
    FractionalDamper,
    JenkinsFriction,
    LuGreFriction,
    NormalForce,
    PendulumAbsorber,
    PolynomialSpring,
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
    SpeedControl,
    SpeedLoad,
    StartingEngine,
    TorqueSeries,
)
from ..models.network import Model
from . import layout as L

ANGLE_SCALE = 1e-2  # [rad]   typical vibration angle: atol = rtol × scale
SPEED_SCALE = 1.0  # [rad/s]
ANGLE_LIMIT = 1e6  # [rad]   beyond this the state has diverged
SPEED_LIMIT = 1e5  # [rad/s]
# Contacts with a faster contact mode become constraints with impacts. This switch is an
# implementation choice for speed, not a second contact law: the rigid contact rebounds with the
# compliant contact's e(ζ) (contact_restitution) and ends a bounce sequence where the compliant one
# does, so results are continuous across it (tests/solvers/test_contact_law.py: drive work within
# 0.5 % at b = 1.0e8 compliant vs 1.2e8 and 3e9 rigid, and the rigid vs compliant integration of the
# same 3e9 contacts); a compliant 50–70 kHz contact mode would instead need the implicit method
# (simulate.STIFF_RATE) and steps that follow the contact's oscillation.
RIGID_CONTACT_RATE = 2 * math.pi * 10e3  # [rad/s]


def contact_restitution(zeta: float) -> float:
    """Coefficient of restitution e of a Kelvin–Voigt contact T = max(0, b·x + c·ẋ) of damping ratio
    ζ = c/(2·sqrt(b·J_eff)), x the penetration, hitting at any speed (it is speed-independent) [-].

    The contact force never pulls (elements.ContactSpring), so the bodies separate where b·x + c·ẋ
    returns to zero, i.e. where ẍ = 0, not where x does. With x = v0/ω_d·e^(−ζω_n t)·sin ω_d t this
    happens at ω_d·t* = 2·arccos ζ, and there ẋ = −v0·e^(−ζω_n t*), so
        e = exp(−2ζ·arccos(ζ)/sqrt(1 − ζ²))          (ζ < 1)
        e = exp(−2)                                  (ζ = 1)
        e = exp(−2ζ·arccosh(ζ)/sqrt(ζ² − 1))         (ζ > 1; e → 1/(4ζ²), never 0)
    one analytic function of ζ. (A contact that may pull — no clipping — would instead give
    exp(−ζπ/sqrt(1 − ζ²)) and e = 0 from ζ = 1 on; the clipped law is the one the compliant kernel
    evaluates, so its rigid limit is this e.) Verified against the compiled contact in
    tests/solvers/test_contact_law.py.
    """
    z = max(float(zeta), 0.0)
    if z < 1.0 - 1e-6:
        return math.exp(-2.0 * z * math.acos(z) / math.sqrt(1.0 - z * z))
    if z > 1.0 + 1e-6:
        return math.exp(-2.0 * z * math.acosh(z) / math.sqrt(z * z - 1.0))
    return math.exp(-2.0)


@functools.lru_cache(maxsize=256)
def fractional_fit(alpha: float, band_low: float, band_high: float, n_terms: int):
    """Poles p_k [rad/s] and weights w_k ≥ 0 with Σ w_k·iω/(iω + p_k) ≈ (iω)^α on the band [Hz].

    See elements.FractionalDamper. Least squares in the relative error, non-negative weights."""
    # poles well beyond the band on both sides: the representation of (iω)^α degrades near the
    # outermost poles, most for α near 0 or 1 (measured: 2 % error at α = 0.9 with a ×10 margin)
    poles = 2 * np.pi * np.logspace(np.log10(band_low / 30), np.log10(band_high * 300), n_terms)
    w = 2 * np.pi * np.logspace(np.log10(band_low), np.log10(band_high), 40 * n_terms)
    s = 1j * w
    target = s**alpha
    basis = (s[:, None] / (s[:, None] + poles[None, :])) / target[:, None]
    a = np.vstack([basis.real, basis.imag])
    b = np.concatenate([np.ones(w.size), np.zeros(w.size)])
    weights, _ = nnls(a, b, maxiter=50 * n_terms)
    return tuple(poles.tolist()), tuple(weights.tolist())


def fractional_fit_error(order: float, band_low: float, band_high: float, n_terms: int):
    """(max relative magnitude error, max phase error [rad]) of the damper's D^β on its band."""
    alpha = order - 1.0 if order > 1.0 else order
    poles, weights = fractional_fit(alpha, band_low, band_high, n_terms)
    w = 2 * np.pi * np.logspace(np.log10(band_low), np.log10(band_high), 400)
    s = 1j * w
    approx = sum(wk * s / (s + pk) for wk, pk in zip(weights, poles))
    exact = s**alpha
    ratio = approx / exact
    return float(np.max(np.abs(np.abs(ratio) - 1))), float(np.max(np.abs(np.angle(ratio))))


@functools.lru_cache(maxsize=64)
def _engine_series(engine: EngineTorque):
    return engine.fourier_series()


@dataclass(frozen=True)
class AssembledModel:
    model: Model
    ip: np.ndarray
    fp: np.ndarray
    node_names: tuple[str, ...]
    free_nodes: tuple[str, ...]
    element_names: tuple[str, ...]  # in kernel order
    state_names: tuple[str, ...]
    state_scale: np.ndarray
    state_limit: np.ndarray
    y0: np.ndarray
    ratios: dict
    stiffness_estimate: float  # largest natural rate of any element [rad/s]
    work_len: int

    @property
    def n_state(self) -> int:
        return int(self.ip[L.H_NSTATE])

    @property
    def n_free(self) -> int:
        return len(self.free_nodes)

    def work(self) -> np.ndarray:
        return np.zeros(self.work_len)

    def element_index(self, name: str) -> int:
        try:
            return self.element_names.index(name)
        except ValueError:
            raise ModelError(f"no element named {name!r}; the model has {', '.join(self.element_names)}") from None

    def state_index(self, name: str) -> int:
        return self.state_names.index(name)

    def signal_columns(self) -> list[str]:
        cols = []
        for q in ("angle", "speed", "acceleration", "torque"):
            cols += [f"{n}.{q}" for n in self.node_names]
        for q in ("torque", "twist", "twist_rate", "capacity", "state"):
            cols += [f"{e}.{q}" for e in self.element_names]
        return cols

    def with_speed(self, speed: float, ramp: float | None = None) -> AssembledModel:
        """Same arrays with another reference speed (cheap: no re-assembly of the network)."""
        fp = self.fp.copy()
        fp[L.F_OMEGA0] = speed
        if ramp is not None:
            fp[L.F_ALPHA] = ramp
        return _replace(self, fp=fp, model=self.model.with_speed(speed, ramp=ramp))


def _motion_values(model: Model, m) -> list[float]:
    """The fp record of one prescribed motion: its offset, then per component a kind code and its
    parameters (angles [rad], frequencies as ω [rad/s])."""
    vals = [m.offset + model.inertia(m.node).angle0]
    for comp in m.components:
        if isinstance(comp, Harmonic):
            vals += [L.MC_HARMONIC, comp.amplitude, 2 * math.pi * comp.frequency, comp.phase]
        elif isinstance(comp, OrderMotion):
            vals += [L.MC_ORDER, comp.order, comp.amplitude, comp.phase]
        elif isinstance(comp, CardanMotion):
            vals += [L.MC_CARDAN, comp.joint_angle, comp.phase]
        elif isinstance(comp, MotionSeries):
            vals += [L.MC_SERIES, float(len(comp.time))] + list(comp.time) + list(comp.angle) + list(comp.speed)
    return [float(x) for x in vals]


def with_motions(asm: AssembledModel, model: Model) -> AssembledModel:
    """`asm` for `model`, which must differ from asm.model only in its prescribed motions' parameters
    (a rig's frequency or amplitude along a sweep): the motion records of fp are re-packed and nothing
    else is rebuilt. Anything else that differs — another node prescribed, another kind or number of
    components, a longer series, any other field — gets a full assemble(model)."""
    old = asm.model
    same_structure = (
        len(old.motions) == len(model.motions)
        # same nodes and component kinds; a series is re-assembled (its length is part of the layout)
        and all(
            a.node == b.node
            and [type(c) for c in a.components] == [type(c) for c in b.components]
            and not any(isinstance(c, MotionSeries) for c in b.components)
            for a, b in zip(old.motions, model.motions)
        )
        and all(
            getattr(old, f.name) == getattr(model, f.name) for f in dataclasses.fields(model) if f.name != "motions"
        )
    )
    if not same_structure:
        return assemble(model)
    fp = asm.fp.copy()
    rec = int(asm.ip[L.H_MOTION_OFF])
    for j, m in enumerate(model.motions):  # assemble() packs the motions in this order
        off = int(asm.ip[rec + L.MOTION_ISTRIDE * j + 2])
        vals = _motion_values(model, m)
        fp[off : off + len(vals)] = vals
    if not np.all(np.isfinite(fp)):
        raise ModelError("assembled parameters contain non-finite values")
    return _replace(asm, fp=fp, model=model)


def _replace(obj, **kw):
    return dataclasses.replace(obj, **kw)


def _pack_normal(normal: NormalForce, elem_pos: dict[str, int], pass1: set[str], owner: str) -> list[float]:
    out = [float(normal.bias), float(normal.mass * normal.radius), float(len(normal.taps))]
    for tap in normal.taps:
        if tap.element not in pass1:
            raise ModelError(f"{owner}: normal-force tap {tap.element!r} must refer to a spring-type element")
        kind = 0 if tap.kind == "linear" else 1
        if kind == 0:
            out += [float(elem_pos[tap.element]), 0.0, tap.weight * tap.factor, 1.0, 1.0]
        else:
            out += [float(elem_pos[tap.element]), 1.0, tap.weight, tap.factor, tap.coils]
    return out


def assemble(model: Model) -> AssembledModel:
    """Compile `model` into kernel arrays. Raises ModelError/ParameterError on inconsistencies."""
    node_names = model.node_names
    nidx = {n: i for i, n in enumerate(node_names)}
    nidx[GROUND] = -1
    ratios = model.speed_ratios()
    prescribed = {m.node: k for k, m in enumerate(model.motions)}
    free = tuple(n for n in node_names if n not in prescribed)
    free_idx = {n: i for i, n in enumerate(free)}
    nf = len(free)
    inertia = {i.name: i.inertia for i in model.inertias}

    def inv_j(n):
        if n == GROUND or n in prescribed:
            return 0.0
        return 1.0 / inertia[n]

    def is_rigid(e) -> bool:
        if not isinstance(e, ContactSpring) or e.ratio != 1.0:
            return False
        if e.rigid is not None:
            return e.rigid
        return math.sqrt(e.stiffness * (inv_j(e.a) + inv_j(e.b))) > RIGID_CONTACT_RATE

    constraint = [e for e in model.elements if isinstance(e, CoulombFriction) or is_rigid(e)]
    cnames = {e.name for e in constraint}
    pass1 = [e for e in model.elements if not e.is_friction and e.name not in cnames]
    pass2a = [e for e in model.elements if e.is_friction and e.name not in cnames]
    ordered = pass1 + pass2a + constraint
    elem_pos = {e.name: k for k, e in enumerate(ordered)}
    pass1_names = {e.name for e in pass1}

    # ---- state layout
    state_names = [f"{n}.angle" for n in free] + [f"{n}.speed" for n in free]
    scale = [ANGLE_SCALE] * nf + [SPEED_SCALE] * nf
    limit = [ANGLE_LIMIT] * nf + [SPEED_LIMIT] * nf
    soffs = []
    off = 2 * nf
    for e in ordered:
        soffs.append(off)
        names = e.state_names()
        state_names += list(names)
        if isinstance(e, LuGreFriction):
            scale.append(1e-4)
            limit.append(1e3)
        elif isinstance(e, JenkinsFriction):
            scale.append(1e-3)
            limit.append(1e3)
        elif isinstance(e, FractionalDamper):
            alpha = e.order - 1 if e.order > 1 else e.order
            poles, _ = (
                fractional_fit(alpha, e.band_low, e.band_high, e.n_terms) if alpha > 0 else ((1.0,) * e.n_terms, None)
            )
            u_scale = SPEED_SCALE if e.order > 1 else ANGLE_SCALE
            scale += [u_scale / max(p, 1e-6) for p in poles]
            limit += [1e12] * len(names)
        elif isinstance(e, CentrifugalPendulum):
            # the arc's tolerance as the angles' at the pendulum's radius [m, m/s]
            scale += [ANGLE_SCALE * e.radius, SPEED_SCALE * e.radius]
            limit += [1e3 * e.radius, SPEED_LIMIT * e.radius]
        off += len(names)
    n_state = off

    # ---- stiffness estimate (decides explicit vs implicit in method="auto")
    rates = [0.0]

    def add_rate(k, a, b):
        s = k * (inv_j(a) + inv_j(b))
        if s > 0:
            rates.append(math.sqrt(s))

    # ---- element records and parameters
    fvals: list[float] = []
    erecs: list[list[int]] = []
    for k, e in enumerate(ordered):
        a = b = c = -1
        params: list[float]
        if isinstance(e, ArcSpringEnd):
            typ = L.ET_ARCEND
            a, b, c = nidx[e.mass], nidx[e.body_a], nidx[e.body_b]
            if len({ratios[e.mass], ratios[e.body_a], ratios[e.body_b]}) != 1:
                raise ModelError(f"{e.name}: mass and stopper bodies must turn at the same mean speed")
            params = [e.stiffness, e.free_length, float(e.side), e.stop_a, e.stop_b]
            add_rate(e.stiffness, e.mass, e.body_a)
        else:
            a = nidx[e.a]
            b = nidx[e.b]
            r = e.ratio
            if e.b != GROUND and abs(ratios[e.a] / r - ratios[e.b]) > 1e-9 * abs(ratios[e.b]):
                raise ModelError(f"{e.name}: inconsistent ratio")
            if isinstance(e, Spring):
                typ, params = L.ET_SPRING, [r, e.stiffness, e.offset]
                add_rate(e.stiffness, e.a, e.b)
            elif isinstance(e, PolynomialSpring):
                typ, params = L.ET_POLY, [r, e.k1, e.k2, e.k3]
                # the stiffest rate the integrator may meet is not known before the amplitude; the
                # linear part gives the small-motion rate
                add_rate(e.k1, e.a, e.b)
            elif isinstance(e, ViscousDamper):
                typ, params = L.ET_VISCOUS, [r, e.damping]
            elif isinstance(e, StagedSpring):
                typ = L.ET_STAGED
                params = [r, 1.0 if e.compression_only else 0.0, float(len(e.gaps))]
                for g, kk in zip(e.gaps, e.stiffnesses):
                    params += [g, kk]
                add_rate(sum(e.stiffnesses), e.a, e.b)
            elif isinstance(e, ContactSpring) and e.name in cnames:
                # one contact law on both sides of RIGID_CONTACT_RATE: the rigid limit of the
                # Kelvin–Voigt contact rebounds with its coefficient of restitution (contact_restitution)
                inv = inv_j(e.a) + inv_j(e.b)
                zeta = (
                    e.damping * math.sqrt(inv) / (2.0 * math.sqrt(e.stiffness)) if inv > 0 and e.stiffness > 0 else 0.0
                )
                # [.., e, lowest bounce speed ε/τ, 1/sqrt(b·J_eff): lift-off speed per N·m of pressing torque,
                #  1/J_eff: pressing acceleration per N·m (the Zeno limit of kernel.apply_impacts)]
                lift = 1.0 / math.sqrt(e.stiffness / inv) if inv > 0 and e.stiffness > 0 else 0.0
                typ, params = (
                    L.ET_RIGID,
                    [
                        r,
                        e.gap,
                        e.settle_time,
                        e.capture,
                        contact_restitution(zeta),
                        e.capture / e.settle_time,
                        lift,
                        inv,
                    ],
                )
                rates.append(2.0 / e.settle_time)
            elif isinstance(e, ContactSpring):
                typ, params = L.ET_CONTACT, [r, e.stiffness, e.gap, e.damping]
                add_rate(e.stiffness, e.a, e.b)
            elif isinstance(e, EndStop):
                typ, params = L.ET_ENDSTOP, [r, e.stop_angle, e.stiffness, e.damping]
                add_rate(e.stiffness, e.a, e.b)
            elif isinstance(e, Backlash):
                typ, params = L.ET_BACKLASH, [r, e.stiffness, e.half_gap, e.sharpness, e.damping]
                add_rate(e.stiffness, e.a, e.b)
            elif isinstance(e, TabulatedSpring):
                typ = L.ET_TABLE
                params = [r, float(len(e.twist))] + list(e.twist) + list(e.torque)
                slopes = np.abs(np.diff(e.torque) / np.diff(e.twist))
                add_rate(float(np.max(slopes)), e.a, e.b)
            elif isinstance(e, FractionalDamper):
                typ = L.ET_FRACTIONAL
                mode = 1.0 if e.order > 1 else 0.0
                alpha = e.order - 1 if e.order > 1 else e.order
                if alpha < 1e-12:  # β = 1: plain viscous through the first state-free term
                    raise ModelError(f"{e.name}: order 1 is a viscous damper; use ViscousDamper")
                poles, weights = fractional_fit(alpha, e.band_low, e.band_high, e.n_terms)
                params = [r, e.coefficient, mode, float(e.n_terms)] + list(weights) + list(poles)
                rates.append(max(poles))
            elif isinstance(e, CardanJoint):
                typ, params = L.ET_CARDAN, [e.stiffness, e.damping, e.joint_angle, e.phase]
                add_rate(e.stiffness, e.a, e.b)
            elif isinstance(e, PendulumAbsorber):
                typ = L.ET_ABSORBER
                k2 = inertia[e.b] * e.order**2
                params = [r, k2, e.damping]
                add_rate(k2 * (ratios[e.a] * max(abs(model.speed), 1.0)) ** 2, e.a, e.b)
            elif isinstance(e, CentrifugalPendulum):
                typ = L.ET_CPVA
                path = L.CP_CIRCULAR if e.path == "circular" else L.CP_EPICYCLOID
                c_stop = 2.0 * e.stop_damping_ratio * math.sqrt(e.stop_stiffness * e.mass)
                params = [
                    r,
                    float(path),
                    e.mass,
                    e.radius,
                    e.order,
                    e.stop_arc,
                    e.damping,
                    e.friction,
                    e.friction_velocity,
                    e.stop_stiffness,
                    c_stop,
                ]
                rates.append(e.order * abs(ratios[e.a]) * max(abs(model.speed), 1.0))
                rates.append(math.sqrt(e.stop_stiffness / e.mass))
                rates.append((e.damping + e.friction / e.friction_velocity) / e.mass)
            elif isinstance(e, CoulombFriction):
                typ = L.ET_COULOMB
                params = [r, e.mu * e.radius, e.v_min, e.stick_time] + _pack_normal(
                    e.normal, elem_pos, pass1_names, e.name
                )
                rates.append(1.0 / e.stick_time)
            elif isinstance(e, LuGreFriction):
                typ = L.ET_LUGRE
                params = [r, e.sigma0, e.sigma1, e.sigma2, e.mu_c, e.mu_s, e.v_s, e.radius] + _pack_normal(
                    e.normal, elem_pos, pass1_names, e.name
                )
                add_rate(e.sigma0 * e.radius**2, e.a, e.b)
            elif isinstance(e, JenkinsFriction):
                typ = L.ET_JENKINS
                params = [r, e.stiffness, e.mu * e.radius, e.stick_time] + _pack_normal(
                    e.normal, elem_pos, pass1_names, e.name
                )
                add_rate(e.stiffness, e.a, e.b)
            else:  # pragma: no cover - every element class is handled above
                raise ModelError(f"element type {type(e).__name__} is not supported by the kernel")
        erecs.append([typ, a, b, c, -1, soffs[k], len(fvals)])
        fvals.extend(float(x) for x in params)

    # ---- motions
    mrecs = []
    for m in model.motions:
        vals = _motion_values(model, m)
        mrecs.append((nidx[m.node], len(m.components), len(fvals)))
        fvals.extend(vals)

    # ---- torques
    trecs = []
    for tq in model.torques:
        if isinstance(tq, ConstantTorque):
            kind, vals = L.TQ_CONST, [tq.torque]
        elif isinstance(tq, OrderTorque):
            kind = L.TQ_ORDERS
            vals = [tq.mean, float(len(tq.orders))]
            for q, amp, ph in zip(tq.orders, tq.amplitudes, tq.phases):
                vals += [q, amp, ph]
        elif isinstance(tq, HarmonicTorque):
            kind, vals = L.TQ_HARMONIC, [tq.mean, tq.amplitude, tq.frequency, tq.phase]
        elif isinstance(tq, SpeedLoad):
            kind, vals = L.TQ_SPEEDLOAD, [tq.c0, tq.c1, tq.c2]
        elif isinstance(tq, SpeedControl):
            kind, vals = L.TQ_SPEEDCTRL, [tq.kp, tq.ki, tq.feedforward, model.inertia(tq.node).angle0]
            rates.append(tq.kp / inertia[tq.node])
        elif isinstance(tq, TorqueSeries):
            kind, vals = L.TQ_SERIES, [float(len(tq.time))] + list(tq.time) + list(tq.torque)
        elif isinstance(tq, EngineTorque):
            kind = L.TQ_ENGINE
            ks, ga, gb, ma, mb = _engine_series(tq)
            vals = [float(len(ks))] + list(ga) + list(gb) + list(ma) + list(mb)
        elif isinstance(tq, StartingEngine):
            kind = L.TQ_ENGINE_START
            sp = tq.series()
            vals = (
                [float(len(sp.k))]
                + list(sp.mot_a)
                + list(sp.mot_b)
                + list(sp.comb_a)
                + list(sp.comb_b)
                + list(sp.mass_a)
                + list(sp.mass_b)
                + [
                    tq.starter_stall_torque,
                    tq.starter_free_speed,
                    tq.starter_off_time,
                    tq.fuel_on_time,
                    tq.fuel_off_time,
                    tq.idle_speed,
                    tq.governor_gain,
                    tq.feedforward_fuel(),
                    tq.max_fuel,
                    tq.friction_torque,
                    tq.friction_viscous,
                    tq.friction_smoothing,
                    tq.starter_rise_time,
                ]
            )
            rates.append(tq.friction_torque / tq.friction_smoothing / inertia[tq.node])
        else:  # pragma: no cover
            raise ModelError(f"torque type {type(tq).__name__} is not supported by the kernel")
        trecs.append((kind, nidx[tq.node], len(fvals)))
        fvals.extend(float(x) for x in vals)

    # ---- nodes
    node_foff = L.FP_HEADER
    node_f = []
    for n in node_names:
        node_f += [inertia[n], ratios[n]]

    # ---- int program
    nn, ne = len(node_names), len(ordered)
    ip = np.zeros(
        L.IP_HEADER
        + L.NODE_ISTRIDE * nn
        + L.ELEM_ISTRIDE * ne
        + L.MOTION_ISTRIDE * len(mrecs)
        + L.TORQUE_ISTRIDE * len(trecs),
        dtype=np.int64,
    )
    ip[L.H_NNODE] = nn
    ip[L.H_NFREE] = nf
    ip[L.H_NEXTRA] = n_state - 2 * nf
    ip[L.H_NELEM] = ne
    ip[L.H_NMOTION] = len(mrecs)
    ip[L.H_NTORQUE] = len(trecs)
    ip[L.H_NPASS1] = len(pass1)
    ip[L.H_NCOULOMB0] = len(pass1) + len(pass2a)
    ip[L.H_NSTATE] = n_state
    ip[L.H_NCPVA] = sum(1 for e in ordered if isinstance(e, CentrifugalPendulum))
    p = L.IP_HEADER
    ip[L.H_NODE_OFF] = p
    for n in node_names:
        ip[p] = free_idx.get(n, -1)
        ip[p + 1] = prescribed.get(n, -1)
        p += L.NODE_ISTRIDE
    ip[L.H_ELEM_OFF] = p
    param_base = L.FP_HEADER + len(node_f)
    for rec in erecs:
        typ, a, b, c, _, soff, fo = rec
        ip[p : p + L.ELEM_ISTRIDE] = (typ, a, b, c, param_base + fo, soff)
        p += L.ELEM_ISTRIDE
    ip[L.H_MOTION_OFF] = p
    for node, ncomp, fo in mrecs:
        ip[p : p + L.MOTION_ISTRIDE] = (node, ncomp, param_base + fo)
        p += L.MOTION_ISTRIDE
    ip[L.H_TORQUE_OFF] = p
    for kind, node, fo in trecs:
        ip[p : p + L.TORQUE_ISTRIDE] = (kind, node, param_base + fo)
        p += L.TORQUE_ISTRIDE

    fp = np.array(
        [model.speed, model.speed_ramp, 0.0, float(node_foff), 1.0 if model.centrifugal == "absolute" else 0.0]
        + node_f
        + fvals,
        dtype=float,
    )
    if not np.all(np.isfinite(fp)):
        raise ModelError("assembled parameters contain non-finite values")

    y0 = np.zeros(n_state)
    for i, n in enumerate(free):
        y0[i] = model.inertia(n).angle0

    return AssembledModel(
        model=model,
        ip=ip,
        fp=fp,
        node_names=node_names,
        free_nodes=free,
        element_names=tuple(e.name for e in ordered),
        state_names=tuple(state_names),
        state_scale=np.array(scale, dtype=float),
        state_limit=np.array(limit, dtype=float),
        y0=y0,
        ratios=ratios,
        stiffness_estimate=float(max(rates)),
        work_len=L.work_size(nn, ne),
    )
