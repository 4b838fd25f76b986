"""Linearisation, modes, Campbell diagram and analytic complex stiffness (issue 3 items 3 and 6).

Linearising a DMF is not unique (003 §4): it depends on the friction state and on which stiffness of
the non-linear springs is used. `linearize` states both:
* friction="stuck":  every Karnopp contact is held stuck (the two bodies move as one), LuGre shoes
  act through their bristles (σ0·r_f² in series with the damping σ1, σ2); rigid contacts that are
  closed at the operating point are held closed;
  friction="sliding": Coulomb friction contributes a constant torque only (no stiffness or damping),
  LuGre contributes its viscous part σ2·r_f².
* stiffness="tangent": dT/dδ of every spring at the operating twist; "secant": T(δ)/δ measured from
  zero twist (for a spring with its free length offset, from its free length).
The operating point is the static equilibrium under the mean loads (excitations replaced by their
means, friction ignored), or a state the caller gives.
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
from ..models.excitations import (CardanMotion, ConstantTorque, EngineTorque, Harmonic, MotionSeries, OrderMotion,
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


@dataclass(frozen=True)
class LinearModel:
    """ẏ = A·(y − y_op) + …  about the operating point y_op; M, K, C the second-order matrices of the
    free nodes (K and C include the constraint stabilisation of stuck contacts), states as in the
    assembled model."""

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

    def as_dict(self):
        return dict(friction=self.friction, stiffness=self.stiffness, speed_rad_s=self.speed,
                    free_nodes=list(self.free_nodes), M=self.M, K=self.K, C=self.C)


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
    work[-1] = 1.0   # freeze the constraint modes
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
              stiffness: str = "tangent") -> LinearModel:
    """Linear model about an operating point (see the module docstring for the two choices)."""
    if friction not in ("stuck", "sliding"):
        raise ParameterError("friction", "must be 'stuck' or 'sliding'", friction)
    if stiffness not in ("tangent", "secant"):
        raise ParameterError("stiffness", "must be 'tangent' or 'secant'", stiffness)
    lin_model = _friction_as_linear(mean_load_model(model), friction)
    asm = assemble(lin_model)
    y_model = operating_point(model) if y_op is None else np.asarray(y_op, float)
    y = _map_state(assemble(model), y_model, asm)
    if stiffness == "secant":
        lin_model = _secant_model(lin_model, y, asm)
        asm = assemble(lin_model)
    statuses = _constraint_statuses(asm, y, friction)
    A = _jacobian(asm, y, statuses)
    nf = asm.n_free
    M = np.diag([lin_model.inertia(n).inertia for n in asm.free_nodes])
    K = -M @ A[nf:2 * nf, :nf]
    C = -M @ A[nf:2 * nf, nf:2 * nf]
    return LinearModel(A=A, M=M, K=K, C=C, y_op=y, state_names=asm.state_names, free_nodes=asm.free_nodes,
                       friction=friction, stiffness=stiffness, speed=model.speed)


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
    """Modes of a linear model: frequencies [Hz], damping ratios [-], complex mode shapes of the free
    nodes' angles (normalised to unit largest magnitude, phase of the largest entry zero), and the
    undamped normal modes from M, K."""

    frequencies: np.ndarray          # damped natural frequencies |λ|/2π of the oscillatory modes [Hz]
    damping_ratios: np.ndarray       # −Re λ / |λ|
    shapes: np.ndarray               # [n_modes, n_free] complex
    undamped_frequencies: np.ndarray  # [Hz]
    undamped_shapes: np.ndarray      # [n_modes, n_free] real
    nodes: tuple[str, ...]
    friction: str
    stiffness: str

    def as_dict(self):
        return dict(frequencies_Hz=self.frequencies, damping_ratios=self.damping_ratios,
                    shapes_real=self.shapes.real, shapes_imag=self.shapes.imag,
                    undamped_frequencies_Hz=self.undamped_frequencies, undamped_shapes=self.undamped_shapes,
                    nodes=list(self.nodes), friction=self.friction, stiffness=self.stiffness)


def _normalise(v):
    k = int(np.argmax(np.abs(v)))
    return v / v[k] if abs(v[k]) > 0 else v


def modes(lin: LinearModel, *, f_max: float | None = None) -> ModalResult:
    """Natural frequencies, damping ratios and mode shapes of a linear model.

    Non-oscillatory eigenvalues (real, or damping ratio ≥ 1 — e.g. the drift/decay pair of a stuck
    contact's stabilisation) are not modes and are dropped, as are rigid-body modes (|λ| ≈ 0)."""
    nf = len(lin.free_nodes)
    lam, vec = np.linalg.eig(lin.A)
    keep = (lam.imag > 1e-6 * np.maximum(1.0, np.abs(lam))) & (np.abs(lam) > 1e-3)
    zeta = -lam.real / np.maximum(np.abs(lam), 1e-300)
    keep &= zeta < 0.999
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    freq = np.abs(lam) / (2 * np.pi)
    zeta = -lam.real / np.abs(lam)
    shapes = np.array([_normalise(vec[:nf, k]) for k in range(vec.shape[1])]).reshape(-1, nf)
    # undamped normal modes
    w2, v = np.linalg.eig(np.linalg.solve(lin.M, lin.K))
    w2 = w2.real
    ok = w2 > 1e-6
    w2, v = w2[ok], v[:, ok].real
    o = np.argsort(w2)
    uf = np.sqrt(w2[o]) / (2 * np.pi)
    us = np.array([_normalise(v[:, k]) for k in o]).reshape(-1, nf).real
    if f_max is not None:
        sel = freq <= f_max
        freq, zeta, shapes = freq[sel], zeta[sel], shapes[sel]
        sel = uf <= f_max
        uf, us = uf[sel], us[sel]
    return ModalResult(frequencies=freq, damping_ratios=zeta, shapes=shapes, undamped_frequencies=uf,
                       undamped_shapes=us, nodes=lin.free_nodes, friction=lin.friction, stiffness=lin.stiffness)


def mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion |aᴴb|² / (aᴴa·bᴴb) ∈ [0, 1]."""
    num = abs(np.vdot(a, b)) ** 2
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(num / den) if den > 0 else 0.0


@dataclass(frozen=True)
class CampbellDiagram:
    """Mode frequencies against engine speed, tracked across speed by MAC, with engine-order lines.

    frequencies[i, k]: mode k at speed i [Hz] (NaN where the mode was lost); crossings: speeds where
    an order line meets a mode [rpm]."""

    speeds: np.ndarray            # [rad/s]
    frequencies: np.ndarray       # [n_speeds, n_modes] [Hz]
    damping_ratios: np.ndarray
    mac_min: np.ndarray           # smallest MAC along each track
    orders: tuple[float, ...]
    crossings: list               # [(order, mode, speed_rpm, frequency_Hz)]
    mode_labels: tuple[str, ...]
    friction: str
    stiffness: str

    def as_dict(self):
        return dict(speeds_rpm=self.speeds * 30 / np.pi, frequencies_Hz=self.frequencies,
                    damping_ratios=self.damping_ratios, mac_min=self.mac_min, orders=list(self.orders),
                    crossings=[dict(order=o, mode=m, speed_rpm=s, frequency_Hz=f) for o, m, s, f in self.crossings],
                    mode_labels=list(self.mode_labels), friction=self.friction, stiffness=self.stiffness)


def campbell(model: Model, speeds: np.ndarray, *, orders=(0.5, 1.0, 1.5, 2.0, 4.0), friction: str = "stuck",
             stiffness: str = "tangent", f_max: float = 200.0, n_modes: int | None = None) -> CampbellDiagram:
    """Campbell diagram: linearise at each speed [rad/s] (operating point: static equilibrium under
    the mean loads at that speed), compute the modes, follow each mode from speed to speed by the best
    MAC match, and intersect the engine orders (frequency = order·speed/2π) with the tracks."""
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(speeds < 0) or not np.all(np.isfinite(speeds)):
        raise ParameterError("speeds", "needs at least two finite non-negative speeds")
    per_speed = [modes(linearize(model.with_speed(float(w)), friction=friction, stiffness=stiffness), f_max=f_max)
                 for w in speeds]
    n = n_modes or max(len(r.frequencies) for r in per_speed)
    freqs = np.full((speeds.size, n), np.nan)
    damp = np.full((speeds.size, n), np.nan)
    macs = np.ones(n)
    ref = per_speed[0]
    shapes = [ref.shapes[k] if k < len(ref.frequencies) else None for k in range(n)]
    for k in range(min(n, len(ref.frequencies))):
        freqs[0, k] = ref.frequencies[k]
        damp[0, k] = ref.damping_ratios[k]
    for i in range(1, speeds.size):
        cur = per_speed[i]
        used = set()
        for k in range(n):
            if shapes[k] is None:
                continue
            best, best_j = -1.0, None
            for j in range(len(cur.frequencies)):
                if j in used:
                    continue
                m = mac(shapes[k], cur.shapes[j])
                # prefer the nearby frequency among shapes that match about equally well
                score = m - 0.05 * abs(math.log(cur.frequencies[j] / freqs[i - 1, k])) if np.isfinite(freqs[i - 1, k]) else m
                if score > best:
                    best, best_j = score, j
            if best_j is not None:
                used.add(best_j)
                freqs[i, k] = cur.frequencies[best_j]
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
    labels = tuple(mode_label(ref.shapes[k], ref.nodes) if k < len(ref.frequencies) else f"mode {k + 1}"
                   for k in range(n))
    return CampbellDiagram(speeds=speeds, frequencies=freqs, damping_ratios=damp, mac_min=macs, orders=tuple(orders),
                           crossings=crossings, mode_labels=labels, friction=friction, stiffness=stiffness)


def mode_label(shape, nodes) -> str:
    """Name a mode by the nodes that move most (in opposite phase)."""
    mag = np.abs(shape)
    order = np.argsort(mag)[::-1]
    top = [nodes[order[0]]]
    if len(order) > 1 and mag[order[1]] > 0.3 * mag[order[0]]:
        top.append(nodes[order[1]])
    return " / ".join(top)


def mode_sensitivity(model_for_value, values, *, friction="stuck", stiffness="tangent", f_max=200.0):
    """Mode frequencies as a parameter varies (003 Fig 5): model_for_value(v) builds the model for each
    value; returns (values, list of ModalResult)."""
    return list(values), [modes(linearize(model_for_value(v), friction=friction, stiffness=stiffness), f_max=f_max)
                          for v in values]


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
