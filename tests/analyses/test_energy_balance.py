"""Energy balance per element group (analyses/energy.py).

Over a steady-state period the drive work equals the dissipation of the elements (stored energies are
periodic); the loop area is another quantity and is reported beside it, never as the dissipation.
"""

from __future__ import annotations

import math

import pytest

from dmflab.analyses.hysteresis import hysteresis_loop, running_loop
from dmflab.models import build_preset
from dmflab.models.elements import Spring, ViscousDamper
from dmflab.models.network import Inertia, Model

DEG = math.pi / 180
RPM = math.pi / 30
CLOSURE = 5e-3  # issue 15: the balance closes within 0.5 % for every preset


def _check(loop):
    eb = loop.energy
    assert loop.steady_kind == "periodic"
    assert eb.drive_work == loop.drive_work
    assert abs(eb.closure_error) < CLOSURE
    # springs store and return: their net is the quadrature error only
    assert abs(eb.groups["conservative"]) < 1e-3 * abs(eb.input_work)
    return eb


def test_viscous_damper_closed_form():
    """T = c·θ̇ driven with θ0·sin ωt: ∮ T dθ = π·c·ω·θ0², all of it in the viscous group."""
    c, k, th0, f = 2.0, 500.0, 0.1, 3.0
    m = Model(
        name="kv",
        inertias=(Inertia(name="primary", inertia=0.1), Inertia(name="secondary", inertia=0.1)),
        elements=(
            Spring(name="k", a="primary", b="secondary", stiffness=k),
            ViscousDamper(name="c", a="primary", b="secondary", damping=c),
        ),
    )
    loop = hysteresis_loop(m, amplitude=th0, frequency=f, driven="primary", held="secondary")
    exact = math.pi * c * 2 * math.pi * f * th0**2
    eb = _check(loop)
    assert loop.drive_work == pytest.approx(exact, rel=1e-5)
    assert eb.groups["viscous"] == pytest.approx(exact, rel=1e-5)
    assert loop.loop_area == pytest.approx(exact, rel=1e-3)  # held torque = drive torque here


@pytest.mark.parametrize("speed_rpm", [0.0, 2000.0])
def test_arc_spring_rig_loop_closes(speed_rpm):
    loop = hysteresis_loop(build_preset("arc-spring-5-mass"), amplitude=40 * DEG, frequency=0.5, speed=speed_rpm * RPM)
    eb = _check(loop)
    assert eb.groups["friction"] > 0.99 * eb.dissipated


def test_heavy_duty_running_loop_closes_with_impact_losses():
    """000 at 800 rpm: LuGre, viscous (caps, f_ps) and contacts; the rigid caps' impacts are counted in
    the contacts group (measured: 20.72 J drive work, 10.17 friction, 9.62 viscous, 0.90 contacts)."""
    loop = running_loop(build_preset("heavy-duty-sliding-shoe"), speed=800 * RPM)
    eb = _check(loop)
    assert eb.impacts > 0 and eb.impact_loss > 0
    # closed rigid contacts add only their drift stabilisation (measured −0.002 J) to the impacts
    assert eb.groups["contacts"] == pytest.approx(eb.impact_loss, rel=0.01)
    for g in ("friction", "viscous"):
        assert eb.groups[g] > 0.3 * eb.dissipated
    # the order-filtered loop's area is not the drive work
    assert loop.loop_area != pytest.approx(loop.drive_work, rel=1e-3)


def test_heavy_duty_rig_closes_through_the_cardan_joint():
    """The rig motor turns at constant speed: its work reaches the DMF through the universal joint's
    kinematics (energy.py docstring), and the balance still closes."""
    loop = running_loop(build_preset("heavy-duty-rig"), speed=800 * RPM)
    eb = _check(loop)
    assert eb.drive_work > 0


@pytest.mark.parametrize("frequency, area_low", [(30.0, 0.05), (47.0, 0.6)])
def test_fractional_002_drive_work_is_not_the_loop_area(frequency, area_low):
    """002 at 30 and 47 Hz: the balance closes; the loop area at the held side is 7 % / 73 % below the
    drive work (measured 8.30 vs 8.89 J and 7.07 vs 26.10 J), as the issue reported."""
    loop = hysteresis_loop(build_preset("equivalent-fractional"), amplitude=3.5 * DEG, frequency=frequency, speed=0.0)
    eb = _check(loop)
    assert eb.groups["fractional"] > 0.3 * eb.dissipated
    assert loop.loop_area < (1 - area_low) * loop.drive_work


def test_driveline_rig_loop_closes():
    loop = hysteresis_loop(build_preset("driveline-4cyl"), amplitude=10 * DEG, frequency=5.0, speed=1500 * RPM)
    eb = _check(loop)
    assert eb.groups["friction"] > 0 and eb.groups["viscous"] > 0


