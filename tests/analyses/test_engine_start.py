"""Engine start and stop through the DMF resonance.

Runs are short (2–2.5 s simulated, 0.25 ms output) and take about a second each.
"""

import math

import numpy as np
import pytest

from dmflab.analyses.engine_start import (ASSUMED, RPM, StartSettings, engine_start, predicted_crossing,
                                          start_model)
from dmflab.models.excitations import EngineTorque, StartingEngine
from dmflab.models.network import Inertia, Model
from dmflab.solvers.simulate import simulate


@pytest.mark.parametrize("preset", ["arc-spring-5-mass", "driveline-4cyl"])
def test_start_reaches_idle_and_stop_comes_to_rest(preset):
    """A start runs up to the governed idle; a stop (fuel cut at idle) ends at rest, without divergence."""
    s = StartSettings()
    start = engine_start(preset, case="start", settings=s)
    last = start.time > start.time[-1] - 0.4
    idle = float(np.mean(start.primary_speed[last])) / RPM
    assert abs(idle - s.idle_rpm) < 0.1 * s.idle_rpm      # proportional governor: a small droop only
    assert start.fuel.max() <= s.max_fuel + 1e-12 and start.fuel[start.time < s.fuel_on_s].max() == 0.0
    assert np.all(np.isfinite(start.twist)) and start.peak_twist < math.radians(90)
    stop = engine_start(preset, case="stop", settings=s)
    assert abs(stop.final_speed) / RPM < 30.0
    assert np.all(stop.fuel[stop.time >= s.fuel_cut_s] == 0.0)
    assert np.all(np.isfinite(stop.twist)) and stop.peak_twist < math.radians(90)


@pytest.mark.parametrize("preset, case, overrides", [
    ("driveline-4cyl", "stop", None),
    # the arc spring's friction (centrifugal + 500 N bias on the end masses) lowers the twist frequency at
    # the crossing by ~20 % (18 Hz against the linear 22.7 Hz): the closed form holds for the frictionless
    # spring, which also shows the DMF hanging in its resonance and going to block.
    ("arc-spring-5-mass", "start", {"mu": 0.0, "T_seal": 0.0}),
])
def test_crossing_speed_matches_the_linear_mode(preset, case, overrides):
    """n_res = 60·f/2 from the linear DMF mode predicts the speed of the largest twist within 20 %, and
    the twist oscillates there at order 2 of the engine speed (within 0.1).

    Measured (2026-12-17): driveline-4cyl stop 332 rpm against 380 (−12 %) with the nonlinear pendulum
    absorber, 330 against 400 (−17 %) with the linear one; the twist rings at 11 Hz where the linear mode
    (no DMF hysteresis friction, absorber at small swing, no stops) has 12.7 Hz. arc-spring-5-mass
    frictionless start: 625 against 682 rpm (−8 %)."""
    r = engine_start(preset, case=case, overrides=overrides)
    assert r.observed_crossing_speed == pytest.approx(r.predicted_crossing_speed, rel=0.2)
    assert r.observed_order == pytest.approx(2.0, abs=0.1)
    assert r.predicted_crossing_speed == pytest.approx(2 * math.pi * r.mode_frequency / 2.0)


@pytest.mark.parametrize("preset, overrides, ratio", [
    ("driveline-4cyl", {"k1_arc": 3.0}, 1.1),
    ("arc-spring-5-mass", {"c_spring": 150.0}, 1.5),
])
def test_slow_passage_gives_larger_twist(preset, overrides, ratio):
    """A weak starter carries the engine through the DMF resonance slowly: the twist envelope there is
    larger than with a strong one (a stated DMF behaviour). The soft springs put the resonance
    (≈ 270 and 375 rpm) inside the cranking speed range, where the starter, not the firing, passes it."""
    weak = engine_start(preset, case="start", overrides=overrides, duration=1.2,
                        settings=StartSettings(starter_stall_torque=120.0))
    strong = engine_start(preset, case="start", overrides=overrides, duration=1.2,
                          settings=StartSettings(starter_stall_torque=300.0))
    assert weak.peak_envelope_twist > ratio * strong.peak_envelope_twist


def test_impacts_counted_at_the_block():
    """With the stop moved into the twist range the block contacts are counted and carry torque."""
    r = engine_start("arc-spring-5-mass", case="start", settings=StartSettings(stop_angle_deg=15.0), duration=1.0)
    assert r.impacts >= 1 and r.peak_stop_torque > 0
    assert len(r.impact_times) == r.impacts
    free = engine_start("arc-spring-5-mass", case="start", duration=1.0)
    assert free.impacts == 0 and free.peak_stop_torque == 0.0


def test_kernel_engine_start_torque_matches_numpy():
    """The compiled TQ_ENGINE_START evaluates StartingEngine.torque (on one free inertia)."""
    eng = StartingEngine(node="crank", engine=EngineTorque(node="crank", misfire=3), fuel_on_time=0.1)
    model = Model(name="one", inertias=(Inertia(name="crank", inertia=0.2),), torques=(eng,), speed=0.0)
    res = simulate(model, duration=0.6, output_step=1e-3)
    t = res.time
    expect = eng.torque(t, res.angle("crank"), res.speed("crank"))
    assert np.max(np.abs(res.node_torque("crank") - expect)) < 1e-9 * np.max(np.abs(expect)) + 1e-9


def test_start_model_is_neutral_gearbox():
    """driveline-4cyl is cut at the gearbox input; every assumed value is within its plausible range."""
    m, _ = start_model("driveline-4cyl")
    assert "ring_gear" not in m.node_names and "rig_left" not in m.node_names
    assert m.centrifugal == "absolute" and m.speed == 0.0
    for name, (value, low, high, unit, why) in ASSUMED.items():
        assert low <= value <= high and unit and why, name
    f, n = predicted_crossing("driveline-4cyl", m)
    assert 5.0 < f < 30.0 and n == pytest.approx(2 * math.pi * f / 2)


@pytest.mark.parametrize("preset", ["arc-spring-5-mass", "driveline-4cyl"])
def test_start_model_rhs_equals_the_reference(preset):
    """Kernel and plain-Python reference agree on the start model (starting engine, absolute-speed
    centrifugal friction, end stops) at random running states."""
    from dmflab.solvers.assembly import assemble
    from dmflab.solvers.kernel import rhs
    from dmflab.solvers.reference import ReferenceRHS

    model, _ = start_model(preset, case="start")
    asm = assemble(model)
    ref = ReferenceRHS(model, asm)
    rng = np.random.default_rng(3)
    work = asm.work()
    nf = asm.n_free
    for _ in range(20):
        y = asm.y0 + rng.standard_normal(asm.n_state) * asm.state_scale * 3
        y[nf:2 * nf] += rng.uniform(20.0, 90.0)
        t = rng.uniform(0.0, 1.0)
        d_kernel = np.zeros(asm.n_state)
        rhs(t, y, asm.ip, asm.fp, work, d_kernel)
        d_ref = ref(t, y)
        scale = np.maximum(np.abs(d_kernel), 1.0)
        assert np.max(np.abs(d_kernel - d_ref) / scale) < 1e-8


def test_settings_validation():
    from dmflab.errors import ParameterError

    with pytest.raises(ParameterError):
        StartSettings(idle_rpm=0.0)
    with pytest.raises(ParameterError):
        StartSettings(max_fuel=1.5)
    with pytest.raises(ParameterError):
        StartSettings(polytropic=float("nan"))
    assert StartSettings(starter_stall_torque=0.0, gearbox_drag=0.0).gearbox_drag == 0.0
    with pytest.raises(ParameterError):
        engine_start("heavy-duty-rig")
