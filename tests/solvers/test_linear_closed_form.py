"""Linear systems against closed forms: free vibration, forced response, both integrators."""

import numpy as np
import pytest

from dmflab.models import Harmonic, Inertia, Model, PrescribedMotion, Spring, ViscousDamper
from dmflab.models.excitations import OrderTorque
from dmflab.solvers.simulate import simulate

J1, J2, K = 0.1, 0.05, 500.0


def two_inertia(angle0=0.01, damping=0.0):
    el = [Spring(name="k", a="p", b="s", stiffness=K)]
    if damping:
        el.append(ViscousDamper(name="c", a="p", b="s", damping=damping))
    return Model(
        name="2dof",
        inertias=(Inertia(name="p", inertia=J1, angle0=angle0), Inertia(name="s", inertia=J2)),
        elements=tuple(el),
    )


@pytest.mark.parametrize("method", ["dopri5", "rodas4"])
def test_free_vibration_two_inertias(method):
    """q = θp − θs oscillates at ω = √(k(1/J1 + 1/J2)) with q(0) = 0.01 rad (undamped)."""
    res = simulate(two_inertia(), duration=1.0, method=method, rtol=1e-9, n_output=2001)
    w = np.sqrt(K * (1 / J1 + 1 / J2))
    q = res.relative_angle("p", "s")
    assert np.max(np.abs(q - 0.01 * np.cos(w * res.time))) < 1e-7
    # momentum is conserved: J1 ω1 + J2 ω2 = 0
    mom = J1 * res.speed("p") + J2 * res.speed("s")
    assert np.max(np.abs(mom)) < 1e-9


@pytest.mark.parametrize("method", ["dopri5", "rodas4"])
def test_damped_free_vibration(method):
    c = 2.0
    res = simulate(two_inertia(damping=c), duration=0.5, method=method, rtol=1e-9, n_output=1001)
    jr = J1 * J2 / (J1 + J2)
    wn = np.sqrt(K / jr)
    zeta = c / (2 * np.sqrt(K * jr))
    wd = wn * np.sqrt(1 - zeta**2)
    t = res.time
    q_exact = 0.01 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    assert np.max(np.abs(res.relative_angle("p", "s") - q_exact)) < 1e-7


def test_forced_base_excitation_steady_amplitude():
    """Prescribed base θ0 sin ωt through k, c to a mass J: amplitude ratio |k + icω|/|k − Jω² + icω|."""
    J, k, c, f, a0 = 0.05, 800.0, 1.5, 15.0, 0.002
    m = Model(
        name="base",
        inertias=(Inertia(name="base", inertia=1.0), Inertia(name="m", inertia=J)),
        elements=(Spring(name="k", a="base", b="m", stiffness=k), ViscousDamper(name="c", a="base", b="m", damping=c)),
        motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=a0, frequency=f),)),),
    )
    res = simulate(m, duration=3.0, rtol=1e-9, output_step=1e-4)
    w = 2 * np.pi * f
    expected = a0 * abs((k + 1j * c * w) / (k - J * w**2 + 1j * c * w))
    tail = res.time > 2.0  # transient decays with ζωn ≈ 1.5/(2·0.05) = 15 s⁻¹ → e^(−30)
    amp = 0.5 * (res.angle("m")[tail].max() - res.angle("m")[tail].min())
    assert amp == pytest.approx(expected, rel=2e-4)


def test_order_torque_on_free_rotor_conserves_energy():
    """A rotor at mean speed Ω under T = A·cos(2θ) keeps ½Jω² − (A/2)·sin 2θ constant (exact invariant;
    θ = Ωt + φ is the absolute angle, built from the rotating-frame deviation φ)."""
    J, A, om = 0.2, 50.0, 300.0
    m = Model(
        name="rotor",
        inertias=(Inertia(name="r", inertia=J),),
        torques=(OrderTorque(node="r", orders=(2.0,), amplitudes=(A,)),),
        speed=om,
    )
    res = simulate(m, duration=0.1, rtol=1e-10, n_output=1001)
    theta = om * res.time + res.angle("r")
    w = res.speed("r")
    invariant = 0.5 * J * w**2 - 0.5 * A * np.sin(2 * theta)
    assert np.max(np.abs(invariant - invariant[0])) < 1e-7 * invariant[0]
    # and the speed fluctuation has the first-order amplitude A/(2ΩJ) within 1 %
    assert 0.5 * (w.max() - w.min()) == pytest.approx(A / (2 * om * J), rel=1e-2)


@pytest.mark.parametrize("method, order", [("dopri5", 5), ("rodas4", 4)])
def test_fixed_step_convergence_order(method, order):
    """Fixed-step error falls like h^p (measured p within 0.6 of the method's order)."""
    m = two_inertia()
    w = np.sqrt(K * (1 / J1 + 1 / J2))
    errs = []
    hs = [2e-3, 1e-3, 5e-4]
    for h in hs:
        res = simulate(m, duration=0.2, method=method, fixed_step=h, n_output=201)
        errs.append(np.max(np.abs(res.relative_angle("p", "s") - 0.01 * np.cos(w * res.time))))
    p = np.log(errs[0] / errs[-1]) / np.log(hs[0] / hs[-1])
    assert abs(p - order) < 0.6, (errs, p)


def test_dense_output_accuracy():
    """Output between steps comes from the dense output at the integrator's accuracy."""
    m = two_inertia()
    w = np.sqrt(K * (1 / J1 + 1 / J2))
    coarse = simulate(m, duration=0.3, method="dopri5", rtol=1e-8, output_step=1e-5)
    assert coarse.stats.steps < 0.1 * coarse.time.size  # far fewer steps than samples
    assert np.max(np.abs(coarse.relative_angle("p", "s") - 0.01 * np.cos(w * coarse.time))) < 1e-7
