"""Friction laws: Karnopp stick below the static limit (001 eqs 16–17), LuGre steady sliding
F = Fc + σ2·v (000 eq 1), Jenkins elasto-plastic limit, joint stick of several contacts."""

import numpy as np
import pytest

from dmflab.models import (
    ConstantTorque,
    CoulombFriction,
    Inertia,
    JenkinsFriction,
    LuGreFriction,
    Model,
    NormalForce,
    PrescribedMotion,
)
from dmflab.models.excitations import Harmonic, OrderTorque
from dmflab.solvers.simulate import simulate


def block(torque, capacity, **kw):
    return Model(
        name="block",
        inertias=(Inertia(name="m", inertia=0.01),),
        elements=(CoulombFriction.constant_torque(name="f", a="m", b="ground", torque=capacity, **kw),),
        torques=(ConstantTorque(node="m", torque=torque),),
    )


def test_karnopp_stays_stuck_below_static_limit():
    res = simulate(block(torque=9.9, capacity=10.0), duration=1.0, n_output=101)
    assert np.max(np.abs(res.angle("m"))) < 1e-9
    assert np.max(np.abs(res.speed("m"))) < 1e-9
    assert res.torque("f")[-1] == pytest.approx(9.9, rel=1e-9)  # friction carries the load
    assert np.all(res.signal("f.state") == 1.0)


def test_karnopp_slides_above_limit_with_kinetic_torque():
    res = simulate(block(torque=12.0, capacity=10.0), duration=0.5, n_output=101)
    # accelerates at (T − T_max)/J once sliding; inside the band it breaks away at T_max too
    assert res.speed("m")[-1] == pytest.approx(2.0 / 0.01 * 0.5, rel=1e-6)


def test_karnopp_sticks_again_after_reversal():
    """Oscillating load below the limit after a start above it: the mass stops and sticks."""
    m = Model(
        name="b",
        inertias=(Inertia(name="m", inertia=0.01),),
        elements=(CoulombFriction.constant_torque(name="f", a="m", b="ground", torque=10.0),),
        torques=(OrderTorque(node="m", mean=0.0, orders=(1.0,), amplitudes=(5.0,)),),
    )
    res = simulate(m, duration=0.5, n_output=501)
    assert np.max(np.abs(res.speed("m"))) < 1e-9


def test_joint_stick_of_masses_sharing_a_body():
    """Five small masses stuck to one free body move with it exactly (001's five spring masses)."""
    nodes = [Inertia(name="p", inertia=0.1)] + [Inertia(name=f"m{i}", inertia=0.002) for i in range(5)]
    el = [CoulombFriction.constant_torque(name=f"f{i}", a=f"m{i}", b="p", torque=50.0) for i in range(5)]
    m = Model(name="star", inertias=tuple(nodes), elements=tuple(el), torques=(ConstantTorque(node="p", torque=100.0),))
    res = simulate(m, duration=0.2, n_output=101)
    acc = 100.0 / (0.1 + 5 * 0.002)
    # stuck to integration accuracy (rtol 1e-6 of the speeds reached)
    for i in range(5):
        assert np.max(np.abs(res.speed(f"m{i}") - res.speed("p"))) < 2e-6 * res.speed("p")[-1]
        # +T acts on b (the body), −T on a (the mass): the mass is dragged along, T = −J_m·a
        assert res.torque(f"f{i}")[-1] == pytest.approx(-0.002 * acc, rel=1e-3)
    assert res.speed("p")[-1] == pytest.approx(acc * 0.2, rel=1e-6)


def test_lugre_steady_sliding_force():
    """At steady sliding v ≫ v_s the bristle settles at z = g/σ0 and F = Fc + σ2·v (000 eq 1)."""
    fn, mu, s2, rf = 2000.0, 0.08, 120.0, 0.191
    for v in (0.05, 0.2, 1.0):
        om = v / rf
        m = Model(
            name="shoe",
            inertias=(Inertia(name="s", inertia=0.04),),
            elements=(
                LuGreFriction(
                    name="f",
                    a="s",
                    b="ground",
                    sigma0=1e5,
                    sigma1=350.0,
                    sigma2=s2,
                    mu_c=mu,
                    mu_s=mu,
                    v_s=0.01,
                    radius=rf,
                    normal=NormalForce(bias=fn),
                ),
            ),
            motions=(PrescribedMotion(node="s"),),
            speed=om,
        )
        # the bristle settles with rate σ0·v/F_c ≥ 31 s⁻¹: after 1 s its transient is e^−31
        res = simulate(m, duration=1.0, n_output=11)
        force = res.torque("f")[-1] / rf
        assert force == pytest.approx(mu * fn + s2 * v, rel=1e-6)


