"""Order-track diagnosis on its own evidence (docs/diagnosis.md "Order tracks").

An effect is named only when its defining parameter's 95 % interval (Wald, or the profile likelihood
on the response surface where that is not finite or the value sits at a bound) excludes the value at
which the effect vanishes; a second effect is looked for on top of the first; the report carries a
verdict. The unit tests check the profile interval on closed-form χ² curves; the slow ones run the
whole diagnosis (~30–60 s each with 2 workers on an idle 2-core machine, 2–3× that under load).

Every whole diagnosis runs once, in a module-scoped fixture, and every test that reads it checks its
part. The tracks come from `dmflab.diagnosis.orders.simulate_order_tracks`: the preset plus hidden DMF
elements on dmflab's own periodic steady state, i.e. the same model family the diagnosis fits (an
order-track generator independent of dmflab does not exist yet; the rig has one, independent_rig.py).
"""

import json
import math
import pathlib

import numpy as np
import pytest

from dmflab.diagnosis.effects import VOCABULARY
from dmflab.diagnosis.orders import _scan_interval, diagnose_order_tracks, profile_interval, simulate_order_tracks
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
    ok, why = own_evidence(
        "fractional_damping",
        {
            "fractional_damping.coefficient_1Hz_Nm_per_deg": dict(value=1.0, ci95=[0.5, 1.5]),
            "fractional_damping.order": dict(value=0.7, ci95=[lo, hi]),
        },
    )
    assert ok, why
    lo, hi = _scan_interval([(0.3, 12.0), (0.7, 10.0), (1.0, 30.0)], 0.7, 15.0, (0.0, 1.0))
    assert lo == 0.0 and 0.7 < hi < 1.0
    ok, why = own_evidence(
        "fractional_damping",
        {
            "fractional_damping.coefficient_1Hz_Nm_per_deg": dict(value=1.0, ci95=[0.5, 1.5]),
            "fractional_damping.order": dict(value=0.7, ci95=[lo, hi]),
        },
    )
    assert not ok and "a spring" in why


# ---------------------------------------------------------------- whole diagnoses
@pytest.fixture(scope="module")
def pool():
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=2) as ex:
        yield ex


def _diagnose(pool, text_or_path, **kw):
    from dmflab.diagnosis import diagnose

    rep = diagnose(text_or_path, model="driveline-4cyl", executor=pool, **kw)
    return rep, json.loads(json.dumps(rep.as_dict(), allow_nan=True))


def _why(d):
    return [
        (
            st["step"],
            st["named"],
            st["rejected"],
            [
                (
                    r["name"],
                    round(r["gap"], 4),
                    round(r["significance"], 1),
                    round(r["threshold"], 1),
                    r["own_evidence"],
                    r["own_evidence_reason"],
                )
                for r in st["ranking"]
            ],
        )
        for st in d["steps"]
    ]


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
        assert (
            all(v is not None and math.isfinite(v) for v in p["ci95"]) and p["ci95"][0] <= p["value"] <= p["ci95"][1]
        ), (k, p)
        assert p["interval"] in ("wald", "profile"), (k, p)
    assert list(d["effects_added"]) == [st["named"] for st in d["steps"] if st["named"] != "none"]


@pytest.fixture(scope="module")
def shipped(pool):
    truth = json.loads((EXAMPLES / "order_tracks_hidden_effect.truth.json").read_text())
    rep, d = _diagnose(pool, EXAMPLES / "order_tracks_hidden_effect.csv", overrides=truth["overrides"])
    return rep, d, truth


