"""Issue 15 item 6: which frequency a mode reports, and the friction state of the linearisation.

* A damped single inertia (f_n = 10 Hz, ζ = 0.5): modal |λ|/2π = 10 Hz, damped Im λ/2π = 8.660 Hz, undamped
  10 Hz — and its simulated free decay rings at the damped frequency.
* A damped 2-DOF chain against scipy.linalg.eig of the state matrix assembled here.
* Each describing function against the first harmonic of the element's own torque, simulated by the
  compiled kernel under a prescribed sinusoidal twist.
* The arc-spring preset: the DMF mode (≈ 33 Hz) exists with friction sliding and with the equivalent
  linearisation at a large amplitude; it is absent with friction stuck.
"""

import math

import numpy as np
import pytest
import scipy.linalg as sl

from dmflab.analyses.linear import campbell, describing_function, equivalent_elements, linearize, modes, ramp_fraction
from dmflab.errors import ParameterError
from dmflab.models import Inertia, Model, PrescribedMotion, Spring, ViscousDamper, build_preset
from dmflab.models.elements import (
    Backlash,
    ContactSpring,
    CoulombFriction,
    EndStop,
    JenkinsFriction,
    LuGreFriction,
    NormalForce,
    StagedSpring,
)
from dmflab.models.excitations import Harmonic
from dmflab.solvers.simulate import simulate


def _sdof(fn=10.0, zeta=0.5, J=0.2):
    k = J * (2 * math.pi * fn) ** 2
    c = 2 * zeta * math.sqrt(k * J)
    return Model(
        name="sdof",
        inertias=(Inertia(name="a", inertia=J),),
        elements=(
            Spring(name="k", a="a", b="ground", stiffness=k),
            ViscousDamper(name="c", a="a", b="ground", damping=c),
        ),
    )


def test_damped_sdof_closed_form():
    """f_n = 10 Hz, ζ = 0.5: ω_d = ω_n·√(1 − ζ²) → 8.660 Hz; |λ| = ω_n → 10 Hz; K, M alone → 10 Hz."""
    r = modes(linearize(_sdof()))
    assert r.modal_frequencies == pytest.approx([10.0], rel=1e-6)
    assert r.damped_frequencies == pytest.approx([10.0 * math.sqrt(0.75)], rel=1e-6)  # 8.6603 Hz
    assert r.undamped_frequencies == pytest.approx([10.0], rel=1e-6)
    assert r.damping_ratios == pytest.approx([0.5], rel=1e-6)
    assert r.eigenvalues[0] == pytest.approx(
        complex(-0.5 * 2 * math.pi * 10, 2 * math.pi * 10 * math.sqrt(0.75)), rel=1e-6
    )
    with pytest.warns(DeprecationWarning):
        assert r.frequencies == pytest.approx(r.modal_frequencies)


def test_damped_sdof_free_decay_rings_at_the_damped_frequency():
    """Zero crossings of the simulated free decay are Im λ apart in phase: half period 1/(2·8.660 Hz)."""
    m = _sdof()
    y0 = np.zeros(2)
    y0[0] = 0.01
    res = simulate(m, duration=0.25, initial_state=y0, output_step=1e-5, rtol=1e-10)
    t, x = np.asarray(res.time), np.asarray(res.signal("a.angle"))
    i = np.nonzero(np.sign(x[:-1]) != np.sign(x[1:]))[0][:3]
    tz = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    half = np.diff(tz)
    np.testing.assert_allclose(half, 1 / (2 * 10 * math.sqrt(0.75)), rtol=1e-3)  # not 1/(2·10 Hz): 15 % apart


