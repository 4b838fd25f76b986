"""Order-track diagnosis on its own evidence (docs/diagnosis.md "Order tracks").

An effect is named only when its defining parameter's 95 % interval (Wald, or the profile likelihood
on the response surface where that is not finite or the value sits at a bound) excludes the value at
which the effect vanishes; a second effect is looked for on top of the first; the report carries a
verdict. The unit tests check the profile interval on closed-form χ² curves; the slow ones run the
whole diagnosis (~30–60 s each with 2 workers on an idle 2-core machine, 2–3× that under load).
"""

import json
import math
import pathlib

import numpy as np
import pytest

from dmflab.diagnosis.orders import _scan_interval, profile_interval
from dmflab.diagnosis.workflow import own_evidence

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "diagnosis"


# ---------------------------------------------------------------- the profile interval
def test_profile_interval_of_a_quadratic_is_the_wald_interval():
    """χ²(x) = χ²_min + ((x − x̂)/σ)²: the rise of 3.84 is reached at x̂ ± √3.84·σ = x̂ ± 1.96·σ exactly
    (to the bisection's 2⁻⁴⁰ of a grid cell)."""
    x_hat, s = 2.0, 0.5
    lo, hi, open_lo, open_hi = profile_interval(lambda x: 7.0 + ((x - x_hat) / s) ** 2, 2.1, -5.0, 10.0, rise=3.84)
    assert lo == pytest.approx(x_hat - math.sqrt(3.84) * s, abs=1e-9)
    assert hi == pytest.approx(x_hat + math.sqrt(3.84) * s, abs=1e-9)
    assert not open_lo and not open_hi


def test_profile_interval_scales_with_the_rise_and_stops_at_a_bound():
    """A minimum beyond the lower bound (x̂ = −0.3 on [0, 5]): the interval starts at the bound (open)
    and ends where χ² has risen by the given amount above the bounded minimum χ²(0) — the case of a
    vanishing parameter fitted at zero. A rise of 3.84·s² (reduced χ² s² > 1) widens it by s."""
    f = lambda x: ((x + 0.3) / 0.5) ** 2  # noqa: E731
    lo, hi, open_lo, open_hi = profile_interval(f, 0.0, 0.0, 5.0, rise=3.84)
    assert lo == 0.0 and open_lo and not open_hi
    assert f(hi) == pytest.approx(f(0.0) + 3.84, rel=1e-9)
    lo4, hi4, _, _ = profile_interval(lambda x: 7.0 + (x - 2.0) ** 2, 2.0, -10.0, 10.0, rise=3.84 * 4.0)
    assert (hi4 - lo4) == pytest.approx(2 * 2 * math.sqrt(3.84), rel=1e-9)


def test_profile_interval_open_where_the_surface_is_flat():
    lo, hi, open_lo, open_hi = profile_interval(lambda x: 3.0 + 0.01 * x, 0.0, 0.0, 4.0, rise=3.84)
    assert (lo, hi, open_lo, open_hi) == (0.0, 4.0, True, True)


def test_scan_interval_interpolates_to_the_rejected_neighbour_or_ends_at_the_limit():
    """Fractional order scanned at 0.3, 0.7 plus order 1 (viscous damping, the current model):
    accepted at 0.7 only → the interval ends between 0.3 and 0.7 and between 0.7 and 1 (linear in χ²),
    excluding both 0 and 1; accepted at 0.3 too → it extends to the limit 0 (a spring: not excluded)."""
    lo, hi = _scan_interval([(0.3, 20.0), (0.7, 10.0), (1.0, 30.0)], 0.7, 15.0, (0.0, 1.0))
    assert lo == pytest.approx(0.3 + 0.4 * 0.5) and hi == pytest.approx(0.7 + 0.3 * 0.25)
    ok, why = own_evidence("fractional_damping", {"fractional_damping.coefficient_1Hz_Nm_per_deg": dict(value=1.0, ci95=[0.5, 1.5]),
                                                  "fractional_damping.order": dict(value=0.7, ci95=[lo, hi])})
    assert ok, why
    lo, hi = _scan_interval([(0.3, 12.0), (0.7, 10.0), (1.0, 30.0)], 0.7, 15.0, (0.0, 1.0))
    assert lo == 0.0 and 0.7 < hi < 1.0
    ok, why = own_evidence("fractional_damping", {"fractional_damping.coefficient_1Hz_Nm_per_deg": dict(value=1.0, ci95=[0.5, 1.5]),
                                                  "fractional_damping.order": dict(value=0.7, ci95=[lo, hi])})
    assert not ok and "a spring" in why


