"""Pseudo-arclength continuation of the solutions of R(u, λ) = 0 (generic; no harmonic balance in here).

A branch of solutions x(s) = (u(s), λ(s)) of n equations in n + 1 unknowns is followed by arclength s
(Keller's pseudo-arclength method; Seydel, *Practical Bifurcation and Stability Analysis*, 3rd ed.,
2010, §4.4–4.6; Allgower & Georg, *Introduction to Numerical Continuation Methods*, 1990, ch. 2):

    tangent     [R_u  R_λ; t_oldᵀ] t = [0; 1],  t ← t/‖t‖ (oriented so that t·t_old > 0)
    predictor   x_p = x_i + h·t
    corrector   Newton on  R(u, λ) = 0,  tᵀ(x − x_p) = 0      (bordered (n+1)×(n+1) system)
    step        h ← h·clip(n_opt/n_iter, ½, 2), halved when the corrector fails, within [h_min, h_max]

All of it is done in scaled variables ũ = u/u_scale, λ̃ = λ/lam_scale so that the arclength weighs
the state and the parameter comparably. A fold (turning point, saddle-node) lies where the tangent's
λ-component changes sign: between two such points it is located by the secant method on the
predictor length from the earlier point, each trial corrected onto the branch. A turning point is
passed, not stopped at — the arclength constraint stays regular there where R_u is singular.

Stability is optional: `stability(u, lam, R_u)` returns (stable, multipliers), the Floquet
multipliers μ of the periodic solution (or, for an equilibrium, e^{λ_i·1}); a change of the stable
flag between neighbours is classified by the multiplier that crossed the unit circle: μ ≈ +1 fold /
branch point, μ ≈ −1 period doubling, a complex pair Neimark–Sacker (Seydel 2010, §7.4).

`residual(u, lam) -> R^n` with n = len(u); `jacobian(u, lam) -> (R_u [n×n], R_λ [n])`, by forward
differences when not given. Cancel: `cancel()` is polled once per point and raises
dmflab.Cancelled; `progress(fraction, message)` is called once per point.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import Cancelled, ParameterError


@dataclass(frozen=True)
class BranchPoint:
    """One solution on a branch: state u [problem units], parameter lam, corrector iterations, and —
    when a stability function was given — the stable flag and the Floquet multipliers [-]."""
    u: np.ndarray
    lam: float
    tangent_lam: float          # λ-component of the unit tangent in scaled variables (sign flips at folds)
    iterations: int
    stable: bool | None = None
    multipliers: np.ndarray | None = None


@dataclass(frozen=True)
class SpecialPoint:
    """A located fold (kind "fold") or a stability change between points `index` and `index + 1`
    (kind "fold", "branch_point", "period_doubling", "neimark_sacker" or "stability_change")."""
    kind: str
    u: np.ndarray
    lam: float
    index: int


@dataclass(frozen=True)
class Branch:
    """A continued branch: its points in arclength order, the folds (turning points in λ, located),
    the bifurcations (stability changes, between two points), and why the continuation stopped
    ("lam_range", "max_points", "step_min", "corrector")."""
    points: tuple[BranchPoint, ...]
    folds: tuple[SpecialPoint, ...]
    bifurcations: tuple[SpecialPoint, ...] = field(default=())
    stop_reason: str = ""

    @property
    def lam(self) -> np.ndarray:
        return np.array([p.lam for p in self.points])

    @property
    def u(self) -> np.ndarray:
        return np.array([p.u for p in self.points])

    @property
    def stable(self) -> np.ndarray:
        return np.array([p.stable for p in self.points])


def _fd_jacobian(residual, u, lam, r0):
    n = u.size
    Ju = np.empty((n, n))
    for j in range(n):
        h = 1e-7 * max(1.0, abs(u[j]))
        up = u.copy()
        up[j] += h
        Ju[:, j] = (residual(up, lam) - r0) / h
    hl = 1e-7 * max(1.0, abs(lam))
    Jl = (residual(u, lam + hl) - r0) / hl
    return Ju, Jl


def classify_crossing(mu_before: np.ndarray, mu_after: np.ndarray) -> str:
    """Kind of bifurcation between two sets of Floquet multipliers of which one side is stable:
    the multiplier of the unstable side farthest outside the unit circle tells how it left —
    real near +1: "fold" (or a branch point), real near −1: "period_doubling", complex:
    "neimark_sacker" (Seydel 2010, §7.4)."""
    side = mu_after if np.max(np.abs(mu_after)) > np.max(np.abs(mu_before)) else mu_before
    m = side[int(np.argmax(np.abs(side)))]
    if abs(m.imag) > 1e-3 * max(1.0, abs(m)):
        return "neimark_sacker"
    return "period_doubling" if m.real < 0 else "fold"


def continue_branch(residual: Callable[[np.ndarray, float], np.ndarray], u0, lam0: float, *,
                    jacobian: Callable | None = None, step: float = 0.05, step_min: float = 1e-6,
                    step_max: float = 0.5, lam_range: tuple[float, float] = (-math.inf, math.inf),
                    max_points: int = 200, direction: int = 1, u_scale=1.0, lam_scale: float = 1.0,
                    tol: float = 1e-9, max_iter: int = 12, n_opt: int = 4,
                    stability: Callable | None = None, progress: Callable | None = None,
                    cancel: Callable | None = None, locate_folds: bool = True,
                    u_norm: Callable[[np.ndarray], float] | None = None) -> Branch:
    """Follow the solution branch of residual(u, λ) = 0 from (u0, lam0) by pseudo-arclength continuation
    (see the module docstring for the equations and sources).

    u0: a guess of the first solution (corrected at fixed λ = lam0). direction: +1 / −1, the sign of
    the first step's dλ. step, step_min, step_max: arclength steps in the scaled variables
    ũ = u/u_scale, λ̃ = λ/lam_scale. tol: Newton convergence on max|R| (problem units) together with a
    scaled update below √tol. lam_range: (a, b); the branch ends where it leaves [a, b] (the end point is
    corrected onto the boundary). max_points: the most points stored (including the first).
    u_norm: when given, the state scale grows with the branch: u_scale·max(1, u_norm(u)/u_norm(u0))
    over the points so far (a branch that starts at a weak response and climbs a resonance would
    otherwise crawl in steps sized for the start)."""
    u0 = np.asarray(u0, float).reshape(-1)
    n = u0.size
    a, b = float(lam_range[0]), float(lam_range[1])
    if not a < b:
        raise ParameterError("lam_range", "must be (a, b) with a < b", lam_range)
    if not a <= float(lam0) <= b:
        raise ParameterError("lam0", f"must lie in lam_range [{a:g}, {b:g}]", lam0)
    if not (step_min > 0 and step_min <= step <= step_max):
        raise ParameterError("step", "must satisfy 0 < step_min ≤ step ≤ step_max", (step_min, step, step_max))
    if direction not in (1, -1):
        raise ParameterError("direction", "must be +1 or −1", direction)
    if int(max_points) < 2:
        raise ParameterError("max_points", "must be ≥ 2", max_points)
    us = np.broadcast_to(np.asarray(u_scale, float), (n,)).copy()
    if np.any(~np.isfinite(us)) or np.any(us <= 0) or not lam_scale > 0:
        raise ParameterError("u_scale", "scales must be finite and > 0", u_scale)
    ls = float(lam_scale)

    def jac(u, lam, r):
        if jacobian is not None:
            Ju, Jl = jacobian(u, lam)
            return np.asarray(Ju, float), np.asarray(Jl, float).reshape(-1)
        return _fd_jacobian(residual, u, lam, r)

    def newton_fixed(u, lam):
        """Newton on R(u, λ) = 0 at fixed λ: the start and the end points."""
        for it in range(1, 4 * max_iter + 1):
            r = residual(u, lam)
            Ju, _ = jac(u, lam, r)
            du = np.linalg.lstsq(Ju, -r, rcond=None)[0]
            u = u + du
            if np.max(np.abs(residual(u, lam))) < tol and np.max(np.abs(du / us)) < math.sqrt(tol):
                return u, it, True
        return u, it, False

    def tangent(Ju, Jl, t_old):
        # scaled Jacobian: R_ũ = R_u·diag(us), R_λ̃ = R_λ·ls
        A = np.empty((n + 1, n + 1))
        A[:n, :n] = Ju * us[None, :]
        A[:n, n] = Jl * ls
        A[n] = t_old
        rhs = np.zeros(n + 1)
        rhs[n] = 1.0
        t = np.linalg.solve(A, rhs)
        t /= np.linalg.norm(t)
        return t if t @ t_old >= 0 else -t

    def correct(x_pred, t):
        """Newton on the bordered system; x in scaled variables. Returns (x, iterations, ok, Ju, Jl)."""
        x = x_pred.copy()
        for it in range(1, max_iter + 1):
            u, lam = x[:n] * us, x[n] * ls
            r = residual(u, lam)
            if not np.all(np.isfinite(r)):
                return x, it, False, None, None
            Ju, Jl = jac(u, lam, r)
            A = np.empty((n + 1, n + 1))
            A[:n, :n] = Ju * us[None, :]
            A[:n, n] = Jl * ls
            A[n] = t
            g = np.concatenate([r, [t @ (x - x_pred)]])
            try:
                dx = np.linalg.solve(A, -g)
            except np.linalg.LinAlgError:
                return x, it, False, None, None
            x = x + dx
            if np.max(np.abs(dx)) < math.sqrt(tol):
                u, lam = x[:n] * us, x[n] * ls
                r = residual(u, lam)
                if np.max(np.abs(r)) < tol:
                    Ju, Jl = jac(u, lam, r)
                    return x, it, True, Ju, Jl
            if np.max(np.abs(dx)) > 10 * max(step_max, 1.0):
                return x, it, False, None, None
        return x, max_iter, False, None, None

    def point(x, t, iters, Ju):
        u, lam = x[:n] * us, x[n] * ls
        if stability is None:
            return BranchPoint(u=u, lam=lam, tangent_lam=float(t[n]), iterations=iters)
        st, mu = stability(u, lam, Ju)
        return BranchPoint(u=u, lam=lam, tangent_lam=float(t[n]), iterations=iters, stable=bool(st),
                           multipliers=np.asarray(mu))

    u_start, it0, ok = newton_fixed(u0.copy(), float(lam0))
    if not ok:
        from ..errors import SimulationError
        raise SimulationError(f"continuation: the first point at λ = {lam0:g} did not converge")
    r = residual(u_start, float(lam0))
    Ju, Jl = jac(u_start, float(lam0), r)
    seed = np.zeros(n + 1)
    seed[n] = float(direction)
    t = tangent(Ju, Jl, seed)
    x = np.concatenate([u_start / us, [float(lam0) / ls]])
    points = [point(x, t, it0, Ju)]
    norm0 = u_norm(u_start) if u_norm is not None else 0.0
    grow = 1.0
    tangents = [t]
    folds: list[SpecialPoint] = []
    bif: list[SpecialPoint] = []
    h = float(step)
    stop = "max_points"
    while len(points) < max_points:
        if cancel is not None and cancel():
            raise Cancelled("continuation cancelled")
        while True:
            x_new, iters, ok, Ju, Jl = correct(x + h * t, t)
            if ok and np.linalg.norm(x_new - x) < 3 * h + 1e-12:
                break
            h *= 0.5
            if h < step_min:
                stop = "step_min"
                break
        if stop == "step_min":
            break
        t_new = tangent(Ju, Jl, t)
        lam_new = x_new[n] * ls
        if not a <= lam_new <= b:
            # the end of the range: correct onto the boundary at fixed λ from the linear interpolation
            edge = b if lam_new > b else a
            f = (edge - x[n] * ls) / (lam_new - x[n] * ls)
            u_guess = (x[:n] + f * (x_new[:n] - x[:n])) * us
            u_e, it_e, ok_e = newton_fixed(u_guess, edge)
            if ok_e:
                r = residual(u_e, edge)
                Ju_e, Jl_e = jac(u_e, edge, r)
                x_e = np.concatenate([u_e / us, [edge / ls]])
                t_e = tangent(Ju_e, Jl_e, t)
                points.append(point(x_e, t_e, it_e, Ju_e))
                tangents.append(t_e)
            stop = "lam_range"
            break
        if np.sign(t_new[n]) != np.sign(t[n]) and t[n] != 0 and locate_folds:
            fp = _locate_fold(x, t, h, correct, tangent, n)
            if fp is not None:
                folds.append(SpecialPoint(kind="fold", u=fp[:n] * us, lam=float(fp[n] * ls),
                                          index=len(points) - 1))
        new_point = point(x_new, t_new, iters, Ju)
        if stability is not None and new_point.stable != points[-1].stable:
            bif.append(_locate_stability_change(x, t, h, correct, stability, points[-1], new_point, us, ls, n,
                                                len(points) - 1))
        points.append(new_point)
        tangents.append(t_new)
        x, t = x_new, t_new
        if u_norm is not None and norm0 > 0:
            g = max(grow, u_norm(x[:n] * us) / norm0)
            if g > 1.5 * grow:
                # new scaled coordinates ũ' = ũ·(old/new); the tangent follows, renormalised
                f = grow / g
                x[:n] *= f
                t = t.copy()
                t[:n] *= f
                t /= np.linalg.norm(t)
                us = us / f
                grow = g
        h = min(step_max, max(step_min, h * min(2.0, max(0.5, n_opt / max(iters, 1)))))
        if progress is not None:
            progress(len(points) / max_points, f"point {len(points)} at λ = {x[n] * ls:.6g}")
    return Branch(points=tuple(points), folds=tuple(folds), bifurcations=tuple(bif), stop_reason=stop)


def _locate_stability_change(x, t, h, correct, stability, p, q, us, ls, n, index, max_iter: int = 10):
    """The point between p (at x, tangent t) and q (predictor length h) where the largest Floquet
    multiplier crosses the unit circle: regula falsi on g(s) = log max|μ| of the corrected point at
    predictor length s (zero at the crossing); when a trial fails to converge, the interpolation of g
    between p and q is kept."""
    def g_of(mu):
        return math.log(max(float(np.max(np.abs(mu))), 1e-300))
    g0, g1 = g_of(p.multipliers), g_of(q.multipliers)
    f = 0.5 if g0 == g1 else min(1.0, max(0.0, g0 / (g0 - g1)))
    best_u, best_lam = p.u + f * (q.u - p.u), p.lam + f * (q.lam - p.lam)
    mu_side = (p.multipliers, q.multipliers)
    lo, glo, hi, ghi = 0.0, g0, h, g1
    for _ in range(max_iter):
        sm = hi - ghi * (hi - lo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        if not lo < sm < hi:
            sm = 0.5 * (lo + hi)
        xs, _, ok, Ju, _ = correct(x + sm * t, t)
        if not ok:
            break
        u_s, lam_s = xs[:n] * us, float(xs[n] * ls)
        _, mu = stability(u_s, lam_s, Ju)
        gs = g_of(mu)
        best_u, best_lam = u_s, lam_s
        if abs(gs) < 1e-9:
            break
        if np.sign(gs) == np.sign(glo):
            lo, glo = sm, gs
            ghi *= 0.5
        else:
            hi, ghi = sm, gs
            glo *= 0.5
        if hi - lo < 1e-10 * max(h, 1e-12):
            break
    return SpecialPoint(kind=classify_crossing(*mu_side), u=best_u, lam=best_lam, index=index)


def _locate_fold(x, t, h, correct, tangent, n, max_iter: int = 12):
    """The fold between x (tangent t) and the next point, predictor length h: secant iteration on the
    predictor length s ∈ (0, h) for the zero of the corrected point's tangent λ-component."""
    def tl(s):
        xs, _, ok, Ju, Jl = correct(x + s * t, t)
        if not ok:
            return None, None
        ts = tangent(Ju, Jl, t)
        return ts[n], xs
    s0, f0 = 0.0, t[n]
    s1 = h
    f1, x1 = tl(s1)
    if f1 is None:
        return None
    lo, flo, hi, fhi = s0, f0, s1, f1
    best = x1
    for _ in range(max_iter):
        # regula falsi with the Illinois modification: bracketed, converges superlinearly
        s = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        fs, xs = tl(s)
        if fs is None:
            return best
        best = xs
        if abs(fs) < 1e-10:
            break
        if np.sign(fs) == np.sign(flo):
            lo, flo = s, fs
            fhi *= 0.5
        else:
            hi, fhi = s, fs
            flo *= 0.5
        if hi - lo < 1e-9 * max(h, 1e-12):
            break
    return best


