"""Harmonic balance with alternating frequency/time (AFT) for smooth models.

The free nodes' angles are truncated Fourier series of the forcing frequency ω,
    φ_i(t) = a_i0 + Σ_{k=1..H} a_ik·cos(kωt) + b_ik·sin(kωt),
their speeds and accelerations follow analytically. The compiled kernel evaluates the non-linear
torques at N time samples (the "time" half of AFT); a fractional damper's diffusive states, linear in
the twist, are slaved harmonic by harmonic, x_k = U/(ikω + p_k). The residual of the equations of
motion J·φ̈ − T(φ, φ̇, t) is projected back on the harmonics (the "frequency" half) and driven to
zero by a Newton iteration with a finite-difference Jacobian.

Suitable for smooth models (linear, fractional, arctangent backlash, tabulated springs, absorbers);
friction with stick–slip and impacts are non-smooth and are refused (use integration or shooting).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ModelError, ParameterError
from ..signals import SignalColumns
from ..solvers import layout as L
from ..solvers.assembly import AssembledModel
from ..solvers.kernel import rhs
from ..solvers.simulate import sample_signals

SMOOTH_TYPES = {
    L.ET_SPRING,
    L.ET_STAGED,
    L.ET_ENDSTOP,
    L.ET_BACKLASH,
    L.ET_TABLE,
    L.ET_VISCOUS,
    L.ET_FRACTIONAL,
    L.ET_CARDAN,
    L.ET_ABSORBER,
    L.ET_ARCEND,
    L.ET_CONTACT,
    L.ET_POLY,
}


#: elements with memory whose torque over a period follows from the twist history by a return map
#: (AFT with the periodic element state, see `kernel_accelerations`): the Jenkins element
HYSTERETIC_TYPES = {L.ET_JENKINS}


def supports_harmonic_balance(asm: AssembledModel) -> bool:
    """True when every element is smooth enough for harmonic balance (no friction, no impacts)."""
    off = asm.ip[L.H_ELEM_OFF]
    return all(int(asm.ip[off + L.ELEM_ISTRIDE * e]) in SMOOTH_TYPES for e in range(int(asm.ip[L.H_NELEM])))


def _jenkins_records(asm: AssembledModel):
    """(element index, state offset, stiffness k_j [N·m/rad]) of every Jenkins element."""
    off = asm.ip[L.H_ELEM_OFF]
    el, so, kj = [], [], []
    for e in range(int(asm.ip[L.H_NELEM])):
        rec = off + L.ELEM_ISTRIDE * e
        if int(asm.ip[rec]) == L.ET_JENKINS:
            el.append(e)
            so.append(int(asm.ip[rec + 5]))
            kj.append(float(asm.fp[int(asm.ip[rec + 4]) + 1]))
    return np.array(el, np.int64), np.array(so, np.int64), np.array(kj, float)


def is_hysteretic(asm: AssembledModel) -> bool:
    """True when the model is smooth except for Jenkins elements (spring + Coulomb slider), whose
    periodic state harmonic balance finds by a return map over the period (`kernel_accelerations`)."""
    off = asm.ip[L.H_ELEM_OFF]
    types = [int(asm.ip[off + L.ELEM_ISTRIDE * e]) for e in range(int(asm.ip[L.H_NELEM]))]
    n_j = sum(t in HYSTERETIC_TYPES for t in types)
    return (
        n_j > 0
        and all(t in SMOOTH_TYPES or t in HYSTERETIC_TYPES for t in types)
        and asm.n_state == 2 * asm.n_free + n_j
    )


@njit(cache=True)
def _hysteretic_accelerations(ts, ys, ip, fp, work, jel, jsoff, jkj, o_ed, o_aux, out, e_out):
    """out[j, :] = dy(t_j, y_j) with each Jenkins state e set to its periodic value at sample j.

    The twist δ_j and capacity T_max,j come from the kernel (they do not depend on e); the slider's
    return map (elastic–perfectly-plastic update, e.g. Simo & Hughes, *Computational Inelasticity*,
    1998, §1.2) on the sampled, piecewise-linear twist
        e_j = clip(e_{j−1} + δ_j − δ_{j−1}, −T_max,j/k_j, +T_max,j/k_j)
    is run over the period until e at the period's end repeats (the periodic state: after a pass in
    which the element slipped both ways it has forgotten its start, so two passes suffice then).
    Start: the element relaxed at the mean twist, e_0 = δ_0 − mean δ — the state a never-slipping
    element keeps (its torque then has zero mean), and forgotten by one that slips."""
    n, ns = ys.shape
    nj = jel.size
    dy = np.empty(ns)
    y = np.empty(ns)
    d = np.empty((n, nj))
    cap = np.empty((n, nj))
    for j in range(n):
        for i in range(ns):
            y[i] = ys[j, i]
        for q in range(nj):
            y[jsoff[q]] = 0.0
        rhs(ts[j], y, ip, fp, work, dy)
        for q in range(nj):
            d[j, q] = work[o_ed + jel[q]]
            cap[j, q] = work[o_aux + jel[q]]
    for q in range(nj):
        dm = 0.0
        for j in range(n):
            dm += d[j, q]
        dm /= n
        xs = cap[0, q] / jkj[q]
        ej = min(max(d[0, q] - dm, -xs), xs)
        last = ej
        for p in range(6):
            for j in range(n):
                if p > 0 or j > 0:
                    prev = d[j - 1, q] if j > 0 else d[n - 1, q]
                    xs = cap[j, q] / jkj[q]
                    ej = min(max(ej + d[j, q] - prev, -xs), xs)
                e_out[j, q] = ej
            if p > 0 and abs(ej - last) <= 1e-13 * max(abs(ej), cap[n - 1, q] / jkj[q], 1e-300):
                break
            last = ej
    for j in range(n):
        for i in range(ns):
            y[i] = ys[j, i]
        for q in range(nj):
            y[jsoff[q]] = e_out[j, q]
        rhs(ts[j], y, ip, fp, work, dy)
        for i in range(ns):
            out[j, i] = dy[i]


@njit(cache=True)
def _accelerations(ts, ys, ip, fp, work, out):
    """out[j, :] = dy(t_j, y_j) for all samples (one compiled call instead of N Python calls)."""
    dy = np.empty(ys.shape[1])
    for j in range(ts.size):
        rhs(ts[j], ys[j], ip, fp, work, dy)
        for i in range(ys.shape[1]):
            out[j, i] = dy[i]


@dataclass(frozen=True)
class HarmonicBalanceResult(SignalColumns):
    period: float
    n_harmonics: int
    coefficients: np.ndarray  # [n_free, 2H+1]: a0, a1, b1, ..., aH, bH
    residual: float  # max |residual torque| relative to the torque scale
    iterations: int
    converged: bool
    time: np.ndarray
    states: np.ndarray
    signals: np.ndarray
    signal_names: tuple[str, ...]


def _basis(n_samples, H, omega):
    t = np.arange(n_samples) * (2 * np.pi / omega) / n_samples
    k = np.arange(1, H + 1)
    c = np.cos(np.outer(t, k) * omega)
    s = np.sin(np.outer(t, k) * omega)
    return t, c, s, k


def _series(coef, c, s, k, omega):
    a0 = coef[:, 0]
    a = coef[:, 1::2]
    b = coef[:, 2::2]
    x = a0[None, :] + c @ a.T + s @ b.T
    v = -(s * (k * omega)) @ a.T + (c * (k * omega)) @ b.T
    acc = -(c * (k * omega) ** 2) @ a.T - (s * (k * omega) ** 2) @ b.T
    return x, v, acc


def _fit_guess(g: np.ndarray, nf: int, H: int) -> np.ndarray:
    """Coefficients [nf, 2H'+1] of another truncation padded with zeros or cut to 2H+1 columns."""
    out = np.zeros((nf, 2 * H + 1))
    m = min(g.shape[1], 2 * H + 1)
    out[:, :m] = g[:, :m]
    return out


def truncation_error(coefficients: np.ndarray) -> float:
    """Amplitude of the upper third of the retained harmonics (k > 2H/3) relative to the whole
    oscillating amplitude, the largest over the free nodes: small when H resolves the response."""
    H = (coefficients.shape[1] - 1) // 2
    amp = np.hypot(coefficients[:, 1::2], coefficients[:, 2::2])  # [nf, H]
    total = np.sum(amp, axis=1)
    k_top = int(math.floor(2 * H / 3))
    top = np.sum(amp[:, k_top:], axis=1)
    rel = np.where(total > 0, top / np.maximum(total, 1e-300), 0.0)
    return float(np.max(rel)) if rel.size else 0.0


def harmonic_balance(
    asm: AssembledModel,
    period: float,
    *,
    n_harmonics: int = 10,
    guess=None,
    tol: float = 1e-9,
    max_iter: int = 50,
    samples: int = 256,
    harmonics_tol: float | None = None,
) -> HarmonicBalanceResult:
    """Periodic solution of a smooth model by harmonic balance (see the module docstring).

    guess: coefficient array [n_free, 2H'+1] (any H') or a state y(0) to start from (default: rest).
    harmonics_tol: when given, the number of harmonics adapts: from 2, doubled until the upper third
    of the retained harmonics carries less than harmonics_tol of the amplitude (`truncation_error`),
    at most n_harmonics — a nearly linear response needs few, and the finite-difference Jacobian costs
    2H+1 residual evaluations. Otherwise exactly n_harmonics are used."""
    if harmonics_tol is not None:
        H_max = int(n_harmonics)
        H = min(2, H_max)
        g = guess
        while True:
            res = harmonic_balance(asm, period, n_harmonics=H, guess=g, tol=tol, max_iter=max_iter, samples=samples)
            if not res.converged or H >= H_max or truncation_error(res.coefficients) < harmonics_tol:
                return res
            g = res.coefficients
            H = min(2 * H, H_max)
    if not supports_harmonic_balance(asm):
        raise ModelError(_non_smooth_message(asm))
    if guess is None and n_harmonics > 4:
        # continuation in the number of harmonics: Newton from rest with many harmonics of a strongly
        # non-linear torque can wander; the low-order solution is a good start
        low = harmonic_balance(asm, period, n_harmonics=max(3, n_harmonics // 2), tol=tol, max_iter=max_iter, samples=8)
        if low.converged:
            g = np.zeros((asm.n_free, 2 * n_harmonics + 1))
            g[:, : low.coefficients.shape[1]] = low.coefficients
            guess = g
    if asm.ip[L.H_NFREE] == 0:
        raise ModelError("nothing to solve: every node is prescribed")
    H = int(n_harmonics)
    if not 1 <= H <= 64:
        raise ParameterError("n_harmonics", "must be an integer in [1, 64]", n_harmonics)
    omega = 2 * np.pi / period
    nf = asm.n_free
    nt = max(8 * H + 8, 64)  # oversampled: non-linear torques have harmonics beyond H (aliasing)
    t, c, s, k = _basis(nt, H, omega)
    work = asm.work()
    # prescribed motions and fractional elements: their kinematics at the samples
    fracs = _fractional_slaves(asm)
    J = np.array([asm.model.inertia(n).inertia for n in asm.free_nodes])
    y_samples = np.zeros((nt, asm.n_state))
    acc_model = np.zeros((nt, asm.n_state))
    proj = _projector(nt, H, c, s)

    # u = δ or δ̇ of a fractional element is the prescribed nodes' part (from the kernel, once) plus
    # the free nodes' series, and its slaved states are linear in u: only the free part is recomputed
    free_index = [int(asm.ip[asm.ip[L.H_NODE_OFF] + L.NODE_ISTRIDE * i]) for i in range(len(asm.node_names))]
    frac_parts = []
    for soff, (na, nb), poles, mode in fracs:
        u_presc = _twist_samples(asm, t, y_samples, work, (na, nb), mode)
        fa = free_index[na]
        fb = free_index[nb] if nb >= 0 else -1
        frac_parts.append((soff, poles, mode, fa, fb, _slaved(u_presc, poles, omega, H, proj, c, s)))

    # series → samples as three matrix products: columns a0, a1, b1, ..., aH, bH
    kw_ = k * omega
    Bx = np.empty((nt, 2 * H + 1))
    Bx[:, 0] = 1.0
    Bx[:, 1::2], Bx[:, 2::2] = c, s
    Bv = np.zeros((nt, 2 * H + 1))
    Bv[:, 1::2], Bv[:, 2::2] = -s * kw_, c * kw_
    Ba = np.zeros((nt, 2 * H + 1))
    Ba[:, 1::2], Ba[:, 2::2] = -c * kw_**2, -s * kw_**2

    def states_for(coef, xv=None):
        x, v = (Bx @ coef.T, Bv @ coef.T) if xv is None else xv
        y_samples[:, :nf] = x
        y_samples[:, nf : 2 * nf] = v
        for soff, poles, mode, fa, fb, z_presc in frac_parts:
            if fa < 0 and fb < 0:
                y_samples[:, soff : soff + poles.size] = z_presc
                continue
            series = v if mode == 1 else x
            u_free = (series[:, fa] if fa >= 0 else 0.0) - (series[:, fb] if fb >= 0 else 0.0)
            y_samples[:, soff : soff + poles.size] = z_presc + _slaved(u_free, poles, omega, H, proj, c, s)
        return y_samples

    def residual(flat):
        coef = flat.reshape(nf, 2 * H + 1)
        ys = states_for(coef, (Bx @ coef.T, Bv @ coef.T))
        _accelerations(t, ys, asm.ip, asm.fp, work, acc_model)
        r = (Ba @ coef.T - acc_model[:, nf : 2 * nf]) * J[None, :]
        return (proj @ r).T.reshape(-1)  # harmonic coefficients of the residual torque

    if guess is None:
        coef = np.zeros((nf, 2 * H + 1))
        coef[:, 0] = asm.y0[:nf]
    else:
        g = np.asarray(guess, float)
        if g.ndim == 2 and g.shape[0] == nf:
            coef = _fit_guess(g, nf, H)
        else:
            coef = np.zeros((nf, 2 * H + 1))
            coef[:, 0] = g[:nf]
    x = coef.reshape(-1)
    r = residual(x)
    scale = max(1e-12, float(np.max(np.abs(r))), _torque_scale(asm))
    it = 0
    converged = False
    jac = None
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is reported after the loop)
        if jac is None:
            jac = np.empty((x.size, x.size))
            for j in range(x.size):
                h = 1e-7 * max(1.0, abs(x[j])) if j % (2 * H + 1) == 0 else 1e-7 * max(1e-3, abs(x[j]))
                xp = x.copy()
                xp[j] += h
                jac[:, j] = (residual(xp) - r) / h
        step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        lam = 1.0
        r_norm = np.max(np.abs(r))
        for _ in range(8):
            x_try = x + lam * step
            r_try = residual(x_try)
            if np.max(np.abs(r_try)) < r_norm or lam < 1e-2:
                break
            lam *= 0.5
        if lam == 1.0:
            # Broyden's rank-one update: the next step reuses this Jacobian, corrected by what the
            # step taught (a finite-difference Jacobian costs nf·(2H+1) residuals); a step that had
            # to be damped gets a fresh finite-difference one
            dx, dr = x_try - x, r_try - r
            jac = jac + np.outer(dr - jac @ dx, dx) / max(float(dx @ dx), 1e-300)
        else:
            jac = None
        x, r = x_try, r_try
        if np.max(np.abs(r)) < tol * scale and np.max(np.abs(lam * step)) < 1e-9 * max(1.0, np.max(np.abs(x))):
            converged = True
            break
        if lam == 1.0 and np.max(np.abs(r)) < tol * scale and np.max(np.abs(r)) < 1e-6 * r_norm:
            # a full Newton step that cut the residual a millionfold to below tol: the quadratic (or,
            # for a linear model, exact) convergence is evident without another Jacobian
            converged = True
            break
        if np.max(np.abs(r)) < tol * scale * 1e-3:
            converged = True
            break
    coef = x.reshape(nf, 2 * H + 1)
    # fine output over one period
    tf = np.linspace(0.0, period, samples + 1)
    cf = np.cos(np.outer(tf, k) * omega)
    sf = np.sin(np.outer(tf, k) * omega)
    xf, vf, _ = _series(coef, cf, sf, k, omega)
    yf = np.zeros((tf.size, asm.n_state))
    yf[:, :nf] = xf
    yf[:, nf : 2 * nf] = vf
    ys = states_for(coef)
    for soff, u_nodes, poles, mode in fracs:
        u = _twist_samples(asm, t, ys, work, u_nodes, mode)
        U = _coef_to_complex(proj @ u, H)
        yf[:, soff : soff + poles.size] = _slaved_eval(U, poles, omega, cf + 1j * sf)
    sig = sample_signals(asm, tf, yf)
    return HarmonicBalanceResult(
        period=period,
        n_harmonics=H,
        coefficients=coef,
        residual=float(np.max(np.abs(r)) / scale),
        iterations=it,
        converged=converged,
        time=tf,
        states=yf,
        signals=sig,
        signal_names=tuple(asm.signal_columns()),
    )


def _torque_scale(asm):
    """Residual torques are compared with 1 N·m (scale of the smallest torques of interest)."""
    return 1.0


def _projector(nt, H, c, s):
    """Rows: a0, a1, b1, ..., aH, bH coefficients of a sampled periodic signal (least squares = DFT)."""
    P = np.zeros((2 * H + 1, nt))
    P[0] = 1.0 / nt
    P[1::2] = 2.0 / nt * c.T
    P[2::2] = 2.0 / nt * s.T
    return P


def _coef_to_complex(cf, H):
    """Real coefficients (a0, a_k, b_k) → complex amplitudes U_k with u = U0 + 2·Re Σ U_k e^{ikωt}."""
    U = np.zeros(H + 1, dtype=complex)
    U[0] = cf[0]
    U[1:] = 0.5 * (cf[1::2] - 1j * cf[2::2])
    return U


def _slaved_eval(U, poles, omega, e):
    """Periodic solution of ẋ = u − p·x for each pole at the samples where e = e^{ikωt}, from the
    complex harmonics U of u (u = U0 + 2·Re Σ U_k e^{ikωt}): X_k = U_k/(ikω + p)."""
    H = U.size - 1
    k = np.arange(1, H + 1)
    gain = U[1:, None] / (1j * k[:, None] * omega + poles[None, :])  # [H, poles]
    return U[0].real / poles[None, :] + 2 * (e @ gain).real


def _slaved(u, poles, omega, H, proj, c, s):
    return _slaved_eval(_coef_to_complex(proj @ u, H), poles, omega, c + 1j * s)


def _fractional_slaves(asm: AssembledModel):
    """(state offset, (node a, node b), poles, mode) of every fractional element."""
    out = []
    off = asm.ip[L.H_ELEM_OFF]
    for e in range(int(asm.ip[L.H_NELEM])):
        rec = off + L.ELEM_ISTRIDE * e
        if int(asm.ip[rec]) != L.ET_FRACTIONAL:
            continue
        fo = int(asm.ip[rec + 4])
        n = int(asm.fp[fo + 3])
        poles = asm.fp[fo + 4 + n : fo + 4 + 2 * n].copy()
        out.append((int(asm.ip[rec + 5]), (int(asm.ip[rec + 1]), int(asm.ip[rec + 2])), poles, int(asm.fp[fo + 2])))
    return out


@njit(cache=True)
def _twist_kernel(ts, ys, ip, fp, work, a, b, nn, mode, out):
    """out[j] = δ (mode 0) or δ̇ (mode 1) of nodes a, b at sample j (b < 0: ground), the prescribed
    nodes' motion from the kernel (one compiled call instead of a Python loop over the samples)."""
    dy = np.empty(ys.shape[1])
    for j in range(ts.size):
        rhs(ts[j], ys[j], ip, fp, work, dy)
        if mode == 1:
            out[j] = work[nn + a] - (work[nn + b] if b >= 0 else 0.0)
        else:
            out[j] = work[a] - (work[b] if b >= 0 else 0.0)


def _twist_samples(asm, t, ys, work, nodes, mode):
    """u = δ (mode 0) or δ̇ (mode 1) of a two-node element at the samples (prescribed nodes from the
    kernel's motion evaluation)."""
    vals = np.empty(t.size)
    _twist_kernel(
        t,
        np.ascontiguousarray(ys),
        asm.ip,
        asm.fp,
        work,
        int(nodes[0]),
        int(nodes[1]),
        len(asm.node_names),
        int(mode),
        vals,
    )
    return vals


# ------------------------------------------------------------------ AFT system for continuation and Hill's method


def _harmonic_index(m: int) -> np.ndarray:
    """Harmonic number of each column a0, a1, b1, ..., aH, bH."""
    return np.concatenate([[0], np.repeat(np.arange(1, (m - 1) // 2 + 1), 2)])


def _derivative_matrix(H: int) -> np.ndarray:
    """∇ with (d/dt)(Bx·c) = ω·Bx·∇·c on the coefficients (a0, a1, b1, ..., aH, bH):
    d/dt (a_k·cos kωt + b_k·sin kωt) = kω·(b_k·cos kωt − a_k·sin kωt)."""
    m = 2 * H + 1
    D = np.zeros((m, m))
    for k in range(1, H + 1):
        D[2 * k - 1, 2 * k] = k
        D[2 * k, 2 * k - 1] = -k
    return D


class AFTSystem:
    """Harmonic-balance residual, analytic-in-the-harmonics Jacobian and Hill stability of
        J_i·φ̈_i = J_i·a_i(t, φ, φ̇; λ),   i = 1..n_f
    for the truncated Fourier series φ_i = a_i0 + Σ_k a_ik·cos kωt + b_ik·sin kωt (AFT: Cameron &
    Griffin, J. Appl. Mech. 56, 1989). `accel(t [N], X [N, n_f], V [N, n_f], lam) -> A [N, n_f]` is the
    acceleration at the time samples t_j = j·T/N, T = 2π/ω [rad/s², s]; `inertia` [kg·m²] turns the
    residual into torques [N·m]:
        R = P·(J ⊙ (Ba·C − A(Bx·C, ω·Bx·∇·C)))      (P: projection on the harmonics, Bx: synthesis)
    The Jacobian dR/dC = J ⊙ (Ba − P·Kx·Bx − P·Kv·ω·Bx·∇) uses the sample-wise tangents Kx = ∂a/∂φ,
    Kv = ∂a/∂φ̇ from central differences in the time domain (2·2·n_f evaluations of `accel`, whatever
    H), valid when a at a sample depends only on the state at that sample (no internal element states).

    Hill's method (Hill 1886; von Groll & Ewins, J. Sound Vib. 241, 2001; Lazarus & Thomas,
    C. R. Mécanique 338, 2010): a perturbation e^{st}·p(t), p T-periodic, of the solution obeys
        (Δ0 + s·Δ1 + s²·Δ2)·P = 0,  Δ0 = dR/dC,  Δ1 = J ⊙ (2ω∇ − P·Kv·Bx),  Δ2 = J ⊙ I
    whose 2·n_f·(2H+1) eigenvalues s are the Floquet exponents repeated by multiples of iω plus
    truncation artefacts; the 2·n_f kept are those in the strip |Im s| ≤ ω/2 whose eigenvectors are
    most concentrated on the low harmonics (Lazarus & Thomas 2010, §3.2). Multipliers μ = e^{sT}.
    """

    def __init__(self, accel, inertia, n_harmonics: int, *, n_samples: int | None = None, local: bool = True):
        H = int(n_harmonics)
        # local=False: a sample's acceleration depends on the whole sampled period (a hysteretic
        # element's return map); the sample-wise tangents do not exist, dR/dC is differenced instead
        self.local = bool(local)
        if not 1 <= H <= 64:
            raise ParameterError("n_harmonics", "must be an integer in [1, 64]", n_harmonics)
        self.accel = accel
        self.J = np.asarray(inertia, float).reshape(-1)
        self.nf = self.J.size
        self.H = H
        self.m = 2 * H + 1
        # a cubic term of H harmonics makes 3H: 8H+8 samples keep its aliasing off the retained ones
        self.nt = int(n_samples) if n_samples is not None else max(8 * H + 8, 64)
        if self.nt < 2 * self.m:
            raise ParameterError("n_samples", f"must be ≥ 2·(2H+1) = {2 * self.m}", n_samples)
        j = np.arange(self.nt)
        k = np.arange(1, H + 1)
        arg = 2 * np.pi * np.outer(j, k) / self.nt
        c, s = np.cos(arg), np.sin(arg)
        self.Bx = np.empty((self.nt, self.m))
        self.Bx[:, 0] = 1.0
        self.Bx[:, 1::2], self.Bx[:, 2::2] = c, s
        self.D = _derivative_matrix(H)
        self.Bv1 = self.Bx @ self.D  # ×ω: velocity synthesis
        self.Ba1 = self.Bv1 @ self.D  # ×ω²: acceleration synthesis
        self.P = _projector(self.nt, H, c, s)
        self.hidx = _harmonic_index(self.m)

    def times(self, omega: float) -> np.ndarray:
        return np.arange(self.nt) * (2 * np.pi / omega) / self.nt

    def _xv(self, C, omega):
        return self.Bx @ C.T, omega * (self.Bv1 @ C.T)

    def residual(self, u, omega: float, lam) -> np.ndarray:
        """R (flattened [n_f, 2H+1], node-major) [N·m] for coefficients u (same layout) [rad]."""
        C = np.asarray(u, float).reshape(self.nf, self.m)
        X, V = self._xv(C, omega)
        A = self.accel(self.times(omega), X, V, lam)
        r = (omega**2 * (self.Ba1 @ C.T) - A) * self.J[None, :]
        return (self.P @ r).T.reshape(-1)

    def tangents(self, u, omega: float, lam):
        """Kx[j, i, l] = ∂a_i/∂φ_l and Kv[j, i, l] = ∂a_i/∂φ̇_l at each sample j (central differences)."""
        C = np.asarray(u, float).reshape(self.nf, self.m)
        X, V = self._xv(C, omega)
        t = self.times(omega)
        Kx = np.empty((self.nt, self.nf, self.nf))
        Kv = np.empty((self.nt, self.nf, self.nf))
        hx = 1e-6 * max(1e-3, float(np.max(np.abs(X - X.mean(axis=0))) if X.size else 1.0))
        hv = 1e-6 * max(1e-3 * max(omega, 1.0), float(np.max(np.abs(V))) if V.size else 1.0)
        for l in range(self.nf):
            Xp, Xm = X.copy(), X.copy()
            Xp[:, l] += hx
            Xm[:, l] -= hx
            Kx[:, :, l] = (self.accel(t, Xp, V, lam) - self.accel(t, Xm, V, lam)) / (2 * hx)
            Vp, Vm = V.copy(), V.copy()
            Vp[:, l] += hv
            Vm[:, l] -= hv
            Kv[:, :, l] = (self.accel(t, X, Vp, lam) - self.accel(t, X, Vm, lam)) / (2 * hv)
        return Kx, Kv

    def _proj_tangent(self, K, B):
        """[n_f, m, n_f, m] blocks P·diag(K[:, i, l])·B."""
        out = np.empty((self.nf, self.m, self.nf, self.m))
        for i in range(self.nf):
            for l in range(self.nf):
                out[i, :, l, :] = self.P @ (K[:, i, l, None] * B)
        return out

    def jacobian(self, u, omega: float, lam, tangents=None) -> np.ndarray:
        """dR/du [N·m/rad], (n_f·m) × (n_f·m), node-major like u."""
        if not self.local:
            return self._fd_jacobian(u, omega, lam)
        Kx, Kv = self.tangents(u, omega, lam) if tangents is None else tangents
        nf, m = self.nf, self.m
        G = self._proj_tangent(Kx, self.Bx) + omega * self._proj_tangent(Kv, self.Bv1)
        G = -G
        for i in range(nf):
            G[i, :, i, :] += omega**2 * self.D @ self.D
        G *= self.J[:, None, None, None]
        return G.reshape(nf * m, nf * m)

    def _fd_jacobian(self, u, omega, lam):
        """dR/du by central differences of the residual over the coefficients (2·n_f·(2H+1) residuals):
        the derivative of the residual actually solved, kinks of a slider's onset included."""
        u = np.asarray(u, float)
        n = u.size
        scale = max(1e-6, float(np.max(np.abs(u.reshape(self.nf, self.m)[:, 1:]))) if self.m > 1 else 1.0)
        G = np.empty((n, n))
        for j in range(n):
            h = 1e-6 * scale
            up, um = u.copy(), u.copy()
            up[j] += h
            um[j] -= h
            G[:, j] = (self.residual(up, omega, lam) - self.residual(um, omega, lam)) / (2 * h)
        return G

    def hill(self, u, omega: float, lam, tangents=None, jac=None):
        """Floquet exponents s [1/s] (2·n_f of them) and multipliers μ = e^{sT} [-] of the periodic
        solution u by Hill's method (see the class docstring)."""
        if not self.local:
            raise ModelError(
                "Hill's method needs sample-wise tangents; a hysteretic (Jenkins) element's "
                "torque depends on the twist history: use shooting for its stability"
            )
        Kx, Kv = self.tangents(u, omega, lam) if tangents is None else tangents
        nf, m = self.nf, self.m
        n = nf * m
        D0 = self.jacobian(u, omega, lam, (Kx, Kv)) if jac is None else jac
        D1 = -self._proj_tangent(Kv, self.Bx)
        for i in range(nf):
            D1[i, :, i, :] += 2 * omega * self.D
        D1 = (D1 * self.J[:, None, None, None]).reshape(n, n)
        Jinv = np.repeat(1.0 / self.J, m)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Jinv[:, None] * D0
        A[n:, n:] = -Jinv[:, None] * D1
        s, vec = np.linalg.eig(A)
        w = np.abs(vec[:n]) ** 2
        hid = np.tile(self.hidx, nf)
        centroid = (hid @ w) / np.maximum(np.sum(w, axis=0), 1e-300)
        in_strip = np.abs(s.imag) <= 0.5 * omega * (1 + 1e-6)
        order = np.lexsort((centroid, ~in_strip))
        # an exponent on the strip's edge (Im s = ±ω/2: a period-doubling tongue) appears twice, s and
        # s − iω, with one multiplier: keep one copy, never two (a genuine double exponent has k = 0)
        keep = []
        tol = 1e-5 * omega
        for i in order:
            dup = False
            for j in keep:
                k = round((s[i].imag - s[j].imag) / omega)
                if k != 0 and abs(s[i].real - s[j].real) < tol and abs(s[i].imag - s[j].imag - k * omega) < tol:
                    dup = True
                    break
            if not dup:
                keep.append(i)
            if len(keep) == 2 * nf:
                break
        s = s[np.array(keep)]
        T = 2 * np.pi / omega
        return s, np.exp(s * T)


def kernel_accelerations(asm: AssembledModel, asm_for=None, *, hysteretic: bool = False):
    """accel(t, X, V, lam) of an assembled smooth model for AFTSystem: φ̈ of the free nodes from the
    compiled kernel at the samples (the kernel evaluates the prescribed motions and excitations at t).
    asm_for(lam) -> AssembledModel lets λ change the model (same layout); default: `asm` as it is.

    hysteretic=True also takes Jenkins elements (`is_hysteretic`): their states are set to the
    periodic return-map values over the samples (`_hysteretic_accelerations`), so the acceleration
    at a sample depends on the whole sampled period — give the AFTSystem local=False."""
    if hysteretic and is_hysteretic(asm):
        return _hysteretic_kernel_accelerations(asm, asm_for)
    if not supports_harmonic_balance(asm):
        raise ModelError(_non_smooth_message(asm))
    if asm.n_state != 2 * asm.n_free:
        raise ModelError(
            "harmonic-balance continuation needs a model without internal element states "
            "(fractional dampers): use harmonic_balance point by point or shooting"
        )
    nf = asm.n_free
    cache = {}

    def accel(t, X, V, lam):
        a = asm if asm_for is None else asm_for(lam)
        key = id(a)
        if key not in cache or cache[key][0].shape[0] != t.size:
            cache.clear()
            cache[key] = (np.zeros((t.size, a.n_state)), np.zeros((t.size, a.n_state)), a.work())
        ys, out, work = cache[key]
        ys[:, :nf] = X
        ys[:, nf : 2 * nf] = V
        _accelerations(t, ys, a.ip, a.fp, work, out)
        return out[:, nf : 2 * nf].copy()

    return accel


def _hysteretic_kernel_accelerations(asm: AssembledModel, asm_for=None):
    nf = asm.n_free
    cache = {}

    def accel(t, X, V, lam):
        a = asm if asm_for is None else asm_for(lam)
        key = id(a)
        if key not in cache or cache[key][0].shape[0] != t.size:
            cache.clear()
            # the kernel's work regions: node φ, φ̇, φ̈, T (4·nn), then element T, δ, δ̇, aux (solvers/kernel.py)
            nn, ne = int(a.ip[L.H_NNODE]), int(a.ip[L.H_NELEM])
            cache[key] = (
                np.zeros((t.size, a.n_state)),
                np.zeros((t.size, a.n_state)),
                a.work(),
                _jenkins_records(a),
                4 * nn + ne,
                4 * nn + 3 * ne,
            )
        ys, out, work, (jel, jso, jkj), o_ed, o_aux = cache[key]
        ys[:, :nf] = X
        ys[:, nf : 2 * nf] = V
        e_out = np.empty((t.size, jel.size))
        _hysteretic_accelerations(t, ys, a.ip, a.fp, work, jel, jso, jkj, o_ed, o_aux, out, e_out)
        return out[:, nf : 2 * nf].copy()

    return accel


def _non_smooth_message(asm: AssembledModel) -> str:
    """Which elements keep harmonic balance off, by name and class, and what to use instead."""
    kinds = {e.name: type(e).__name__ for e in asm.model.elements}
    off = asm.ip[L.H_ELEM_OFF]
    bad = []
    for e in range(int(asm.ip[L.H_NELEM])):
        typ = int(asm.ip[off + L.ELEM_ISTRIDE * e])
        if typ not in SMOOTH_TYPES:
            name = asm.element_names[e]
            bad.append(f"{name} ({kinds.get(name, typ)})")
    return (
        "harmonic balance needs a smooth model; not supported: "
        + ", ".join(bad)
        + " — friction (stick–slip), rigid contacts and centrifugal pendulums need shooting "
        "(time integration of the period)"
    )
