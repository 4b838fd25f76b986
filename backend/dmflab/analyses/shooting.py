"""Shooting for periodic solutions, their Floquet multipliers and bifurcations, and shooting branches.

A periodic solution of a T-periodically forced model ẏ = f(t, y) is a fixed point of the period map
φ_T (the state after one forcing period, or after N of them for a period-N orbit):

    R(y0) = φ_NT(y0) − y0 = 0                                                       (1)

solved by Newton, (M − I)·Δy = −R, with the monodromy matrix M = ∂φ_NT/∂y0. The eigenvalues μ of M
are the Floquet multipliers; the orbit is asymptotically stable when all |μ| < 1 (Seydel, *Practical
Bifurcation and Stability Analysis*, 3rd ed., 2010, §7.1–7.4; Nayfeh & Balachandran, *Applied
Nonlinear Dynamics*, 1995, §5.4). Along a branch a multiplier leaving the unit circle at
    μ = +1   a fold (saddle-node, cyclic fold) or branch point,
    μ = −1   a period doubling (a period-2 branch is born: solve (1) over 2T from y0 + δ·v, v the
             eigenvector of μ = −1),
    μ = e^{±iθ}  a Neimark–Sacker (secondary Hopf, torus) bifurcation.
For a linear system ẏ = A·y + g(t), M = exp(A·T) and μ_i = exp(λ_i·T), λ_i the eigenvalues of A.

The monodromy matrix is built by finite differences of the flow (one integration per perturbed
column, forward or central), not from the variational equations with saltation matrices: the
project's integrator handles stick–slip and contact events inside its compiled kernel (Karnopp stick
with a continuous slip-speed reset, impacts as events), and the perturbed trajectories pass those
events the way the integrator does, so the difference quotient is the derivative of the map the
integrator actually computes. This is what most nonsmooth codes do (Leine & Nijmeijer, *Dynamics
and Bifurcations of Non-Smooth Mechanical Systems*, 2004, §7.2); its error is about
rtol/fd_step + fd_step (forward) or rtol/fd_step + fd_step² (central), so the flow is integrated at
a tight rtol (≤ 1e-9 by default).

Coordinates: the state's angles are deviations from the mean rotation (solvers/assembly.py), so they
do not grow with time and no cyclic coordinate needs removing. A stuck Karnopp friction element is
not a reduced state here — the kernel keeps its slip speed near zero by the stick term (001 eqs
16–17 in continuous form), so the stuck state is an ordinary, strongly contracting direction of M.
A body floating in a free angle held only by friction is neutral (μ = 1 exactly: every position in
the free play is a solution); Newton then takes the minimum-norm step (least squares), which is the
anchor condition "no correction along the neutral direction", and the orbit reports the neutral
multipliers it found (`neutral`).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SimulationError
from ..signals import SignalColumns
from ..solvers.assembly import AssembledModel
from ..solvers.simulate import integrate, sample_signals

#: a multiplier within this distance of the unit circle counts as on it (neutral) [-]
UNIT_TOL = 1e-3
#: a multiplier with |Im μ| below this (relative to |μ|) is real [-]
REAL_TOL = 1e-6


@dataclass(frozen=True)
class PeriodicOrbit(SignalColumns):
    """A periodic solution found by shooting: one orbit period (n_periods forcing periods), sampled.

    `y0` the state at t = 0 (phase 0 of the forcing) [SI state units]; `monodromy` M = ∂φ_NT/∂y0 at
    the converged y0 (finite differences); `multipliers` its eigenvalues sorted by |μ|, largest first;
    `residual` max_i |φ_NT(y0) − y0|_i / s_i with s_i the range of state i over the orbit (at least
    its nominal scale)."""

    period: float                 # orbit period N·T [s]
    forcing_period: float         # T [s]
    n_periods: int
    y0: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray
    converged: bool
    residual: float
    iterations: int
    periods_integrated: float     # forcing periods of simulation spent, perturbed runs included
    time: np.ndarray              # [s]
    states: np.ndarray
    state_names: tuple[str, ...]
    signals: np.ndarray
    signal_names: tuple[str, ...]
    method: str = "shooting"

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if self.multipliers.size else 0.0

    @property
    def neutral(self) -> int:
        """Number of multipliers on the unit circle within UNIT_TOL (a family of orbits, e.g. a free angle)."""
        return int(np.sum(np.abs(np.abs(self.multipliers) - 1.0) < UNIT_TOL))

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle, neutral ones (|μ| = 1 ± UNIT_TOL) allowed: a
        family of orbits along a free angle is stable in the sense of Lyapunov, not asymptotically."""
        return bool(self.spectral_radius < 1.0 + UNIT_TOL)

    def amplitude(self, name: str, harmonic: int = 1) -> float:
        """Amplitude of the signal's harmonic `harmonic` of the *forcing* frequency over the orbit
        (the orbit's samples without the repeated end point) [signal unit]."""
        return harmonic_amplitude(self.signal(name)[:-1], harmonic * self.n_periods)


