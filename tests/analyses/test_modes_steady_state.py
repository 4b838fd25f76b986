"""Modes with friction linearised at the operating point's periodic steady state (analyses/linear.py:
steady_state_amplitudes, modes_at_steady_state, campbell(amplitude_source="steady-state")).

* A spring–mass with Coulomb friction under a harmonic torque: the amplitude taken from the steady state
  equals the half range of an independent long simulation from rest, and the loss stiffness is the
  closed-form describing function 4F/(πA) at that amplitude.
* A spring–mass with a Jenkins element (spring in series with a slider): the peak of the nonlinear forced
  response, found by a brute-force frequency sweep of steady states, lies where the equivalent-linear
  model at the peak's own steady state has its modal frequency (the backbone), between the stuck and the
  slipped natural frequencies.
* driveline-4cyl: every element has its own amplitude (the arc spring's is three orders above the gear
  mesh's), each the half range of its twist in an independent simulation.
* The LuGre describing function at a given frequency (quadrature of the kernel's own law, Stribeck rise
  and σ1 included) against the kernel's simulated first harmonic.
* The arc-spring preset with a large 2nd-order torque: a Coulomb element that never leaves its Karnopp
  band is held stuck, the others slide with amplitudes growing along the spring.
"""

import math

import numpy as np
import pytest

from dmflab.analyses.linear import (
    campbell,
    forcing_period,
    linearize,
    modes,
    modes_at_steady_state,
    steady_state_amplitudes,
)
from dmflab.errors import ParameterError
from dmflab.models import Inertia, Model, Spring, ViscousDamper, build_preset
from dmflab.models.elements import CoulombFriction, JenkinsFriction, NormalForce
from dmflab.models.excitations import HarmonicTorque
from dmflab.solvers.simulate import simulate

RPM = math.pi / 30


def _coulomb_oscillator(f, *, J=0.01, k=400.0, F=0.5, T0=2.0):
    """J·φ̈ + k·φ + F·sign φ̇ = T0·cos 2πft (f_n = 31.8 Hz; F < π·T0/4: it slides all the time)."""
    return Model(
        name="coulomb-sdof",
        inertias=(Inertia(name="a", inertia=J),),
        elements=(
            Spring(name="k", a="a", b="ground", stiffness=k),
            CoulombFriction.constant_torque(name="f", a="a", b="ground", torque=F, v_min=1e-3),
        ),
        torques=(HarmonicTorque(node="a", amplitude=T0, frequency=f),),
    )


JENKINS = dict(J=0.01, k0=200.0, kj=800.0, Fj=0.4, c=0.02, T0=0.2)


def _jenkins_oscillator(f):
    """J·φ̈ + c·φ̇ + k0·φ + T_j = T0·cos 2πft, T_j a Jenkins element (k_j in series with a slider of
    capacity F_j): natural frequency 50.3 Hz while it sticks, 22.5 Hz once it slips freely."""
    p = JENKINS
    return Model(
        name="jenkins-sdof",
        inertias=(Inertia(name="a", inertia=p["J"]),),
        elements=(
            Spring(name="k0", a="a", b="ground", stiffness=p["k0"]),
            ViscousDamper(name="c", a="a", b="ground", damping=p["c"]),
            JenkinsFriction(
                name="j", a="a", b="ground", stiffness=p["kj"], mu=1.0, radius=1.0, normal=NormalForce.constant(p["Fj"])
            ),
        ),
        torques=(HarmonicTorque(node="a", amplitude=p["T0"], frequency=f),),
    )