def test_as_dict_names_both_quantities():
    loop = hysteresis_loop(build_preset("arc-spring-5-mass"), amplitude=20 * DEG, frequency=0.5, speed=0.0)
    d = loop.as_dict()
    assert d["drive_work_J"] == loop.drive_work and d["loop_area_J"] == loop.metrics.loop_area
    assert set(d["energy_balance"]["groups_J"]) == {
        "friction",
        "viscous",
        "contacts",
        "fractional",
        "conservative",
        "other",
    }
    assert "dissipated_energy" not in d["metrics"]


@pytest.mark.parametrize("absorber", [2.0, 1.0])
def test_driveline_under_engine_torque_closes_with_the_pendulum(absorber):
    """driveline-4cyl at 1250 rpm under its own engine torque, over one engine cycle (2 revolutions):
    the engine's work (an applied torque, "other" input) equals the dissipation; the nonlinear
    pendulum (absorber 2) dissipates ∮ T·θ̇_carrier dt at the carrier's absolute speed, part of it drawn
    from the mean rotation — counted that way the balance closes as with the linear absorber (1)."""
    from dmflab.analyses.energy import energy_balance
    from dmflab.analyses.steady_state import periodic_steady_state
    from dmflab.solvers.assembly import assemble

    model = build_preset("driveline-4cyl", {"absorber": absorber})
    asm = assemble(model)
    period = 4 * math.pi / model.speed
    ss = periodic_steady_state(asm, period, tol=1e-6)
    assert ss.kind == "periodic"
    eb = energy_balance(asm, ss.final_state, float(ss.time[-1]), period)
    assert eb.input_work > 1.0
    assert abs(eb.closure_error) < CLOSURE
    assert abs(eb.groups["conservative"]) < 1e-3 * abs(eb.input_work)
    # the absorber's own losses (viscous along the path, Coulomb, stops) are positive and small
    assert 0.0 < eb.groups["other"] < 0.1 * eb.input_work


@pytest.mark.slow
def test_adaptive_quadrature_matches_the_densest_trapezoid():
    """The default sampling stops doubling when the trapezoid sums at N and N/2 agree within
    ADAPTIVE_TOL (step halving); the result must agree with the trapezoid on all 2**17 outputs of
    the same period — an independent, fixed-resolution evaluation — within a few times that tolerance
    (the rule's error is O(h) at stick–slip transitions, so the N-sample sums are within ~ΔN of the limit)."""
    from dmflab.analyses import energy as E
    from dmflab.analyses.rig import torsion_rig
    from dmflab.analyses.steady_state import periodic_steady_state
    from dmflab.solvers.assembly import assemble

    rig = torsion_rig(build_preset("arc-spring-5-mass"), amplitude=40 * DEG, frequency=0.5, speed=2000 * RPM)
    asm = assemble(rig)
    ss = periodic_steady_state(
        asm, 2.0, tol=1e-4, samples=360, observe=["primary.torque"], preroll=0.5, start_friction="sliding"
    )
    args = (asm, ss.states[0], float(ss.time[0]), 2.0)
    adaptive = E.energy_balance(*args, driven="secondary", rtol=1e-6)
    dense = E.energy_balance(*args, driven="secondary", rtol=1e-6, samples=2**17)
    assert dense.samples == 2**17
    assert E.ADAPTIVE_START <= adaptive.samples < dense.samples  # it did stop early here
    scale = abs(dense.drive_work)
    assert abs(adaptive.drive_work - dense.drive_work) < 4 * E.ADAPTIVE_TOL * scale
    for name, w in dense.elements.items():
        assert abs(adaptive.elements[name] - w) < 4 * E.ADAPTIVE_TOL * scale, name
    assert abs(adaptive.closure_error) < CLOSURE


def test_explicit_samples_are_used_as_given_and_checked():
    from dmflab.analyses.energy import energy_balance
    from dmflab.errors import ParameterError
    from dmflab.solvers.assembly import assemble

    c, k, th0, f = 2.0, 500.0, 0.1, 3.0
    m = Model(
        name="kv",
        inertias=(Inertia(name="primary", inertia=0.1), Inertia(name="secondary", inertia=0.1)),
        elements=(
            Spring(name="k", a="primary", b="secondary", stiffness=k),
            ViscousDamper(name="c", a="primary", b="secondary", damping=c),
        ),
    )
    loop = hysteresis_loop(m, amplitude=th0, frequency=f, driven="primary", held="secondary", energy=False)
    from dmflab.analyses.rig import torsion_rig

    asm = assemble(torsion_rig(m, amplitude=th0, frequency=f, driven="primary", held="secondary"))
    eb = energy_balance(asm, loop.final_state, 0.0, 1 / f, driven="primary", samples=1000)
    assert eb.samples == 1000
    # trapezoid of a sinusoid's power over whole periods is exact up to the integrator: π·c·ω·θ0²
    assert eb.groups["viscous"] == pytest.approx(math.pi * c * 2 * math.pi * f * th0**2, rel=1e-4)
    with pytest.raises(ParameterError, match="samples"):
        energy_balance(asm, loop.final_state, 0.0, 1 / f, samples=1)