def switch_branch(residual: Callable[[np.ndarray, float], np.ndarray], u_b, lam_b: float, *,
                  jacobian: Callable | None = None, offset: float, u_scale=1.0, tol: float = 1e-9,
                  max_iter: int = 30, **continue_kw) -> Branch:
    """Follow the branch that crosses the known one at a bifurcation point (u_b, lam_b): a pitchfork
    of R(u, λ) = 0, e.g. the period-2 branch at a period doubling written as a solution of the
    doubled-period equations (Seydel 2010, §5.6). The new branch leaves along the null vector v of
    R_u(u_b, λ_b) (its right singular vector of the smallest singular value): the first point solves
        R(u, λ) = 0,  vᵀ(u − u_b)/u_scale = offset
    by Newton (λ free), and the branch is continued from there away from λ_b. offset: the distance
    from the bifurcation in the scaled state along v (small, a few % of the expected amplitude).
    continue_kw go to continue_branch (lam_range, step, max_points, stability, ...)."""
    u_b = np.asarray(u_b, float).reshape(-1)
    n = u_b.size
    us = np.broadcast_to(np.asarray(u_scale, float), (n,)).copy()

    def jac(u, lam):
        if jacobian is not None:
            Ju, Jl = jacobian(u, lam)
            return np.asarray(Ju, float), np.asarray(Jl, float).reshape(-1)
        return _fd_jacobian(residual, u, lam, residual(u, lam))

    Ju, _ = jac(u_b, lam_b)
    _, sv, vt = np.linalg.svd(Ju * us[None, :])
    v = vt[-1]                       # in scaled variables
    if sv[-1] > 1e-3 * sv[0]:
        raise ParameterError("u_b", f"R_u is not singular there (smallest/largest singular value "
                                    f"{sv[-1] / sv[0]:.2g}): not a bifurcation point", lam_b)
    u = u_b + offset * v * us
    lam = float(lam_b)
    for _ in range(max_iter):
        r = residual(u, lam)
        g = np.concatenate([r, [v @ ((u - u_b) / us) - offset]])
        Ju, Jl = jac(u, lam)
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = Ju
        A[:n, n] = Jl
        A[n, :n] = v / us
        dx = np.linalg.lstsq(A, -g, rcond=None)[0]
        u, lam = u + dx[:n], lam + float(dx[n])
        if np.max(np.abs(residual(u, lam))) < tol and np.max(np.abs(dx[:n] / us)) < math.sqrt(tol):
            break
    else:
        from ..errors import SimulationError
        raise SimulationError(f"branch switching at λ = {lam_b:g} did not converge")
    direction = 1 if lam >= lam_b else -1
    lo, hi = continue_kw.pop("lam_range", (-math.inf, math.inf))
    return continue_branch(residual, u, lam, jacobian=jacobian, u_scale=us, tol=tol, direction=direction,
                           lam_range=(lo, hi), **continue_kw)