def test_two_dof_chain_against_scipy_eig():
    J1, J2, k1, k2, c1, c2 = 0.3, 0.05, 4e4, 1.5e4, 6.0, 3.0
    m = Model(
        name="2dof",
        inertias=(Inertia(name="a", inertia=J1), Inertia(name="b", inertia=J2)),
        elements=(
            Spring(name="k1", a="a", b="ground", stiffness=k1),
            Spring(name="k2", a="a", b="b", stiffness=k2),
            ViscousDamper(name="c1", a="a", b="ground", damping=c1),
            ViscousDamper(name="c2", a="a", b="b", damping=c2),
        ),
    )
    r = modes(linearize(m))
    M = np.diag([J1, J2])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    C = np.array([[c1 + c2, -c2], [-c2, c2]])
    Z = np.zeros((2, 2))
    A = np.block([[Z, np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam = sl.eig(A, right=False)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    np.testing.assert_allclose(r.modal_frequencies, np.abs(lam) / (2 * np.pi), rtol=1e-6)
    np.testing.assert_allclose(r.damped_frequencies, lam.imag / (2 * np.pi), rtol=1e-6)
    np.testing.assert_allclose(r.damping_ratios, -lam.real / np.abs(lam), rtol=1e-5)
    mu = np.sort(sl.eig(K, M, right=False).real)
    np.testing.assert_allclose(r.undamped_frequencies, np.sqrt(mu) / (2 * np.pi), rtol=1e-6)
    assert np.all(r.damped_frequencies < r.modal_frequencies)


# ------------------------------------------------------------------ describing functions


def _kernel_first_harmonic(e, amplitude, *, twist=0.0, f=5.0, periods=10, n=800):
    """(k', k'' [N·m/rad], capacity [N·m]) of the element's simulated torque under
    δ = twist + A·sin(2πft): the last of 10 periods' sin and cos coefficients over A (a LuGre loop's turning
    value settles as e^(−2a) per half period, slowly for small a = σ0·r²·A/C)."""
    m = Model(
        name="df",
        inertias=(Inertia(name="a", inertia=0.01),),
        elements=(e,),
        motions=(PrescribedMotion(node="a", offset=twist, components=(Harmonic(amplitude=amplitude, frequency=f),)),),
    )
    res = simulate(m, duration=periods / f, output_step=1 / (f * n), rtol=1e-10)
    t = np.asarray(res.time)
    sel = np.nonzero(t >= (periods - 1) / f - 1e-12)[0][:n]
    tq = np.asarray(res.signal(f"{e.name}.torque"))[sel]
    th = 2 * np.pi * f * t[sel]
    cap = float(np.asarray(res.signal(f"{e.name}.capacity"))[-1])
    return 2 * np.mean(tq * np.sin(th)) / amplitude, 2 * np.mean(tq * np.cos(th)) / amplitude, cap


F10 = NormalForce.constant(10.0)
ELEMENTS = [
    # (element, amplitudes [rad], twist [rad], rtol) — kernel laws the closed forms describe exactly
    (CoulombFriction.constant_torque(name="c", a="a", b="ground", torque=10.0, v_min=1e-4), (0.005, 0.05), 0.0, 2e-3),
    (
        JenkinsFriction(name="j", a="a", b="ground", stiffness=2000.0, mu=1.0, radius=1.0, normal=F10),
        (0.004, 0.008, 0.02, 0.2),
        0.0,
        2e-3,
    ),
    (
        LuGreFriction(
            name="l",
            a="a",
            b="ground",
            sigma0=1e5,
            sigma1=0.0,
            sigma2=0.0,
            mu_c=0.1,
            mu_s=0.1,
            v_s=0.01,
            radius=0.1,
            normal=NormalForce.constant(1000.0),
        ),
        (0.002, 0.02, 0.2),
        0.0,
        2e-3,
    ),
    (
        ContactSpring(name="cs", a="a", b="ground", stiffness=1e4, gap=0.005, rigid=False, damping=2.0),
        (0.004, 0.02),
        0.002,
        5e-3,
    ),
    (
        EndStop(name="es", a="a", b="ground", stiffness=1e4, stop_angle=0.012, damping=1.0),
        (0.01, 0.02, 0.05),
        0.004,
        5e-3,
    ),
    (
        StagedSpring(
            name="ss", a="a", b="ground", stiffnesses=(1000.0, 5000.0), gaps=(0.0, 0.01), compression_only=False
        ),
        (0.005, 0.02),
        0.003,
        5e-3,
    ),
    (
        StagedSpring(name="sc", a="a", b="ground", stiffnesses=(1000.0, 5000.0), gaps=(0.002, 0.01)),
        (0.005, 0.02),
        0.006,
        5e-3,
    ),
]


@pytest.mark.parametrize("e, amplitudes, twist, rtol", ELEMENTS, ids=[x[0].name for x in ELEMENTS])
def test_describing_function_against_the_kernels_first_harmonic(e, amplitudes, twist, rtol):
    f = 5.0
    for A in amplitudes:
        k1, k2, cap = _kernel_first_harmonic(e, A, twist=twist, f=f)
        eq = describing_function(e, amplitude=A, twist=twist, capacity=cap)
        scale = max(abs(k1), abs(k2))
        assert eq.stiffness == pytest.approx(k1, rel=rtol, abs=rtol * scale), (A, "in phase")
        assert eq.loss_stiffness + 2 * np.pi * f * eq.damping == pytest.approx(k2, rel=rtol, abs=rtol * scale), (
            A,
            "quadrature",
        )


def test_backlash_describing_function_is_its_sharp_limit():
    """The arctangent-smoothed backlash differs from the sharp dead zone by its rounding (width ~g/s):
    within 1 % of k at s = 50, and closer as s grows."""
    errs = []
    for s in (50.0, 500.0):
        e = Backlash(name="bl", a="a", b="ground", stiffness=1e4, half_gap=0.01, sharpness=s)
        for A in (0.012, 0.02, 0.05):
            k1, k2, _ = _kernel_first_harmonic(e, A)
            errs.append(abs(describing_function(e, amplitude=A).stiffness - k1) / 1e4)
            assert abs(k2) < 1e-6 * 1e4
    assert max(errs[:3]) < 0.01 and max(errs[3:]) < 0.1 * max(errs[:3])


def test_lugre_with_stribeck_and_bristle_damping_stays_close():
    """With F_s > F_c and σ1 > 0 (left out of the closed form) the first harmonic is still within 15 %."""
    e = LuGreFriction(
        name="l",
        a="a",
        b="ground",
        sigma0=1e5,
        sigma1=300.0,
        sigma2=0.5,
        mu_c=0.1,
        mu_s=0.12,
        v_s=0.01,
        radius=0.1,
        normal=NormalForce.constant(1000.0),
    )
    for A in (0.002, 0.02, 0.2):
        k1, k2, cap = _kernel_first_harmonic(e, A)
        eq = describing_function(e, amplitude=A, capacity=cap)
        assert abs(eq.stiffness - k1) <= 0.15 * max(abs(k1), abs(k2))
        assert abs(eq.loss_stiffness + 2 * np.pi * 5.0 * eq.damping - k2) <= 0.15 * max(abs(k1), abs(k2))


def test_ramp_fraction_limits():
    assert ramp_fraction(-2.0) == 1.0 and ramp_fraction(2.0) == 0.0 and ramp_fraction(0.0) == pytest.approx(0.5)
    assert ramp_fraction(0.3) + ramp_fraction(-0.3) == pytest.approx(1.0)
    with pytest.raises(ParameterError, match="amplitude"):
        describing_function(EndStop(name="es", a="a", b="ground", stiffness=1.0, stop_angle=0.1), amplitude=0.0)


def test_equivalent_coulomb_on_a_sdof_is_solved_at_its_own_frequency():
    """A spring-mass with Coulomb friction: loss stiffness 4F/(πA) → ζ = 4F/(πA)/(2k) at ω = ω_n (the
    hysteretic damping does not shift |λ| from ω_n)."""
    J, k, F, A = 0.1, 4e4, 20.0, 0.01
    m = Model(
        name="cf",
        inertias=(Inertia(name="a", inertia=J),),
        elements=(
            Spring(name="k", a="a", b="ground", stiffness=k),
            CoulombFriction.constant_torque(name="f", a="a", b="ground", torque=F),
        ),
    )
    r = modes(linearize(m, friction="equivalent", amplitude=A))
    wn = math.sqrt(k / J)
    c_eq = 4 * F / (math.pi * A) / wn
    assert r.modal_frequencies == pytest.approx([wn / (2 * math.pi)], rel=1e-6)
    assert r.damping_ratios == pytest.approx([c_eq / (2 * math.sqrt(k * J))], rel=1e-6)
    assert r.amplitudes == {"f": A}


def test_arc_spring_dmf_mode_by_friction_state():
    """The arc-spring preset at 2000 rpm: stuck shows only the quasi-rigid ≈ 2 Hz mode; sliding the DMF mode
    near 33 Hz (the arc spring between primary and secondary); the equivalent linearisation keeps it at a
    large twist amplitude (friction slips: damped but oscillatory) and damps it out at a small one."""
    model = build_preset("arc-spring-5-mass").with_speed(2000 * math.pi / 30)
    stuck = modes(linearize(model, friction="stuck"), f_max=300)
    assert not np.any((stuck.modal_frequencies > 25) & (stuck.modal_frequencies < 40))
    sliding = modes(linearize(model, friction="sliding"), f_max=300)
    dmf = sliding.modal_frequencies[(sliding.modal_frequencies > 30) & (sliding.modal_frequencies < 35)]
    assert dmf.size == 1
    big = modes(linearize(model, friction="equivalent", amplitude=math.radians(20)), f_max=300)
    sel = (big.modal_frequencies > 30) & (big.modal_frequencies < 35)
    assert (
        sel.sum() == 1 and big.damping_ratios[sel][0] > sliding.damping_ratios[sliding.modal_frequencies == dmf[0]][0]
    )
    small = modes(linearize(model, friction="equivalent", amplitude=math.radians(0.5)), f_max=300)
    assert not np.any((small.modal_frequencies > 30) & (small.modal_frequencies < 35))
    assert set(big.amplitudes) == set(equivalent_elements(model))


def test_equivalent_amplitude_errors():
    model = build_preset("arc-spring-5-mass")
    with pytest.raises(ParameterError, match="amplitude"):
        linearize(model, friction="equivalent")
    with pytest.raises(ParameterError, match="no friction or clearance"):
        linearize(model, friction="equivalent", amplitude=0.1, amplitudes={"S2": 0.1})
    with pytest.raises(ParameterError, match="only applies"):
        linearize(model, friction="sliding", amplitude=0.1)
    with pytest.raises(ParameterError, match="friction"):
        linearize(model, friction="locked")
    lin = linearize(model, friction="equivalent", amplitude=0.1, amplitudes={"seal": 0.02})
    assert lin.amplitudes["seal"] == 0.02 and lin.amplitudes["F1"] == 0.1


def test_campbell_names_its_frequencies_and_takes_the_friction_state():
    model = build_preset("arc-spring-5-mass")
    speeds = np.array([1000.0, 1500.0, 2000.0]) * math.pi / 30
    c = campbell(model, speeds, orders=(2.0,), friction="equivalent", amplitude=math.radians(20), f_max=150)
    assert c.modal_frequencies.shape == c.damped_frequencies.shape
    ok = np.isfinite(c.modal_frequencies)
    assert np.all(c.damped_frequencies[ok] <= c.modal_frequencies[ok])
    assert c.friction == "equivalent" and c.amplitudes["F1"] == pytest.approx(math.radians(20))
    for q, _k, n_rpm, f in c.crossings:
        assert f == pytest.approx(q * n_rpm / 60, rel=1e-9)
