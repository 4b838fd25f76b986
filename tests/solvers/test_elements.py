"""Elements engage where their equations say (staged springs, gaps, contacts, backlash, tables,
Cardan kinematics, fractional damper fit)."""

import math

import numpy as np
import pytest

from dmflab.models import (
    Backlash,
    ContactSpring,
    EndStop,
    FractionalDamper,
    Harmonic,
    Inertia,
    Model,
    PendulumAbsorber,
    PrescribedMotion,
    StagedSpring,
    TabulatedSpring,
)
from dmflab.models.excitations import CardanMotion
from dmflab.solvers.assembly import assemble, fractional_fit_error
from dmflab.solvers.kernel import cardan_error
from dmflab.solvers.simulate import simulate


def quasi_static_torque(element, twist):
    """Torque of `element` between a prescribed node and ground-held node for a list of twists."""
    nodes = (Inertia(name="a", inertia=1.0), Inertia(name="b", inertia=1.0))
    m = Model(
        name="qs",
        inertias=nodes,
        elements=(element,),
        motions=(
            PrescribedMotion(node="a", components=(Harmonic(amplitude=2.0, frequency=1e-3),)),
            PrescribedMotion(node="b"),
        ),
    )
    from dmflab.solvers.simulate import sample_signals

    asm = assemble(m)
    y = np.zeros((len(twist), asm.n_state))
    # choose times so that sin(2π·1e-3·t) = twist
    t = np.arcsin(np.asarray(twist) / 2.0) / (2 * math.pi * 1e-3)
    sig = sample_signals(asm, t, y)
    return sig[:, asm.signal_columns().index(f"{element.name}.torque")]


def test_staged_spring_engages_at_clearances():
    e = StagedSpring(name="k2", a="a", b="b", stiffnesses=(2.1e4, 5.35e4), gaps=(0.0, 0.007))
    tw = np.array([-0.01, -0.001, 0.0, 0.003, 0.0069, 0.0071, 0.01])
    T = quasi_static_torque(e, tw)
    expected = 2.1e4 * np.maximum(tw, 0) + 5.35e4 * np.maximum(tw - 0.007, 0)
    np.testing.assert_allclose(T, expected, rtol=1e-9, atol=1e-9)
    sym = StagedSpring(name="k2", a="a", b="b", stiffnesses=(100.0, 400.0), gaps=(0.01, 0.03), compression_only=False)
    tw = np.array([-0.05, -0.02, -0.005, 0.005, 0.02, 0.05])
    T = quasi_static_torque(sym, tw)
    expected = np.sign(tw) * (100 * np.maximum(abs(tw) - 0.01, 0) + 400 * np.maximum(abs(tw) - 0.03, 0))
    np.testing.assert_allclose(T, expected, rtol=1e-9, atol=1e-12)


def test_contact_closes_after_gap_and_never_pulls():
    e = ContactSpring(name="b1", a="a", b="b", stiffness=1e6, gap=0.002, rigid=False)
    tw = np.array([-0.01, 0.0, 0.0019, 0.0021, 0.005])
    T = quasi_static_torque(e, tw)
    np.testing.assert_allclose(T, 1e6 * np.maximum(tw - 0.002, 0), rtol=1e-9, atol=1e-9)


def test_end_stop_and_backlash_limits():
    stop = EndStop(name="st", a="a", b="b", stop_angle=0.5, stiffness=1e4)
    tw = np.array([-0.6, -0.4, 0.4, 0.7])
    np.testing.assert_allclose(quasi_static_torque(stop, tw), [-1e3, 0, 0, 2e3], atol=1e-9)
    g, k = 0.01, 1e5
    sharp = Backlash(name="bl", a="a", b="b", stiffness=k, half_gap=g, sharpness=1e4)
    tw = np.array([-0.05, -0.005, 0.0, 0.005, 0.05])
    T = quasi_static_torque(sharp, tw)
    np.testing.assert_allclose(T, [k * (-0.05 + g), 0, 0, 0, k * (0.05 - g)], atol=k * g * 2e-3)
    # softer sharpness: odd, monotonic, zero at zero, approaches the asymptotes far out
    soft = Backlash(name="bl", a="a", b="b", stiffness=k, half_gap=g, sharpness=3.0)
    tw = np.linspace(-0.1, 0.1, 41)
    T = quasi_static_torque(soft, tw)
    assert np.all(np.diff(T) > 0) and abs(T[20]) < 1e-9
    np.testing.assert_allclose(T, -T[::-1], atol=1e-9)
    assert T[-1] == pytest.approx(k * (0.1 - g), rel=0.02)


