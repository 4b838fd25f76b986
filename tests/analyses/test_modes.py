"""Modes of 2- and 3-DOF systems against closed forms and an independent scipy eigen solve; Campbell
tracking; the driveline's fundamental below 800 rpm in every order (003 §3)."""

import math

import numpy as np
import pytest
import scipy.linalg as sl

from dmflab.analyses.linear import campbell, linearize, mac, modes
from dmflab.models import Inertia, Model, PendulumAbsorber, PrescribedMotion, Spring, ViscousDamper, build_preset


def test_two_inertia_closed_form():
    J1, J2, k = 0.1, 0.05, 500.0
    m = Model(
        name="2",
        inertias=(Inertia(name="a", inertia=J1), Inertia(name="b", inertia=J2)),
        elements=(Spring(name="k", a="a", b="b", stiffness=k),),
    )
    r = modes(linearize(m))
    assert r.modal_frequencies.size == 1
    assert r.modal_frequencies[0] == pytest.approx(math.sqrt(k * (1 / J1 + 1 / J2)) / (2 * math.pi), rel=1e-6)
    shape = r.shapes[0]
    assert shape[1] / shape[0] == pytest.approx(-J1 / J2, rel=1e-6)  # momentum: J1·x1 + J2·x2 = 0


def test_three_dof_against_scipy_and_damping():
    J = np.array([1.0, 2.0, 0.5])
    k1, k2, c = 1000.0, 3000.0, 2.0
    m = Model(
        name="3",
        inertias=tuple(Inertia(name=n, inertia=j) for n, j in zip("abc", J)),
        elements=(
            Spring(name="k1", a="a", b="b", stiffness=k1),
            Spring(name="k2", a="b", b="c", stiffness=k2),
            ViscousDamper(name="d", a="b", b="c", damping=c),
        ),
    )
    r = modes(linearize(m))
    K = np.array([[k1, -k1, 0], [-k1, k1 + k2, -k2], [0, -k2, k2]])
    C = np.array([[0, 0, 0], [0, c, -c], [0, -c, c]])
    w2 = sl.eigh(K, np.diag(J), eigvals_only=True)
    np.testing.assert_allclose(r.undamped_frequencies, np.sqrt(w2[w2 > 1e-9]) / (2 * np.pi), rtol=1e-6)
    # damped: eigenvalues of the state matrix assembled here independently
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(np.diag(J), K), -np.linalg.solve(np.diag(J), C)]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 1e-6]
    np.testing.assert_allclose(np.sort(np.abs(lam)) / (2 * np.pi), r.modal_frequencies, rtol=1e-6)
    np.testing.assert_allclose(
        np.sort(-lam.real / np.abs(lam))[::-1][: r.modal_frequencies.size].min(), r.damping_ratios.min(), rtol=1e-5
    )


def test_campbell_tracks_an_order_tuned_absorber():
    """An order-2 absorber on a held carrier has its mode at exactly 2·Ω: the track follows it and
    crosses the order-2 line everywhere (frequency = 2·speed/2π)."""
    m = Model(
        name="cpva",
        inertias=(
            Inertia(name="carrier", inertia=1.0),
            Inertia(name="abs", inertia=0.01),
            Inertia(name="rotor", inertia=0.2),
        ),
        elements=(
            PendulumAbsorber(name="p", a="carrier", b="abs", order=2.0),
            Spring(name="shaft", a="carrier", b="rotor", stiffness=2e5),
        ),
        motions=(PrescribedMotion(node="carrier"),),
        speed=100.0,
    )
    speeds = np.linspace(100, 400, 7)
    c = campbell(m, speeds, orders=(2.0,), f_max=500)
    k = int(np.nanargmin(np.abs(c.modal_frequencies[0] - 2 * speeds[0] / (2 * np.pi))))
    np.testing.assert_allclose(c.modal_frequencies[:, k], 2 * speeds / (2 * np.pi), rtol=1e-5)
    assert c.mac_min[k] > 0.99
    # the shaft mode (rotor on 2e5 N·m/rad) does not depend on speed
    j = 1 - k
    np.testing.assert_allclose(c.modal_frequencies[:, j], math.sqrt(2e5 / 0.2) / (2 * np.pi), rtol=1e-6)


def test_mac_properties():
    a = np.array([1.0, -0.5, 0.2])
    assert mac(a, 3 * a) == pytest.approx(1.0)
    assert mac(a, np.array([0.5, 1.0, 0.0])) == pytest.approx(0.0, abs=1e-12)


def test_driveline_fundamental_below_800_rpm_in_every_order():
    """003 §3: the fundamental torsional resonance is placed below 800 rpm. With the friction
    stuck or sliding, the DMF mode (the lowest lightly damped mode) lies below 800 rpm even in the
    lowest engine order that matters, the 2nd (and in the 1st)."""
    model = build_preset("driveline-4cyl", {"speed": 800})
    for friction in ("stuck", "sliding"):
        r = modes(linearize(model, friction=friction), f_max=300)
        light = r.modal_frequencies[r.damping_ratios < 0.2]
        f1 = light.min()
        assert f1 * 60 / 2 < 800  # crossing of order 2 [rpm]
        assert f1 * 60 < 800  # and of order 1


def test_operating_point_of_a_wound_up_chain_and_of_an_unrestrained_one():
    """A chain held at one end under a constant torque at the other winds up by T/k per spring
    (the static equilibrium the modes linearise about); two free inertias under a net torque have
    none, and linearising them is a clear ModelError, not a solver's best try."""
    from dmflab.analyses.linear import operating_point
    from dmflab.errors import ModelError
    from dmflab.models.excitations import ConstantTorque

    held = Model(
        name="held",
        inertias=(Inertia(name="base", inertia=1.0), Inertia(name="a", inertia=0.1), Inertia(name="b", inertia=0.2)),
        elements=(
            Spring(name="k1", a="base", b="a", stiffness=1000.0),
            Spring(name="k2", a="a", b="b", stiffness=500.0),
        ),
        motions=(PrescribedMotion(node="base"),),
        torques=(ConstantTorque(node="b", torque=50.0),),
    )
    y = operating_point(held)
    # angles of the free nodes a, b: T/k1 and T/k1 + T/k2
    assert y[0] == pytest.approx(50.0 / 1000.0, rel=1e-9) and y[1] == pytest.approx(50.0 / 1000 + 50.0 / 500, rel=1e-9)
    free = Model(
        name="free",
        inertias=(Inertia(name="a", inertia=0.1), Inertia(name="b", inertia=0.2)),
        elements=(Spring(name="k", a="a", b="b", stiffness=500.0),),
        torques=(ConstantTorque(node="b", torque=50.0),),
    )
    with pytest.raises(ModelError, match="equilibrium"):
        operating_point(free)
