"""Parameter identification: a global search, then local least squares, with the uncertainty of the result.

    ident = identify(residuals, bounds={"b": (0, 2), "beta": (0.05, 1.95)}, x0={"b": 0.1, "beta": 1.0})

`residuals(values: dict[str, float]) -> 1-D array` is the weighted residual vector r(x) of the data
(e.g. `objectives.relative_residuals_002`); the cost is ½·Σ r². The parameters are searched in the
unit cube z = (x − low)/(high − low), so that a stiffness in N·m/rad and an exponent share one scale.

1. Global search (global_search="de"): scipy's differential evolution (Storn & Price 1997; 002 used
   a genetic algorithm) on Σ r² over the bounds — a population of 10·n members per generation; with
   an executor the members of a generation are evaluated in parallel (its `map`).
   global_search="scan" instead evaluates `scan_points` (rounded up to a power of 2) scrambled Sobol points (and x0) in
   parallel and starts from the best — for costly residuals of one or two parameters.
2. Local refinement: trust-region reflective least squares (scipy.optimize.least_squares, method
   "trf") inside the bounds, with a forward-difference Jacobian whose columns run in parallel on the
   executor.
3. Uncertainty, from the Jacobian J = ∂r/∂x at the optimum (Gauss–Newton approximation):
       s² = Σ r² / (m − n),   Cov = s²·(JᵀJ)⁻¹,   σ_i = √Cov_ii,
       CI95_i = x_i ± t_{0.975, m−n}·σ_i,   ρ_ij = Cov_ij / (σ_i σ_j).
   This presumes residuals that are independent with equal variance after weighting, and a model
   that is locally linear in x over the interval; parameters at a bound or a singular JᵀJ give
   infinite σ (reported as None in as_dict) rather than a false precision.

`residuals` must be picklable (a module-level function, functools.partial or a dataclass instance)
when an executor of processes is passed. progress(fraction, message) is called after every
generation and every Jacobian; cancel() → True stops with dmflab.Cancelled.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, check_cancel


@dataclass(frozen=True)
class Identification:
    names: tuple[str, ...]
    values: dict  # identified values, in the units the residual function takes
    initial: dict  # start of the local refinement (global optimum or x0)
    bounds: dict  # name -> (low, high)
    stderr: dict  # name -> σ (inf where not identifiable)
    ci95: dict  # name -> (low, high)
    correlation: np.ndarray  # n × n
    cost: float  # Σ r² at the optimum
    initial_cost: float  # Σ r² at x0 (or the bounds' centre)
    residuals: np.ndarray  # r at the optimum
    nfev: int
    n_data: int
    message: str
    wall_time: float
    history: list = field(default_factory=list)  # [(stage, evaluations, best Σ r²)]

    @property
    def at_bound(self) -> tuple[str, ...]:
        out = []
        for n in self.names:
            lo, hi = self.bounds[n]
            span = hi - lo
            if min(abs(self.values[n] - lo), abs(hi - self.values[n])) < 1e-6 * span:
                out.append(n)
        return tuple(out)

    def as_dict(self) -> dict:
        def fin(v):
            return float(v) if math.isfinite(v) else None

        return dict(
            parameters=[
                dict(
                    name=n,
                    value=self.values[n],
                    initial=self.initial[n],
                    low=self.bounds[n][0],
                    high=self.bounds[n][1],
                    stderr=fin(self.stderr[n]),
                    ci95=[fin(self.ci95[n][0]), fin(self.ci95[n][1])],
                    at_bound=n in self.at_bound,
                )
                for n in self.names
            ],
            correlation=[[fin(c) for c in row] for row in self.correlation],
            cost=self.cost,
            initial_cost=self.initial_cost,
            nfev=self.nfev,
            n_data=self.n_data,
            message=self.message,
            wall_time_s=self.wall_time,
            history=[dict(stage=s, evaluations=e, cost=c) for s, e, c in self.history],
        )


class _Scaled:
    """r(z) on the unit cube, picklable for process executors."""

    def __init__(self, residuals, names, lo, hi):
        self.residuals, self.names, self.lo, self.hi = residuals, names, lo, hi

    def values(self, z) -> dict:
        x = self.lo + np.clip(z, 0.0, 1.0) * (self.hi - self.lo)
        return {n: float(v) for n, v in zip(self.names, x)}

    def __call__(self, z) -> np.ndarray:
        r = np.asarray(self.residuals(self.values(z)), dtype=float).ravel()
        return np.where(np.isfinite(r), r, 1e6)  # a failed model evaluation is a bad fit, not a crash

    def cost(self, z) -> float:
        r = self(z)
        return float(r @ r)


def _check_bounds(bounds: Mapping[str, tuple[float, float]]):
    if not bounds:
        raise ParameterError("bounds", "name at least one parameter to identify")
    names = tuple(bounds)
    lo = np.array([float(bounds[n][0]) for n in names])
    hi = np.array([float(bounds[n][1]) for n in names])
    for n, a, b in zip(names, lo, hi):
        if not (math.isfinite(a) and math.isfinite(b) and b > a):
            raise ParameterError(f"bounds.{n}", "needs finite low < high", (a, b))
    return names, lo, hi


def identify(
    residuals: Callable[[dict], np.ndarray],
    *,
    bounds: Mapping[str, tuple[float, float]],
    x0: Mapping[str, float] | None = None,
    global_search: str | None = "de",
    maxiter: int = 30,
    popsize: int = 10,
    local: bool = True,
    max_nfev: int = 200,
    executor=None,
    progress=None,
    cancel=None,
    seed: int = 0,
    diff_step: float = 1e-4,
    scan_points: int = 8,
    tol: float = 1e-10,
) -> Identification:
    """Identify the parameters in `bounds` that minimise Σ r² (see module docstring)."""
    start = time.perf_counter()
    names, lo, hi = _check_bounds(bounds)
    if global_search not in (None, "de", "scan"):
        raise ParameterError("global_search", "must be 'de' (differential evolution), 'scan' or None", global_search)
    n = len(names)
    scaled = _Scaled(residuals, names, lo, hi)
    if x0 is not None:
        unknown = set(x0) - set(names)
        if unknown:
            raise ParameterError("x0", f"names parameters not in bounds: {', '.join(sorted(unknown))}")
    z0 = np.array([(float(x0[k]) - lo[i]) / (hi[i] - lo[i]) if x0 and k in x0 else 0.5 for i, k in enumerate(names)])
    if np.any(z0 < 0) or np.any(z0 > 1):
        bad = [names[i] for i in np.flatnonzero((z0 < 0) | (z0 > 1))]
        raise ParameterError(f"x0.{bad[0]}", "must lie within its bounds", x0[bad[0]])
    history: list = []
    nfev = 0

    def stop():
        check_cancel(cancel, "identification")

    def report(frac, msg):
        if progress is not None:
            progress(float(min(1.0, frac)), msg)

    r_init = scaled(z0)
    initial_cost = float(r_init @ r_init)
    nfev += 1
    m = r_init.size
    if m < n:
        raise ParameterError("residuals", f"{m} residuals cannot identify {n} parameters")
    z_start = z0
    g_share = 0.7 if (global_search and local) else (1.0 if global_search else 0.0)
    if global_search == "de":
        from scipy.optimize import differential_evolution

        gen = [0]

        def callback(intermediate_result):  # scipy >= 1.12 passes the generation's OptimizeResult
            gen[0] += 1
            stop()
            best = float(intermediate_result.fun)
            history.append(("global", gen[0], best))
            report(
                g_share * gen[0] / maxiter,
                f"global search: generation {gen[0]} of at most {maxiter}, best Σr² {best:.4g}",
            )

        workers = (lambda f, xs: list(executor.map(f, list(xs)))) if executor is not None else 1
        res = differential_evolution(
            scaled.cost,
            [(0.0, 1.0)] * n,
            maxiter=maxiter,
            popsize=popsize,
            seed=seed,
            polish=False,
            tol=1e-6,
            init="sobol",
            x0=z0 if x0 else None,
            updating="deferred" if executor is not None else "immediate",
            workers=workers,
            callback=callback,
        )
        stop()
        nfev += int(res.nfev)
        z_start = np.clip(res.x, 0.0, 1.0)
    if global_search == "scan":
        # a space-filling scan (scrambled Sobol points and x0), evaluated in parallel: for costly
        # residuals of a few parameters whose cost is piecewise flat (003's peak-speed error δ)
        from scipy.stats import qmc

        # a power of 2 keeps the Sobol sequence balanced: scan_points is rounded up to one
        pts = qmc.Sobol(n, scramble=True, seed=seed).random_base2(int(math.ceil(math.log2(max(2, scan_points)))))
        pts = np.vstack([z0, pts])
        stop()
        costs = list(executor.map(scaled.cost, list(pts))) if executor is not None else [scaled.cost(z) for z in pts]
        nfev += len(pts)
        k = int(np.argmin(costs))
        z_start = pts[k]
        history.append(("scan", len(pts), float(costs[k])))
        report(g_share, f"scan of {len(pts)} points: best Σr² {costs[k]:.4g}")
    if local:
        from scipy.optimize import least_squares

        jac_calls = [0]

        def jac(z):
            stop()
            f0 = scaled(z)
            J = _jacobian_fd(scaled, z, f0, diff_step, executor)
            jac_calls[0] += 1
            best = float(f0 @ f0)
            history.append(("local", jac_calls[0], best))
            report(g_share + (1 - g_share) * min(1.0, jac_calls[0] / 15), f"local refinement: Σr² {best:.4g}")
            return J

        ls = least_squares(
            scaled,
            z_start,
            jac=jac,
            bounds=(0.0, 1.0),
            method="trf",
            x_scale="jac",
            max_nfev=max_nfev,
            ftol=tol,
            xtol=tol,
            gtol=tol,
        )
        z_opt = ls.x
        nfev += int(ls.nfev) + jac_calls[0] * (n + 1)
        message = str(ls.message)
    else:
        z_opt = z_start
        message = "global search only"
    r = scaled(z_opt)
    J_z = _jacobian_fd(scaled, z_opt, r, diff_step, executor)
    nfev += n + 1
    values = scaled.values(z_opt)
    span = hi - lo
    J = J_z / span  # ∂r/∂x in the residual function's units
    stderr, corr = _uncertainty(J, r, n)
    x_opt = np.array([values[k] for k in names])
    from scipy.stats import t as student_t

    dof = max(1, r.size - n)
    tq = float(student_t.ppf(0.975, dof))
    report(1.0, "identified")
    return Identification(
        names=names,
        values=values,
        initial=scaled.values(z_start),
        bounds={k: (float(a), float(b)) for k, a, b in zip(names, lo, hi)},
        stderr={k: float(s) for k, s in zip(names, stderr)},
        ci95={k: (float(x - tq * s), float(x + tq * s)) for k, x, s in zip(names, x_opt, stderr)},
        correlation=corr,
        cost=float(r @ r),
        initial_cost=initial_cost,
        residuals=r,
        nfev=nfev,
        n_data=int(r.size),
        message=message,
        wall_time=time.perf_counter() - start,
        history=history,
    )


def _jacobian_fd(fun, z, f0, diff_step, executor):
    """Forward differences on the unit cube, stepping inward at the upper bound; columns in parallel."""
    n = z.size
    pts = []
    for i in range(n):
        h = diff_step * max(1.0, abs(z[i]))
        zi = z.copy()
        zi[i] = z[i] + h if z[i] + h <= 1.0 else z[i] - h
        pts.append((zi, zi[i] - z[i]))
    vals = list(executor.map(fun, [p[0] for p in pts])) if executor is not None else [fun(p[0]) for p in pts]
    return np.column_stack([(fi - f0) / dz for (_, dz), fi in zip(pts, vals)])


def _uncertainty(J: np.ndarray, r: np.ndarray, n: int):
    """σ and correlation from the Gauss–Newton covariance s²·(JᵀJ)⁻¹ (module docstring, item 3)."""
    m = r.size
    s2 = float(r @ r) / max(1, m - n)
    try:
        u, sv, vt = np.linalg.svd(J, full_matrices=False)
        if sv.size == 0 or sv[-1] <= 1e-12 * sv[0]:
            raise np.linalg.LinAlgError("singular")
        cov = s2 * (vt.T / sv**2) @ vt
    except np.linalg.LinAlgError:
        cov = np.full((n, n), np.inf)  # not identifiable from these data: no precision claimed
    sd = np.sqrt(np.where(np.isfinite(np.diag(cov)), np.diag(cov), np.inf))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    np.fill_diagonal(corr, 1.0)
    return sd, corr
