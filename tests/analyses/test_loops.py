"""Loops and dynamic stiffness: the loop area equals the friction work; the
loop method and the analytic K* agree within 1 % for a linear viscoelastic model (002 eq 23);
the running-DMF loop of 000 Fig 8."""

import math

import numpy as np
import pytest

from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
from dmflab.analyses.hysteresis import hysteresis_loop, running_loop
from dmflab.analyses.linear import complex_stiffness, complex_stiffness_002
from dmflab.models import CoulombFriction, Inertia, Model, Spring, build_preset, get_preset

DEG = math.pi / 180


def test_loop_area_equals_friction_work():
    """A spring in parallel with Coulomb friction T_f on the rig: the loop is a parallelogram of
    area 4·T_f·θ0 (all of it friction work) and the driven side's work equals it."""
    Tf, k, th0 = 7.0, 300.0, 0.2
    m = Model(
        name="f",
        inertias=(
            Inertia(name="primary", inertia=0.1),
            Inertia(name="mid", inertia=0.002),
            Inertia(name="secondary", inertia=0.1),
        ),
        elements=(
            Spring(name="k", a="primary", b="secondary", stiffness=k),
            Spring(name="ks", a="primary", b="mid", stiffness=1e5),
            CoulombFriction.constant_torque(name="f", a="mid", b="secondary", torque=Tf),
        ),
    )
    loop = hysteresis_loop(m, amplitude=th0, frequency=0.5, driven="primary", held="secondary", samples=2000)
    friction_work = 4 * Tf * (th0 - Tf / 1e5)  # slip amplitude: the series spring takes T_f/1e5
    assert loop.metrics.loop_area == pytest.approx(friction_work, rel=5e-3)
    assert loop.drive_work == pytest.approx(loop.metrics.loop_area, rel=5e-3)
    assert loop.metrics.width_at_zero == pytest.approx(2 * Tf, rel=5e-3)
    # at the turning points the friction adds ±T_f: secant = k + T_f/θ0
    assert loop.metrics.secant_stiffness == pytest.approx(k + Tf / th0, rel=1e-2)


@pytest.mark.parametrize("f", [2.0, 5.0, 10.0, 20.0])
def test_loop_method_matches_analytic_complex_stiffness(f):
    """equivalent-fractional (linear): |k_T|, the lag angle and k_d from the loop agree with K*(iω)
    within 1 %. SAE's area method folds lags beyond 90° back below 90° (ψ and 180° − ψ share sin ψ);
    the first-harmonic phase keeps the quadrant."""
    model = build_preset("equivalent-fractional")
    p = get_preset("equivalent-fractional").si_values()
    loop = hysteresis_loop(model, amplitude=2.5 * DEG, frequency=f, pretwist=20 * DEG, samples=512)
    K = complex_stiffness_002(
        [f],
        b=p["b"],
        beta=p["beta"],
        c=p["C"],
        c_eq=p["c_eq"],
        k_e=p["k_e"],
        m_e=p["m_e"],
        R=p["R"],
        c_e=p["c_e"],
        p1=p["p1"],
        side="held",
    )[0]
    m = loop.metrics
    assert m.complex_stiffness == pytest.approx(abs(K), rel=1e-2)
    psi = abs(math.atan2(K.imag, K.real))
    assert m.phase == pytest.approx(math.atan2(K.imag, K.real), abs=1e-2)
    assert m.lag_angle == pytest.approx(min(psi, math.pi - psi), abs=1e-2)
    assert m.storage_stiffness == pytest.approx(K.real, rel=1e-2, abs=1e-2 * abs(K))
    # the general network K* equals the closed form of eq 23
    K2 = complex_stiffness(model, [f], driven="primary", held="secondary", side="held")[0]
    assert K2 == pytest.approx(K, rel=1e-12)


