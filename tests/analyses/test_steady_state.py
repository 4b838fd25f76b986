"""Periodic steady state: against a long integration within 0.5 %, shooting on a
lightly damped model, harmonic balance against integration, and the detection of period-2 and
irregular responses (impact oscillator, a case found by brute-force integration)."""

import math

import numpy as np
import pytest

from dmflab.analyses.harmonic_balance import harmonic_balance
from dmflab.analyses.steady_state import linear_harmonic_start, periodic_steady_state
from dmflab.models import (Backlash, EndStop, Harmonic, Inertia, Model, PrescribedMotion, Spring, ViscousDamper,
                           build_preset)
from dmflab.analyses.rig import torsion_rig
from dmflab.solvers.assembly import assemble
from dmflab.solvers.simulate import simulate


def impact_oscillator(f, amp):
    return Model(name="impact", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="m", inertia=0.01)),
                 elements=(Spring(name="k", a="base", b="m", stiffness=4.0 * math.pi ** 2 * 0.01),
                           ViscousDamper(name="c", a="base", b="m", damping=0.008),
                           EndStop(name="stop", a="base", b="m", stop_angle=0.02, stiffness=40.0)),
                 motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=amp, frequency=f),)),))


def test_steady_state_matches_long_integration():
    """arc-spring-5-mass on the rig at 2000 rpm: the steady loop equals the last period of a long
    plain simulation within 0.5 % of the torque range."""
    rig = torsion_rig(build_preset("arc-spring-5-mass"), amplitude=math.radians(30), frequency=4.0,
                      speed=2000 * math.pi / 30)
    asm = assemble(rig)
    ss = periodic_steady_state(asm, 0.25, tol=1e-5, samples=200, observe=["primary.torque"])
    assert ss.kind == "periodic" and ss.converged
    long = simulate(asm, duration=0.25 * 40, output_step=0.25 / 200, rtol=1e-8)
    last = long.signal("primary.torque")[-201:]
    tq = ss.signal("primary.torque")
    assert np.max(np.abs(last - tq)) < 5e-3 * np.ptp(last)


def test_shooting_on_a_lightly_damped_linear_model_gives_multipliers():
    """Lightly damped oscillator: shooting converges in a few Newton steps where integration would
    need ln(tol)/ln|μ| periods; the multipliers are exp(λ·T) of the linear system."""
    J, k, c, f = 0.05, 800.0, 0.05, 10.0
    m = Model(name="light", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="m", inertia=J)),
              elements=(Spring(name="k", a="base", b="m", stiffness=k), ViscousDamper(name="c", a="base", b="m", damping=c)),
              motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=0.01, frequency=f),)),))
    asm = assemble(m)
    ss = periodic_steady_state(asm, 1 / f, method="shooting", tol=1e-9, y0=asm.y0)
    assert ss.converged and ss.method == "shooting"
    lam = np.roots([J, c, k])
    expected = np.sort(np.abs(np.exp(lam / f)))
    np.testing.assert_allclose(np.sort(np.abs(ss.multipliers)), expected, rtol=1e-4)
    w = 2 * math.pi * f
    amp = 0.01 * abs((k + 1j * c * w) / (k - J * w ** 2 + 1j * c * w))
    assert 0.5 * np.ptp(ss.signal("m.angle")) == pytest.approx(amp, rel=1e-5)


def _driven_spring_damper():
    """A mass on a spring and damper whose base is driven at 7 Hz (linear: the harmonic start is exact)."""
    m = Model(name="lin", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="m", inertia=0.05)),
              elements=(Spring(name="k", a="base", b="m", stiffness=800.0),
                        ViscousDamper(name="c", a="base", b="m", damping=0.2)),
              motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=0.01, frequency=7.0),)),))
    return assemble(m)


def test_linear_start_is_exact_for_a_linear_model():
    """000 §4.1's cold start: for a linear model the linearised harmonic response is the answer."""
    asm = _driven_spring_damper()
    y0 = linear_harmonic_start(asm, 1 / 7.0)
    ss = periodic_steady_state(asm, 1 / 7.0, y0=y0, tol=1e-8)
    assert ss.periods_integrated == 1           # the state returned to within tol after one period
    np.testing.assert_allclose(ss.states[0], y0, atol=1e-8)
    np.testing.assert_allclose(ss.final_state, y0, atol=1e-8 * 0.5 * np.ptp(ss.states, axis=0).max() + 1e-12)


def test_one_period_acceptance_needs_the_state_to_return():
    """A start off the cycle must not be accepted after one period: the state-return test fails and
    the sampled periods decide; the result still matches the exact harmonic response."""
    asm = _driven_spring_damper()
    exact = linear_harmonic_start(asm, 1 / 7.0)
    ss = periodic_steady_state(asm, 1 / 7.0, y0=exact * 1.2, tol=1e-6)
    assert ss.converged and ss.periods_integrated > 5
    np.testing.assert_allclose(ss.states[0], exact, atol=2e-6 * np.abs(exact).max())