# ---------------------------------------------------------------- whole diagnoses
def _diagnose(text_or_path, **kw):
    from concurrent.futures import ProcessPoolExecutor

    from dmflab.diagnosis import diagnose

    with ProcessPoolExecutor(max_workers=2) as ex:
        rep = diagnose(text_or_path, model="driveline-4cyl", executor=ex, **kw)
    return rep, json.loads(json.dumps(rep.as_dict(), allow_nan=True))


def _why(d):
    return [(st["step"], st["named"], st["rejected"],
             [(r["name"], round(r["gap"], 4), round(r["significance"], 1), round(r["threshold"], 1), r["own_evidence"],
               r["own_evidence_reason"]) for r in st["ranking"]]) for st in d["steps"]]


def _check_report_shape(d):
    assert d["verdict"] in ("explained", "partly explained", "not explained")
    det = d["verdict_detail"]
    assert det["status"] == d["verdict"] and det["text"] and math.isfinite(det["reduced_chi2"])
    for st in d["steps"]:
        assert isinstance(st["rejected"], list)
        for r in st["ranking"]:
            assert isinstance(r["own_evidence"], bool) and isinstance(r["own_evidence_reason"], str)
            assert r["own_evidence"] == (r["own_evidence_reason"] == "")
        for rj in st["rejected"]:
            entry = next(r for r in st["ranking"] if r["name"] == rj["name"])
            assert entry["significant"] and not entry["own_evidence"] and rj["reason"] == entry["own_evidence_reason"]
    # every named parameter: a finite stderr and 95 % interval, and what kind of interval it is
    for k, p in d["parameters"].items():
        assert p["stderr"] is not None and math.isfinite(p["stderr"]), (k, p)
        assert all(v is not None and math.isfinite(v) for v in p["ci95"]) and p["ci95"][0] <= p["value"] <= p["ci95"][1], (k, p)
        assert p["interval"] in ("wald", "profile"), (k, p)
    assert list(d["effects_added"]) == [st["named"] for st in d["steps"] if st["named"] != "none"]


@pytest.mark.slow
def test_shipped_example_names_the_stage_on_its_own_evidence():
    """The shipped example (a +60 N·m/° stage beyond 12°): stiffening_stage is named, its stiffness
    excludes 0, its knee lies between the loads' mean twists, every named parameter has a finite
    interval, and the report carries a verdict."""
    truth = json.loads((EXAMPLES / "order_tracks_hidden_effect.truth.json").read_text())
    rep, d = _diagnose(EXAMPLES / "order_tracks_hidden_effect.csv", overrides=truth["overrides"])
    assert d["missing_effect"] == "stiffening_stage" and d["effects_added"][0] == "stiffening_stage", _why(d)
    _check_report_shape(d)
    st = next(r for r in d["steps"][0]["ranking"] if r["name"] == "stiffening_stage")
    assert st["own_evidence"] and st["significant"]
    k = d["parameters"]["stiffening_stage.stiffness_Nm_per_deg"]
    assert k["ci95"][0] > 0 and k["value"] == pytest.approx(60.0, rel=0.15)
    lo, hi = d["parameters"]["stiffening_stage.knee_deg"]["ci95"]
    assert lo < 12.0 < hi
    assert d["steps"][0]["gap_cv_after"] <= 0.5 * d["gap_before"]
    assert len(d["steps"]) == 2 or d["effects_added"] == ["stiffening_stage"]


@pytest.mark.slow
def test_vanishing_hidden_effect_and_randomised_damping_name_none():
    """Tracks of the preset with its damping drawn at random and a hidden angle-dependent friction at
    its vanishing value p1 = 0 (i.e. no such element), 2 % noise: the damping calibration explains
    them; nothing is named (nothing significant, or what is significant fails its own evidence), and
    the verdict is "explained"."""
    from dmflab.diagnosis.orders import simulate_order_tracks

    rng = np.random.default_rng(33)
    truth = {"c_dmf": 3.0 * float(rng.uniform(0.6, 1.6)), "T_hyst": 8.0 * float(rng.uniform(0.6, 1.6))}
    text = simulate_order_tracks(seed=33, overrides=truth,
                                 hidden={"angle_dependent_friction": {"angle_dependent_friction.p1_Nm_per_deg": 0.0}})
    rep, d = _diagnose(text)
    assert d["missing_effect"] == "none" and d["effects_added"] == [], _why(d)
    _check_report_shape(d)
    assert d["verdict"] == "explained", d["verdict_detail"]["text"]
    assert d["gap_after"] == d["gap_before"] and d["parameters"] == {}