def test_coulomb_amplitude_and_describing_function_from_the_steady_state():
    """At 0.7·f_n: the steady state's half range against a 60-period simulation from rest (the last
    period), and the linear model's loss stiffness H against 4F/(πA) at that measured amplitude."""
    f, F = 0.7 * math.sqrt(400.0 / 0.01) / (2 * math.pi), 0.5
    m = _coulomb_oscillator(f, F=F)
    op = steady_state_amplitudes(m)
    assert op.kind == "periodic" and op.period == pytest.approx(1 / f)
    n = 400
    res = simulate(m, duration=60 / f, output_step=1 / (f * n), rtol=1e-9)
    a_sim = float(np.ptp(np.asarray(res.signal("f.twist"))[-(n + 1) :])) / 2
    e = op.elements["f"]
    # the steady state converges to 1e-3 of the twist range; 60 periods from rest settle further
    assert e.amplitude == pytest.approx(a_sim, rel=2e-3)
    assert not e.stuck and e.capacity == pytest.approx(F)
    # nearly sinusoidal away from resonance: both measures agree to 1 %
    assert e.first_harmonic == pytest.approx(e.half_range, rel=0.01) and e.frequency == pytest.approx(f)
    lin = linearize(
        m, friction="equivalent", amplitudes=op.amplitudes, twists=op.twists, capacities=op.capacities, stuck=op.stuck
    )
    assert lin.H[0, 0] == pytest.approx(4 * F / (math.pi * a_sim), rel=2e-3)
    r = modes_at_steady_state(m)
    assert r.amplitudes == {"f": pytest.approx(a_sim, rel=2e-3)} and r.steady_state.measure == "half-range"
    fh = steady_state_amplitudes(m, measure="first-harmonic").elements["f"]
    assert fh.amplitude == pytest.approx(e.first_harmonic, rel=1e-3) and fh.twist == pytest.approx(fh.mean)


def test_jenkins_resonance_peak_is_the_equivalent_linear_modal_frequency():
    """Brute-force sweep 36–48 Hz (1 Hz, warm-started steady states), peak by a parabola through the three
    highest points. Tolerance 1 %: the describing function is a one-harmonic balance of a waveform that
    yields twice per period (0.25 % here), and the parabola on a 1 Hz grid. The stuck (50.3 Hz) and the
    slipped (22.5 Hz) linearisations and the equivalent one at twice the amplitude are all > 5 % away, so
    an amplitude taken wrongly would fail."""
    fs = np.arange(36.0, 48.5, 1.0)
    amps, y0 = [], None
    for f in fs:
        op = steady_state_amplitudes(_jenkins_oscillator(f), y0=y0)
        assert op.kind == "periodic"
        y0 = op.final_state
        amps.append(op.elements["j"].amplitude)
    amps = np.array(amps)
    i = int(np.argmax(amps))
    assert 0 < i < fs.size - 1, "the peak must lie inside the sweep"
    a, b, _ = np.polyfit(fs[i - 1 : i + 2], amps[i - 1 : i + 2], 2)
    f_peak = -b / (2 * a)
    r = modes_at_steady_state(_jenkins_oscillator(f_peak))
    assert r.modal_frequencies.size == 1
    assert r.modal_frequencies[0] == pytest.approx(f_peak, rel=0.01)
    A = r.amplitudes["j"]
    assert A > JENKINS["Fj"] / JENKINS["kj"]  # it slips at the peak
    p = JENKINS
    for other in (
        math.sqrt((p["k0"] + p["kj"]) / p["J"]) / (2 * math.pi),
        math.sqrt(p["k0"] / p["J"]) / (2 * math.pi),
        modes(linearize(_jenkins_oscillator(f_peak), friction="equivalent", amplitude=2 * A)).modal_frequencies[0],
    ):
        assert abs(other / f_peak - 1) > 0.05


@pytest.mark.slow
def test_driveline_elements_each_have_their_own_amplitude():
    """driveline-4cyl at 1200 rpm, 40 % throttle: the arc spring's half range is ~60× the gear mesh's;
    each matches the last engine cycle of a 40-cycle simulation from the preset's initial state to 1 %
    (its gear and final-drive twists are still settling by ~0.5 %)."""
    m = build_preset("driveline-4cyl").with_speed(1200 * RPM)
    r = modes_at_steady_state(m, f_max=200)
    op = r.steady_state
    assert op.period == pytest.approx(4 * math.pi / (1200 * RPM))  # two crank turns: half orders
    assert set(r.amplitudes) == {"arc_spring", "dmf_hysteresis", "gear_mesh", "final_drive"}
    assert r.amplitudes["arc_spring"] > 50 * r.amplitudes["gear_mesh"]
    assert r.amplitudes["gear_mesh"] != pytest.approx(r.amplitudes["final_drive"], rel=0.1)
    n = 512
    res = simulate(m, duration=40 * op.period, output_step=op.period / n, rtol=1e-7)
    for name in ("arc_spring", "gear_mesh", "final_drive"):
        a_sim = float(np.ptp(np.asarray(res.signal(f"{name}.twist"))[-(n + 1) :])) / 2
        assert op.elements[name].amplitude == pytest.approx(a_sim, rel=0.01), name
    # the same model linearised at one global amplitude (the arc spring's) differs: per-element matters
    one = modes(linearize(m, friction="equivalent", amplitude=r.amplitudes["arc_spring"]), f_max=200)
    assert one.modal_frequencies.size != r.modal_frequencies.size or not np.allclose(
        one.modal_frequencies, r.modal_frequencies, rtol=0.01
    )


