"""The fast steady-state rig evaluator of the effect library against the core (simulate / periodic
steady state), and the vectorised loop metrics against dmflab.analyses.hysteresis.loop_metrics."""

import math

import numpy as np
import pytest

from dmflab.analyses.hysteresis import loop_metrics
from dmflab.diagnosis.effects import (
    DEG,
    ISSUE_VOCABULARY,
    RPM,
    VOCABULARY,
    RigGrid,
    core_rig_torque,
    parse_effects,
    rig_model,
    rig_torque,
)
from dmflab.errors import ParameterError

P = {
    "spring.stiffness_Nm_per_deg": 8.0,
    "viscous_damping.damping_Nms_per_deg": 0.05,
    "coulomb_friction.torque_Nm": 10.0,
    "centrifugal_friction.torque_at_1000rpm_Nm": 3.0,
    "angle_dependent_friction.p1_Nm_per_deg": 0.6,
    "clearance.clearance_deg": 1.5,
    "stiffening_stage.stiffness_Nm_per_deg": 15.0,
    "stiffening_stage.knee_deg": 12.0,
    "stiction.breakaway_excess_Nm": 6.0,
    "stiction.stribeck_speed_deg_s": 8.0,
    "fractional_damping.coefficient_1Hz_Nm_per_deg": 0.8,
    "fractional_damping.order": 0.4,
    "spring_mass.inertia_kgm2": 0.05,
}

CASES = [
    (),
    ("viscous_damping",),
    ("coulomb_friction",),
    ("centrifugal_friction",),
    ("angle_dependent_friction",),
    ("clearance", "coulomb_friction"),
    ("stiffening_stage",),
    ("coulomb_friction", "stiction"),
    ("fractional_damping",),
    (
        "coulomb_friction",
        "angle_dependent_friction",
        "centrifugal_friction",
        "clearance",
        "stiffening_stage",
        "viscous_damping",
    ),
    ("spring_mass",),
    ("angle_dependent_friction", "coulomb_friction", "spring_mass"),
]


@pytest.mark.parametrize("effects", CASES, ids=lambda e: "+".join(e) or "spring")
@pytest.mark.parametrize("cond", [(0.0, 10.0, 1.0, 2000.0), (15.0, 6.0, 3.0, 3000.0)], ids=["centred", "pretwisted"])
def test_rig_torque_matches_core(effects, cond):
    """Same model, two implementations: rig_torque (closed forms, LuGre by exact exponential steps)
    and the compiled kernel. Compared at the grid's phases (j + ½)/m, which the core samples exactly
    (odd samples of 2m per period), so friction jumps are not smeared by interpolation. Tolerance
    5e-4 of the torque half range (LuGre with 2 substeps per phase: 2e-4 measured; everything else
    to rounding), 20× below the 1 % noise of the synthetic data."""
    th0, a, f, rpm = cond
    m = 512  # the workflow's grid: 64 phase bins × 8
    g = RigGrid.build(pretwist=[th0 * DEG], amplitude=[a * DEG], frequency=[f], speed=[rpm * RPM], m=m)
    fast = rig_torque(effects, P, g)[0]
    ph, core = core_rig_torque(
        rig_model(effects, P), pretwist=th0 * DEG, amplitude=a * DEG, frequency=f, speed=rpm * RPM, samples=2 * m
    )
    assert np.allclose(ph[1::2][:m], g.phase, atol=1e-9)
    scale = 0.5 * np.ptp(fast)
    assert np.max(np.abs(core[1::2][:m] - fast)) < 5e-4 * scale


def test_dynamic_metrics_match_loop_metrics():
    from dmflab.diagnosis.dynamic import DynProblem
    from dmflab.diagnosis.measurements import read_dynamic_stiffness

    text = "frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg\n1,0,5,8,5\n5,10,8,9,3\n20,0,2,10,10\n"
    prob = DynProblem(read_dynamic_stiffness(text), samples=1024)
    effects = ("coulomb_friction", "fractional_damping", "stiffening_stage")
    k, lag = prob.predict(effects, P)
    T = rig_torque(effects, P, prob.grid)
    for i in range(3):
        tw = np.append(prob.grid.theta[i], prob.grid.theta[i][0])
        mm = loop_metrics(tw, np.append(T[i], T[i][0]))
        assert k[i] == pytest.approx(mm.dynamic_stiffness * DEG, rel=2e-3)
        assert lag[i] == pytest.approx(mm.lag_angle / DEG, abs=0.02)


def test_vocabulary_and_parsing():
    assert ISSUE_VOCABULARY == (
        "viscous_damping",
        "coulomb_friction",
        "centrifugal_friction",
        "angle_dependent_friction",
        "clearance",
        "stiffening_stage",
        "stiction",
        "fractional_damping",
    )
    assert VOCABULARY[:8] == ISSUE_VOCABULARY and "spring_mass" in VOCABULARY
    with pytest.raises(ParameterError, match="not combined"):
        parse_effects("spring_mass,clearance")
    assert parse_effects("") == ()
    assert parse_effects("stiction") == ("coulomb_friction", "stiction")  # stiction builds on Coulomb friction
    assert parse_effects(" viscous_damping ,coulomb_friction") == ("viscous_damping", "coulomb_friction")
    with pytest.raises(ParameterError, match="unknown effect 'backlash'"):
        parse_effects("backlash")


