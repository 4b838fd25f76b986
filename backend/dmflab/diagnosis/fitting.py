"""Fits of the workflow: dmflab.calibration.identify when it is there, a stand-in with the same
signature until then, and multi-start over the shape parameters (knee, clearance, Stribeck speed,
fractional order) whose least-squares cost is not convex."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Identification:
    """Stand-in for dmflab.calibration's result (values, stderr, ci95, correlation, cost, nfev)."""

    values: dict
    stderr: dict
    ci95: dict
    correlation: np.ndarray
    cost: float
    nfev: int

    def as_dict(self):
        return dict(values=self.values, stderr=self.stderr, ci95=self.ci95, correlation=self.correlation.tolist(),
                    cost=self.cost, nfev=self.nfev)


def _fallback_identify(residuals, bounds, x0=None, global_search=None, maxiter=200, executor=None, progress=None,
                       cancel=None, seed=0):
    """scipy least_squares (trf, bounded, scaled by the bound widths); covariance from the Jacobian
    scaled by the reduced χ² of the fit."""
    from scipy.optimize import least_squares

    names = list(bounds)
    lo = np.array([bounds[n][0] for n in names], float)
    hi = np.array([bounds[n][1] for n in names], float)
    x = np.array([(x0 or {}).get(n, 0.5 * (lo[i] + hi[i])) for i, n in enumerate(names)], float)
    x = np.clip(x, lo + 1e-12 * (hi - lo), hi - 1e-12 * (hi - lo))
    scale = np.where(np.isfinite(hi - lo), hi - lo, np.maximum(1.0, np.abs(x)))

    def fun(v):
        if cancel is not None and cancel():
            from ..errors import Cancelled
            raise Cancelled("identification cancelled")
        return residuals(dict(zip(names, v.tolist())))

    r = least_squares(fun, x, bounds=(lo, hi), x_scale=scale, method="trf", max_nfev=maxiter * (len(names) + 1),
                      xtol=1e-10, ftol=1e-10, gtol=1e-10)
    J = r.jac
    m, p = J.shape
    s2 = float(2 * r.cost / max(1, m - p))
    try:
        cov = np.linalg.pinv(J.T @ J) * s2
    except np.linalg.LinAlgError:
        cov = np.full((p, p), np.nan)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    values = dict(zip(names, r.x.tolist()))
    stderr = dict(zip(names, sd.tolist()))
    ci = {n: (values[n] - 1.96 * stderr[n], values[n] + 1.96 * stderr[n]) for n in names}
    return Identification(values=values, stderr=stderr, ci95=ci, correlation=corr, cost=float(r.cost), nfev=int(r.nfev))


def get_identify():
    """(identify, source): the calibration package's function, or the stand-in."""
    try:
        from ..calibration import identify  # type: ignore[attr-defined]
        return identify, "dmflab.calibration.identify"
    except ImportError:
        return _fallback_identify, "dmflab.diagnosis.fitting (stand-in for dmflab.calibration.identify)"


def fit_multistart(residuals, bounds: dict, starts: list[dict], *, maxiter: int = 100, seed: int = 0, cancel=None):
    """Best of one identification per start [the cost is recomputed here as Σ r², whatever the
    identify's own convention]. Returns (identification, Σ r², identify source)."""
    identify, source = get_identify()
    best, best_c = None, math.inf
    seen = set()
    for x0 in starts:
        key = tuple(sorted((k, round(v, 12)) for k, v in x0.items()))
        if key in seen:
            continue
        seen.add(key)
        x0c = {n: float(np.clip(x0.get(n, 0.5 * (lo + hi)), lo, hi)) for n, (lo, hi) in bounds.items()}
        kw = dict(x0=x0c, global_search=None, maxiter=maxiter, seed=seed)
        if cancel is not None:
            kw["cancel"] = cancel
        ident = identify(residuals, bounds=bounds, **kw)
        c = float(np.sum(residuals(dict(ident.values)) ** 2))
        if c < best_c:
            best, best_c = ident, c
    return best, best_c, source
