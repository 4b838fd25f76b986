"""Dynamic-stiffness tables from the independent generator (5 for tables).

The loops come from tests/diagnosis/independent_rig.py (no dmflab code: its own friction stepping,
fractional steady state, out-of-vocabulary rate); k_dyn and the lag angle are taken from each loop
here by the area method of 002 eq 26 (SAE J1085), written out below — not dmflab's loop_metrics:

    E = ∮T dθ,  T0, θ0 the half ranges of torque and twist,  sin ψ = E/(π·θ0·T0),  k_d = (T0/θ0)·cos ψ

Two replicate rows per condition with 1 % noise on k_dyn and 0.3° on the lag (a rig's repeatability).
"""

import math

import independent_rig as rig
import numpy as np
import pytest

from dmflab.diagnosis import diagnose

FREQUENCIES = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
LOOPS = ((0.0, 5.0), (0.0, 10.0), (10.0, 5.0))  # (pretwist °, amplitude °): up to 15° of twist


def loop_k_lag(theta, torque):
    """(k_dyn [N·m/°], lag [°]) of one closed loop sampled uniformly over whole cycles (002 eq 26)."""
    th = np.append(theta, theta[0])
    tq = np.append(torque, torque[0])
    area = abs(float(np.sum(0.5 * (tq[1:] + tq[:-1]) * np.diff(th))))
    cycles = 2.0  # the generator records two cycles below
    area /= cycles
    t0, th0 = 0.5 * np.ptp(torque), 0.5 * np.ptp(theta)
    psi = math.asin(min(1.0, area / (math.pi * th0 * t0)))
    return t0 / th0 * math.cos(psi), math.degrees(psi)


def table_csv(values, *, law, seed, k_noise=0.01, lag_noise_deg=0.3, replicates=2):
    rng = np.random.default_rng(seed)
    conds = [(0.0, th0, a, f, 2.0) for th0, a in LOOPS for f in FREQUENCIES]
    t, theta, T = rig.held_side_torques(values, law=law, conditions=conds, phases=np.zeros(len(conds)), n_samples=2048)
    lines = ["frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg"]
    for i, (_, th0, a, f, _) in enumerate(conds):
        k, lag = loop_k_lag(theta[i], T[i])
        for _ in range(replicates):
            lines.append(
                f"{f:g},{th0:g},{a:g},{k * (1 + rng.normal(0, k_noise)):.5f},"
                f"{max(0.0, lag + rng.normal(0, lag_noise_deg)):.4f}"
            )
    return "\n".join(lines) + "\n"


def test_loop_k_lag_of_a_kelvin_voigt_loop():
    """The test's own area method on a spring-damper: k_d = k, tan ψ = c·ω/k (closed form)."""
    k, c, f, a = 8.0, 0.05, 2.0, 5.0
    ph = np.linspace(0, 4 * math.pi, 4096, endpoint=False)
    th = a * np.sin(ph)
    T = k * th + c * a * 2 * math.pi * f * np.cos(ph)
    kd, lag = loop_k_lag(th, T)
    # T0 = a·√(k² + (cω)²), so k_d = T0/θ0·cos ψ = k
    assert kd == pytest.approx(k, rel=1e-4)
    assert math.tan(math.radians(lag)) == pytest.approx(c * 2 * math.pi * f / k, rel=1e-3)


@pytest.mark.slow
def test_table_names_two_hidden_effects():
    """A hidden stiffening stage and fractional damping on a Coulomb baseline: both named, one per
    step, the gap at least halved, the verdict at the noise."""
    v = {
        "spring.stiffness_Nm_per_deg": 9.0,
        "coulomb_friction.torque_Nm": 8.0,
        "friction.presliding_deg": 0.1,
        "stiffening_stage.stiffness_Nm_per_deg": 9.0,
        "stiffening_stage.knee_deg": 9.0,
        "fractional_damping.order": 0.5,
        "fractional_damping.coefficient_1Hz_Nm_per_deg": 0.6,
    }
    rep = diagnose(table_csv(v, law="jenkins", seed=3), baseline="coulomb_friction")
    d = rep.as_dict()
    assert d["kind"] == "dynamic_stiffness"
    assert set(d["effects_added"]) == {"stiffening_stage", "fractional_damping"}, d["effects_added"]
    assert d["gap_after"] <= 0.5 * d["gap_before"]
    for k, p in d["parameters"].items():
        assert all(math.isfinite(x) for x in (p["value"], p["stderr"], *p["ci95"])), (k, p)
    assert d["verdict"] == "explained", d["verdict_detail"]["text"]


@pytest.mark.slow
def test_table_out_of_vocabulary_rate_is_not_explained():
    """A lossless rate growing with ln f (no vocabulary entry has it): whatever is named, the verdict
    must not claim the table is explained."""
    v = {
        "spring.stiffness_Nm_per_deg": 9.0,
        "coulomb_friction.torque_Nm": 8.0,
        "friction.presliding_deg": 0.1,
        "frequency_dependent_rate.a_per_ln_Hz": 0.08,
    }
    rep = diagnose(table_csv(v, law="dahl", seed=4), baseline="coulomb_friction")
    d = rep.as_dict()
    assert d["verdict"] in ("partly explained", "not explained"), d["verdict_detail"]["text"]
    assert d["verdict_detail"]["worst_tests"] and "χ²" in d["verdict_detail"]["text"]