def test_fractional_closed_form_is_002_steady_state():
    """D^β of A·sin ωt in the steady state is A·ω^β·sin(ωt + βπ/2) (002 eqs 18–20)."""
    g = RigGrid.build(pretwist=[0.0], amplitude=[0.1], frequency=[2.0], speed=[0.0], m=64)
    p = {
        "spring.stiffness_Nm_per_deg": 1e-9,
        "fractional_damping.coefficient_1Hz_Nm_per_deg": 2.0 * DEG * (2 * math.pi) ** 0.5,
        "fractional_damping.order": 0.5,
    }
    T = rig_torque(("fractional_damping",), p, g)[0]
    w = 4 * math.pi
    assert np.allclose(T, 2.0 * w**0.5 * 0.1 * np.sin(2 * math.pi * g.phase + math.pi / 4), atol=1e-9)


# ------------------------------------------------------------------ presliding friction
PRE = dict(P, **{"friction.compliance_deg_per_Nm": 0.01})


@pytest.mark.parametrize("alpha", [1.0, 0.0], ids=["dahl-lugre", "jenkins"])
@pytest.mark.parametrize(
    "effects",
    [
        ("coulomb_friction",),
        ("coulomb_friction", "centrifugal_friction"),
        ("coulomb_friction", "angle_dependent_friction", "centrifugal_friction"),
    ],
    ids=lambda e: "+".join(e),
)
def test_presliding_friction_matches_core(effects, alpha):
    """Dahl's law in the fast evaluation against the core's elements of the same law: α = 1 is
    LuGreFriction with σ1 = σ2 = 0, α = 0 JenkinsFriction (one element carrying the whole capacity).
    The core's normal force is |F0 + taps|, the fast one F0 + |taps|: equal when the spring torque
    keeps its sign over the loop, hence the pretwisted condition for the angle-dependent case.
    Tolerance 1e-3 of the torque half range (measured: ≤ 1.2e-4; Jenkins' capacity-drop relaxation
    with τ = 0.1 ms in the core against an instant one here)."""
    conds = [(15.0, 6.0, 3.0, 3000.0)] + (
        [(0.0, 10.0, 1.0, 2000.0)] if "angle_dependent_friction" not in effects else []
    )
    p = dict(PRE, **{"friction.dahl_exponent": alpha})
    for th0, a, f, rpm in conds:
        m = 512
        g = RigGrid.build(pretwist=[th0 * DEG], amplitude=[a * DEG], frequency=[f], speed=[rpm * RPM], m=m)
        fast = rig_torque(effects, p, g)[0]
        ph, core = core_rig_torque(
            rig_model(effects, p), pretwist=th0 * DEG, amplitude=a * DEG, frequency=f, speed=rpm * RPM, samples=2 * m
        )
        assert np.max(np.abs(core[1::2][:m] - fast)) < 1e-3 * 0.5 * np.ptp(fast)


def test_stiction_with_presliding_matches_core():
    """Stiction's Stribeck term on Dahl's law (α = 1) is the core's LuGre element exactly (000 eq 1)."""
    p = dict(PRE, **{"friction.dahl_exponent": 1.0})
    m = 512
    g = RigGrid.build(pretwist=[0.0], amplitude=[10.0 * DEG], frequency=[1.0], speed=[0.0], m=m)
    fast = rig_torque(("coulomb_friction", "stiction"), p, g)[0]
    ph, core = core_rig_torque(
        rig_model(("coulomb_friction", "stiction"), p),
        pretwist=0.0,
        amplitude=10.0 * DEG,
        frequency=1.0,
        speed=0.0,
        samples=2 * m,
    )
    assert np.max(np.abs(core[1::2][:m] - fast)) < 1e-3 * 0.5 * np.ptp(fast)


def _friction_only(alpha, compliance, amp_deg=1.0, tc=10.0, m=2048):
    g = RigGrid.build(pretwist=[0.0], amplitude=[amp_deg * DEG], frequency=[1.0], speed=[0.0], m=m)
    p = {
        "spring.stiffness_Nm_per_deg": 0.0,
        "coulomb_friction.torque_Nm": tc,
        "friction.compliance_deg_per_Nm": compliance,
        "friction.dahl_exponent": alpha,
    }
    return g, rig_torque(("coulomb_friction",), p, g)[0]


def test_dahl_peak_friction_closed_form():
    """Dahl, α = 1, constant capacity g, sinusoid of amplitude A: on the periodic loop the friction at
    the twist extreme is g·tanh(A/(C·g)) (from T(θ_min) = −T(θ_max) and the exponential approach)."""
    g, T = _friction_only(1.0, 0.05)
    j = int(np.argmin(np.abs(g.phase - 0.25)))  # the grid phase nearest the upper extreme
    assert T[j] == pytest.approx(10.0 * math.tanh(1.0 / (0.05 * 10.0)), rel=2e-5)


def test_jenkins_loop_area_closed_form():
    """Jenkins (α = 0): the loop of a stick spring σ0 = 1/C and a slider g over ±A is a parallelogram
    of area 4·g·(A − C·g) [N·m·°]; and C → 0 gives Coulomb's rectangle 4·g·A."""
    for c in (0.02, 0.0):
        g, T = _friction_only(0.0, c)
        th = g.theta[0] / DEG
        area = abs(np.sum(0.5 * (T + np.roll(T, -1)) * (np.roll(th, -1) - th)))
        assert area == pytest.approx(4 * 10.0 * (1.0 - c * 10.0), rel=2e-3)


def test_dahl_exponent_spans_jenkins_to_exponential():
    """The general law's exponent moves the reversal's shape continuously: α = 1e-6 is Jenkins to
    rounding, α → 1 the exponential."""
    _, t0 = _friction_only(0.0, 0.02)
    _, t_small = _friction_only(1e-6, 0.02)
    _, t1 = _friction_only(1.0, 0.02)
    _, t_near1 = _friction_only(1.0 - 1e-7, 0.02)
    assert np.max(np.abs(t_small - t0)) < 1e-3
    assert np.max(np.abs(t_near1 - t1)) < 1e-4
