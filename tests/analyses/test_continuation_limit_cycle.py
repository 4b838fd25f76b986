"""Free-frequency harmonic balance on the van der Pol oscillator ẍ − μ·(1 − x²)·ẋ + x = 0.

Its limit cycle for small μ (averaging; Strogatz, *Nonlinear Dynamics and Chaos*, §7.6): amplitude 2,
ω = 1 − μ²/16 + O(μ⁴), non-trivial Floquet exponent −μ + O(μ²); for μ = 1 the period is checked
against an independent time integration (scipy's solve_ivp, crossings located by events)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dmflab.analyses.frequency_response import continue_limit_cycle, limit_cycle
from dmflab.errors import ParameterError


def vdp(t, X, V, mu):
    """x'' = μ·(1 − x²)·x' − x at the samples (J = 1)."""
    return mu * (1 - X ** 2) * V - X


def _period_by_integration(mu):
    up = lambda t, y: y[0]          # noqa: E731  upward zero crossings of x
    up.direction = 1
    sol = solve_ivp(lambda t, y: [y[1], mu * (1 - y[0] ** 2) * y[1] - y[0]], (0, 80), [2.0, 0.0],
                    events=up, rtol=1e-11, atol=1e-12, method="DOP853")
    te = sol.t_events[0]
    return float(np.mean(np.diff(te[-4:])))


def test_small_mu_amplitude_frequency_and_exponent():
    mu = 0.1
    lc = limit_cycle(vdp, [1.0], omega_guess=1.1, amplitude_guess=1.5, n_harmonics=9, lam=mu)
    assert lc.amplitude() == pytest.approx(2.0, abs=2e-3)       # O(μ²) corrections
    assert lc.omega == pytest.approx(1 - mu ** 2 / 16, abs=2e-5)  # O(μ⁴) = 1e-4·(coefficient ≈ 0.02)
    assert lc.coefficients[0, 2] == 0.0 or abs(lc.coefficients[0, 2]) < 1e-12   # the phase condition
    assert lc.stable
    s = lc.exponents[np.argsort(np.abs(lc.exponents))]
    assert abs(s[0]) < 1e-8                                       # the phase-shift mode
    assert s[1].real == pytest.approx(-mu, rel=0.02)


def test_mu_one_period_equals_time_integration():
    lc = limit_cycle(vdp, [1.0], omega_guess=1.0, amplitude_guess=2.0, n_harmonics=15, lam=1.0)
    T_ivp = _period_by_integration(1.0)
    assert 2 * math.pi / lc.omega == pytest.approx(T_ivp, rel=1e-7)
    assert 2 * math.pi / lc.omega == pytest.approx(6.6632868593, rel=1e-8)   # the known period at μ = 1


def test_continuation_in_mu_keeps_the_cycle_and_its_period_grows():
    start = limit_cycle(vdp, [1.0], omega_guess=1.0, amplitude_guess=2.0, n_harmonics=15, lam=0.2)
    br = continue_limit_cycle(vdp, [1.0], start, 0.2, (0.1, 1.5), max_points=60)
    assert br.stop_reason == "lam_range" and br.lam[-1] == pytest.approx(1.5)
    T = 2 * np.pi / br.u[:, -1]
    assert np.all(np.diff(T) > 0)                     # the period lengthens with μ (relaxation)
    assert all(br.stable)
    assert T[-1] == pytest.approx(_period_by_integration(1.5), rel=1e-6)


def test_bad_guesses_are_named():
    with pytest.raises(ParameterError, match="amplitude_guess"):
        limit_cycle(vdp, [1.0], omega_guess=1.0, amplitude_guess=0.0, lam=0.1)
    with pytest.raises(ParameterError, match="omega_guess"):
        limit_cycle(vdp, [1.0], omega_guess=-1.0, amplitude_guess=1.0, lam=0.1)
