"""95 % intervals of fitted parameters that an engineer can quote.

Wald intervals x ± t·σ come from the Gauss–Newton covariance s²·(JᵀJ)⁻¹ over the parameters that are
free (not at a bound), with s² = max(1, χ²/dof): a fit worse than the noise widens the interval, a
noise estimate too large never narrows it. A parameter at a bound, or in a direction the data cannot
see (a singular value below 1e-9 of the largest), has no Wald interval; for those the interval is
the profile likelihood's: the values of the parameter at which the cost, re-minimised over all the
others, rises by 3.84·s² (χ²₁ at 95 %), searched outwards and bisected, clipped at the bounds.
"""

from __future__ import annotations

import math

import numpy as np

from .fitting import fit_multistart

Z95 = 1.959963984540054
CHI2_1_95 = 3.841458820694124


def _at_bound(x, lo, hi) -> bool:
    span = hi - lo
    return x <= lo + 1e-6 * span or x >= hi - 1e-6 * span


def wald(residuals, values: dict, bounds: dict, *, dof_lost: int = 0) -> tuple[dict, float, float]:
    """({key: σ or inf}, Σr², s²) at `values`; σ is inf at a bound or in an unseen direction."""
    names = list(bounds)
    x = np.array([values[k] for k in names])
    r0 = residuals(values)
    chi2 = float(r0 @ r0)
    dof = max(1, r0.size - len(names) - dof_lost)
    s2 = max(1.0, chi2 / dof)
    free = [i for i, k in enumerate(names) if not _at_bound(x[i], *bounds[k])]
    se = {k: math.inf for k in names}
    if not free:
        return se, chi2, s2
    cols = []
    for i in free:
        lo, hi = bounds[names[i]]
        h = 1e-5 * (hi - lo)
        xi = dict(values)
        xi[names[i]] = x[i] + h if x[i] + h <= hi else x[i] - h
        cols.append((residuals(xi) - r0) / (xi[names[i]] - x[i]))
    J = np.column_stack(cols)
    u, sv, vt = np.linalg.svd(J, full_matrices=False)
    if sv.size == 0 or sv[0] <= 0:
        return se, chi2, s2
    seen = sv > 1e-9 * sv[0]
    cov = s2 * (vt[seen].T / sv[seen] ** 2) @ vt[seen]
    blind = np.any(np.abs(vt[~seen]) > 1e-3, axis=0) if (~seen).any() else np.zeros(len(free), bool)
    for j, i in enumerate(free):
        se[names[i]] = math.inf if blind[j] else float(math.sqrt(max(cov[j, j], 0.0)))
    return se, chi2, s2


def profile_interval(
    residuals, values: dict, bounds: dict, key: str, *, s2: float, chi2: float, maxiter: int = 30, steps: int = 5
) -> tuple[float, float]:
    """Profile-likelihood 95 % interval of `key` (module docstring) [its unit]."""
    lo_b, hi_b = bounds[key]
    x0 = values[key]
    target = chi2 + CHI2_1_95 * s2
    others = {k: b for k, b in bounds.items() if k != key}
    start = {k: v for k, v in values.items() if k in others}

    def cost(t):
        if not others:
            r = residuals({**values, key: t})
            return float(r @ r)

        def fn(v):
            return residuals({**values, **v, key: t})

        _, c, _ = fit_multistart(fn, others, [start], maxiter=maxiter)
        return c

    def edge(direction):
        bound = hi_b if direction > 0 else lo_b
        if abs(bound - x0) <= 1e-9 * (hi_b - lo_b):
            return bound
        inside, outside = x0, None
        step = 0.02 * (hi_b - lo_b)
        t = x0
        while outside is None:
            t = x0 + direction * step
            if (t - bound) * direction >= 0:
                t = bound
            if cost(t) > target:
                outside = t
            else:
                inside = t
                if t == bound:
                    return bound
                step *= 3.0
        for _ in range(steps):
            mid = 0.5 * (inside + outside)
            if cost(mid) > target:
                outside = mid
            else:
                inside = mid
        return 0.5 * (inside + outside)

    return float(edge(-1)), float(edge(+1))


def interval_table(
    residuals, values: dict, bounds: dict, keys, *, units: dict, dof_lost: int = 0, profile: bool = True
) -> dict:
    """{key: {value, unit, stderr, ci95, interval}} for `keys`: Wald where it exists, else the profile
    (interval "profile", stderr = half the interval's width / 1.96) — finite numbers throughout when
    profile is True; without it a missing Wald interval is [value, value] marked "none"."""
    se, chi2, s2 = wald(residuals, values, bounds, dof_lost=dof_lost)
    out = {}
    for k in keys:
        v = float(values[k])
        if math.isfinite(se[k]):
            out[k] = dict(
                value=v, unit=units.get(k, ""), stderr=se[k], ci95=[v - Z95 * se[k], v + Z95 * se[k]], interval="wald"
            )
        elif profile:
            a, b = profile_interval(residuals, values, bounds, k, s2=s2, chi2=chi2)
            out[k] = dict(
                value=v, unit=units.get(k, ""), stderr=float(0.5 * (b - a) / Z95), ci95=[a, b], interval="profile"
            )
        else:
            out[k] = dict(value=v, unit=units.get(k, ""), stderr=math.inf, ci95=[v, v], interval="none")
    return out