def harmonic_amplitude(x: np.ndarray, k: int) -> float:
    """|X_k|·2/N of samples x over one period: the amplitude of harmonic k [unit of x]."""
    n = x.size
    if k == 0:
        return float(abs(np.mean(x)))
    return float(2.0 * abs(np.fft.rfft(x)[k]) / n)


def default_shooting_rtol(tol: float) -> float:
    """The integrator's rtol for a shooting tolerance tol: 1e-3·tol, at most 1e-9 and at least 1e-12
    (the finite-difference monodromy loses rtol/fd_step of its accuracy)."""
    return float(min(1e-9, max(1e-12, 1e-3 * tol)))


def period_map(asm: AssembledModel, period: float, y0: np.ndarray, *, rtol: float = 1e-10,
               integrator: str = "auto", n_samples: int = 0, work: np.ndarray | None = None):
    """φ_T(y0): the state after one orbit period [s] from t = 0. With n_samples > 1 also returns the
    states at n_samples equally spaced times over [0, period] (for scales and signals)."""
    if n_samples > 1:
        t_out = np.linspace(0.0, period, n_samples)
    else:
        t_out = np.array([period])
    out, y_end, _, _ = integrate(asm, np.asarray(y0, float), 0.0, period, t_out, method=integrator, rtol=rtol,
                                 work=asm.work() if work is None else work)
    return (y_end, out) if n_samples > 1 else y_end


def monodromy(asm: AssembledModel, period: float, y0: np.ndarray, *, steps: np.ndarray, f0: np.ndarray | None = None,
              rtol: float = 1e-10, integrator: str = "auto", central: bool = False, workers: int | None = None):
    """M = ∂φ_T/∂y0 by finite differences of the flow, column j perturbed by steps[j] [state units].

    Forward: M[:, j] = (φ(y0 + h_j e_j) − φ(y0))/h_j; central: (φ(y0 + h_j e_j) − φ(y0 − h_j e_j))/(2h_j).
    The columns are independent integrations; with workers > 1 they run on threads (the compiled
    integrator releases the GIL), each with its own work array."""
    y0 = np.asarray(y0, float)
    n = y0.size
    if f0 is None and not central:
        f0 = period_map(asm, period, y0, rtol=rtol, integrator=integrator)

    def column(j):
        yp = y0.copy()
        yp[j] += steps[j]
        fp = period_map(asm, period, yp, rtol=rtol, integrator=integrator)
        if not central:
            return (fp - f0) / steps[j]
        ym = y0.copy()
        ym[j] -= steps[j]
        fm = period_map(asm, period, ym, rtol=rtol, integrator=integrator)
        return (fp - fm) / (2 * steps[j])

    workers = _workers(workers, n)
    if workers > 1:
        with ThreadPoolExecutor(workers) as pool:
            cols = list(pool.map(column, range(n)))
    else:
        cols = [column(j) for j in range(n)]
    return np.column_stack(cols) if cols else np.zeros((0, 0))