def test_arc_spring_stuck_and_sliding_elements_at_the_operating_point():
    """arc-spring-5-mass, T_mean 50 N·m, T_2 400 N·m at 1500 rpm: the first mass stays in its Karnopp band
    (held stuck), the others slide with amplitudes growing towards the secondary's end; with the default
    T_2 = 100 N·m at 2000 rpm every mass and the seal stick (the arc spring is locked by centrifugal friction)."""
    m = build_preset("arc-spring-5-mass", {"T_2": 400.0, "T_mean": 50.0}).with_speed(1500 * RPM)
    op = steady_state_amplitudes(m)
    assert op.stuck == ("F1",)
    amps = [op.elements[f"F{i}"].half_range for i in range(2, 6)]
    assert all(b > a for a, b in zip(amps, amps[1:]))
    lin = linearize(
        m, friction="equivalent", amplitudes=op.amplitudes, twists=op.twists, capacities=op.capacities, stuck=op.stuck
    )
    assert set(lin.amplitudes) == set(op.elements)
    locked = steady_state_amplitudes(build_preset("arc-spring-5-mass").with_speed(2000 * RPM))
    assert set(locked.stuck) == {"F1", "F2", "F3", "F4", "F5", "seal"}


def test_forcing_period_and_errors():
    assert forcing_period(_coulomb_oscillator(20.0)) == pytest.approx(0.05)
    m = build_preset("arc-spring-5-mass").with_speed(3000 * RPM)
    assert forcing_period(m) == pytest.approx(0.5 / 50)  # order 2 at 50 rev/s
    with pytest.raises(ParameterError, match="no periodic excitation"):
        forcing_period(m.with_speed(0.0))
    with pytest.raises(ParameterError, match="measure"):
        steady_state_amplitudes(m, measure="rms")
    with pytest.raises(ParameterError, match="no friction or clearance"):
        steady_state_amplitudes(build_preset("equivalent-fractional"))
    with pytest.raises(ParameterError, match="only apply to friction='equivalent'"):
        campbell(m, np.array([1000, 2000]) * RPM, friction="sliding", amplitude_source="steady-state")
    with pytest.raises(ParameterError, match="not both"):
        campbell(m, np.array([1000, 2000]) * RPM, friction="equivalent", amplitude=0.1, amplitude_source="steady-state")
    with pytest.raises(ParameterError, match="at 0 rpm"):
        campbell(m, np.array([0.0, 1000.0]) * RPM, friction="equivalent", amplitude_source="steady-state")
    with pytest.raises(ParameterError, match="Coulomb"):
        linearize(m, friction="equivalent", amplitude=0.1, stuck=("seal_typo",))


def test_campbell_interpolates_between_the_solved_speeds():
    """Three speeds, steady states at the two ends: the middle speed's amplitude of each element is the
    mean of the ends' (linear in speed), and the tracks exist at every speed."""
    m = build_preset("arc-spring-5-mass", {"T_2": 400.0, "T_mean": 50.0})
    speeds = np.array([1000.0, 1250.0, 1500.0]) * RPM
    c = campbell(
        m,
        speeds,
        orders=(2.0,),
        friction="equivalent",
        amplitude_source="steady-state",
        steady_state_speeds=2,
        f_max=150,
    )
    assert [op.speed for op in c.steady_states] == pytest.approx([speeds[0], speeds[2]])
    lo, hi = (op.elements for op in c.steady_states)
    from dmflab.analyses.linear import _interpolated_operating

    mid = _interpolated_operating(c.steady_states, float(speeds[1]))
    for n in lo:
        assert mid["amplitudes"][n] == pytest.approx(0.5 * (lo[n].amplitude + hi[n].amplitude))
    assert np.all(np.isfinite(c.modal_frequencies[:, 0]))
    assert c.as_dict()["steady_states"][0]["elements"]["F5"]["amplitude_deg"] == pytest.approx(
        math.degrees(lo["F5"].amplitude)
    )