@pytest.mark.slow
def test_shipped_example_names_the_stage_on_its_own_evidence(shipped):
    """The shipped example (a +60 N·m/° stage beyond 12°, regenerated by examples/diagnosis/make_datasets.py,
    diagnosed with the preset values it was generated with): the stage engages at the high load only;
    stiffening_stage is named, its stiffness excludes 0 and is within 15 % of the truth, its knee lies
    between the loads' mean twists, the held-out gap at least halves (also at the exact re-evaluation),
    every named parameter has a finite interval, and the report carries a verdict."""
    rep, d, truth = shipped
    assert d["missing_effect"] == "stiffening_stage" and d["effects_added"][0] == "stiffening_stage", _why(d)
    _check_report_shape(d)
    st = next(r for r in d["steps"][0]["ranking"] if r["name"] == "stiffening_stage")
    assert st["own_evidence"] and st["significant"]
    k = d["parameters"]["stiffening_stage.stiffness_Nm_per_deg"]
    assert k["ci95"][0] > 0 and k["value"] == pytest.approx(
        truth["values"]["stiffening_stage.stiffness_Nm_per_deg"], rel=0.15
    )
    lo, hi = d["parameters"]["stiffening_stage.knee_deg"]["ci95"]
    assert lo < truth["values"]["stiffening_stage.knee_deg"] < hi
    assert d["steps"][0]["gap_cv_after"] <= 0.5 * d["gap_before"]
    assert rep.gap_after <= 0.5 * rep.gap_before and rep.extras["gap_after_exact"] <= 0.5 * rep.gap_before
    # nothing spurious after it: the second step looks and names none
    assert d["effects_added"] == ["stiffening_stage"] and d["steps"][-1]["named"] == "none", _why(d)


@pytest.mark.slow
def test_shipped_example_calibrates_the_damping_and_lists_every_effect(shipped):
    """Step (a) on the shipped example: the damping is calibrated (with uncertainty) and the preset's
    gap reported before and after; every vocabulary effect is ranked or listed with its reason."""
    rep, d, truth = shipped
    assert rep.kind == "order_tracks"
    cal = d["baseline_calibration"]
    assert set(cal["parameters"]) == {"c_dmf", "T_hyst"} and d["baseline_parameters"] == cal["parameters"]
    for v in cal["parameters"].values():
        assert math.isfinite(v["stderr"]) and v["ci95"][0] < v["value"] < v["ci95"][1] and "preset_value" in v
    assert cal["gap_calibrated"] <= cal["gap_preset"] == d["gap_preset"]
    assert d["gap_before"] == cal["gap_calibrated_cv"]
    ranked = {r["name"] for r in d["ranking"]}
    skipped = {r["name"]: r["reason"] for r in d["not_ranked"]}
    assert ranked | set(skipped) == set(VOCABULARY) and not ranked & set(skipped)
    assert {
        "stiffening_stage",
        "centrifugal_friction",
        "angle_dependent_friction",
        "stiction",
        "fractional_damping",
    } <= ranked
    assert "c_dmf" in skipped["viscous_damping"] and "zero" in skipped["clearance"]


@pytest.fixture(scope="module")
def randomised_null(pool):
    rng = np.random.default_rng(33)
    truth = {"c_dmf": 3.0 * float(rng.uniform(0.6, 1.6)), "T_hyst": 8.0 * float(rng.uniform(0.6, 1.6))}
    # a hidden angle-dependent friction at its vanishing value p1 = 0, i.e. no such element
    text = simulate_order_tracks(
        seed=33, overrides=truth, hidden={"angle_dependent_friction": {"angle_dependent_friction.p1_Nm_per_deg": 0.0}}
    )
    rep, d = _diagnose(pool, text)
    return rep, d, truth


@pytest.mark.slow
def test_vanishing_hidden_effect_and_randomised_damping_name_none(randomised_null):
    """The null case of step (a): tracks of driveline-4cyl whose DMF damping (c_dmf, T_hyst) is drawn
    at random (×0.6–1.6) and a hidden angle-dependent friction at its vanishing value p1 = 0, 2 % noise,
    diagnosed against the preset's nominal values (seed 33: c_dmf 3.13 N·m·s/rad, T_hyst 9.35 N·m).
    Uncalibrated the preset misses by more than twice the noise (9.4 %); the calibration recovers the
    damping (within 10 % or its 95 % interval) and explains the tracks; nothing is named (nothing
    significant, or what is significant fails its own evidence). This is also the plain null case
    (tracks of the preset and nothing else: with its damping at ×1 it was one more diagnosis with a
    subset of these checks)."""
    rep, d, truth = randomised_null
    assert d["missing_effect"] == "none" and d["effects_added"] == [], _why(d)
    _check_report_shape(d)
    assert d["verdict"] == "explained", d["verdict_detail"]["text"]
    assert d["gap_after"] == d["gap_before"] and d["parameters"] == {}
    assert d["gap_preset"] > 0.05 and d["baseline_calibration"]["gap_calibrated"] < 0.05
    for k, v in truth.items():
        got = rep.baseline_parameters[k]
        assert got["value"] == pytest.approx(v, rel=0.1) or got["ci95"][0] <= v <= got["ci95"][1], (k, got, v)


