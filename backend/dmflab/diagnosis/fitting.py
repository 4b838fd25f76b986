"""Fits of the workflow: dmflab.calibration.identify, multi-started over the shape parameters (knee,
clearance, Stribeck speed, fractional order) whose least-squares cost is not convex."""

from __future__ import annotations

import math

import numpy as np

#: relative change of the cost (and step) at which a fit stops: χ² of a 16-test dataset is ~10³, so
#: 1e-8 leaves it within 1e-5 — far below the naming threshold's ~10²
FIT_TOL = 1e-8


def fit_multistart(residuals, bounds: dict, starts: list[dict], *, maxiter: int = 100, seed: int = 0, cancel=None):
    """Best of one identification per start [the cost is recomputed here as Σ r², whatever the
    identify's own convention]. Returns (identification, Σ r², identify source)."""
    from ..calibration import identify

    source = "dmflab.calibration.identify"
    best, best_c = None, math.inf
    seen = set()
    for x0 in starts:
        key = tuple(sorted((k, round(v, 12)) for k, v in x0.items()))
        if key in seen:
            continue
        seen.add(key)
        x0c = {n: float(np.clip(x0.get(n, 0.5 * (lo + hi)), lo, hi)) for n, (lo, hi) in bounds.items()}
        kw = dict(x0=x0c, global_search=None, maxiter=maxiter, seed=seed, tol=FIT_TOL)
        if cancel is not None:
            kw["cancel"] = cancel
        ident = identify(residuals, bounds=bounds, **kw)
        c = float(np.sum(residuals(dict(ident.values)) ** 2))
        if c < best_c:
            best, best_c = ident, c
    return best, best_c, source
