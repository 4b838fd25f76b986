"""Shooting and Floquet multipliers (analyses/shooting.py) against closed forms and independent solutions.

* linear damped chain: the multipliers are exp(λ_i·T), λ_i the eigenvalues of the state matrix
  (closed form, Floquet theory of a constant-coefficient system);
* hardening Duffing (base-excited): the folds of the shooting branch against the closed-form
  single-harmonic amplitude equation (Nayfeh & Mook 1979, §4.1), the branch between them unstable
  with a real multiplier beyond +1;
* quadratic–cubic Duffing forced near twice its natural frequency: the period-1 orbit loses stability
  through μ = −1 (principal parametric resonance of the quadratic term, Nayfeh & Mook 1979 §4.6);
  multipliers and the period-doubling amplitude against an independent scipy solution of the
  variational equations, and the period-2 orbit against a scipy simulation;
* a Coulomb friction oscillator with stick–slip: the shooting orbit against an independent
  solve_ivp simulation of a smoothed-free, event-based stick–slip model written here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

from dmflab.analyses.shooting import detect_bifurcations, period_doubled_orbit, shoot, shooting_branch
from dmflab.models.elements import CoulombFriction, PolynomialSpring, Spring, ViscousDamper
from dmflab.models.excitations import Harmonic, PrescribedMotion
from dmflab.models.network import Inertia, Model
from dmflab.solvers.assembly import assemble, with_motions

J, K, C = 0.01, 400.0, 0.1     # [kg·m², N·m/rad, N·m·s/rad]: 31.8 Hz, 2.5 % damping


def base_excited(f, U, *, k2=0.0, k3=0.0):
    """rotor on a polynomial spring and damper to a base driven with u = U·sin(2πft): in the twist
    z = θ − u,  J·z̈ + c·ż + k·z + k2·z² + k3·z³ = J·U·ω²·sin ωt."""
    return Model(name="base-duffing", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="rotor", inertia=J)),
                 elements=(PolynomialSpring(name="k", a="rotor", b="base", k1=K, k2=k2, k3=k3),
                           ViscousDamper(name="c", a="rotor", b="base", damping=C)),
                 motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=U, frequency=f),)),))


def test_linear_chain_multipliers_are_exp_lambda_T():
    j1, j2, k1, k2, c1, c2 = 0.02, 0.01, 900.0, 300.0, 0.3, 0.05
    f = 17.0
    m = Model(name="chain", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="a", inertia=j1),
                                      Inertia(name="b", inertia=j2)),
              elements=(Spring(name="s1", a="a", b="base", stiffness=k1), ViscousDamper(name="d1", a="a", b="base", damping=c1),
                        Spring(name="s2", a="b", b="a", stiffness=k2), ViscousDamper(name="d2", a="b", b="a", damping=c2)),
              motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=0.01, frequency=f),)),))
    asm = assemble(m)
    orbit = shoot(asm, 1 / f, tol=1e-9)
    assert orbit.converged and orbit.state_names == ("a.angle", "b.angle", "a.speed", "b.speed")
    Kmat = np.array([[k1 + k2, -k2], [-k2, k2]])
    Cmat = np.array([[c1 + c2, -c2], [-c2, c2]])
    Minv = np.diag([1 / j1, 1 / j2])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ Kmat, -Minv @ Cmat]])
    expected = np.exp(np.linalg.eigvals(A) / f)
    got = orbit.multipliers
    # pair each expected multiplier with the nearest computed one
    err = max(np.min(np.abs(got - e)) for e in expected)
    assert err < 1e-5, (got, expected)   # FD monodromy at rtol 1e-12 / step 1e-6: ~1e-6
    assert orbit.stable and orbit.neutral == 0
    # the orbit itself: the steady receptance of the chain
    w = 2 * math.pi * f
    Kb = np.array([k1 + 1j * w * c1, 0.0])
    X = np.linalg.solve(Kmat + 1j * w * Cmat - w * w * np.diag([j1, j2]), Kb * 0.01)
    assert orbit.amplitude("a.angle") == pytest.approx(abs(X[0]), rel=1e-6)
    assert orbit.amplitude("b.angle") == pytest.approx(abs(X[1]), rel=1e-6)


def _single_harmonic_folds(U, k3, f_lo, f_hi):
    """Folds of A²[(k − Jω² + ¾k3A²)² + (cω)²] = (J·U·ω²)²: where dω/dA = 0 on the curve [Hz]."""
    A = np.linspace(1e-4, 0.05, 200001)
    # for each A the equation is a quadratic in x = ω²: (J² − J²U²/A²)x² + (c² − 2J·a)x + a² = 0, a = k + ¾k3A²
    a = K + 0.75 * k3 * A**2
    qa = J**2 - (J * U)**2 / A**2
    qb = C**2 - 2 * J * a
    qc = a**2
    disc = qb**2 - 4 * qa * qc
    ok = disc >= 0
    out = []
    for sgn in (1, -1):
        x = np.where(ok, (-qb + sgn * np.sqrt(np.where(ok, disc, 0))) / (2 * qa), np.nan)
        fr = np.sqrt(np.where(x > 0, x, np.nan)) / (2 * math.pi)
        d = np.diff(fr)
        idx = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0] + 1
        out += [float(fr[i]) for i in idx if f_lo < fr[i] < f_hi]
    return sorted(out)


@pytest.fixture(scope="module")
def duffing_branch():
    U, k3 = 0.0006, 4e5
    asm0 = assemble(base_excited(25.0, U, k3=k3))
    br = shooting_branch(lambda f: with_motions(asm0, base_excited(f, U, k3=k3)), lambda f: 1 / f, None, 25.0,
                         lam_range=(25.0, 45.0), signal="k.twist", tol=1e-8, step=0.05, step_max=0.2, workers=1)
    return br, _single_harmonic_folds(U, k3, 25.0, 45.0)


def test_duffing_folds_against_single_harmonic_closed_form(duffing_branch):
    br, closed = duffing_branch
    assert br.stop_reason == "lam_range" and br.lam[-1] == pytest.approx(45.0)
    got = sorted(f for f, _ in br.folds)
    assert len(closed) == 2 and len(got) == 2, (got, closed)
    # the single-harmonic closed form neglects the 3rd harmonic (~1 % of the amplitude here): 0.1 %
    for g, e in zip(got, closed):
        assert g == pytest.approx(e, rel=1e-3)


def test_duffing_branch_unstable_exactly_between_the_folds(duffing_branch):
    br, _ = duffing_branch
    f_lo, f_hi = sorted(f for f, _ in br.folds)
    # walk the branch: stable up to the upper fold (jump-down), unstable on the middle branch until the
    # lower fold (jump-up), stable after; the middle branch has a real multiplier > 1 (saddle)
    fold_idx = [i for i in range(1, len(br.lam) - 1)
                if (br.lam[i] - br.lam[i - 1]) * (br.lam[i + 1] - br.lam[i]) < 0]
    assert len(fold_idx) == 2
    i1, i2 = fold_idx
    assert np.all(br.stable[: i1 - 1]) and np.all(br.stable[i2 + 2:])
    middle = slice(i1 + 2, i2 - 1)
    assert np.all(~br.stable[middle])
    for mu in br.multipliers[i1 + 2: i2 - 1]:
        top = mu[0]
        assert abs(top.imag) < 1e-9 and top.real > 1.0
    assert np.all((br.lam[middle] > f_lo - 1e-9) & (br.lam[middle] < f_hi + 1e-9))


# ---------------------------------------------------------------- period doubling

F_PD, K2, K3 = 64.0, 2e4, 4e5


def _scipy_orbit(U, y_guess):
    """Independent: the period-1 orbit and its monodromy from the variational equations by solve_ivp.
    State (θ, θ̇) of the rotor; base u = U sin ωt; torque T(z) + c·ż on the rotor, z = θ − u."""
    w = 2 * math.pi * F_PD
    T = 1 / F_PD

    def rhs(t, x):
        th, om = x[0], x[1]
        z = th - U * math.sin(w * t)
        zd = om - U * w * math.cos(w * t)
        kt = K + 2 * K2 * z + 3 * K3 * z * z
        acc = -(K * z + K2 * z * z + K3 * z**3 + C * zd) / J
        Phi = x[2:].reshape(2, 2)
        Amat = np.array([[0.0, 1.0], [-kt / J, -C / J]])
        return np.concatenate([[om, acc], (Amat @ Phi).ravel()])

    def flow(y):
        s = solve_ivp(rhs, (0, T), np.concatenate([y, np.eye(2).ravel()]), rtol=1e-11, atol=1e-13, method="DOP853")
        return s.y[:2, -1], s.y[2:, -1].reshape(2, 2)

    y = fsolve(lambda y: flow(y)[0] - y, y_guess, xtol=1e-13)
    return y, np.linalg.eigvals(flow(y)[1])


@pytest.fixture(scope="module")
def pd_case():
    asm0 = assemble(base_excited(F_PD, 3e-4, k2=K2, k3=K3))
    make = lambda U: with_motions(asm0, base_excited(F_PD, U, k2=K2, k3=K3))  # noqa: E731
    return asm0, make


def test_multipliers_match_variational_equations(pd_case):
    _, make = pd_case
    U = 0.002
    orbit = shoot(make(U), 1 / F_PD, tol=1e-9)
    y, mu = _scipy_orbit(U, orbit.y0)
    np.testing.assert_allclose(orbit.y0, y, rtol=0, atol=1e-8 * np.max(np.abs(y)))
    mu = mu[np.argsort(-np.abs(mu))]
    np.testing.assert_allclose(orbit.multipliers, mu, atol=1e-5)
    assert orbit.multipliers[0].real < -1.0 and not orbit.stable


@pytest.mark.slow
def test_period_doubling_located_and_period_two_orbit(pd_case):
    asm0, make = pd_case
    # independent location of μ = −1: brentq on the variational-equation multiplier
    y_guess = np.zeros(2)

    def crit(U):
        nonlocal y_guess
        y, mu = _scipy_orbit(U, y_guess)
        y_guess = y
        return float(np.min(mu.real)) + 1.0

    U_pd = brentq(crit, 4e-4, 1.5e-3, xtol=1e-9)
    # the shooting branch in the base amplitude U detects it from the multipliers
    br = shooting_branch(make, lambda U: 1 / F_PD, None, 3e-4, lam_range=(3e-4, 1.5e-3), signal="k.twist",
                         tol=1e-9, step=0.05, step_max=0.3, workers=1)
    pds = [b for b in br.bifurcations if b.kind == "period_doubling"]
    assert len(pds) == 1 and not br.folds
    # linear interpolation of |μ| − 1 between neighbouring points: within 2 % of the step there
    assert pds[0].lam == pytest.approx(U_pd, rel=2e-2)
    assert abs(pds[0].multiplier + 1) < 0.1
    # past the doubling: the period-2 orbit (stable), y(2T) = y(0) but y(T) ≠ y(0), checked by solve_ivp
    U = 1.3 * U_pd
    p1 = shoot(make(U), 1 / F_PD, tol=1e-9)
    assert p1.multipliers[0].real < -1
    p2 = period_doubled_orbit(make(U), p1, tol=1e-9)
    assert p2.converged and p2.n_periods == 2 and p2.stable
    w = 2 * math.pi * F_PD

    def rhs(t, x):
        z = x[0] - U * math.sin(w * t)
        zd = x[1] - U * w * math.cos(w * t)
        return [x[1], -(K * z + K2 * z * z + K3 * z**3 + C * zd) / J]

    s = solve_ivp(rhs, (0, 2 / F_PD), p2.y0, rtol=1e-11, atol=1e-13, method="DOP853", dense_output=True)
    np.testing.assert_allclose(s.y[:, -1], p2.y0, atol=1e-7 * np.max(np.abs(p2.y0)))
    half = s.sol(1 / F_PD)
    assert np.max(np.abs(half - p2.y0) / np.ptp(p2.states, axis=0)) > 1e-2   # a true period-2 orbit
    # its 1/2-subharmonic is present, absent on the period-1 orbit
    x = p2.signal("k.twist")[:-1]
    sub = 2 * abs(np.fft.rfft(x)[1]) / x.size
    assert sub > 0.1 * p1.amplitude("k.twist")
    # the period-2 branch followed from there back down in U ends on the period doubling: there the
    # doubled orbit merges with the period-1 orbit (and with its own copy shifted by T), a turning point
    # of the 2T-map branch with μ → +1 (a pitchfork of φ_2T) and its subharmonic → 0
    br2 = shooting_branch(make, lambda U: 1 / F_PD, p2.y0, U, lam_range=(3e-4, 1.5e-3), signal="k.twist", tol=1e-9,
                          step=0.02, step_max=0.05, workers=1, n_periods=2, direction=-1, max_points=60)
    assert len(br2.folds) == 1
    assert br2.folds[0][0] == pytest.approx(U_pd, rel=5e-3)
    assert np.all(br2.stable)   # supercritical: the doubled orbit is stable where it exists


def test_detect_bifurcations_kinds():
    lam = [0.0, 1.0, 2.0, 3.0]
    mus = [np.array([0.5, 0.2]), np.array([0.9, -0.5]), np.array([-1.2, 0.3]), np.array([1.1j * np.exp(0.3j), -1.1j])]
    kinds = [(b.kind, b.index) for b in detect_bifurcations(lam, mus)]
    assert ("period_doubling", 1) in kinds and ("neimark_sacker", 2) in kinds
    pd = [b for b in detect_bifurcations(lam, mus) if b.kind == "period_doubling"][0]
    assert pd.lam == pytest.approx(1.0 + (0.5 - 1) / ((0.2) - (-0.5)) * -1, rel=1e-12)   # |μ| − 1: −0.5 → +0.2
    assert detect_bifurcations([0.0, 1.0], [np.array([0.5 + 0.5j, 0.5 - 0.5j]), np.array([0.6, 0.1])]) == []


# ---------------------------------------------------------------- stick–slip friction oscillator

def test_friction_oscillator_stick_slip_orbit_against_solve_ivp():
    """Rotor on a spring to a base driven with u = U sin ωt, Coulomb friction T_f to ground.
    Independent model: solve_ivp with stick/slip as events (stuck: θ̇ = 0 while |k·(θ − u)| ≤ T_f)."""
    Jr, k, Tf, U, f = 0.01, 400.0, 2.0, 0.02, 5.0
    w = 2 * math.pi * f
    m = Model(name="friction-osc", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="rotor", inertia=Jr)),
              elements=(Spring(name="k", a="rotor", b="base", stiffness=k),
                        CoulombFriction.constant_torque(name="fr", a="rotor", b="ground", torque=Tf, v_min=1e-3,
                                                        stick_time=1e-4)),
              motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=U, frequency=f),)),))
    asm = assemble(m)
    orbit = shoot(asm, 1 / f, tol=1e-7, central=True, fd_step=1e-5)
    assert orbit.converged
    stuck = orbit.signal("fr.state")
    assert 0.05 < np.mean(stuck > 0.5) < 0.95   # the orbit sticks and slips

    def spring(t, th):
        return -k * (th - U * np.sin(w * t))

    # from the shooting's y0 for 8 periods (|μ| ≤ 0.29: a start error decays to 1e-4), the last compared
    t_end = 8 / f
    t_last = 7 / f + orbit.time
    th_ref = np.full(t_last.size, np.nan)
    t, th, om = 0.0, float(orbit.y0[0]), float(orbit.y0[1])
    mode = int(np.sign(om)) if abs(om) > 1e-6 else 0
    for _ in range(2000):
        if t >= t_end:
            break
        if mode == 0:
            # stuck: θ constant until |k(θ − u(t))| reaches T_f (located on a grid, then brentq)
            grid = t + np.linspace(0.0, 1 / f, 2001)[1:]
            g = np.abs(spring(grid, th)) - Tf
            hit = np.nonzero(g > 0)[0]
            t1 = min(t_end, brentq(lambda tt, th=th: abs(spring(tt, th)) - Tf, grid[hit[0] - 1] if hit[0] else t,
                                   grid[hit[0]], xtol=1e-14) if hit.size else t + 1 / f)
            sel = (t_last >= t) & (t_last <= t1)
            th_ref[sel] = th
            t, om = t1, 0.0
            mode = 1 if spring(t, th) > 0 else -1
            continue
        sg = mode
        ev = lambda tt, xx: xx[1]  # noqa: E731
        ev.terminal, ev.direction = True, -sg
        sol = solve_ivp(lambda tt, xx, sg=sg: [xx[1], (spring(tt, xx[0]) - sg * Tf) / Jr], (t, t_end), [th, om],
                        events=ev, rtol=1e-11, atol=1e-13, dense_output=True)
        t1 = float(sol.t[-1])
        sel = (t_last >= t) & (t_last <= t1)
        if np.any(sel):
            th_ref[sel] = sol.sol(t_last[sel])[0]
        t, th, om = t1, float(sol.y[0, -1]), 0.0
        # at rest: stick when the spring cannot overcome friction, else slip back
        mode = 0 if abs(spring(t, th)) <= Tf else (1 if spring(t, th) > 0 else -1)
    assert np.all(np.isfinite(th_ref))
    th_dmf = orbit.signal("rotor.angle")
    span = np.ptp(th_ref)
    # Karnopp band 1e-3 rad/s and stick time 1e-4 s against exact sticking: ~1e-3 of the stroke
    assert np.max(np.abs(th_dmf - th_ref)) < 5e-3 * span, np.max(np.abs(th_dmf - th_ref)) / span


# ---------------------------------------------------------------- Floquet (shooting) vs Hill (harmonic balance)

def test_floquet_multipliers_match_hill_on_duffing_preset():
    """The `duffing` preset's harmonic-balance branch (9 harmonics, Hill's method for stability, analyses/
    frequency_response.py) against shooting started from the HB state at phase 0: the orbits, the
    stable flags and the multipliers agree — two independent stability computations (Fourier–Floquet
    eigenvalues of the Hill matrix vs. eigenvalues of the finite-difference monodromy)."""
    from dmflab.analyses.frequency_response import frequency_response
    from dmflab.models.presets import build_preset

    fr = frequency_response(build_preset("duffing"), signal="rotor.angle", from_hz=25, to_hz=45, n_harmonics=9)
    b = fr.branches[0]
    H = (b.coefficients.shape[2] - 1) // 2
    k = np.arange(1, H + 1)
    n_unstable = 0
    for i in np.linspace(0, len(b.values) - 1, 9).astype(int):
        f = float(b.frequency_Hz[i])
        c = b.coefficients[i, 0]
        w = 2 * math.pi * f
        # x(t) = a0 + Σ a_k cos kωt + b_k sin kωt at t = 0
        y_hb = np.array([c[0] + c[1::2].sum(), (k * w * c[2::2]).sum()])
        orbit = shoot(assemble(build_preset("duffing", {"frequency": f})), 1 / f, y_hb, tol=1e-10)
        assert orbit.converged
        assert np.max(np.abs(orbit.y0 - y_hb) / np.abs(y_hb).max()) < 1e-6   # 9 harmonics: truncation ~1e-9
        mu_h = b.multipliers[i][np.argsort(-np.abs(b.multipliers[i]))]
        np.testing.assert_allclose(orbit.multipliers, mu_h, atol=1e-5)
        assert orbit.stable == bool(b.stable[i])
        n_unstable += not orbit.stable
    assert n_unstable >= 1   # the samples include the middle (saddle) branch