ORDER_HIDDEN = {
    "centrifugal_friction": {"centrifugal_friction.torque_at_1000rpm_Nm": 0.5},
    "angle_dependent_friction": {"angle_dependent_friction.p1_Nm_per_deg": 0.3},
    "stiffening_stage": {"stiffening_stage.stiffness_Nm_per_deg": 40.0, "stiffening_stage.knee_deg": 13.0},
}


# one friction element alone (the stage alone is the shipped example; the stage of 40 N·m/° beyond 13°
# is named first in both two-effect cases below, where its value is checked)
@pytest.fixture(scope="module", params=["centrifugal_friction", "angle_dependent_friction"])
def one_hidden(request, pool):
    return request.param, *_diagnose(
        pool, simulate_order_tracks(hidden={request.param: ORDER_HIDDEN[request.param]}, seed=7)
    )


@pytest.mark.slow
def test_order_tracks_name_hidden_dmf_effects(one_hidden):
    """Tracks of driveline-4cyl with one further DMF element (2 % noise, seed 7), diagnosed against the
    nominal preset with its damping calibrated: the element is named and nothing after it, and the
    held-out gap at least halves. The centrifugal friction's level trades against the calibrated
    hysteresis torque (they act alike at 1000 rpm), so only p1's value is checked."""
    hidden, rep, d = one_hidden
    assert d["missing_effect"] == hidden and d["effects_added"] == [hidden], _why(d)
    _check_report_shape(d)
    assert rep.gap_after <= 0.5 * rep.gap_before and rep.extras["gap_after_exact"] <= 0.5 * rep.gap_before
    if hidden == "angle_dependent_friction":
        key = "angle_dependent_friction.p1_Nm_per_deg"
        assert rep.parameters[key]["value"] == pytest.approx(ORDER_HIDDEN[hidden][key], rel=0.15)


TWO_HIDDEN = {
    "stiffening_stage": ORDER_HIDDEN["stiffening_stage"],
    "angle_dependent_friction": ORDER_HIDDEN["angle_dependent_friction"],
}


@pytest.fixture(scope="module")
def stage_and_centrifugal(pool):
    hidden = {
        "stiffening_stage": ORDER_HIDDEN["stiffening_stage"],
        "centrifugal_friction": ORDER_HIDDEN["centrifugal_friction"],
    }
    return _diagnose(pool, simulate_order_tracks(hidden=hidden, seed=7))