def _workers(workers, n):
    if workers is None:
        workers = min(os.cpu_count() or 1, 2)
    return max(1, min(int(workers), n))


def floquet_multipliers(mono: np.ndarray) -> np.ndarray:
    """Eigenvalues of the monodromy matrix sorted by modulus, largest first [-]."""
    if mono.size == 0:
        return np.zeros(0, complex)
    mu = np.linalg.eigvals(mono)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def shoot(asm: AssembledModel, period: float, y0: np.ndarray | None = None, *, n_periods: int = 1,
          tol: float = 1e-8, max_iter: int = 20, rtol: float | None = None, integrator: str = "auto",
          samples: int = 256, fd_step: float = 1e-6, central: bool = False, workers: int | None = None,
          require: bool = False) -> PeriodicOrbit:
    """Periodic solution of `asm` under forcing of period `period` [s] by Newton shooting on eq (1).

    y0: the start guess at phase 0 (default: the model's rest state). n_periods: N of a period-N orbit.
    tol: convergence on max_i |φ(y0) − y0|_i / s_i (s_i the state's range over the orbit, at least its
    nominal scale). fd_step: finite-difference step relative to s_i. central: central differences
    (twice the integrations; use for stick–slip, where the one-sided quotient sees the kink).
    rtol: integrator tolerance (default_shooting_rtol(tol)). require: raise SimulationError when
    Newton does not converge (otherwise the orbit is returned with converged=False).
    The monodromy matrix of the returned orbit is evaluated at the converged y0."""
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise ParameterError("period", "must be a positive finite time [s]", period)
    if isinstance(n_periods, bool) or int(n_periods) != n_periods or not 1 <= n_periods <= 64:
        raise ParameterError("n_periods", "must be an integer in [1, 64]", n_periods)
    if not 1e-13 < tol < 1:
        raise ParameterError("tol", "must lie in (1e-13, 1)", tol)
    if not 1e-10 <= fd_step <= 1e-2:
        raise ParameterError("fd_step", "must lie in [1e-10, 1e-2] (relative to the state's range)", fd_step)
    n_periods = int(n_periods)
    rtol = default_shooting_rtol(tol) if rtol is None else float(rtol)
    n = asm.n_state
    T = period * n_periods
    y = asm.y0.copy() if y0 is None else np.array(y0, dtype=float)
    if y.shape != (n,):
        raise ParameterError("y0", f"must have {n} entries ({', '.join(asm.state_names)})")
    n_s = 33 * n_periods
    used = 0.0
    converged = False
    residual = math.inf
    mono = np.eye(n)
    it = 0
    f0, samp = period_map(asm, T, y, rtol=rtol, integrator=integrator, n_samples=n_s)
    used += n_periods
    for it in range(1, max_iter + 1):  # noqa: B007 (`it` reports the iterations)
        s = np.maximum(np.ptp(samp, axis=0), asm.state_scale)
        r = f0 - y
        residual = float(np.max(np.abs(r) / s)) if n else 0.0
        if residual < tol:
            converged = True
            break
        mono = monodromy(asm, T, y, steps=fd_step * s, f0=f0, rtol=rtol, integrator=integrator, central=central,
                         workers=workers)
        used += n * n_periods * (2 if central else 1)
        # minimum-norm Newton step: a neutral direction (μ = 1, a family of orbits) gets no correction
        # (the anchor condition); rcond drops the singular values of M − I that FD noise leaves there
        step = np.linalg.lstsq((mono - np.eye(n)) / s[:, None] * s[None, :], -r / s, rcond=1e-10)[0] * s
        lam = 1.0
        accepted = False
        for _ in range(8):
            y_try = y + lam * step
            try:
                f_try, samp_try = period_map(asm, T, y_try, rtol=rtol, integrator=integrator, n_samples=n_s)
                used += n_periods
                s_try = np.maximum(np.ptp(samp_try, axis=0), asm.state_scale)
                if np.max(np.abs(f_try - y_try) / s_try) < residual:
                    accepted = True
                    break
            except SimulationError:
                pass
            lam *= 0.5
        if not accepted:
            break
        y, f0, samp = y_try, f_try, samp_try
    if converged or it == 0:
        s = np.maximum(np.ptp(samp, axis=0), asm.state_scale)
        mono = monodromy(asm, T, y, steps=fd_step * s, f0=f0, rtol=rtol, integrator=integrator, central=central,
                         workers=workers)
        used += n * n_periods * (2 if central else 1)
    if require and not converged:
        raise SimulationError(f"shooting did not converge at T = {period:.6g} s: residual {residual:.2e} "
                              f"after {it} Newton iterations (tol {tol:g})")
    t_out = np.linspace(0.0, T, samples * n_periods + 1)
    out, _, _, _ = integrate(asm, y, 0.0, T, t_out, method=integrator, rtol=rtol, work=asm.work())
    used += n_periods
    sig = sample_signals(asm, t_out, out)
    return PeriodicOrbit(period=T, forcing_period=period, n_periods=n_periods, y0=y, monodromy=mono,
                         multipliers=floquet_multipliers(mono), converged=converged, residual=residual,
                         iterations=it, periods_integrated=used, time=t_out, states=out,
                         state_names=asm.state_names, signals=sig, signal_names=tuple(asm.signal_columns()))