def test_lugre_presliding_is_elastic():
    """Small oscillation far below breakaway: the bristles act as a spring σ0 (hysteresis-free)."""
    fn, rf, s0 = 5000.0, 0.2, 1e5
    amp = 1e-7 / rf  # 0.1 µm at the contact
    m = Model(
        name="shoe",
        inertias=(Inertia(name="s", inertia=0.04),),
        elements=(
            LuGreFriction(
                name="f",
                a="s",
                b="ground",
                sigma0=s0,
                sigma1=0.0,
                sigma2=0.0,
                mu_c=0.1,
                mu_s=0.1,
                v_s=0.01,
                radius=rf,
                normal=NormalForce(bias=fn),
            ),
        ),
        motions=(PrescribedMotion(node="s", components=(Harmonic(amplitude=amp, frequency=2.0),)),),
    )
    res = simulate(m, duration=0.5, n_output=501, rtol=1e-9)
    stiffness = s0 * rf**2
    np.testing.assert_allclose(res.torque("f"), stiffness * res.angle("s"), atol=2e-3 * stiffness * amp)


def test_jenkins_limits_torque():
    m = Model(
        name="j",
        inertias=(Inertia(name="a", inertia=1.0),),
        elements=(
            JenkinsFriction(
                name="f", a="a", b="ground", stiffness=1e4, mu=1.0, radius=1.0, normal=NormalForce(bias=20.0)
            ),
        ),
        motions=(PrescribedMotion(node="a", components=(Harmonic(amplitude=0.01, frequency=1.0),)),),
    )
    res = simulate(m, duration=2.0, n_output=2001)
    T = res.torque("f")
    assert np.max(np.abs(T)) == pytest.approx(20.0, rel=1e-3)
    # elastic at the start (|k·θ| < 20 N·m for θ < 2 mrad)
    early = np.abs(res.angle("a")) < 1.5e-3
    early[res.time > 0.05] = False
    np.testing.assert_allclose(T[early], 1e4 * res.angle("a")[early], rtol=1e-6, atol=1e-6)
    # loop area = 4·T_max·(θ0 − T_max/k) per cycle (elasto-plastic closed form)
    tail = res.time >= 1.0
    th, tq = res.angle("a")[tail], T[tail]
    area = abs(np.trapezoid(tq, th))
    assert area == pytest.approx(4 * 20 * (0.01 - 20 / 1e4), rel=5e-3)


def test_load_change_under_stick_slip_does_not_chatter_to_a_halt():
    """Regression (found by the gallery): arc-spring-5-mass at 800 rpm with engine and clutch
    torque stepping 60 → 140 → 60 N·m over 30 ms plus a ±30 N·m 2nd order used to cut every step at a
    stick/slip change (over a million events before t = 0.8 s). The chattering guard takes such steps
    whole; the result must still converge with the tolerance."""
    import dmflab
    from dmflab.models.excitations import OrderTorque, SpeedControl, TorqueSeries

    base = dmflab.build_preset("arc-spring-5-mass", {"speed": 800})
    t = (0.0, 0.4, 0.43, 0.8, 0.83, 1.2)
    y = (60.0, 60.0, 140.0, 140.0, 60.0, 60.0)
    model = base.replace(
        torques=(
            TorqueSeries(node="primary", time=t, torque=y),
            OrderTorque(node="primary", mean=0.0, orders=(2.0,), amplitudes=(30.0,)),
            TorqueSeries(node="secondary", time=t, torque=tuple(-v for v in y)),
            SpeedControl(node="secondary", kp=2.0, ki=20.0),
        )
    )
    runs = [dmflab.simulate(model, duration=1.2, n_output=600, rtol=rtol) for rtol in (1e-6, 1e-8)]
    assert runs[0].stats.steps < 50_000
    name = "arc_spring.twist" if "arc_spring.twist" in runs[0].signal_names else None
    for sig in [s for s in runs[0].signal_names if s.endswith(".speed")][:3] + ([name] if name else []):
        a, b = runs[0].signal(sig), runs[1].signal(sig)
        assert np.max(np.abs(a - b)) < 0.01 * max(np.ptp(b), 1e-9), sig
