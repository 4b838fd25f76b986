"""Centrifugal pendulum absorber with exact path kinematics (elements.CentrifugalPendulum).

Closed forms: small-swing order n = sqrt(R/ℓ) on a carrier held at speed; the circular path's order
falls with amplitude as the plain pendulum's (ℓ·φ̈ = −R·Ω²·sin φ, period 4·K(sin(φ0/2))/(n·Ω), checked
against an independent solve_ivp of that 1-DOF equation); the epicycloid keeps its order at every
amplitude; a free-spinning carrier with a pendulum conserves angular momentum and energy; the stops
limit the swing; at small swings the element is the linear PendulumAbsorber.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from dmflab.models import (
    CentrifugalPendulum,
    CoulombFriction,
    Inertia,
    Model,
    OrderMotion,
    PendulumAbsorber,
    PrescribedMotion,
    Spring,
    ViscousDamper,
)
from dmflab.solvers.assembly import assemble
from dmflab.solvers.kernel import rhs
from dmflab.solvers.reference import ReferenceRHS
from dmflab.solvers.simulate import simulate

OMEGA = 200.0  # carrier speed [rad/s]
R0, N, MASS = 0.08, 2.0, 0.5


def _held(path, **kw):
    e = CentrifugalPendulum(name="p", a="carrier", mass=MASS, radius=R0, order=N, path=path, **kw)
    m = Model(
        name="held",
        inertias=(Inertia(name="carrier", inertia=0.05),),
        elements=(e,),
        motions=(PrescribedMotion(node="carrier"),),
        speed=OMEGA,
    )
    return e, assemble(m)


def _swing(path, phi0, duration, **kw):
    e, asm = _held(path, **kw)
    y0 = asm.y0.copy()
    y0[asm.state_index("p.arc")] = phi0 * e.length
    res = simulate(asm, duration=duration, rtol=1e-10, n_output=20001, initial_state=y0)
    return e, res


def _period(t, x):
    """Mean period from the upward zero crossings (linear interpolation) [s]."""
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return float(np.mean(np.diff(tc)))


@pytest.mark.parametrize("path", ["circular", "epicycloid"])
def test_small_swing_order(path):
    """Small swings on a carrier held at Ω: s = s0·cos(n·Ω·t), n = sqrt(R/ℓ) for the circular path."""
    e, res = _swing(path, 1e-4, 0.1)
    phi = res.signal("p.twist")
    assert np.max(np.abs(phi - 1e-4 * np.cos(N * OMEGA * res.time))) < 1e-4 * 1e-4
    if path == "circular":
        assert math.sqrt(e.pivot_radius / e.length) == pytest.approx(N, rel=1e-12)
        c = CentrifugalPendulum.circular(name="q", a="x", mass=1.0, pivot_radius=0.064, length=0.016)
        assert (c.radius, c.order) == (pytest.approx(0.08), pytest.approx(2.0))


@pytest.mark.parametrize("phi0_deg", [20.0, 40.0, 60.0])
def test_circular_order_falls_with_amplitude(phi0_deg):
    """Circular path: the plain pendulum in the centrifugal field, ℓ·φ̈ = −R·Ω²·sin φ. Its order at
    amplitude φ0 is n·π/(2·K(sin(φ0/2))): checked against solve_ivp of that equation and the closed form."""
    phi0 = math.radians(phi0_deg)
    e, res = _swing("circular", phi0, 0.25, travel=math.radians(80.0))
    order = 2 * math.pi / (_period(res.time, res.signal("p.twist")) * OMEGA)
    closed = N * math.pi / (2 * ellipk(math.sin(phi0 / 2) ** 2))
    sol = solve_ivp(
        lambda t, z: [z[1], -(e.pivot_radius / e.length) * OMEGA**2 * math.sin(z[0])],
        (0, 0.25),
        [phi0, 0.0],
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
    )
    tt = np.linspace(0, 0.25, 20001)
    independent = 2 * math.pi / (_period(tt, sol.sol(tt)[0]) * OMEGA)
    assert order == pytest.approx(closed, rel=2e-5)
    assert order == pytest.approx(independent, rel=2e-5)
    # the softening is real: ≈ φ0²/16 to leading order (0.8 % at 20°, 3 % at 40°, 7 % at 60°)
    assert order < N * (1 - 0.9 * phi0**2 / 16)


@pytest.mark.parametrize("phi0_deg", [10.0, 40.0, 55.0])
def test_epicycloid_order_constant(phi0_deg):
    """Tautochronic path: order n at every amplitude inside the path's existence (64° for n = 2)."""
    e, res = _swing("epicycloid", math.radians(phi0_deg), 0.25, travel=math.radians(60.0))
    order = 2 * math.pi / (_period(res.time, res.signal("p.twist")) * OMEGA)
    assert order == pytest.approx(N, rel=1e-5)
    phi = res.signal("p.twist")
    assert np.max(np.abs(phi - math.radians(phi0_deg) * np.cos(N * OMEGA * res.time))) < 1e-5