# ------------------------------------------------------------------------------- bifurcations

def multiplier_counts(mu: np.ndarray, unit_tol: float = UNIT_TOL) -> tuple[int, int, int]:
    """(real μ > 1, real μ < −1, complex μ with |μ| > 1), each beyond unit_tol of the circle."""
    mu = np.asarray(mu, complex)
    real = np.abs(mu.imag) <= REAL_TOL * np.maximum(np.abs(mu), 1.0)
    out = np.abs(mu) > 1.0 + unit_tol
    return (int(np.sum(real & out & (mu.real > 0))), int(np.sum(real & out & (mu.real < 0))),
            int(np.sum(~real & out)))


@dataclass(frozen=True)
class Bifurcation:
    """A multiplier crossing the unit circle between branch points `index` and `index + 1`.

    kind: "fold" (real μ through +1), "period_doubling" (real μ through −1) or "neimark_sacker"
    (a complex pair through |μ| = 1); `lam` the parameter where the critical |μ| − 1 changes sign,
    by linear interpolation between the two points [parameter unit]; `multiplier` the critical
    multiplier at the nearer point."""

    kind: str
    index: int
    lam: float
    multiplier: complex


def _critical(mu: np.ndarray, kind: str) -> float:
    """The signed distance |μ| − 1 of the multiplier of `kind` nearest the circle (−inf if none)."""
    mu = np.asarray(mu, complex)
    real = np.abs(mu.imag) <= REAL_TOL * np.maximum(np.abs(mu), 1.0)
    if kind == "fold":
        sel = mu[real & (mu.real > 0)]
    elif kind == "period_doubling":
        sel = mu[real & (mu.real < 0)]
    else:
        sel = mu[~real]
    if sel.size == 0:
        return -math.inf
    d = np.abs(sel) - 1.0
    return float(d[np.argmin(np.abs(d))])


def detect_bifurcations(lams, multipliers, *, unit_tol: float = UNIT_TOL) -> list[Bifurcation]:
    """Bifurcations along a branch from its multipliers: between neighbouring points the count of
    real multipliers beyond +1, beyond −1, or of complex ones outside the unit circle changes
    (Seydel 2010, §7.4). lams: the branch parameter per point; multipliers: one array per point."""
    lams = np.asarray(lams, float)
    out = []
    counts = [multiplier_counts(m, unit_tol) for m in multipliers]
    for i in range(len(counts) - 1):
        for k, kind in enumerate(("fold", "period_doubling", "neimark_sacker")):
            if counts[i][k] != counts[i + 1][k]:
                a, b = _critical(multipliers[i], kind), _critical(multipliers[i + 1], kind)
                if math.isfinite(a) and math.isfinite(b) and a != b:
                    f = min(1.0, max(0.0, -a / (b - a)))
                else:
                    f = 0.5
                lam = float(lams[i] + f * (lams[i + 1] - lams[i]))
                near = multipliers[i] if f < 0.5 else multipliers[i + 1]
                crit = near[np.argmin(np.abs(np.abs(near) - 1.0))] if len(near) else complex("nan")
                out.append(Bifurcation(kind=kind, index=i, lam=lam, multiplier=complex(crit)))
    return out


