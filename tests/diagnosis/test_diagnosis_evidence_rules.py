"""The naming rules and intervals of issue 14 (items 2, 3, 5) on problems with known answers."""

import math

import numpy as np
import pytest

from dmflab.diagnosis.intervals import CHI2_1_95, interval_table, profile_interval, wald
from dmflab.diagnosis.measurements import read_rig_tests
from dmflab.diagnosis.workflow import chi2_limit, own_evidence, verdict_for

X = np.linspace(0.0, 1.0, 200)
SIGMA = 0.1


def _line(a_true=0.3, b_true=2.0, seed=0):
    rng = np.random.default_rng(seed)
    y = a_true + b_true * X + rng.normal(0.0, SIGMA, X.size)
    return lambda v: (v["a"] + v["b"] * X - y) / SIGMA, y


def test_wald_matches_the_closed_form_of_a_straight_line():
    """For y = a + b·x with white noise σ the Gauss–Newton σ_b is σ/√Σ(x − x̄)² (exact, linear)."""
    res, y = _line()
    A = np.column_stack([np.ones_like(X), X])
    a, b = np.linalg.lstsq(A, y, rcond=None)[0]
    se, chi2, s2 = wald(res, {"a": a, "b": b}, {"a": (-10, 10), "b": (-10, 10)})
    # s² = max(1, χ²/dof): with the right σ the reduced χ² is ≈ 1
    assert se["b"] == pytest.approx(SIGMA * math.sqrt(s2) / math.sqrt(np.sum((X - X.mean()) ** 2)), rel=1e-3)


def test_profile_interval_at_a_bound_is_finite_and_reaches_it():
    """A slope fitted at its bound 0 (the truth is 0): no Wald interval, the profile's lower edge is the
    bound, the upper edge where Σr² rises by 3.84·s² — for a linear model the Wald half-width."""
    res, y = _line(b_true=0.0, seed=3)
    bounds = {"a": (-10, 10), "b": (0.0, 10)}
    A = np.column_stack([np.ones_like(X), X])
    a, b = np.linalg.lstsq(A, y, rcond=None)[0]
    if b < 0:  # the constrained optimum sits on the bound
        a, b = float(np.mean(y)), 0.0
    se, chi2, s2 = wald(res, {"a": a, "b": b}, bounds)
    tab = interval_table(res, {"a": a, "b": b}, bounds, ["b"], units={"b": "-"})["b"]
    if b == 0.0:
        assert not math.isfinite(se["b"]) and tab["interval"] == "profile"
        assert tab["ci95"][0] == 0.0
    assert all(math.isfinite(x) for x in (tab["stderr"], *tab["ci95"]))
    lo, hi = profile_interval(res, {"a": a, "b": b}, bounds, "b", s2=s2, chi2=chi2)
    sxx = math.sqrt(np.sum((X - X.mean()) ** 2))
    half = math.sqrt(CHI2_1_95 * s2) * SIGMA / sxx
    assert hi == pytest.approx(b + half, rel=0.05)


def _p(value, lo, hi, unit=""):
    return dict(value=value, ci95=[lo, hi], unit=unit)


def test_own_evidence_rules():
    ok, why = own_evidence(
        "stiction",
        {"stiction.breakaway_excess_Nm": _p(0.4, -0.1, 0.9, "N·m"), "stiction.stribeck_speed_deg_s": _p(5, 1, 9)},
    )
    assert not ok and "includes 0" in why
    assert own_evidence(
        "stiction", {"stiction.breakaway_excess_Nm": _p(4, 3, 5), "stiction.stribeck_speed_deg_s": _p(5, 1, 9)}
    )[0]
    frac = {"fractional_damping.coefficient_1Hz_Nm_per_deg": _p(0.5, 0.4, 0.6)}
    ok, why = own_evidence("fractional_damping", {**frac, "fractional_damping.order": _p(0.95, 0.85, 1.05)})
    assert not ok and "viscous" in why
    ok, why = own_evidence("fractional_damping", {**frac, "fractional_damping.order": _p(0.05, -0.02, 0.12)})
    assert not ok and "a spring" in why
    assert own_evidence("fractional_damping", {**frac, "fractional_damping.order": _p(0.5, 0.45, 0.55)})[0]
    stage = {"stiffening_stage.stiffness_Nm_per_deg": _p(10, 9, 11), "stiffening_stage.knee_deg": _p(25, 24, 26)}
    ok, why = own_evidence("stiffening_stage", stage, twist_range_deg=(0.0, 20.0))
    assert not ok and "outside the measured twist range" in why
    stage["stiffening_stage.knee_deg"] = _p(9, 8.5, 9.5)
    assert own_evidence("stiffening_stage", stage, twist_range_deg=(0.0, 20.0))[0]
    ok, why = own_evidence("clearance", {"clearance.clearance_deg": _p(0.2, math.nan, math.nan)})
    assert not ok and "no finite" in why


def test_verdict_rule():
    N = 1000
    assert chi2_limit(N) == pytest.approx(1.5)  # 4·√(2/N) = 0.18 < 0.5
    v = verdict_for(reduced_chi2=1.1, N=N, named=True, gap_after=0.01, gap_noise=0.009)
    assert v["status"] == "explained" and "Explained" in v["text"]
    v = verdict_for(
        reduced_chi2=30.0,
        N=N,
        named=True,
        gap_after=0.05,
        gap_noise=0.01,
        worst_tests=[dict(name="T03", reduced_chi2=80.0, gap=0.1)],
        worst_regions=[dict(name="mid_twist", gap=0.2)],
    )
    assert v["status"] == "partly explained" and "T03" in v["text"] and "mid_twist" in v["text"]
    assert verdict_for(reduced_chi2=30.0, N=N, named=False, gap_after=0.05, gap_noise=0.01)["status"] == "not explained"


def _rig_csv(*, drift=0.0, spike_rows=(), offset=0.0, f=1.0, n=640, cycles=4, seed=0):
    """A spring-and-Coulomb loop written here (k = 10 N·m/°, T_c = 8 N·m) with sensor faults."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * cycles / (f * n)
    th = 10.0 * np.sin(2 * math.pi * f * t + 0.3)
    T = 10.0 * th + 8.0 * np.sign(np.cos(2 * math.pi * f * t + 0.3)) + offset + drift * t + rng.normal(0, 0.25, n)
    for j in spike_rows:
        T[j] += 5.0
    lines = ["test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm"]
    lines += [f"T1,0,0,10,{f:g},{a:.6f},{b + rng.normal(0, 0.01):.5f},{c:.4f}" for a, b, c in zip(t, th, T)]
    return "\n".join(lines) + "\n"


def test_reader_removes_drift_and_spikes():
    """Drift fitted with the periodic part (0.05 N·m/s back to within 0.01), spikes of 20σ left out,
    and the bins of the faulty record equal the clean record's to within their noise. (A spike on the
    sample next to a rigid Coulomb jump: tests/diagnosis/test_diagnosis_spikes.py.)"""
    clean = read_rig_tests(_rig_csv()).tests[0]
    bad = read_rig_tests(_rig_csv(drift=0.05, spike_rows=(60, 200, 417))).tests[0]
    assert bad.drift == pytest.approx(0.05, abs=0.01) and abs(clean.drift) < 0.01
    assert bad.outliers == 3 and clean.outliers == 0
    assert bad.torque_noise == pytest.approx(0.25, rel=0.2)
    # the drift is removed about the record's middle: the bins differ by ≤ 4σ of a bin mean
    d = bad.torque_bins - clean.torque_bins
    assert np.max(np.abs(d - d.mean())) < 4 * 0.25 / math.sqrt(8)
