"""Bifurcation detection along a branch: period doubling from Hill's method on the damped Mathieu
equation (against monodromy matrices integrated by scipy), Neimark–Sacker and fold classification.

Damped Mathieu equation ẍ + c·ẋ + (δ + ε·cos ωt)·x = 0: x ≡ 0 is a T-periodic solution for every ω;
it loses stability in the principal parametric resonance tongue, ω² ≈ 4δ ± 2ε (first order in ε;
Nayfeh & Mook 1979, §5.2), through multipliers leaving the unit circle at −1: period doubling."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from dmflab.analyses.continuation import classify_crossing, continue_branch
from dmflab.analyses.harmonic_balance import AFTSystem

D, EPS, CD = 1.0, 0.2, 0.01


def _accel(t, X, V, lam):
    return -(D + EPS * np.cos(lam * t))[:, None] * X - CD * V


def _monodromy_excess(w):
    """max|μ| − 1 of the monodromy matrix over one period 2π/ω (independent: scipy DOP853)."""
    T = 2 * math.pi / w
    f = lambda t, y: [y[1], -(D + EPS * math.cos(w * t)) * y[0] - CD * y[1]]   # noqa: E731
    M = np.column_stack([solve_ivp(f, (0, T), e, rtol=1e-11, atol=1e-13, method="DOP853").y[:, -1]
                         for e in ([1.0, 0.0], [0.0, 1.0])])
    return float(np.max(np.abs(np.linalg.eigvals(M)))) - 1.0


def test_mathieu_tongue_edges_are_period_doublings_where_the_monodromy_says():
    sysm = AFTSystem(_accel, [1.0], 6)

    def stab(u, lam, Ju):
        _, mu = sysm.hill(u, lam, lam)
        return bool(np.max(np.abs(mu)) < 1 + 1e-9), mu

    br = continue_branch(lambda u, w: sysm.residual(u, w, w), np.zeros(13), 1.6,
                         jacobian=lambda u, w: (sysm.jacobian(u, w, w), np.zeros(13)),
                         lam_range=(1.6, 2.4), step=0.01, step_max=0.01, stability=stab, max_points=200)
    assert br.stop_reason == "lam_range"
    kinds = [b.kind for b in br.bifurcations]
    assert kinds == ["period_doubling", "period_doubling"]
    lo = brentq(_monodromy_excess, 1.7, 2.0, xtol=1e-12)
    hi = brentq(_monodromy_excess, 2.0, 2.3, xtol=1e-12)
    # the first-order tongue, for orientation (the test's numbers are the monodromy's)
    assert lo == pytest.approx(math.sqrt(4 * D - 2 * EPS), abs=5e-3)
    assert hi == pytest.approx(math.sqrt(4 * D + 2 * EPS), abs=5e-3)
    # 6 harmonics resolve the Mathieu multipliers far beyond this (ε/ω² ≈ 0.05 per harmonic)
    assert br.bifurcations[0].lam == pytest.approx(lo, rel=1e-5)
    assert br.bifurcations[1].lam == pytest.approx(hi, rel=1e-5)
    inside = (br.lam > lo + 0.01) & (br.lam < hi - 0.01)
    outside = (br.lam < lo - 0.01) | (br.lam > hi + 0.01)
    assert not any(br.stable[inside]) and all(br.stable[outside])
    # inside the tongue the critical multiplier is real and negative
    mu_mid = br.points[int(np.argmin(np.abs(br.lam - 2.0)))].multipliers
    m = mu_mid[np.argmax(np.abs(mu_mid))]
    assert m.real < -1 and abs(m.imag) < 1e-6


def test_neimark_sacker_and_fold_classification():
    """A pair μ = e^{λ ± 0.7i} leaving the unit circle at λ = 0.3 on a trivial branch: one
    Neimark–Sacker point located at 0.3; a real multiplier through +1: a fold."""
    def stab(u, lam, Ju):
        mu = np.exp(lam - 0.3 + np.array([0.7j, -0.7j]))
        return bool(lam < 0.3), mu

    br = continue_branch(lambda u, lam: np.array([u[0] - lam]), [0.0], 0.0, jacobian=lambda u, lam: (
        np.array([[1.0]]), np.array([-1.0])), lam_range=(0.0, 1.0), step=0.05, step_max=0.1, stability=stab)
    assert [b.kind for b in br.bifurcations] == ["neimark_sacker"]
    assert br.bifurcations[0].lam == pytest.approx(0.3, abs=1e-8)
    assert classify_crossing(np.array([0.9, 0.2]), np.array([1.1, 0.2])) == "fold"
    assert classify_crossing(np.array([-0.9, 0.2]), np.array([-1.1, 0.2])) == "period_doubling"
