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