def test_harmonic_balance_matches_integration_on_backlash():
    """Smooth (arctangent) backlash between a driven and a free inertia: harmonic balance with 15
    harmonics and integration to steady state agree within 0.5 %."""
    m = Model(name="bl", inertias=(Inertia(name="drive", inertia=1.0), Inertia(name="gear", inertia=0.002)),
              elements=(Backlash(name="mesh", a="drive", b="gear", stiffness=2e3, half_gap=0.002, sharpness=5.0),
                        ViscousDamper(name="c", a="drive", b="gear", damping=0.3),
                        Spring(name="load", a="gear", b="ground", stiffness=5.0)),
              motions=(PrescribedMotion(node="drive", components=(Harmonic(amplitude=0.004, frequency=40.0),)),))
    asm = assemble(m)
    hb = harmonic_balance(asm, 1 / 40.0, n_harmonics=15)
    assert hb.converged
    ss = periodic_steady_state(asm, 1 / 40.0, tol=1e-8, samples=256)
    assert ss.kind == "periodic"
    a = hb.signal("mesh.torque")
    b = ss.signal("mesh.torque")
    assert np.max(np.abs(a - b)) < 5e-3 * np.ptp(b)


@pytest.mark.slow
def test_period_two_and_irregular_responses_are_reported():
    """Impact oscillator (brute-force integration over 600 periods: period 2 at 3.1 Hz, no period at
    2.3 Hz): the steady-state solver names them instead of returning an arbitrary cycle."""
    # rtol as in the brute-force run: two attractors coexist and the integrator must not hop
    two = periodic_steady_state(assemble(impact_oscillator(3.1, 0.06)), 1 / 3.1, tol=1e-4, max_periods=900,
                                cold_start="rest", rtol=1e-9)
    assert two.kind == "period-2" and two.n_periods == 2
    x = two.signal("m.speed")
    n = (x.size - 1) // 2
    assert np.max(np.abs(x[:n] - x[n:2 * n])) > 1e-2 * np.ptp(x)     # the two periods differ
    assert abs(x[-1] - x[0]) < 1e-3 * np.ptp(x)                         # but the pair repeats
    chaotic = periodic_steady_state(assemble(impact_oscillator(2.3, 0.06)), 1 / 2.3, tol=1e-4, max_periods=300,
                                    cold_start="rest", rtol=1e-9)
    assert chaotic.kind == "irregular" and not chaotic.converged


def test_bad_steady_state_options_name_the_parameter():
    from dmflab.errors import ParameterError

    asm = _driven_spring_damper()
    with pytest.raises(ParameterError, match="preroll"):
        periodic_steady_state(asm, 1 / 7.0, preroll=1.0)
    with pytest.raises(ParameterError, match="start_friction"):
        periodic_steady_state(asm, 1 / 7.0, start_friction="greasy")


def test_noise_floor_is_told_from_a_decaying_mode():
    from dmflab.analyses.steady_state import _stalled

    decaying = [1e-2 * 0.8 ** k for k in range(6)]                 # one real multiplier, |μ| = 0.8
    beating = [1e-2 * 0.7 ** k * (1.5 + math.cos(2.1 * k)) for k in range(6)]   # complex pair, |μ| = 0.7
    assert not _stalled(decaying)
    assert not _stalled(beating)
    # heavy-duty rig, 3°, 1136 rpm at rtol 1e-6 (periods 7-12 of the record)
    assert _stalled([3.1e-4, 4.2e-4, 3.9e-4, 5.5e-4, 1.9e-4, 2.9e-4])


@pytest.mark.xfail(strict=False, reason=(
    "issue 15 item 4: with the contacts' restitution (e = 0.86 at the preset's ζ = 0.05) the caps rattle "
    "between the lugs; warm tracks at 3° get isolated irregular points (measured 1 of 8 at 1050–1200 rpm and "
    "at 800–950 rpm; ζ = 0.5: all periodic but 22.5 periods per point) — open: steady-state detection with "
    "bounce sequences that differ from period to period"))
def test_small_response_track_settles_past_the_integrators_noise_floor():
    """Heavy-duty rig at a 3° joint angle, 1050–1200 rpm: the twist range is 2.6e-4 rad. With the
    nominal tolerances the warm-started points sat on a cycle-to-cycle change of ~1e-3 (integration
    error) for up to 126 periods (mean 32); the response-scaled atol and the rtol tightening settle
    them in 9.6 on average, on the cycle a tight cold track finds."""
    from dmflab.analyses.order_tracking import order_track

    model = build_preset("heavy-duty-sliding-shoe", {"joint_angle": 3.0})
    speeds = np.linspace(1050.0, 1200.0, 8) * math.pi / 30
    rel = "primary.angle - secondary.angle"
    warm = order_track(model, speeds=speeds, orders=(2.0,), signals=(rel,), tol=1e-4)
    cold = order_track(model, speeds=speeds, orders=(2.0,), signals=(rel,), tol=1e-6, warm_start=False)
    assert all(k == "periodic" for k in warm.kinds)
    assert np.mean(warm.periods) < 16, warm.periods
    np.testing.assert_allclose(warm.amplitude(rel, 2.0), cold.amplitude(rel, 2.0), rtol=1e-3)
