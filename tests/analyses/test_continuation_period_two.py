"""Period-2 branches followed from period-doubling points (continuation.switch_branch) on the parametrically
excited Duffing oscillator ẍ + c·ẋ + (δ + ε·cos ωt)·x + γ·x³ = 0.

x ≡ 0 loses stability at the edges of the principal tongue (period doublings, located by Hill's method
on the period-1 branch); there the period-2 responses x ≈ a·cos(ωt/2 + β) branch off. Single-harmonic
balance at Ω = ω/2 gives (the determinant of the 2×2 balance of cos Ωt and sin Ωt)
    a² = 4/(3γ)·(Ω² − δ ± sqrt(ε²/4 − c²·Ω²)),
the + branch (stable, from the lower edge for a hardening γ > 0) and the − branch (unstable, from
the upper edge). The stable branch is also checked against a scipy integration."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dmflab.analyses.continuation import continue_branch, switch_branch
from dmflab.analyses.harmonic_balance import AFTSystem

D, EPS, CD, G = 1.0, 0.2, 0.01, 1.0
H1 = 4            # period-1 harmonics (of ω)
H2 = 2 * H1       # period-2 harmonics (of ω/2): the same frequencies and the subharmonic ones


def _accel(t, X, V, lam):
    return -(D + EPS * np.cos(lam * t))[:, None] * X - G * X ** 3 - CD * V


def _closed_form(w, sign):
    om = w / 2
    return math.sqrt(4 / (3 * G) * (om ** 2 - D + sign * math.sqrt(EPS ** 2 / 4 - (CD * om) ** 2)))


def _ivp_subharmonic(w, y0, t_end=600.0):
    """ω/2 amplitude of a scipy DOP853 integration over its last 10 periods 4π/ω, from y0."""
    f = lambda t, y: [y[1], -(D + EPS * math.cos(w * t)) * y[0] - G * y[0] ** 3 - CD * y[1]]   # noqa: E731
    sol = solve_ivp(f, (0, t_end), y0, rtol=1e-9, atol=1e-11, method="DOP853", dense_output=True)
    T2 = 4 * math.pi / w
    t = np.linspace(t_end - 10 * T2, t_end, 8001)
    x = sol.sol(t)[0]
    a = 2 * np.trapezoid(x * np.cos(w / 2 * t), t) / (t[-1] - t[0])
    b = 2 * np.trapezoid(x * np.sin(w / 2 * t), t) / (t[-1] - t[0])
    return math.hypot(a, b)


@pytest.fixture(scope="module")
def branches():
    s1 = AFTSystem(_accel, [1.0], H1)
    m1 = 2 * H1 + 1

    def stab1(u, w, Ju):
        _, mu = s1.hill(u, w, w)
        return bool(np.max(np.abs(mu)) < 1 + 1e-9), mu

    trivial = continue_branch(lambda u, w: s1.residual(u, w, w), np.zeros(m1), 1.6,
                              jacobian=lambda u, w: (s1.jacobian(u, w, w), np.zeros(m1)), lam_range=(1.6, 2.4),
                              step=0.02, step_max=0.02, stability=stab1, max_points=200)
    s2 = AFTSystem(_accel, [1.0], H2)

    def r2(u, w):
        return s2.residual(u, w / 2, w)

    def j2(u, w):
        h = 1e-7 * w
        return s2.jacobian(u, w / 2, w), (r2(u, w + h) - r2(u, w)) / h

    def stab2(u, w, Ju):
        _, mu = s2.hill(u, w / 2, w)
        return bool(np.max(np.abs(mu)) < 1 + 1e-9), mu

    out = []
    for pd in trivial.bifurcations:
        out.append(switch_branch(r2, np.zeros(2 * H2 + 1), pd.lam, jacobian=j2, offset=0.02, lam_range=(1.6, 2.3),
                                 step=0.02, step_max=0.05, max_points=100, stability=stab2))
    return trivial, out


def test_period_two_branches_leave_the_doublings(branches):
    trivial, (lower, upper) = branches
    assert [b.kind for b in trivial.bifurcations] == ["period_doubling", "period_doubling"]
    for br, pd in zip((lower, upper), trivial.bifurcations):
        assert br.stop_reason == "lam_range" and br.lam[-1] == pytest.approx(2.3)
        assert br.lam[0] == pytest.approx(pd.lam, abs=2e-3)          # starts next to its doubling
        a = np.hypot(br.u[:, 1], br.u[:, 2])                         # the ω/2 component
        assert a[-1] > 0.4
    assert all(lower.stable) and not any(upper.stable[1:])


def test_amplitudes_against_the_closed_form_and_integration(branches):
    """Single-harmonic closed form: within 2 % (the 3Ω harmonic and the ε-coupled ones it leaves out
    carry ~1 % here); the stable branch against a scipy integration near ω = 2.2: 1e-4."""
    _, (lower, upper) = branches
    for br, sign, tol in ((lower, +1, 0.005), (upper, -1, 0.02)):
        a = np.hypot(br.u[:, 1], br.u[:, 2])
        assert a[-1] == pytest.approx(_closed_form(2.3, sign), rel=tol)
    a_low = np.hypot(lower.u[:, 1], lower.u[:, 2])
    assert np.all(np.diff(lower.lam) > 0)
    # the point nearest ω = 2.2: integrated from the HB state at t = 0 the ODE stays on that orbit
    # (HB truncation ~1e-6 at H2 = 8 here, integration 1e-9): equal over 30 subharmonic periods to 1e-5
    i = int(np.argmin(np.abs(lower.lam - 2.2)))
    w = float(lower.lam[i])
    C = lower.u[i]
    k = np.arange(1, H2 + 1)
    y0 = [C[0] + np.sum(C[1::2]), float(np.sum(C[2::2] * k * w / 2))]
    assert max(abs(y0[0]), abs(y0[1])) > 0.3
    assert a_low[i] == pytest.approx(_ivp_subharmonic(w, y0, t_end=30 * 4 * math.pi / w), rel=1e-5)