def test_dynamic_stiffness_sweep_of_002():
    """002 §4.2 behaviour with the Table 4 reading of docs: the lag angle passes 90° where k_d is
    smallest (the "resonance", near 8 Hz with this reading; 002 reports about 10 Hz) and settles
    above 20 Hz; harmonic balance needs no periods of simulation."""
    model = build_preset("equivalent-fractional")
    sw = dynamic_stiffness_sweep(
        model,
        frequencies=np.arange(1.0, 31.0),
        amplitudes=np.array([2.5, 3.5, 5.0]) * DEG,
        pretwists=np.array([20.0]) * DEG,
        method="harmonic-balance",
    )
    assert sw.method == "harmonic-balance" and sw.mean_periods_per_point == 0
    kd = sw.dynamic_stiffness[0, 0]
    lag = np.degrees(sw.lag_angle[0, 0])
    i_min = int(np.argmin(kd))
    assert 6.0 <= sw.frequencies[i_min] <= 10.0
    assert lag[i_min] > 80.0
    assert np.ptp(lag[sw.frequencies >= 20]) < 6.0
    np.testing.assert_allclose(sw.complex_stiffness[0, 0], np.abs(sw.analytic), rtol=1e-3)


def test_running_loop_of_000_fig8():
    """000 Fig 8: at higher speed more energy is dissipated per cycle and the effective stiffness is
    higher; the order filter keeps orders ≤ 12.

    800 and 900 rpm: from 1000–1100 rpm on, the caps' contacts with the preset's assumed damping
    (ζ = 0.05, restitution 0.86) make the response period-2 or irregular, with rigid contacts and with
    the same contacts compliant at b = 3e9 N·m/rad alike (measured at 1100 rpm: drive work 26.05 J
    either way); 1100 rpm was periodic only while rigid impacts were fully plastic."""
    model = build_preset("heavy-duty-sliding-shoe", {"joint_angle": 15})
    low = running_loop(model, speed=800 * math.pi / 30)
    high = running_loop(model, speed=900 * math.pi / 30)
    assert low.steady_kind == "periodic" and high.steady_kind == "periodic"
    # torque per radian of twist (the loops' extent differs with speed)
    assert high.metrics.complex_stiffness > low.metrics.complex_stiffness
    e_low = low.metrics.loop_area / low.metrics.twist_amplitude**2
    e_high = high.metrics.loop_area / high.metrics.twist_amplitude**2
    assert e_high > e_low


def test_rig_ignores_exactly_the_inertias_of_its_prescribed_nodes():
    """On the torsion rig both the driven and the held node follow prescribed motions (002 §4.1), so
    their inertias cannot change a loop, and rig_unused_parameters names them; an inertia of a free
    node (heavy-duty's spring cap j_1, between the primary and the shoes) is used. Checked against
    the loops themselves: bit-identical when J_pri and J_sec move, different when j_1 moves."""
    from dmflab.analyses.hysteresis import rig_unused_parameters

    arc = get_preset("arc-spring-5-mass")
    assert rig_unused_parameters(arc) == ("J_pri", "J_sec")
    hd = get_preset("heavy-duty-sliding-shoe")
    unused = rig_unused_parameters(hd)
    assert "j_p" in unused and "j_1" not in unused and "j_2" not in unused

    kw = dict(amplitude=20 * DEG, frequency=2.0, speed=2000 * math.pi / 30, samples=128, energy=False)
    a = hysteresis_loop(build_preset("arc-spring-5-mass"), **kw)
    b = hysteresis_loop(build_preset("arc-spring-5-mass", {"J_pri": 0.4, "J_sec": 0.15}), **kw)
    assert np.array_equal(a.torque, b.torque) and np.array_equal(a.twist, b.twist) and a.drive_work == b.drive_work
    # the negative control: a free node's inertia changes the loop (±5° at 20 Hz, heavy-duty at rest)
    kw = dict(amplitude=5 * DEG, frequency=20.0, speed=0.0, samples=128, energy=False)
    c = hysteresis_loop(build_preset("heavy-duty-sliding-shoe"), **kw)
    d = hysteresis_loop(build_preset("heavy-duty-sliding-shoe", {"j_1": 0.09}), **kw)
    assert not np.allclose(c.torque, d.torque, rtol=1e-6, atol=0)
