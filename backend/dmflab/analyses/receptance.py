"""Linear fast path: steady-state harmonic response by a direct complex solve per frequency.

For a linear torsional network with inertia, stiffness and damping matrices M, K, C [kg·m², N·m/rad,
N·m·s/rad] and a harmonic torque F·e^{iωt} [N·m], the steady state is θ(t) = Re(X·e^{iωt}) with

    X(ω) = H(ω)·F,   H(ω) = (K − ω²·M + iω·C)⁻¹                                       (receptance)

(Ewins, *Modal Testing: Theory, Practice and Application*, 2nd ed. 2000, ch. 2, the receptance
matrix of a viscously damped MDOF system; Rao, *Mechanical Vibrations*, forced harmonic vibration of
multi-degree-of-freedom systems). A fractional damper T = b·D^β(δ) (002 eq 18) adds b·(iω)^β to the
element's stiffness (its exact complex stiffness, not the time-domain diffusive fit the integrator
uses); a hysteretic loss matrix H of an equivalent linearisation (linear.py, friction="equivalent")
adds i·H. Prescribed motions X_p of some nodes are moved to the right-hand side:
Z_ff·X_f = F_f − Z_fp·X_p, with Z(ω) = K − ω²M + iωC + Σ b·(iω)^β·g·gᵀ.

All frequencies are solved in one batched LAPACK call (numpy.linalg.solve on a stack of matrices):
no integration, no period to converge, no warm start. The results carry the same quantities and
units as the integrated paths (dynamic_stiffness.DynamicStiffnessSweep, order_tracking.OrderTrack)
with method="receptance".

A model is linear (`nonlinear_parts` empty) when its elements are springs, viscous dampers and
fractional dampers; its torques constant, order torques, PI speed controllers or linear speed loads
(c2 = 0); its motions harmonic or order components, and it does not spin up. One approximation is
made and checked: an OrderTorque T = A·cos(q·θ + p) is a function of the node's own angle
θ = n·θ_ref + φ̄ + φ̃ (kernel); the mean deviation φ̄ enters exactly as a phase q·φ̄, the vibration φ̃
is dropped. The dropped term changes the order-q response by a relative O((q·φ̃)²) (its first-order
part q·φ̃·sin(…) only produces orders 0 and 2q); `order_track` refuses the fast path (method="auto"
falls back to integration) when q·|φ̃| exceeds ORDER_TORQUE_PHASE_LIMIT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ModelError, ParameterError
from ..models.elements import GROUND, FractionalDamper, Spring, ViscousDamper
from ..models.excitations import ConstantTorque, Harmonic, OrderMotion, OrderTorque, SpeedControl, SpeedLoad
from ..models.network import Model

if TYPE_CHECKING:
    from .order_tracking import OrderTrack

LINEAR_ELEMENTS = (Spring, ViscousDamper, FractionalDamper)

#: largest q·|φ̃| [rad] (order × vibration amplitude of the node an OrderTorque acts on) for which the
#: forcing is taken at the mean rotation: the neglected part of the order-q response is ~(q·φ̃)² ≤ 1e-4
ORDER_TORQUE_PHASE_LIMIT = 1e-2


# ------------------------------------------------------------------ linearity


def nonlinear_parts(model: Model, *, orders_only: bool = False) -> list[str]:
    """What keeps `model` from the receptance path (empty list: the model is linear).

    orders_only: the excitation must be locked to the rotation (an order track): a Harmonic motion
    at a fixed frequency is then refused as well."""
    out = []
    spinning = model.speed != 0.0
    for e in model.elements:
        if not isinstance(e, LINEAR_ELEMENTS):
            out.append(f"element {e.name} ({type(e).__name__}) is not linear")
        elif e.b == GROUND and spinning and isinstance(e, Spring) and e.stiffness > 0:
            out.append(f"spring {e.name} to ground on a spinning model winds up: no steady state")
        elif e.b == GROUND and spinning and isinstance(e, FractionalDamper):
            out.append(f"fractional damper {e.name} to ground on a spinning model: D^β of the rotation grows")
    for t in model.torques:
        if isinstance(t, SpeedLoad) and t.c2 != 0.0:
            out.append(f"speed load on {t.node} has a quadratic term c2 (not linear)")
        elif isinstance(t, SpeedLoad) and t.c0 != 0.0 and not spinning:
            out.append(f"speed load on {t.node}: its Coulomb term c0·sign ω switches at standstill")
        elif not isinstance(t, (ConstantTorque, OrderTorque, SpeedControl, SpeedLoad)):
            out.append(f"torque on {t.node} ({type(t).__name__}) is not a linear excitation")
    for m in model.motions:
        for c in m.components:
            if isinstance(c, OrderMotion) or (isinstance(c, Harmonic) and not orders_only):
                continue
            out.append(f"motion of {m.node} ({type(c).__name__}) is not a harmonic or order component")
    if getattr(model, "speed_ramp", 0.0):
        out.append("the model spins up (speed_ramp ≠ 0): no steady state")
    for i in model.inertias:
        if type(i).__name__ != "Inertia":
            out.append(f"node {i.name} ({type(i).__name__}) is not a plain inertia")
    return out


def is_linear(model: Model, *, orders_only: bool = False) -> bool:
    """True when `model` can take the receptance path (see `nonlinear_parts`)."""
    return not nonlinear_parts(model, orders_only=orders_only)


def _require_linear(model: Model, *, orders_only: bool = False):
    why = nonlinear_parts(model, orders_only=orders_only)
    if why:
        raise ModelError("method='receptance' needs a linear model: " + "; ".join(why))


# ------------------------------------------------------------------ network matrices


@dataclass(frozen=True)
class LinearNetwork:
    """Matrices of a linear model over all its nodes (prescribed ones included) [SI].

    Element e with twist δ = θ_a/r − θ_b has the incidence g (g_a = 1/r, g_b = −1, ground left out):
    its torque T = k_e(iω)·gᵀθ acts as −T·g on the nodes (−T/r on a, +T on b, as in the kernel)."""

    nodes: tuple[str, ...]
    free: np.ndarray            # indices of the free nodes
    prescribed: np.ndarray      # indices of the prescribed nodes
    M: np.ndarray               # [kg·m²]
    K: np.ndarray               # [N·m/rad]
    C: np.ndarray               # [N·m·s/rad]
    fractional: tuple           # ((β, B [N·m·s^β/rad] matrix), ...)
    G: np.ndarray               # [n_elements, n_nodes] incidence rows g
    k_el: np.ndarray            # spring stiffness per element (0 for the others)
    c_el: np.ndarray            # viscous damping per element
    b_el: np.ndarray            # fractional coefficient per element
    beta_el: np.ndarray         # fractional order per element (0 for the others)
    offset_el: np.ndarray       # spring free twist δ0 [rad]
    ground_rate: np.ndarray     # twist rate of the rotation itself for ground elements, r_a·Ω/r [rad/s]
    elements: tuple[str, ...]
    speed_ratio: np.ndarray     # n per node
    speed: float                # Ω [rad/s]
    F0: np.ndarray              # static applied torques and their linear parts' constants [N·m]

    def dynamic_matrix(self, omega: np.ndarray) -> np.ndarray:
        """Z(ω) = K − ω²·M + iω·C + Σ B·(iω)^β, stacked [n_ω, n, n] [N·m/rad]."""
        w = np.asarray(omega, float)
        s = 1j * w
        Z = self.K[None, :, :] - (w * w)[:, None, None] * self.M[None, :, :] + s[:, None, None] * self.C[None, :, :]
        for beta, B in self.fractional:
            Z = Z + (s ** beta)[:, None, None] * B[None, :, :]
        return Z

    def element_stiffness(self, omega: np.ndarray) -> np.ndarray:
        """k_e(iω) = k + iω·c + b·(iω)^β per element [n_ω, n_elements] [N·m/rad]."""
        s = 1j * np.asarray(omega, float)[:, None]
        frac = np.where(self.beta_el > 0, self.b_el, 0.0) * np.where(self.beta_el > 0, s, 1.0) ** self.beta_el
        return self.k_el + s * self.c_el + frac

    def solve(self, omega, F=None, Xp=None) -> np.ndarray:
        """Complex amplitudes X of every node's angle [n_ω, n_nodes] [rad] for applied torques F
        [n_ω, n_nodes] [N·m] (prescribed nodes' entries ignored) and prescribed motions Xp [n_ω, n_nodes]
        (free nodes' entries ignored): Z_ff·X_f = F_f − Z_fp·X_p."""
        w = np.asarray(omega, float)
        n = len(self.nodes)
        F = np.zeros((w.size, n), complex) if F is None else np.asarray(F, complex)
        Xp = np.zeros((w.size, n), complex) if Xp is None else np.asarray(Xp, complex)
        Z = self.dynamic_matrix(w)
        f, p = self.free, self.prescribed
        X = np.zeros((w.size, n), complex)
        X[:, p] = Xp[:, p]
        if f.size:
            rhs = F[:, f] - np.einsum("wij,wj->wi", Z[:, f][:, :, p], Xp[:, p])
            X[:, f] = np.linalg.solve(Z[:, f][:, :, f], rhs[:, :, None])[:, :, 0]
        return X

    def static(self, X0p: np.ndarray) -> np.ndarray:
        """Mean angles [rad] of every node: K_ff·X̄_f = F̄_f + Σ k·δ0·g − K_fp·X̄_p (the mean loads and
        spring preloads), X̄_p the prescribed offsets. A free rigid-body mode takes the least-squares
        (minimum-norm) mean; a mean torque that accelerates it is an error."""
        n = len(self.nodes)
        F = self.F0 + (self.k_el * self.offset_el) @ self.G
        X = np.zeros(n)
        f, p = self.free, self.prescribed
        X[p] = X0p[p]
        if f.size:
            A = self.K[np.ix_(f, f)]
            b = F[f] - self.K[np.ix_(f, p)] @ X[p]
            x, *_ = np.linalg.lstsq(A, b, rcond=None)
            if np.max(np.abs(A @ x - b), initial=0.0) > 1e-8 * (1.0 + np.max(np.abs(b), initial=0.0)):
                raise ModelError("the mean torques accelerate an unrestrained rigid-body mode: no steady state")
            X[f] = x
        return X


def linear_network(model: Model) -> LinearNetwork:
    """The matrices of a linear `model` (raises ModelError naming what is not linear)."""
    _require_linear(model)
    nodes = tuple(model.node_names)
    idx = {n: i for i, n in enumerate(nodes)}
    n = len(nodes)
    ratios = model.speed_ratios()
    nr = np.array([ratios[x] for x in nodes], float)
    M = np.diag([model.inertia(x).inertia for x in nodes]).astype(float)
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    frac: dict[float, np.ndarray] = {}
    ne = len(model.elements)
    G = np.zeros((ne, n))
    k_el, c_el, b_el, beta_el, off_el, g_rate = (np.zeros(ne) for _ in range(6))
    F0 = np.zeros(n)
    Omega = float(model.speed)
    for j, e in enumerate(model.elements):
        r = float(e.ratio)
        G[j, idx[e.a]] += 1.0 / r
        if e.b != GROUND:
            G[j, idx[e.b]] -= 1.0
        else:
            g_rate[j] = nr[idx[e.a]] * Omega / r
        gg = np.outer(G[j], G[j])
        if isinstance(e, Spring):
            k_el[j], off_el[j] = e.stiffness, e.offset
            K += e.stiffness * gg
        elif isinstance(e, ViscousDamper):
            c_el[j] = e.damping
            C += e.damping * gg
            # a damper to ground on a spinning model carries c·(rotation rate) as a mean torque
            F0 -= e.damping * g_rate[j] * G[j]
        else:
            b_el[j], beta_el[j] = e.coefficient, e.order
            frac[e.order] = frac.get(e.order, np.zeros((n, n))) + e.coefficient * gg
    for t in model.torques:
        i = idx[t.node]
        if isinstance(t, ConstantTorque):
            F0[i] += t.torque
        elif isinstance(t, OrderTorque):
            F0[i] += t.mean
        elif isinstance(t, SpeedControl):
            # T = T_ff − k_p·φ̇ − k_i·(φ − φ0) (excitations.SpeedControl), φ0 the node's rest angle
            C[i, i] += t.kp
            K[i, i] += t.ki
            F0[i] += t.feedforward + t.ki * model.inertia(t.node).angle0
        elif isinstance(t, SpeedLoad):
            w = nr[i] * Omega
            C[i, i] += t.c1
            F0[i] -= t.c0 * math.copysign(1.0, w) * (w != 0.0) + t.c1 * w
    presc = {m.node for m in model.motions}
    free = np.array([i for i, x in enumerate(nodes) if x not in presc], int)
    pres = np.array([i for i, x in enumerate(nodes) if x in presc], int)
    return LinearNetwork(nodes=nodes, free=free, prescribed=pres, M=M, K=K, C=C,
                         fractional=tuple(sorted(frac.items())), G=G, k_el=k_el, c_el=c_el, b_el=b_el,
                         beta_el=beta_el, offset_el=off_el, ground_rate=g_rate,
                         elements=tuple(e.name for e in model.elements), speed_ratio=nr, speed=Omega, F0=F0)


def receptance(M, C, K, frequencies, F=None, *, H=None) -> np.ndarray:
    """Receptance of a linear second-order system (Ewins 2000, ch. 2): H(ω) = (K − ω²M + iωC + iH)⁻¹
    [rad/(N·m)], stacked [n_ω, n, n]; with F [n] or [n_ω, n] (torque amplitudes [N·m]) the response
    X = H·F [n_ω, n] [rad] instead. frequencies [Hz]. H: the hysteretic loss matrix of an equivalent
    linearisation (linear.LinearModel.H, damping H/ω) or None. Works on `linearize`'s LinearModel:
    receptance(lin.M, lin.C, lin.K, f, F, H=lin.H)."""
    f = np.atleast_1d(np.asarray(frequencies, float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ParameterError("frequencies", "must be finite and ≥ 0 [Hz]")
    w = 2 * np.pi * f
    M, C, K = (np.asarray(a, float) for a in (M, C, K))
    for name, a in (("M", M), ("C", C), ("K", K)) + ((("H", np.asarray(H, float)),) if H is not None else ()):
        if a.ndim != 2 or a.shape != (K.shape[0], K.shape[0]) or K.shape[0] != K.shape[-1]:
            raise ParameterError(name, f"must be a square matrix of the shape of K {K.shape}", a.shape)
        if not np.all(np.isfinite(a)):
            raise ParameterError(name, "must be finite")
    Z = K[None] - (w * w)[:, None, None] * M[None] + (1j * w)[:, None, None] * C[None]
    if H is not None:
        Z = Z + 1j * np.asarray(H, float)[None]
    if F is None:
        return np.linalg.inv(Z)
    Fa = np.asarray(F, complex)
    Fa = np.broadcast_to(Fa, (w.size, K.shape[0]))
    return np.linalg.solve(Z, Fa[:, :, None])[:, :, 0]


# ------------------------------------------------------------------ signals


def _signal_amplitudes(net: LinearNetwork, omega: np.ndarray, X: np.ndarray, F: np.ndarray, name: str):
    """Complex amplitude [n_ω] of one kernel signal (`<node>.angle|speed|acceleration|torque`,
    `<element>.torque|twist|twist_rate|capacity|state`) for node amplitudes X and applied torques F."""
    part, _, q = name.rpartition(".")
    s = 1j * omega
    if part in net.nodes:
        i = net.nodes.index(part)
        if q == "angle":
            return X[:, i]
        if q == "speed":
            return s * X[:, i]
        if q == "acceleration":
            return s * s * X[:, i]
        if q == "torque":
            # net torque on the node: applied + element torques = F − (Z − s²M)·X (J·φ̈ on a free node)
            Z = net.dynamic_matrix(omega)
            return F[:, i] - np.einsum("wj,wj->w", Z[:, i, :], X) + (s * s) * net.M[i, i] * X[:, i]
    elif part in net.elements:
        j = net.elements.index(part)
        twist = X @ net.G[j]
        if q == "twist":
            return twist
        if q == "twist_rate":
            return s * twist
        if q == "torque":
            return net.element_stiffness(omega)[:, j] * twist
        if q in ("capacity", "state"):
            return np.zeros(omega.size, complex)
    raise ParameterError("signals", f"unknown signal {name!r}", name)


def _signal_mean(net: LinearNetwork, X0: np.ndarray, name: str) -> float:
    """Mean of a kernel signal at the static state X0 (speeds are absolute: n·Ω)."""
    part, _, q = name.rpartition(".")
    if part in net.nodes:
        i = net.nodes.index(part)
        if q == "angle":
            return float(X0[i])
        if q == "speed":
            return float(net.speed_ratio[i] * net.speed)
        if q == "acceleration":
            return 0.0
        F = net.F0 + (net.k_el * net.offset_el) @ net.G
        return float(F[i] - net.K[i] @ X0)
    j = net.elements.index(part)
    d = float(net.G[j] @ X0)
    if q == "twist":
        return d
    if q == "twist_rate":
        return float(net.ground_rate[j])
    if q == "torque":
        return float(net.k_el[j] * (d - net.offset_el[j]) + net.c_el[j] * net.ground_rate[j])
    return 0.0


def _combined(fn, spec: str):
    """A signal or the difference "a - b" of two (order_tracking.signal_getter's convention)."""
    parts = [p.strip() for p in spec.split(" - ")] if " - " in spec else [spec.strip()]
    if len(parts) > 2:
        raise ParameterError("signals", "use one signal or a difference of two ('a - b')", spec)
    out = fn(parts[0])
    return out - fn(parts[1]) if len(parts) == 2 else out


# ------------------------------------------------------------------ frequency response


@dataclass(frozen=True)
class FrequencyResponse:
    """Steady-state response to a harmonic torque `torque`·cos(2πft) at node `node`.

    responses[signal]: complex amplitude per frequency (the signal's SI unit; signal(t) = Re(X·e^{iωt})),
    amplitude = |X| (peak), phase = arg X [rad] relative to the torque."""

    frequencies: np.ndarray       # [Hz]
    node: str
    torque: float                 # [N·m]
    signals: tuple[str, ...]
    responses: dict
    method: str = "receptance"

    def amplitude(self, signal):
        return np.abs(self.responses[signal])

    def phase(self, signal):
        return np.angle(self.responses[signal])

    def as_dict(self):
        return dict(frequencies_Hz=self.frequencies, node=self.node, torque_Nm=self.torque,
                    signals=list(self.signals), method=self.method,
                    amplitudes={s: np.abs(v) for s, v in self.responses.items()},
                    phases_rad={s: np.angle(v) for s, v in self.responses.items()})


def frequency_response(model: Model, *, frequencies, node: str, signals=None, torque: float = 1.0,
                       network: LinearNetwork | None = None) -> FrequencyResponse:
    """Receptance frequency response of a linear `model` [Hz] to torque·cos(ωt) [N·m] at `node`:
    X(ω) = Z_ff(ω)⁻¹·F (module docstring), every frequency in one batched solve. signals default to
    every node's angle. The model's own excitations' oscillating parts are left out (the response to
    this one input); its prescribed nodes are held (X_p = 0)."""
    net = network or linear_network(model)
    f = np.asarray(frequencies, float).ravel()
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ParameterError("frequencies", "must be a non-empty list of finite frequencies ≥ 0 [Hz]")
    if node not in net.nodes:
        raise ParameterError("node", f"unknown node {node!r}; the model has {', '.join(net.nodes)}", node)
    if net.nodes.index(node) in set(net.prescribed.tolist()):
        raise ParameterError("node", f"node {node!r} has a prescribed motion: a torque on it moves nothing", node)
    w = 2 * np.pi * f
    F = np.zeros((f.size, len(net.nodes)), complex)
    F[:, net.nodes.index(node)] = torque
    X = net.solve(w, F)
    sigs = tuple(signals) if signals else tuple(f"{x}.angle" for x in net.nodes)
    out = {s: _combined(lambda p: _signal_amplitudes(net, w, X, F, p), s) for s in sigs}
    return FrequencyResponse(frequencies=f, node=node, torque=float(torque), signals=sigs, responses=out)


# ------------------------------------------------------------------ dynamic stiffness


def dynamic_stiffness_receptance(model: Model, *, frequencies, amplitudes, pretwists, speed: float, driven: str,
                                 held: str, progress=None):
    """`dynamic_stiffness.dynamic_stiffness_sweep` of a linear model by its complex stiffness.

    On the torsion rig (rig.torsion_rig) the driven node moves θ0·sin ωt about Θ and the held node is
    fixed; with X_d = 1 the receptance solve gives K_h(iω), the torque into the held node, and K_d(iω),
    the torque the actuator applies (002 eq 23 generalised). The loop is the ellipse
    T_h = |K_h|·θ0·sin(ωt + arg K_h) (a linear model's pretwist changes only the mean torque), so
    the loop metrics of hysteresis.loop_metrics are, exactly:
        |k_T| = |K_h|,  sin ψ = |Im K_h|/|K_h|,  k_d = |k_T|·cos ψ  (002 eqs 25–26),
        T1/θ1 = K_h (storage Re K_h, phase arg K_h),  loop area = π·θ0²·|Im K_h|,
        drive work ∮T_in dθ_in = π·θ0²·Im K_d.  [Hz, rad, rad, rad/s → N·m/rad, rad, J]"""
    from .dynamic_stiffness import DynamicStiffnessSweep
    from .rig import torsion_rig

    freqs = np.asarray(frequencies, float)
    amps = np.asarray(amplitudes, float)
    pres = np.asarray(pretwists, float)
    rig = torsion_rig(model, amplitude=float(amps[0]), frequency=float(freqs[0]), pretwist=float(pres[0]),
                      speed=speed, driven=driven, held=held)
    net = linear_network(rig)
    w = 2 * np.pi * freqs
    Xp = np.zeros((w.size, len(net.nodes)), complex)
    Xp[:, net.nodes.index(driven)] = 1.0
    X = net.solve(w, None, Xp)
    F = np.zeros_like(X)
    k_held = _signal_amplitudes(net, w, X, F, f"{held}.torque")
    k_drv = -_signal_amplitudes(net, w, X, F, f"{driven}.torque")
    mag = np.abs(k_held)
    sin_psi = np.minimum(1.0, np.abs(k_held.imag) / np.where(mag > 0, mag, np.nan))
    psi = np.arcsin(sin_psi)
    shape = (pres.size, amps.size, freqs.size)
    per_amp = lambda v: np.broadcast_to(v, shape).copy()   # noqa: E731 — the same for every amplitude
    a2 = (amps ** 2)[None, :, None]
    out = DynamicStiffnessSweep(
        frequencies=freqs, amplitudes=amps, pretwists=pres, speed=float(speed),
        complex_stiffness=per_amp(mag), dynamic_stiffness=per_amp(mag * np.cos(psi)), lag_angle=per_amp(psi),
        phase=per_amp(np.angle(k_held)), storage_stiffness=per_amp(k_held.real),
        loop_area=np.broadcast_to(np.pi * a2 * np.abs(k_held.imag), shape).copy(),
        drive_work=np.broadcast_to(np.pi * a2 * k_drv.imag, shape).copy(),
        kinds=np.full(shape, "periodic"), periods=np.zeros(shape), method="receptance", analytic=k_held,
        driven=driven, held=held)
    if progress is not None:
        progress(1.0, f"{freqs.size} frequencies by receptance")
    return out


# ------------------------------------------------------------------ order track


def _order_forcing(model: Model, net: LinearNetwork, X0: np.ndarray, order: float):
    """Complex torque and motion amplitudes at reference order `order` [n_nodes each], and the orders
    q of the OrderTorques involved per node (for the phase check)."""
    n = len(net.nodes)
    F = np.zeros(n, complex)
    Xp = np.zeros(n, complex)
    q_node = np.zeros(n)
    for t in model.torques:
        if isinstance(t, OrderTorque):
            i = net.nodes.index(t.node)
            r = net.speed_ratio[i]
            for q, a, p in zip(t.orders, t.amplitudes, t.phases):
                # A·cos(q·(n·θ_ref + φ̄) + p): reference order q·n, the mean deviation as a phase
                if abs(q * r - order) <= 1e-9 * max(1.0, order):
                    F[i] += a * np.exp(1j * (p + q * X0[i]))
                q_node[i] = max(q_node[i], q)
    for m in model.motions:
        i = net.nodes.index(m.node)
        for c in m.components:
            if isinstance(c, OrderMotion) and abs(c.order - order) <= 1e-9 * max(1.0, order):
                Xp[i] += c.amplitude * np.exp(1j * c.phase)   # A·cos(q·θ_ref + p)
    return F, Xp, q_node


def order_track_receptance(model: Model, *, speeds, orders, signals, normalise=None, strict: bool = True,
                           progress=None):
    """`order_tracking.order_track` of a linear model: at each speed Ω and order q the response at
    ω = q·Ω is X = Z_ff(ω)⁻¹·(F_q − Z_fp·X_p,q) (module docstring), all speeds of an order in one
    batched solve; amplitudes are peak values, phases those of cos(q·Ω·t + phase), means the static
    state under the mean loads (speeds absolute, n·Ω). Returns None (strict=False) or raises
    ModelError (strict=True) when the model is not linear or an OrderTorque's phase modulation
    q·|φ̃| exceeds ORDER_TORQUE_PHASE_LIMIT at some speed."""
    from .order_tracking import OrderTrack

    why = nonlinear_parts(model, orders_only=True)
    if why:
        if strict:
            raise ModelError("method='receptance' needs a linear model: " + "; ".join(why))
        return None
    speeds = np.asarray(speeds, float)
    n_s = speeds.size
    amps = {s: np.zeros((n_s, len(orders))) for s in signals}
    phs = {s: np.zeros((n_s, len(orders))) for s in signals}
    means = {s: np.zeros(n_s) for s in signals}
    norm = np.zeros(n_s) if normalise else None
    nets = [linear_network(model.with_speed(float(w))) for w in speeds]
    X0s = []
    for net in nets:
        x0p = np.zeros(len(net.nodes))
        for m in model.motions:
            x0p[net.nodes.index(m.node)] = m.offset + model.inertia(m.node).angle0
        X0s.append(net.static(x0p))
    # the matrices do not depend on the speed except through speed-dependent means (ground dampers,
    # speed loads), which only move the static state: one network serves the dynamic solve
    base = nets[0]
    peak_phase = np.zeros((n_s, len(base.nodes)))
    q_all = np.zeros(len(base.nodes))
    for k, q in enumerate(orders):
        w = q * speeds
        F = np.zeros((n_s, len(base.nodes)), complex)
        Xp = np.zeros_like(F)
        for i in range(n_s):
            F[i], Xp[i], qn = _order_forcing(model, base, X0s[i], q)
            q_all = np.maximum(q_all, qn)
        X = base.solve(w, F, Xp)
        peak_phase += np.abs(X)
        for s in signals:
            v = _combined(lambda p, w=w, X=X, F=F: _signal_amplitudes(base, w, X, F, p), s)
            amps[s][:, k] = np.abs(v)
            phs[s][:, k] = np.angle(v)
    worst = float(np.max(q_all[None, :] * peak_phase, initial=0.0))
    if worst > ORDER_TORQUE_PHASE_LIMIT:
        if strict:
            raise ModelError(f"an order torque's node vibrates q·|φ̃| = {worst:.3g} rad > {ORDER_TORQUE_PHASE_LIMIT} "
                             "rad: the torque's phase modulation is not negligible, use method='integration'")
        return None
    for i, net in enumerate(nets):
        for s in signals:
            means[s][i] = _combined(lambda p, net=net, x0=X0s[i]: _signal_mean(net, x0, p), s)
        if normalise:
            norm[i] = abs(_combined(lambda p, net=net, x0=X0s[i]: _signal_mean(net, x0, p), normalise))
    if normalise:
        for s in signals:
            amps[s] = amps[s] / np.where(norm > 0, norm, np.nan)[:, None]
    if progress is not None:
        progress(1.0, f"{n_s} speeds by receptance")
    return OrderTrack(speeds=speeds, orders=tuple(orders), signals=tuple(signals), amplitudes=amps, phases=phs,
                      means=means, normalisation=norm, kinds=np.array(["periodic"] * n_s), periods=np.zeros(n_s),
                      method="receptance")


# ------------------------------------------------------------------ linearised models


def linearised_order_track(model: Model, *, speeds, orders=(2.0,), signals=("secondary.speed",),
                           friction: str = "stuck", stiffness: str = "tangent", amplitude: float | None = None,
                           amplitudes: dict | None = None) -> OrderTrack:
    """Order track of a non-linear model's linearisation (linear.linearize at each speed [rad/s]):
    X = (K − ω²M + iωC + iH)⁻¹·F at ω = q·Ω on the free nodes, F the OrderTorques' amplitudes at
    the operating point (phase p + q·φ̄, module docstring). friction, stiffness, amplitude(s) [rad]
    as in `linearize` (friction="equivalent": H the friction's loss stiffness). An approximation by
    construction — what the linearised DMF does, not the DMF: friction that slips, contacts that open
    are not in it. friction="stuck" is further approximate: linearize holds a stuck Karnopp contact
    by its constraint stabilisation (a stiff spring–damper in K, C), not rigidly — measured on
    arc-spring-5-mass at 1500 and 2500 rpm with 2 % of its order torque, where the integrated
    response is fully stuck (primary and secondary move as one), the linearised secondary speed
    amplitude is 1.2 % and 3.3 % low and 0.16–0.26 rad off in phase, and primary and secondary
    differ by 3–6 %. signals: node angles, speeds, accelerations or a difference "a - b" of two.
    method of the result: "receptance, linearised (friction=…, stiffness=…)"."""
    from .linear import linearize
    from .order_tracking import OrderTrack

    speeds = np.asarray(speeds, float).ravel()
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ParameterError("speeds", "must be positive finite speeds [rad/s]")
    if model.motions:
        raise ModelError("linearised_order_track: prescribed motions are not in the LinearModel (its matrices "
                         "cover the free nodes only); use order_track")
    for t in model.torques:
        if not isinstance(t, (ConstantTorque, OrderTorque, SpeedControl, SpeedLoad)):
            raise ModelError(f"linearised_order_track: torque on {t.node} ({type(t).__name__}) has no order "
                             "amplitudes here; use order_track")
    orders = tuple(float(q) for q in np.atleast_1d(orders))
    lin_kw = dict(friction=friction, stiffness=stiffness)
    if friction == "equivalent":
        lin_kw.update(amplitude=amplitude, amplitudes=amplitudes)
    amps = {s: np.zeros((speeds.size, len(orders))) for s in signals}
    phs = {s: np.zeros((speeds.size, len(orders))) for s in signals}
    means = {s: np.zeros(speeds.size) for s in signals}
    ratios = model.speed_ratios()
    for i, W in enumerate(speeds):
        lin = linearize(model.with_speed(float(W)), **lin_kw)
        nodes = list(lin.free_nodes)
        phi0 = np.array([lin.y_op[lin.state_names.index(f"{n}.angle")] for n in nodes])
        for k, q in enumerate(orders):
            F = np.zeros(len(nodes), complex)
            for t in model.torques:
                if isinstance(t, OrderTorque) and t.node in nodes:
                    j = nodes.index(t.node)
                    for qq, a, p in zip(t.orders, t.amplitudes, t.phases):
                        if abs(qq * ratios[t.node] - q) <= 1e-9 * max(1.0, q):
                            F[j] += a * np.exp(1j * (p + qq * phi0[j]))
            w = q * W
            X = receptance(lin.M, lin.C, lin.K, [w / (2 * np.pi)], F, H=lin.H)[0]

            def one(name, X=X, w=w, nodes=nodes):
                part, _, kind = name.rpartition(".")
                if part not in nodes or kind not in ("angle", "speed", "acceleration"):
                    raise ParameterError("signals", f"{name!r}: a linearised track has the free nodes' angle, "
                                         f"speed and acceleration ({', '.join(nodes)})", name)
                x = X[nodes.index(part)]
                return x * {"angle": 1.0, "speed": 1j * w, "acceleration": -w * w}[kind]

            for s in signals:
                v = _combined(one, s)
                amps[s][i, k], phs[s][i, k] = abs(v), float(np.angle(v))
        for s in signals:
            def mean(name, nodes=nodes, phi0=phi0, W=W):
                part, _, kind = name.rpartition(".")
                j = nodes.index(part)
                return {"angle": phi0[j], "speed": ratios[part] * W, "acceleration": 0.0}[kind]
            means[s][i] = _combined(mean, s)
    return OrderTrack(speeds=speeds, orders=orders, signals=tuple(signals), amplitudes=amps, phases=phs, means=means,
                      normalisation=None, kinds=np.array(["linearised"] * speeds.size), periods=np.zeros(speeds.size),
                      method=f"receptance, linearised (friction={friction}, stiffness={stiffness})")