@pytest.mark.parametrize("path", ["circular", "epicycloid"])
def test_free_carrier_conserves_momentum_and_energy(path):
    """Carrier + pendulum, no external torque, no damping: H = J·θ̇ + m·(G·θ̇ + h·ṡ) and
    E = ½J·θ̇² + ½m·(ṡ² + G·θ̇² + 2h·θ̇·ṡ) stay constant while the swing trades speed with the carrier."""
    J = 0.004  # a light carrier, so that the exchange is large (its speed varies by several %)
    e = CentrifugalPendulum(name="p", a="carrier", mass=MASS, radius=R0, order=N, path=path, travel=math.radians(60.0))
    m = Model(name="free", inertias=(Inertia(name="carrier", inertia=J),), elements=(e,), speed=OMEGA)
    asm = assemble(m)
    y0 = asm.y0.copy()
    y0[asm.state_index("p.arc")] = math.radians(50.0) * e.length
    res = simulate(asm, duration=0.1, rtol=1e-10, n_output=2001, initial_state=y0)
    w = res.speed("carrier")
    s = res.states[:, asm.state_index("p.arc")]
    sd = res.states[:, asm.state_index("p.arc_rate")]
    G, _, h, _ = np.array([e.path_terms(x) for x in s]).T
    H = J * w + MASS * (G * w + h * sd)
    E = 0.5 * J * w**2 + 0.5 * MASS * (sd**2 + G * w**2 + 2 * h * w * sd)
    assert np.ptp(w) / OMEGA > 0.02
    assert np.ptp(H) / abs(H[0]) < 1e-7
    assert np.ptp(E) / E[0] < 1e-7
    # the recorded element torque is the whole reaction on the carrier: J·θ̈ = −T
    acc = res.acceleration("carrier")
    assert np.max(np.abs(J * acc + res.torque("p"))) < 1e-6 * np.max(np.abs(res.torque("p")))


def test_stops_limit_the_swing():
    """Thrown with the energy of a 60° free swing, the pendulum is held near its ±35° stops."""
    travel = math.radians(35.0)
    e, asm = _held("circular", travel=travel, stop_stiffness=1e7, stop_damping_ratio=0.2)
    y0 = asm.y0.copy()
    # free swing φ̈ = −n²Ω²·sin φ: ½φ̇0² = n²Ω²·(1 − cos φ_free)
    phi_free = math.radians(60.0)
    y0[asm.state_index("p.arc_rate")] = e.length * N * OMEGA * 2 * math.sin(phi_free / 2)
    res = simulate(asm, duration=0.1, rtol=1e-8, n_output=20001, initial_state=y0)
    phi = res.signal("p.twist")
    state = res.signal("p.state")
    assert np.max(np.abs(phi)) < travel * 1.15
    assert np.max(np.abs(phi)) > travel
    assert set(np.unique(state)) == {-1.0, 0.0, 1.0}
    # the stop's damping dissipates: the swing decays towards free swings inside the travel
    assert np.max(np.abs(phi[-2000:])) < np.max(np.abs(phi[:2000]))


def _pair(absorber, amplitude):
    """Primary prescribed with an order-2 fluctuation, spring + damper to the carrier, absorber on it."""
    J_a = 0.05
    inert = [Inertia(name="primary", inertia=0.2), Inertia(name="carrier", inertia=J_a)]
    els = [
        Spring(name="k", a="primary", b="carrier", stiffness=800.0),
        ViscousDamper(name="c", a="primary", b="carrier", damping=0.5),
    ]
    if absorber == "linear":
        inert.append(Inertia(name="abs", inertia=MASS * R0**2))
        els.append(PendulumAbsorber(name="p", a="carrier", b="abs", order=N))
    else:
        els.append(CentrifugalPendulum(name="p", a="carrier", mass=MASS, radius=R0, order=N, path=absorber))
    return Model(
        name="pair",
        inertias=tuple(inert),
        elements=tuple(els),
        speed=OMEGA,
        root="primary",
        motions=(PrescribedMotion(node="primary", components=(OrderMotion(order=2.1, amplitude=amplitude),)),),
    )