def period_doubled_orbit(asm: AssembledModel, orbit: PeriodicOrbit, *, deltas=(0.05, 0.2, 0.5, 1.0, 2.0),
                         **kw) -> PeriodicOrbit:
    """The period-2 orbit next to a period-1 orbit at (or past) a period doubling: shooting over 2T
    from y0 ± δ·s·v, v the eigenvector of the multiplier nearest −1 (normalised to max |v_i/s_i| = 1,
    s_i the state's range) — the direction in which the doubled orbit branches off (Seydel 2010,
    §7.6.3). The doubled orbit's subharmonic grows like sqrt(λ − λ_PD) past a supercritical
    doubling, so a little past it the orbit is already far from the period-1 orbit (on the
    quadratic–cubic Duffing of the tests, 30 % past the doubling, its subharmonic is 4× the
    forced response): hence the growing δ.
    Returns the first converged orbit that is not the period-1 orbit itself (its y0 and its state
    after T differ by more than 100·tol of the range); else the last attempt (converged to the
    period-1 orbit or not converged — check `converged` and compare y0)."""
    mu, vecs = np.linalg.eig(orbit.monodromy)
    j = int(np.argmin(np.abs(mu + 1.0)))
    s = np.maximum(np.ptp(orbit.states, axis=0), asm.state_scale)
    v = vecs[:, j].real
    v = v / max(np.max(np.abs(v) / s), 1e-300)
    tol = kw.get("tol", 1e-8)
    last = None
    for delta in deltas:
        for sign in (1.0, -1.0):
            start = orbit.y0 + sign * delta * s * v
            try:
                res = shoot(asm, orbit.forcing_period, start, n_periods=2 * orbit.n_periods, **kw)
            except SimulationError:
                continue
            last = res
            if res.converged:
                half = res.states[(res.states.shape[0] - 1) // 2]
                s2 = np.maximum(np.ptp(res.states, axis=0), asm.state_scale)
                if np.max(np.abs(half - res.y0) / s2) > 100 * tol:
                    return res
    if last is None:
        raise SimulationError("period-2 shooting failed from every start")
    return last


# ------------------------------------------------------------------------------- branches

@dataclass(frozen=True)
class ShootingBranch:
    """A branch of periodic orbits continued in a parameter by shooting (pseudo-arclength,
    analyses/continuation.continue_branch). Arrays per point: `lam` [parameter unit], `y0` [state],
    `amplitude` (first forcing harmonic of `signal`) [signal unit], `stable`, `multipliers`;
    `folds` located turning points (lam, amplitude); `bifurcations` from the multipliers."""

    lam: np.ndarray
    y0: np.ndarray
    amplitude: np.ndarray
    stable: np.ndarray
    multipliers: tuple[np.ndarray, ...]
    folds: tuple[tuple[float, float], ...]
    bifurcations: tuple[Bifurcation, ...]
    signal: str
    stop_reason: str
    wall_time: float   # [s]


def shooting_branch(make_asm, period_of, y_start, lam0: float, *, lam_range, signal: str, step: float = 0.05,
                    step_max: float = 0.3, max_points: int = 200, tol: float = 1e-7, rtol: float | None = None,
                    fd_step: float = 1e-6, integrator: str = "auto", direction: int = 1, lam_scale: float | None = None,
                    workers: int | None = None, n_periods: int = 1, progress=None, cancel=None) -> ShootingBranch:
    """Continue the periodic orbit of the models make_asm(λ) (forcing period period_of(λ) [s]) from
    y_start at λ = lam0 through lam_range, by pseudo-arclength on R(y0, λ) = (φ_T(y0; λ) − y0)/s
    with R_y = (M − I)/s from the finite-difference monodromy and R_λ by a difference in λ.
    s: the state scales of the first orbit. Stability and bifurcations from the multipliers of M.
    n_periods: follow period-N orbits (the map over N forcing periods; e.g. a period-2 branch from
    period_doubled_orbit's y0). `amplitude` is the first forcing harmonic either way."""
    import time as _time

    from .continuation import continue_branch

    t_start = _time.perf_counter()
    rtol = default_shooting_rtol(tol) if rtol is None else rtol
    asm0 = make_asm(lam0)
    N = int(n_periods)
    first = shoot(asm0, period_of(lam0), y_start, tol=tol, rtol=rtol, fd_step=fd_step, integrator=integrator,
                  workers=workers, require=True, n_periods=N)
    s = np.maximum(np.ptp(first.states, axis=0), asm0.state_scale)
    n = asm0.n_state
    cache: dict = {}

    def asm_at(lam):
        key = float(lam)
        if key not in cache:
            if len(cache) > 8:
                cache.clear()
            cache[key] = make_asm(key)
        return cache[key]

    def residual(u, lam):
        y = u * s
        try:
            return (period_map(asm_at(lam), N * period_of(lam), y, rtol=rtol, integrator=integrator) - y) / s
        except SimulationError:
            return np.full(n, np.nan)

    last_mono = {}

    def jacobian(u, lam):
        y = u * s
        asm = asm_at(lam)
        T = N * period_of(lam)
        f0 = period_map(asm, T, y, rtol=rtol, integrator=integrator)
        mono = monodromy(asm, T, y, steps=fd_step * s, f0=f0, rtol=rtol, integrator=integrator, workers=workers)
        last_mono[(float(lam), u.tobytes())] = mono
        Ju = (mono - np.eye(n)) * s[None, :] / s[:, None]
        hl = 1e-6 * max(abs(lam), lam_scale or 1.0)
        fl = period_map(asm_at(lam + hl), N * period_of(lam + hl), y, rtol=rtol, integrator=integrator)
        Jl = (fl - f0) / s / hl
        return Ju, Jl

    def stability(u, lam, Ju):
        mu = floquet_multipliers(Ju * s[:, None] / s[None, :] + np.eye(n))
        return bool(np.max(np.abs(mu)) < 1.0 + UNIT_TOL), mu

    br = continue_branch(residual, first.y0 / s, lam0, jacobian=jacobian, step=step, step_max=step_max,
                         lam_range=lam_range, max_points=max_points, direction=direction, u_scale=1.0,
                         lam_scale=lam_scale or max(abs(lam0), 1e-12), tol=tol, stability=stability,
                         progress=progress, cancel=cancel)
    lams = br.lam
    ys = br.u * s[None, :]

    def amp(y, lam):
        asm = asm_at(lam)
        T = N * period_of(lam)
        t_out = np.linspace(0.0, T, 128 * N + 1)
        out, _, _, _ = integrate(asm, y, 0.0, T, t_out, method=integrator, rtol=rtol, work=asm.work())
        sig = sample_signals(asm, t_out, out)
        return harmonic_amplitude(sig[:-1, asm.signal_columns().index(signal)], N)

    amps = np.array([amp(y, lam) for y, lam in zip(ys, lams)])
    mus = tuple(p.multipliers for p in br.points)
    folds = tuple((float(f.lam), amp(f.u * s, f.lam)) for f in br.folds)
    bif = tuple(b for b in detect_bifurcations(lams, mus) if b.kind != "fold")
    return ShootingBranch(lam=lams, y0=ys, amplitude=amps, stable=br.stable.astype(bool), multipliers=mus,
                          folds=folds, bifurcations=bif, signal=signal, stop_reason=br.stop_reason,
                          wall_time=_time.perf_counter() - t_start)
