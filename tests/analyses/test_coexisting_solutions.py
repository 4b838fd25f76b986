"""Multi-start search for coexisting periodic solutions (analyses/coexisting.py).

* hardening Duffing inside its bistable band: the two stable orbits (and the saddle when a start
  reaches it) against the roots of the closed-form single-harmonic amplitude equation (Nayfeh & Mook
  1979, §4.1), each checked periodic by an independent scipy integration;
* arc-spring DMF on the torsion rig at ±5°, 20 Hz (001 Table I): the spring masses stick in the
  channel, so the orbits form a continuous family (one neutral multiplier per stuck mass); the
  search reports several members with different dynamic stiffness; the family claim is checked by
  moving a stuck mass within the free angle and finding the perturbed state periodic without Newton.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dmflab.analyses.coexisting import coexisting_solutions
from dmflab.analyses.hysteresis import loop_metrics
from dmflab.analyses.rig import torsion_rig
from dmflab.analyses.shooting import period_map
from dmflab.models.elements import PolynomialSpring, ViscousDamper
from dmflab.models.excitations import Harmonic, PrescribedMotion
from dmflab.models.network import Inertia, Model
from dmflab.models.presets import build_preset
from dmflab.solvers.assembly import assemble

DEG = math.pi / 180
J, K, C, K3, U, F = 0.01, 400.0, 0.1, 4e5, 0.001, 35.0


def _roots():
    """Single-harmonic amplitudes A of J·z̈ + c·ż + k·z + k3·z³ = J·U·ω²·sin ωt: roots in a = A² of
    a·[(k − Jω² + ¾k3·a)² + (cω)²] = (J·U·ω²)²."""
    w = 2 * math.pi * F
    p = np.poly1d([0.75 * K3, K - J * w * w]) ** 2 * np.poly1d([1, 0]) + np.poly1d([(C * w) ** 2, 0]) - (J * U * w * w) ** 2
    r = np.roots(p.coeffs)
    return np.sqrt(np.sort(r[np.abs(r.imag) < 1e-12].real))


def test_duffing_bistable_band_both_stable_orbits():
    m = Model(name="base-duffing", inertias=(Inertia(name="base", inertia=1.0), Inertia(name="rotor", inertia=J)),
              elements=(PolynomialSpring(name="k", a="rotor", b="base", k1=K, k3=K3),
                        ViscousDamper(name="c", a="rotor", b="base", damping=C)),
              motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=U, frequency=F),)),))
    asm = assemble(m)
    roots = _roots()
    assert roots.size == 3   # the closed form says: inside the bistable band
    res = coexisting_solutions(asm, 1 / F, signal="k.twist", free_angle=0.0, slip_speed=0.0, tol=1e-8)
    stable = [o for o in res.orbits if o.stable]
    assert len(stable) == 2 and res.multiple and not res.family
    # single harmonic neglects the 3rd harmonic (~1-2 % of A at A = 0.018 rad): 3 %
    assert stable[0].amplitude == pytest.approx(roots[2], rel=3e-2)
    assert stable[1].amplitude == pytest.approx(roots[0], rel=3e-2)
    for o in res.orbits:
        assert o.method == "shooting" and o.basin_hits >= 1
        if not o.stable:   # a start that lands on the saddle: the middle root, a real μ > 1
            assert o.amplitude == pytest.approx(roots[1], rel=3e-2)
            assert abs(o.multipliers[0].imag) < 1e-9 and o.multipliers[0].real > 1
    # independent: each stable orbit repeats under scipy's integrator (z = θ − u, base u = U sin ωt)
    w = 2 * math.pi * F

    def rhs(t, x):
        z = x[0] - U * math.sin(w * t)
        zd = x[1] - U * w * math.cos(w * t)
        return [x[1], -(K * z + K3 * z**3 + C * zd) / J]

    for o in stable:
        s = solve_ivp(rhs, (0, 1 / F), o.y0, rtol=1e-11, atol=1e-13, method="DOP853", dense_output=True)
        rng = np.ptp(s.sol(np.linspace(0, 1 / F, 65)), axis=1)
        assert np.max(np.abs(s.y[:, -1] - o.y0) / rng) < 1e-6   # the search's tol 1e-8 of the range


@pytest.fixture(scope="module")
def arc_spring_20hz():
    rig = torsion_rig(build_preset("arc-spring-5-mass"), amplitude=5 * DEG, frequency=20.0, speed=0.0,
                      driven="secondary", held="primary")
    asm = assemble(rig)
    res = coexisting_solutions(asm, 1 / 20.0, signal="primary.torque", extra_signals=("secondary.angle", "primary.angle"))
    return asm, res


@pytest.mark.slow
def test_arc_spring_free_angle_is_a_family_of_orbits(arc_spring_20hz):
    asm, res = arc_spring_20hz
    assert res.multiple and res.family and not res.failed
    kd = []
    for o in res.orbits:
        tw = o.extra["secondary.angle"] - o.extra["primary.angle"]
        kd.append(loop_metrics(tw, o.values).dynamic_stiffness * DEG)
        assert o.stable is not False
    # the members differ in where the spring sits in the free play: the dynamic stiffness spreads
    # from ~0 (spring idle, sealing friction only) to > 0.5 N·m/° (a spring end on a stopper)
    assert min(kd) < 0.1 and max(kd) > 0.5
    # the masses stick, so only the sealing friction slips: every member dissipates 4·T_seal·θ0 per
    # cycle (Coulomb friction over a full stroke), whatever the spring stores — 0.2 % for the Karnopp
    # band at the reversals (001 Table I: T_seal = 10 N·m)
    for o in res.orbits:
        tw = o.extra["secondary.angle"] - o.extra["primary.angle"]
        assert loop_metrics(tw, o.values).loop_area == pytest.approx(4 * 10.0 * 5 * DEG, rel=2e-3)
    member = max(res.orbits, key=lambda o: o.neutral)
    assert member.neutral >= 1 and member.multipliers is not None
    # family check: move every stuck mass by 0.2° (inside the 5° free play) — the moved state is
    # itself periodic: one period returns to it without any Newton correction
    nf = asm.n_free
    speeds = member.y0[nf:2 * nf]
    y = member.y0.copy()
    y[:nf] += np.where(np.abs(speeds) < 1e-6, 0.2 * DEG, 0.0)
    moved = period_map(asm, 1 / 20.0, y, rtol=1e-10)
    assert np.max(np.abs(moved[:nf] - y[:nf])) < 1e-3 * DEG
    assert np.max(np.abs(moved[:nf] - member.y0[:nf])) > 0.1 * DEG   # and it is another member


def test_bad_input_names_the_parameter():
    asm = assemble(torsion_rig(build_preset("arc-spring-5-mass"), amplitude=0.05, frequency=10.0, speed=0.0))
    with pytest.raises(Exception, match="signal"):
        coexisting_solutions(asm, 0.1, signal="nope.torque")
    with pytest.raises(Exception, match="period"):
        coexisting_solutions(asm, -1.0, signal="primary.torque")


# ---------------------------------------------------------------- path flags of sweeps

@pytest.mark.slow
def test_dynamic_stiffness_sweep_flags_the_free_angle_and_carries_the_other_loop():
    """The issue's case: ±5°, the 10-point sweep 2–20 Hz warm-starts the spring into one place of its
    free play; the reverse path starts cold at 20 Hz, as the Hysteresis view does, and lands on
    another member of the family. The flag is set there and the other loop is the cold loop."""
    from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
    from dmflab.analyses.hysteresis import hysteresis_loop

    model = build_preset("arc-spring-5-mass")
    sw = dynamic_stiffness_sweep(model, frequencies=np.linspace(2, 20, 10), amplitudes=[5 * DEG], speed=0.0,
                                 method="integration")
    assert sw.path_dependent[0, 0, -1]
    cold = hysteresis_loop(model, amplitude=5 * DEG, frequency=20.0, speed=0.0, energy=False)
    assert sw.other_dynamic_stiffness[0, 0, -1] == pytest.approx(cold.metrics.dynamic_stiffness, rel=1e-3)
    assert sw.other_lag_angle[0, 0, -1] == pytest.approx(cold.metrics.lag_angle, rel=1e-3)
    assert abs(sw.dynamic_stiffness[0, 0, -1] - cold.metrics.dynamic_stiffness) > 0.1 / DEG   # > 0.1 N·m/°
    # unchecked points are never flagged, and flagged ones always carry the other solution
    assert np.all(np.isnan(sw.other_dynamic_stiffness[~sw.path_dependent]))


def test_dynamic_stiffness_sweep_unique_orbit_is_not_flagged():
    """A linear viscoelastic chain (primary – mid – secondary) swept by integration: one orbit per
    frequency, so both paths agree and nothing is flagged."""
    from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
    from dmflab.models.elements import Spring

    m = Model(name="chain3", inertias=(Inertia(name="primary", inertia=0.1), Inertia(name="mid", inertia=0.01),
                                        Inertia(name="secondary", inertia=0.05)),
              elements=(Spring(name="s1", a="mid", b="primary", stiffness=2000.0),
                        ViscousDamper(name="d1", a="mid", b="primary", damping=0.5),
                        Spring(name="s2", a="secondary", b="mid", stiffness=1000.0)))
    sw = dynamic_stiffness_sweep(m, frequencies=np.linspace(5, 40, 6), amplitudes=[2 * DEG], method="integration")
    assert sw.path_dependent is not None and not np.any(sw.path_dependent)


def test_order_track_flags_the_bistable_band_of_an_order_excited_duffing():
    """Base-excited hardening Duffing driven by an order-2 motion: the up-track 30–38 Hz (forcing) stays
    on the upper branch past the closed form's jump-up; the reverse path starts cold at 38 Hz and lands
    on the lower branch, which a down-track also reaches. 34 Hz (one solution) is not flagged."""
    from dmflab.analyses.order_tracking import order_track
    from dmflab.models.excitations import OrderMotion

    m = Model(name="order-duffing", inertias=(Inertia(name="primary", inertia=1.0), Inertia(name="rotor", inertia=J)),
              elements=(PolynomialSpring(name="k", a="rotor", b="primary", k1=K, k3=K3),
                        ViscousDamper(name="c", a="rotor", b="primary", damping=C)),
              motions=(PrescribedMotion(node="primary", components=(OrderMotion(order=2.0, amplitude=U),)),),
              speed=100.0, root="primary")
    speeds = 2 * math.pi * np.linspace(30, 38, 9) / 2
    up = order_track(m, speeds=speeds, orders=(2.0,), signals=("k.twist",), method="integration")
    down = order_track(m, speeds=speeds[::-1], orders=(2.0,), signals=("k.twist",), method="integration",
                       path_check=False)
    a_up, a_down = up.amplitudes["k.twist"][:, 0], down.amplitudes["k.twist"][::-1, 0]
    assert a_up[-1] > 3 * a_down[-1]                       # two branches at 38 Hz
    assert up.path_dependent[-1] and not up.path_dependent[4]
    assert up.other_amplitudes["k.twist"][-1, 0] == pytest.approx(a_down[-1], rel=1e-2)   # check's cycle tol 1e-3
    assert np.isnan(up.other_amplitudes["k.twist"][4, 0])
    assert down.path_dependent is None