@pytest.mark.slow
def test_stage_and_centrifugal_friction_are_named_in_two_steps(stage_and_centrifugal):
    """A hidden stage (40 N·m/° beyond 13°) and centrifugal friction (0.5 N·m at 1000 rpm) at once
    (2 % noise, seed 7): the stage is named first, the friction in the second step on top of it, with
    the held-out gap after each step; the final model reaches the noise ("explained") and its damping
    is the one the tracks were made with (c_dmf 3 N·m·s/rad, T_hyst 8 N·m, within their 95 % intervals
    widened to 20 %). The friction grows with speed, the stage with load, so they do not trade as the
    angle-dependent friction does; the friction's level trades against the calibrated T_hyst (both
    act at 1000 rpm), so it is checked to a factor of two. Before the candidates were recentred the
    stage-only model kept the friction's level in T_hyst (12.8 instead of 8 N·m) and the friction,
    its damping refit linear about that, was not significant (χ² drop 20.8 against 25.4)."""
    rep, d = stage_and_centrifugal
    _check_report_shape(d)
    assert d["effects_added"] == ["stiffening_stage", "centrifugal_friction"], _why(d)
    assert d["missing_effect"] == "stiffening_stage"
    screened = {s["name"]: s for s in d["steps"][1]["screened"]}
    assert screened["centrifugal_friction"]["rebuilt"]
    assert d["parameters"]["stiffening_stage.stiffness_Nm_per_deg"]["value"] == pytest.approx(40.0, rel=0.2)
    t = d["parameters"]["centrifugal_friction.torque_at_1000rpm_Nm"]
    assert t["ci95"][0] > 0 and 0.25 < t["value"] < 1.0
    # the gap after each step: it falls at each, and the second step's starting gap is the first's model
    g1, g2 = d["steps"][0]["gap_cv_after"], d["steps"][1]["gap_cv_after"]
    assert g2 < g1 < d["gap_before"] and d["gap_after"] == g2
    assert d["verdict"] == "explained", d["verdict_detail"]["text"]
    for k, v in {"c_dmf": 3.0, "T_hyst": 8.0}.items():
        got = d["model_parameters"][k]
        assert got["value"] == pytest.approx(v, rel=0.2) or got["ci95"][0] <= v <= got["ci95"][1], (k, got)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason=(
        "not named by the workflow although identifiable (measured 2026-12-18, docs/diagnosis.md 'Order "
        "tracks'): the exact in-sample profile (stage stiffness and damping refitted on the core, "
        "benchmarks/bench_diagnosis_orders_profile.py) is χ² 16.0 at p1 = 0 and 4.1 at p1 = 0.3 N·m/° "
        "(k2 40.1, c_dmf 2.94, T_hyst 8.11 — the truth), a likelihood ratio of 11.9 > 3.84. Two causes: "
        "(1) step 2 keeps the stage's stiffness at its step-1 fit, where it took up the friction's growth "
        "with load (45 instead of 40 N·m/°; 43.7 at 1 % noise, where p1 then screens at a χ² drop of "
        "0.002); (2) the naming threshold ln(N)·p + 4·√(2N) = 25.4 at N = 16 exceeds the stage-only "
        "model's whole held-out χ² (17.1), so no second effect can be significant on this plan."
    ),
)
def test_two_hidden_effects_are_both_named(pool):
    """A hidden stage (40 N·m/° beyond 13°) and angle-dependent friction (p1 = 0.3 N·m/°) at once
    (2 % noise, seed 7, the plan of test_order_tracks_name_hidden_dmf_effects): the stage is named
    first, the friction in the second step on top of it; both parameters within 20 %."""
    rep, d = _diagnose(pool, simulate_order_tracks(hidden=TWO_HIDDEN, seed=7))
    _check_report_shape(d)
    assert d["effects_added"] == ["stiffening_stage", "angle_dependent_friction"], _why(d)
    assert d["parameters"]["stiffening_stage.stiffness_Nm_per_deg"]["value"] == pytest.approx(40.0, rel=0.2)
    assert d["parameters"]["angle_dependent_friction.p1_Nm_per_deg"]["value"] == pytest.approx(0.3, rel=0.2)
    assert d["gap_after"] < d["steps"][0]["gap_cv_after"]


def test_order_tracks_report_lists_what_is_not_ranked():
    """A small order-track set (one load, five speeds) with the candidates restricted: the calibrated
    damping, the ranking and the not-ranked effects with their reasons are in the report (~5–10 s)."""
    from dmflab.diagnosis import diagnose
    from dmflab.errors import Cancelled, ParameterError

    text = simulate_order_tracks(seed=3, loads=(0.2,), speeds_rpm=(1000.0, 1500.0, 2000.0, 2500.0, 3000.0))
    with pytest.raises(ParameterError, match="no_such"):
        diagnose_order_tracks(text, model="driveline-4cyl", calibrate=("no_such",))
    with pytest.raises(Cancelled):
        diagnose(text, model="driveline-4cyl", cancel=lambda: True)
    rep = diagnose(text, model="driveline-4cyl", candidates=["centrifugal_friction", "viscous_damping", "clearance"])
    d = json.loads(json.dumps(rep.as_dict(), allow_nan=True))
    assert [r["name"] for r in d["ranking"]] == ["centrifugal_friction"]
    reasons = {r["name"]: r["reason"] for r in d["not_ranked"]}
    assert set(reasons) == set(VOCABULARY) - {"centrifugal_friction"}
    assert "c_dmf" in reasons["viscous_damping"] and "zero" in reasons["clearance"]
    assert "candidates" in reasons["stiffening_stage"]
    assert set(d["baseline_parameters"]) == {"c_dmf", "T_hyst"} and d["steps"][0]["skipped"] == d["not_ranked"]
    assert d["baseline_calibration"]["gap_calibrated"] <= d["gap_preset"] + 1e-9
    assert set(d["comparisons"][0]) == {"name", "measured", "before", "after", "preset"}
