"""The fast steady-state rig evaluator of the effect library against the core (simulate / periodic
steady state), and the vectorised loop metrics against dmflab.analyses.hysteresis.loop_metrics."""

import math

import numpy as np
import pytest

from dmflab.analyses.hysteresis import loop_metrics
from dmflab.diagnosis.effects import (DEG, ISSUE_VOCABULARY, RPM, VOCABULARY, RigGrid, core_rig_torque, parse_effects,
                                      rig_model, rig_torque)
from dmflab.errors import ParameterError

P = {"spring.stiffness_Nm_per_deg": 8.0, "viscous_damping.damping_Nms_per_deg": 0.05, "coulomb_friction.torque_Nm": 10.0,
     "centrifugal_friction.torque_at_1000rpm_Nm": 3.0, "angle_dependent_friction.p1_Nm_per_deg": 0.6,
     "clearance.clearance_deg": 1.5, "stiffening_stage.stiffness_Nm_per_deg": 15.0, "stiffening_stage.knee_deg": 12.0,
     "stiction.breakaway_excess_Nm": 6.0, "stiction.stribeck_speed_deg_s": 8.0,
     "fractional_damping.coefficient_1Hz_Nm_per_deg": 0.8, "fractional_damping.order": 0.4,
     "spring_mass.inertia_kgm2": 0.05}

CASES = [(), ("viscous_damping",), ("coulomb_friction",), ("centrifugal_friction",), ("angle_dependent_friction",),
         ("clearance", "coulomb_friction"), ("stiffening_stage",), ("coulomb_friction", "stiction"),
         ("fractional_damping",), ("coulomb_friction", "angle_dependent_friction", "centrifugal_friction", "clearance",
                                   "stiffening_stage", "viscous_damping"),
         ("spring_mass",), ("angle_dependent_friction", "coulomb_friction", "spring_mass")]


@pytest.mark.parametrize("effects", CASES, ids=lambda e: "+".join(e) or "spring")
@pytest.mark.parametrize("cond", [(0.0, 10.0, 1.0, 2000.0), (15.0, 6.0, 3.0, 3000.0)], ids=["centred", "pretwisted"])
def test_rig_torque_matches_core(effects, cond):
    """Same model, two implementations: rig_torque (closed forms, LuGre by exact exponential steps)
    and the compiled kernel. Compared at the grid's phases (j + ½)/m, which the core samples exactly
    (odd samples of 2m per period), so friction jumps are not smeared by interpolation. Tolerance
    5e-4 of the torque half range (LuGre with 2 substeps per phase: 2e-4 measured; everything else
    to rounding), 20× below the 1 % noise of the synthetic data."""
    th0, a, f, rpm = cond
    m = 512     # the workflow's grid: 64 phase bins × 8
    g = RigGrid.build(pretwist=[th0 * DEG], amplitude=[a * DEG], frequency=[f], speed=[rpm * RPM], m=m)
    fast = rig_torque(effects, P, g)[0]
    ph, core = core_rig_torque(rig_model(effects, P), pretwist=th0 * DEG, amplitude=a * DEG, frequency=f,
                               speed=rpm * RPM, samples=2 * m)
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
    assert ISSUE_VOCABULARY == ("viscous_damping", "coulomb_friction", "centrifugal_friction", "angle_dependent_friction",
                                "clearance", "stiffening_stage", "stiction", "fractional_damping")
    assert VOCABULARY[:8] == ISSUE_VOCABULARY and "spring_mass" in VOCABULARY
    with pytest.raises(ParameterError, match="not combined"):
        parse_effects("spring_mass,clearance")
    assert parse_effects("") == ()
    assert parse_effects("stiction") == ("coulomb_friction", "stiction")      # stiction builds on Coulomb friction
    assert parse_effects(" viscous_damping ,coulomb_friction") == ("viscous_damping", "coulomb_friction")
    with pytest.raises(ParameterError, match="unknown effect 'backlash'"):
        parse_effects("backlash")


def test_fractional_closed_form_is_002_steady_state():
    """D^β of A·sin ωt in the steady state is A·ω^β·sin(ωt + βπ/2) (002 eqs 18–20)."""
    g = RigGrid.build(pretwist=[0.0], amplitude=[0.1], frequency=[2.0], speed=[0.0], m=64)
    p = {"spring.stiffness_Nm_per_deg": 1e-9, "fractional_damping.coefficient_1Hz_Nm_per_deg": 2.0 * DEG * (2 * math.pi) ** 0.5,
         "fractional_damping.order": 0.5}
    T = rig_torque(("fractional_damping",), p, g)[0]
    w = 4 * math.pi
    assert np.allclose(T, 2.0 * w ** 0.5 * 0.1 * np.sin(2 * math.pi * g.phase + math.pi / 4), atol=1e-9)