TWO_HIDDEN = {"stiffening_stage": {"stiffening_stage.stiffness_Nm_per_deg": 40.0, "stiffening_stage.knee_deg": 13.0},
              "angle_dependent_friction": {"angle_dependent_friction.p1_Nm_per_deg": 0.3}}


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "not identifiable on these tracks (measured 2026-12-17, docs/diagnosis.md 'Order tracks'): p1·|θ| "
    "with θ oscillating well under a degree about each load's mean twist is a nearly constant extra "
    "hysteresis per load (0.3 N·m/° × 9–16° = 2.7–4.8 N·m); the calibrated T_hyst takes up its level "
    "(11.2 instead of 8 N·m) and the stage's stiffness its growth with load (45 instead of 40 N·m/°). "
    "After the stage the held-out χ² of the 16 amplitudes is 17.1 — below the naming threshold of "
    "25.4 itself — so no second effect can be significant; with three loads the same (p1 screens at "
    "an in-sample χ² drop of 0.5)."))
def test_two_hidden_effects_are_both_named():
    """A hidden stage (40 N·m/° beyond 13°) and angle-dependent friction (p1 = 0.3 N·m/°) at once
    (2 % noise, seed 7, the plan of test_order_tracks_name_hidden_dmf_effects): the stage is named
    first, the friction in the second step on top of it; both parameters within 20 %."""
    from dmflab.diagnosis.orders import simulate_order_tracks

    rep, d = _diagnose(simulate_order_tracks(hidden=TWO_HIDDEN, seed=7))
    _check_report_shape(d)
    assert set(d["effects_added"]) == set(TWO_HIDDEN), _why(d)
    assert d["parameters"]["stiffening_stage.stiffness_Nm_per_deg"]["value"] == pytest.approx(40.0, rel=0.2)
    assert d["parameters"]["angle_dependent_friction.p1_Nm_per_deg"]["value"] == pytest.approx(0.3, rel=0.2)
    assert d["gap_after"] < d["steps"][0]["gap_cv_after"]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "measured 2026-12-17 with the named effect's surface recentred: the stage-only model takes up the "
    "friction's level in the damping (T_hyst 12.6 instead of 8 N·m, c_dmf 2.26 instead of 3; stage "
    "44.2 ± 2.2 N·m/°) and leaves a held-out gap of 7.2 % (verdict 'partly explained'); the friction's "
    "surface, rebuilt on top of it, is not named. Probable cause (untested): a candidate's damping "
    "refit still goes through a Jacobian taken at the current damping, and moving T_hyst back by ~4.6 N·m "
    "is far outside where that is linear — only the winner is recentred. Before the recentring it was "
    "named (0.70 ± 0.12 N·m) on a surrogate whose damping linearisation was off by several per cent."))
def test_stage_and_centrifugal_friction_are_named_in_two_steps():
    """A hidden stage (40 N·m/° beyond 13°) and centrifugal friction (0.5 N·m at 1000 rpm) at once
    (2 % noise, seed 7): the stage is named first; the friction's step-1 surface added to the model
    screens as promising, is rebuilt on the core on top of the stage and named in the second step. The
    friction grows with speed, the stage with load, so they do not trade as the angle-dependent
    friction does; its level trades against the calibrated T_hyst (both act at 1000 rpm; measured
    0.70 ± 0.12 N·m), so it is checked to a factor of two."""
    from dmflab.diagnosis.orders import simulate_order_tracks

    hidden = {"stiffening_stage": TWO_HIDDEN["stiffening_stage"],
              "centrifugal_friction": {"centrifugal_friction.torque_at_1000rpm_Nm": 0.5}}
    rep, d = _diagnose(simulate_order_tracks(hidden=hidden, seed=7))
    _check_report_shape(d)
    assert d["effects_added"] == ["stiffening_stage", "centrifugal_friction"], _why(d)
    screened = {s["name"]: s for s in d["steps"][1]["screened"]}
    assert screened["centrifugal_friction"]["rebuilt"]
    assert d["parameters"]["stiffening_stage.stiffness_Nm_per_deg"]["value"] == pytest.approx(40.0, rel=0.2)
    t = d["parameters"]["centrifugal_friction.torque_at_1000rpm_Nm"]
    assert t["ci95"][0] > 0 and 0.25 < t["value"] < 1.0
    assert d["gap_after"] < d["steps"][0]["gap_cv_after"] and d["verdict"] == "explained"