LUGRE_STRIBECK = [
    # (F_s/F_c = 1.2, σ1 > 0: what the closed form leaves out; 000 Table 2's σ0–σ2 ×3 sets, μ_s > μ_c)
    dict(sigma0=1e5, sigma1=300.0, sigma2=0.5, mu_c=0.1, mu_s=0.12, v_s=0.01, radius=0.1, fn=1000.0),
    dict(sigma0=3e5, sigma1=1050.0, sigma2=360.0, mu_c=0.08, mu_s=0.12, v_s=0.01, radius=0.191, fn=300.0),
]


@pytest.mark.parametrize("p", LUGRE_STRIBECK, ids=["stribeck", "heavy-duty-like"])
def test_lugre_describing_function_with_stribeck_against_the_kernel(p):
    """At 5 and 30 Hz and 0.002–0.2 rad: in-phase and quadrature parts within 1e-3 of the largest (the
    simulated loop of the compiled kernel, last of 10–30 periods); the rate-independent closed form
    misses by up to 48 % here (σ1's in-phase part grows with ω), so the frequency is what makes it exact."""
    from test_modes_friction import _kernel_first_harmonic

    from dmflab.analyses.linear import describing_function
    from dmflab.models.elements import LuGreFriction

    kw = {k: v for k, v in p.items() if k != "fn"}
    e = LuGreFriction(name="l", a="a", b="ground", normal=NormalForce.constant(p["fn"]), **kw)
    worst_closed = 0.0
    for f in (5.0, 30.0):
        for A in (0.002, 0.02, 0.2):
            k1, k2, cap = _kernel_first_harmonic(e, A, f=f, periods=10 if A > 0.01 else 30)
            q = describing_function(e, amplitude=A, capacity=cap, frequency=f)
            c = describing_function(e, amplitude=A, capacity=cap)
            scale = max(abs(k1), abs(k2))
            w = 2 * math.pi * f
            assert abs(q.stiffness - k1) < 1e-3 * scale, (f, A, "in phase")
            assert abs(q.loss_stiffness + w * q.damping - k2) < 1e-3 * scale, (f, A, "quadrature")
            worst_closed = max(worst_closed, abs(c.stiffness - k1) / scale)
    assert worst_closed > 0.05


def test_lugre_mode_at_a_given_amplitude_uses_the_law_at_its_own_frequency():
    """One inertia on a spring with a LuGre contact (large σ1, F_s = 1.5·F_c) at a given amplitude: the
    mode's frequency ω solves J·ω² = k + k1(ω) with k1 the in-phase first harmonic of the kernel's own
    simulated loop at that frequency (an independent check of the fixed point), to 0.2 % (the 512-step
    quadrature inside the fixed point); the rate-independent closed form misses it by > 1 %."""
    from test_modes_friction import _kernel_first_harmonic

    from dmflab.models.elements import LuGreFriction

    J, k, A = 0.05, 2.0e4, 0.003
    e = LuGreFriction(
        name="l",
        a="a",
        b="ground",
        sigma0=2e5,
        sigma1=2000.0,
        sigma2=5.0,
        mu_c=0.1,
        mu_s=0.15,
        v_s=0.01,
        radius=0.1,
        normal=NormalForce.constant(800.0),
    )
    m = Model(
        name="lugre-sdof",
        inertias=(Inertia(name="a", inertia=J),),
        elements=(Spring(name="k", a="a", b="ground", stiffness=k), e),
    )
    lin = linearize(m, friction="equivalent", amplitude=A)
    assert len(lin.rate_terms) == 1
    f = modes(lin).modal_frequencies[0]
    k1, _, _ = _kernel_first_harmonic(e, A, f=f, periods=30)
    assert J * (2 * math.pi * f) ** 2 == pytest.approx(k + k1, rel=2e-3)
    closed = k + (lin.rate_terms[0][4].stiffness)
    assert abs(J * (2 * math.pi * f) ** 2 / closed - 1) > 0.01
