"""PolynomialSpring T = k1·δ + k2·δ² + k3·δ³: kernel against the plain-Python reference, the element's
own tangent and potential against its torque, and energy conservation of an undamped two-inertia chain."""

import numpy as np
import pytest

from dmflab.errors import ParameterError
from dmflab.models import Inertia, Model, PolynomialSpring, Spring
from dmflab.solvers.assembly import assemble
from dmflab.solvers.kernel import rhs
from dmflab.solvers.reference import ReferenceRHS
from dmflab.solvers.simulate import simulate

POLY = PolynomialSpring(name="poly", a="a", b="b", k1=300.0, k2=-2.0e3, k3=5.0e5, ratio=1.5)


def _chain(poly=POLY):
    return Model(
        name="poly-chain",
        inertias=(Inertia(name="a", inertia=0.02, angle0=0.03), Inertia(name="b", inertia=0.01)),
        elements=(poly, Spring(name="ground_spring", a="b", b="ground", stiffness=200.0)),
        speed=0.0,
    )


def test_torque_tangent_and_potential_are_consistent():
    """k_t = dT/dδ and T = dV/dδ (central differences, error O(h²) ≈ 1e-10 relative)."""
    h = 1e-6
    for d in (-0.08, -0.01, 0.0, 0.02, 0.1):
        assert POLY.torque(d) == pytest.approx(300 * d - 2e3 * d**2 + 5e5 * d**3, rel=1e-14, abs=1e-14)
        assert POLY.tangent_stiffness(d) == pytest.approx((POLY.torque(d + h) - POLY.torque(d - h)) / (2 * h), rel=1e-7)
        assert POLY.torque(d) == pytest.approx(
            (POLY.potential_energy(d + h) - POLY.potential_energy(d - h)) / (2 * h), rel=1e-7, abs=1e-9
        )


def test_kernel_equals_reference_at_random_states():
    model = _chain()
    asm = assemble(model)
    ref = ReferenceRHS(model, asm)
    rng = np.random.default_rng(7)
    work = asm.work()
    for _ in range(30):
        y = rng.standard_normal(asm.n_state) * np.array([0.1, 0.1, 5.0, 5.0])
        dk = np.zeros(asm.n_state)
        rhs(0.0, y, asm.ip, asm.fp, work, dk)
        dr = ref(0.0, y)
        assert np.max(np.abs(dk - dr) / np.maximum(np.abs(dk), 1.0)) < 1e-10
        # and against the equation written out: δ = φa/r − φb, torque −T/r on a, +T on b
        d = y[0] / 1.5 - y[1]
        T = POLY.torque(d)
        assert dk[2] == pytest.approx(-T / 1.5 / 0.02, rel=1e-10, abs=1e-9)
        assert dk[3] == pytest.approx((T - 200.0 * y[1]) / 0.01, rel=1e-10, abs=1e-9)


def test_undamped_chain_conserves_energy():
    """E = ½·Σ J·φ̇² + V_poly(δ) + ½·k·φb² is constant; the drift of a 1e-10 rtol integration over
    ~10 periods of the ~25 Hz motion is ≪ 1e-6·E."""
    model = _chain()
    res = simulate(model, duration=0.5, n_output=501, rtol=1e-10)
    y = res.states
    d = y[:, 0] / 1.5 - y[:, 1]
    E = (
        0.5 * 0.02 * y[:, 2] ** 2
        + 0.5 * 0.01 * y[:, 3] ** 2
        + np.array([POLY.potential_energy(x) for x in d])
        + 0.5 * 200.0 * y[:, 1] ** 2
    )
    assert E[0] > 0.01 * np.max(0.5 * 0.02 * y[:, 2] ** 2)
    assert np.max(np.abs(E - E[0])) < 1e-6 * E[0]
    # the cubic term matters at this amplitude: |k3·δ³| reaches a good part of |k1·δ|
    assert np.max(np.abs(5e5 * d**3)) > 0.3 * np.max(np.abs(300 * d))


def test_bad_coefficients_are_named():
    with pytest.raises(ParameterError, match="poly.k1"):
        PolynomialSpring(name="poly", a="a", b="ground", k1=-1.0)
    with pytest.raises(ParameterError, match="poly.k3"):
        PolynomialSpring(name="poly", a="a", b="ground", k1=1.0, k3=float("nan"))