def test_tabulated_two_stage():
    e = TabulatedSpring.two_stage(name="arc", a="a", b="b", k1=300.0, k2=1500.0, knee=0.3, max_twist=1.0)
    tw = np.array([-1.2, -0.5, -0.1, 0.2, 0.3, 0.6, 1.1])
    T = quasi_static_torque(e, tw)
    expected = np.sign(tw) * (300 * np.minimum(abs(tw), 0.3) + 1500 * np.maximum(abs(tw) - 0.3, 0))
    np.testing.assert_allclose(T, expected, rtol=1e-12, atol=1e-9)


def test_cardan_error_is_second_order_with_beta_squared_amplitude():
    beta = math.radians(15)
    th = np.linspace(0, 2 * math.pi, 721)
    e = np.array([cardan_error(x, beta)[0] for x in th])
    # exact output angle: tan θ_out = tan θ_in / cos β
    exact = np.unwrap(np.arctan2(np.sin(th), math.cos(beta) * np.cos(th))) - th
    np.testing.assert_allclose(e, exact - exact[0], atol=1e-12)
    spec = np.fft.rfft(e[:-1]) / 360
    assert np.argmax(np.abs(spec)) == 2
    assert np.abs(spec[2]) == pytest.approx(math.tan(beta / 2) ** 2, rel=1e-6)
    # derivative: ω_out/ω_in = cos β / (1 − sin²β cos²θ)
    d1 = np.array([cardan_error(x, beta)[1] for x in th])
    np.testing.assert_allclose(1 + d1, math.cos(beta) / (1 - math.sin(beta) ** 2 * np.cos(th) ** 2), rtol=1e-12)


def test_cardan_motion_drives_second_order_speed():
    beta = math.radians(10)
    om = 100.0
    m = Model(
        name="uj",
        inertias=(Inertia(name="out", inertia=1.0),),
        motions=(PrescribedMotion(node="out", components=(CardanMotion(joint_angle=beta),)),),
        speed=om,
    )
    res = simulate(m, duration=2 * math.pi / om, n_output=721)
    w = res.speed("out")
    assert w.max() == pytest.approx(om / math.cos(beta), rel=1e-9)
    assert w.min() == pytest.approx(om * math.cos(beta), rel=1e-9)


@pytest.mark.parametrize("order", [0.3, 0.7, 1.5, 1.9])
def test_fractional_fit_on_band(order):
    mag, ph = fractional_fit_error(order, 0.05, 500.0, 24)
    assert mag < 1e-3 and ph < math.radians(0.05)


def test_fractional_damper_steady_state_matches_complex_stiffness():
    """b·D^β of θ0 sin ωt in steady state is b·ω^β·θ0·sin(ωt + βπ/2) (time domain vs (iω)^β)."""
    b, beta, f, a0 = 0.12, 1.9, 8.0, 0.01
    m = Model(
        name="fd",
        inertias=(Inertia(name="a", inertia=1.0), Inertia(name="b", inertia=1.0)),
        elements=(FractionalDamper(name="fd", a="a", b="b", coefficient=b, order=beta),),
        motions=(
            PrescribedMotion(node="a", components=(Harmonic(amplitude=a0, frequency=f),)),
            PrescribedMotion(node="b"),
        ),
    )
    # the slowest pole (2π·0.005 Hz) forgets the start-up over its memory; run a few periods
    # past many time constants of the dominant poles, compare the last period
    res = simulate(m, duration=40.0, output_step=1 / (f * 200))
    w = 2 * math.pi * f
    tail = res.time > 40.0 - 1 / f
    T = res.torque("fd")[tail]
    exact = b * w**beta * a0 * np.sin(w * res.time[tail] + beta * math.pi / 2)
    assert np.max(np.abs(T - exact)) < 5e-3 * np.max(np.abs(exact))


def test_pendulum_absorber_tuned_order():
    """Linearised CPVA: natural frequency n·Ω on a carrier held at speed Ω."""
    om, n = 200.0, 2.0
    m = Model(
        name="cpva",
        inertias=(Inertia(name="carrier", inertia=1.0), Inertia(name="abs", inertia=0.01, angle0=1e-3)),
        elements=(PendulumAbsorber(name="p", a="carrier", b="abs", order=n),),
        motions=(PrescribedMotion(node="carrier"),),
        speed=om,
    )
    res = simulate(m, duration=0.2, rtol=1e-10, n_output=4001)
    x = res.angle("abs")
    spec = np.abs(np.fft.rfft(x - x.mean()))
    freqs = np.fft.rfftfreq(x.size, res.time[1] - res.time[0])
    assert freqs[np.argmax(spec)] == pytest.approx(n * om / (2 * math.pi), abs=1.0 / 0.2)
    # exact: θ'' = −n²Ω²θ → cos(nΩt)
    assert np.max(np.abs(x - 1e-3 * np.cos(n * om * res.time))) < 1e-8