@pytest.mark.parametrize("path", ["circular", "epicycloid"])
def test_small_swing_limit_is_the_linear_absorber(path):
    """At a small swing (≈0.1°) the carrier's speed matches the linear PendulumAbsorber with J_b = m·r0²."""
    amp = 2e-5
    lin = simulate(_pair("linear", amp), duration=0.3, rtol=1e-10, n_output=3001)
    non = simulate(_pair(path, amp), duration=0.3, rtol=1e-10, n_output=3001)
    w_lin, w_non = lin.speed("carrier"), non.speed("carrier")
    assert np.max(np.abs(w_non - w_lin)) < 2e-3 * np.ptp(w_lin)
    # pendulum angle φ = s/ℓ against the linear absorber's twist δ = −s/r0
    e = CentrifugalPendulum(name="p", a="carrier", mass=MASS, radius=R0, order=N)
    phi_lin = -lin.twist("p") * R0 / e.length
    assert np.max(np.abs(non.twist("p") - phi_lin)) < 5e-3 * np.ptp(phi_lin)


@pytest.mark.parametrize("path", ["circular", "epicycloid"])
def test_kernel_matches_reference_with_friction_cluster(path):
    """Kernel and plain-Python reference agree, also where the carrier is in a stuck Karnopp cluster
    (the pendulum's added inertia enters the cluster's inertia) and beyond a stop."""
    e = CentrifugalPendulum(
        name="p",
        a="carrier",
        mass=MASS,
        radius=R0,
        order=N,
        path=path,
        damping=0.3,
        friction=2.0,
        travel=math.radians(40.0),
    )
    m = Model(
        name="cl",
        inertias=(Inertia(name="primary", inertia=0.2), Inertia(name="carrier", inertia=0.05)),
        elements=(
            Spring(name="k", a="primary", b="carrier", stiffness=800.0),
            CoulombFriction.constant_torque(name="f", a="primary", b="carrier", torque=50.0, v_min=0.05),
            e,
        ),
        speed=OMEGA,
        root="primary",
    )
    asm = assemble(m)
    ref = ReferenceRHS(m, asm)
    rng = np.random.default_rng(3)
    work = asm.work()
    ia, isd = asm.state_index("p.arc"), asm.state_index("p.arc_rate")
    for k in range(30):
        y = asm.y0 + rng.standard_normal(asm.n_state) * asm.state_scale * 3
        y[ia] = rng.uniform(-1.2, 1.2) * e.stop_arc
        y[isd] = rng.normal() * 2.0
        if k % 2:
            y[asm.state_index("carrier.speed")] = y[asm.state_index("primary.speed")] + 0.01  # stuck
        dk = np.zeros(asm.n_state)
        rhs(0.01, y, asm.ip, asm.fp, work, dk)
        dr = ref(0.01, y)
        assert np.max(np.abs(dk - dr) / np.maximum(np.abs(dk), 1.0)) < 1e-9


def test_linearised_modes_reduce_to_the_linear_absorber():
    """Linearised at s = 0 the nonlinear absorber gives the linear absorber's modes."""
    from dmflab.analyses.linear import linearize, modes

    lin = modes(linearize(_pair("linear", 0.0)))
    non = modes(linearize(_pair("circular", 0.0)))
    assert non.modal_frequencies == pytest.approx(lin.modal_frequencies, rel=1e-5)


def test_harmonic_balance_refuses_clearly():
    from dmflab.analyses.harmonic_balance import supports_harmonic_balance

    assert not supports_harmonic_balance(assemble(_pair("circular", 1e-4)))


def test_validation():
    from dmflab.errors import ParameterError

    with pytest.raises(ParameterError):
        CentrifugalPendulum(
            name="p", a="c", mass=1.0, radius=0.08, order=2.0, path="epicycloid", travel=math.radians(64.0)
        )  # the cusp is at 64.1° for n = 2 (stops 5 % inside)
    with pytest.raises(ParameterError):
        CentrifugalPendulum(name="p", a="c", b="d", mass=1.0, radius=0.08, order=2.0)
    with pytest.raises(ParameterError):
        CentrifugalPendulum(name="p", a="c", mass=1.0, radius=0.08, order=2.0, path="cycloid")
