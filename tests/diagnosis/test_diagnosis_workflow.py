"""The discrepancy workflow on data in which the effect is hidden.

Measurements come from a richer model (the baseline plus one hidden effect, parameters randomised)
simulated by the core with noise (dmflab.diagnosis.synthetic). The workflow must name the hidden
effect — and "none" when nothing is missing — and the held-out gap must at least halve whenever an
effect was missing. The fast set uses a reduced candidate list; the slow set the whole vocabulary.
"""

import io
import json
import math
from contextlib import redirect_stdout

import numpy as np
import pytest

from dmflab.diagnosis import diagnose
from dmflab.diagnosis.effects import ISSUE_VOCABULARY, VOCABULARY
from dmflab.diagnosis.orders import diagnose_order_tracks
from dmflab.diagnosis.synthetic import NULL_CASES, hidden_dynamic_dataset, hidden_rig_dataset
from dmflab.errors import Cancelled


def check_named(rep, truth):
    hidden = truth["hidden"]
    assert rep.missing_effect == hidden, (rep.missing_effect, [(r["name"], r["gap"], r["significance"]) for r in rep.ranking])
    if hidden == "none":
        assert rep.effects_added == () and rep.gap_after == rep.gap_before
        return
    assert rep.effects_added == (hidden,), rep.effects_added          # nothing spurious added after it
    # the gap at least halves — or ends at the noise floor: with the friction's presliding compliance
    # in the baseline a hidden stiction leaves little above the noise to remove
    assert rep.gap_after <= 0.5 * rep.gap_before or rep.gap_after <= 1.1 * rep.gap_noise, (
        rep.gap_before, rep.gap_after, rep.gap_noise)
    for k, v in truth["values"].items():
        if k.startswith(hidden + "."):
            got = rep.parameters[k]
            # the truth within 5 % or inside the reported 95 % interval (stiction's breakaway and Stribeck
            # speed are correlated: their intervals are the wider ones)
            assert got["value"] == pytest.approx(v, rel=0.05) or got["ci95"][0] <= v <= got["ci95"][1], (k, got, v)


@pytest.fixture(scope="module")
def centrifugal_report():
    text, base, truth = hidden_rig_dataset("centrifugal_friction", seed=11, samples=400)
    rep = diagnose(text, baseline=base, candidates=["centrifugal_friction", "viscous_damping", "angle_dependent_friction"])
    return rep, truth


def test_names_hidden_centrifugal_friction(centrifugal_report):
    rep, truth = centrifugal_report
    check_named(rep, truth)
    assert rep.gap_after < 1.5 * rep.gap_noise                           # down to what the noise allows
    assert "speed squared" in " ".join(rep.evidence)
    assert rep.ranking[0]["name"] == "centrifugal_friction" and rep.ranking[0]["significant"]


def test_names_none_without_hidden_effect():
    text, base, truth = hidden_rig_dataset("null-coulomb", seed=12, samples=400)
    rep = diagnose(text, baseline=base, candidates=["viscous_damping", "centrifugal_friction", "stiffening_stage"])
    check_named(rep, truth)
    assert rep.as_dict()["effect"]["name"] == "none"


def test_report_shape_for_api_and_dashboard(centrifugal_report):
    """The keys frontend/README.md ("Diagnosis") reads, and the CLI keys of issue 5 item 4."""
    rep, _ = centrifugal_report
    d = json.loads(json.dumps(rep.as_dict()))
    for key in ("missing_effect", "gap_before", "gap_after", "parameters", "ranking", "evidence", "tests", "effect",
                "comparisons"):
        assert key in d
    assert isinstance(d["evidence"], str) and d["effect"]["evidence"] and d["effect"]["name"] == "centrifugal_friction"
    p = d["parameters"]["centrifugal_friction.torque_at_1000rpm_Nm"]
    assert p["unit"] == "N·m" and p["ci95"][0] < p["value"] < p["ci95"][1]
    t = d["tests"][0]
    assert {"name", "gap_before", "gap_after", "unit", "regions"} <= set(t)
    assert {"name", "gap_before", "gap_after"} <= set(t["regions"][0])
    c = d["comparisons"][0]
    assert set(c) == {"name", "measured", "before", "after"} and set(c["measured"]) == {"twist_deg", "torque_Nm"}
    assert {r["name"] for r in d["ranking"]} == {"centrifugal_friction", "viscous_damping", "angle_dependent_friction"}
    assert all(r["gap"] >= 0 for r in d["ranking"])
    assert d["steps"][0]["named"] == "centrifugal_friction" and d["steps"][-1]["named"] == "none"


def test_cancel():
    text, base, _ = hidden_rig_dataset("null-coulomb", seed=1, samples=300)
    with pytest.raises(Cancelled):
        diagnose(text, baseline=base, candidates=["viscous_damping"], cancel=lambda: True)


def test_cli_json(tmp_path):
    from dmflab.cli import main

    text, base, truth = hidden_rig_dataset("coulomb_friction", seed=13, samples=300)
    path = tmp_path / "m.csv"
    path.write_text(text)
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["diagnose", str(path), "--baseline", "", "--candidates", "coulomb_friction,viscous_damping",
                     "--json", "--no-curves"])
    assert code == 0
    out = json.loads(buf.getvalue())
    assert out["missing_effect"] == "coulomb_friction" and out["gap_after"] <= 0.5 * out["gap_before"]
    assert out["parameters"]["coulomb_friction.torque_Nm"]["unit"] == "N·m" and "comparisons" not in out
    bad = tmp_path / "bad.csv"
    bad.write_text(text.replace("\nT01,0,0,10,1,", "\nT01,0,0,10,1,x", 1))
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["diagnose", str(bad), "--json"])
    assert code == 2
    err = json.loads(buf.getvalue())["error"]
    assert "row 2" in err["message"] and "time_s" in err["message"]


# ------------------------------------------------------------------------------------------ slow set
@pytest.mark.slow
@pytest.mark.parametrize("hidden", list(ISSUE_VOCABULARY) + list(NULL_CASES))
def test_rig_names_every_hidden_effect(hidden):
    """Every vocabulary effect hidden in a 16-test, 10,000-row rig dataset, whole vocabulary as candidates."""
    text, base, truth = hidden_rig_dataset(hidden, seed=100 + ISSUE_VOCABULARY.index(hidden) if hidden in ISSUE_VOCABULARY else 200)
    rep = diagnose(text, baseline=base)
    check_named(rep, truth)


@pytest.mark.slow
@pytest.mark.parametrize("hidden", ["fractional_damping", "stiffening_stage", "spring_mass", "none"])
def test_dynamic_stiffness_names_hidden_effect(hidden):
    text, base, truth = hidden_dynamic_dataset(hidden, seed=7)
    rep = diagnose(text, baseline=base)
    assert rep.kind == "dynamic_stiffness"
    assert rep.missing_effect == truth["hidden"], [(r["name"], r["gap"], r["significance"]) for r in rep.ranking]
    if truth["hidden"] != "none":
        assert rep.gap_after <= 0.5 * rep.gap_before
        assert rep.effects_added == (truth["hidden"],)


@pytest.mark.slow
def test_shipped_examples_are_diagnosed(tmp_path):
    import pathlib
    here = pathlib.Path(__file__).resolve().parents[2] / "examples" / "diagnosis"
    for name in ("rig_tests_hidden_effect", "dynamic_stiffness_hidden_effect"):
        truth = json.loads((here / f"{name}.truth.json").read_text())
        rep = diagnose(here / f"{name}.csv", baseline=truth["baseline"])
        assert rep.missing_effect == truth["hidden"] and rep.gap_after <= 0.5 * rep.gap_before


@pytest.mark.slow
def test_order_tracks_name_hidden_stiffening_stage():
    """Order tracks of driveline-4cyl with a hidden stiffening stage (the shipped example, regenerated
    by examples/diagnosis/make_datasets.py) against the preset: the stage engages at the high load
    only, where the order amplitudes rise ×1.4 over the model's. The baseline's damping is calibrated
    first (it must not absorb the stage), every vocabulary effect is ranked or listed as not ranked
    (~35 core order tracks, ~40–70 s)."""
    import pathlib
    here = pathlib.Path(__file__).resolve().parents[2] / "examples" / "diagnosis"
    truth = json.loads((here / "order_tracks_hidden_effect.truth.json").read_text())
    # the preset's values the example was generated with (its defaults may have moved since)
    rep = diagnose(here / "order_tracks_hidden_effect.csv", model="driveline-4cyl", overrides=truth["overrides"])
    assert rep.kind == "order_tracks" and rep.missing_effect == "stiffening_stage"
    assert rep.gap_after <= 0.5 * rep.gap_before and rep.extras["gap_after_exact"] <= 0.5 * rep.gap_before
    p = rep.parameters["stiffening_stage.stiffness_Nm_per_deg"]
    assert p["value"] == pytest.approx(truth["values"]["stiffening_stage.stiffness_Nm_per_deg"], rel=0.15)
    lo, hi = rep.parameters["stiffening_stage.knee_deg"]["ci95"]
    assert lo < truth["values"]["stiffening_stage.knee_deg"] < hi
    d = json.loads(json.dumps(rep.as_dict(), allow_nan=True))
    # step (a): the damping is calibrated (with uncertainty) and the preset's gap reported before and after
    cal = d["baseline_calibration"]
    assert set(cal["parameters"]) == {"c_dmf", "T_hyst"} and d["baseline_parameters"] == cal["parameters"]
    for v in cal["parameters"].values():
        assert math.isfinite(v["stderr"]) and v["ci95"][0] < v["value"] < v["ci95"][1] and "preset_value" in v
    assert cal["gap_calibrated"] <= cal["gap_preset"] == d["gap_preset"]
    assert d["gap_before"] == cal["gap_calibrated_cv"]
    # every vocabulary effect is ranked or listed with its reason
    ranked = {r["name"] for r in d["ranking"]}
    skipped = {r["name"]: r["reason"] for r in d["not_ranked"]}
    assert ranked | set(skipped) == set(VOCABULARY) and not ranked & set(skipped)
    assert {"stiffening_stage", "centrifugal_friction", "angle_dependent_friction", "stiction", "fractional_damping"} <= ranked
    assert "c_dmf" in skipped["viscous_damping"] and "zero" in skipped["clearance"]


def test_progress_and_executor_give_the_same_answer():
    from concurrent.futures import ThreadPoolExecutor

    text, base, truth = hidden_rig_dataset("coulomb_friction", seed=14, samples=300)
    seen = []
    cands = ["coulomb_friction", "viscous_damping"]
    rep1 = diagnose(text, baseline=base, candidates=cands, progress=lambda f, m: seen.append((f, m)))
    with ThreadPoolExecutor(max_workers=2) as ex:
        rep2 = diagnose(text, baseline=base, candidates=cands, executor=ex)
    assert rep1.missing_effect == rep2.missing_effect == "coulomb_friction"
    assert rep1.gap_after == pytest.approx(rep2.gap_after, rel=1e-9)
    fr = [f for f, _ in seen]
    assert fr[0] == 0.0 and fr[-1] == 1.0 and all(b >= a for a, b in zip(fr, fr[1:]))


@pytest.mark.slow
def test_order_tracks_none_when_nothing_is_hidden():
    """Tracks of the plain preset with 2 % noise: the calibration keeps the damping and no candidate
    beats the noise (~40–80 s in one process)."""
    from dmflab.diagnosis.orders import simulate_order_tracks

    rep = diagnose(simulate_order_tracks(seed=5), model="driveline-4cyl")
    assert rep.missing_effect == "none", [(r["name"], r["gap"], r["significance"], r["threshold"]) for r in rep.ranking]
    assert rep.gap_after == rep.gap_before


@pytest.mark.slow
def test_order_tracks_none_from_a_randomised_baseline():
    """The null case of step (a): tracks of driveline-4cyl whose DMF damping (c_dmf, T_hyst) is drawn
    at random (×0.6–1.6), 2 % noise, diagnosed against the preset's nominal values. Uncalibrated the
    preset misses by >10 %; the calibration recovers the damping and nothing is named (~60 s)."""
    from concurrent.futures import ProcessPoolExecutor

    from dmflab.diagnosis.orders import simulate_order_tracks

    rng = np.random.default_rng(21)
    truth = {"c_dmf": 3.0 * float(rng.uniform(0.6, 1.6)), "T_hyst": 8.0 * float(rng.uniform(0.6, 1.6))}
    text = simulate_order_tracks(seed=21, overrides=truth)
    with ProcessPoolExecutor(max_workers=2) as ex:
        rep = diagnose(text, model="driveline-4cyl", executor=ex)
    assert rep.missing_effect == "none", [(r["name"], r["gap"], r["significance"], r["threshold"]) for r in rep.ranking]
    assert rep.gap_after == rep.gap_before and rep.effects_added == ()
    d = rep.as_dict()
    assert d["gap_preset"] > 0.1 and d["baseline_calibration"]["gap_calibrated"] < 0.05
    for k, v in truth.items():
        got = rep.baseline_parameters[k]
        assert got["value"] == pytest.approx(v, rel=0.1) or got["ci95"][0] <= v <= got["ci95"][1], (k, got, v)


ORDER_HIDDEN = {
    "centrifugal_friction": {"centrifugal_friction.torque_at_1000rpm_Nm": 0.5},
    "angle_dependent_friction": {"angle_dependent_friction.p1_Nm_per_deg": 0.3},
    "stiffening_stage": {"stiffening_stage.stiffness_Nm_per_deg": 40.0, "stiffening_stage.knee_deg": 13.0},
}


@pytest.mark.slow
@pytest.mark.parametrize("hidden", list(ORDER_HIDDEN))
def test_order_tracks_name_hidden_dmf_effects(hidden):
    """Tracks of driveline-4cyl with one further DMF element (2 % noise), diagnosed against the
    nominal preset with its damping calibrated: the element is named and the held-out gap at least
    halves (~30 s each with 2 workers). The centrifugal friction's level trades against the calibrated
    hysteresis torque (they act alike at 1000 rpm), so only the stage's and p1's values are checked."""
    from concurrent.futures import ProcessPoolExecutor

    from dmflab.diagnosis.orders import simulate_order_tracks

    text = simulate_order_tracks(hidden={hidden: ORDER_HIDDEN[hidden]}, seed=7)
    with ProcessPoolExecutor(max_workers=2) as ex:
        rep = diagnose(text, model="driveline-4cyl", executor=ex)
    assert rep.missing_effect == hidden, [(r["name"], r["gap"], r["significance"], r["threshold"]) for r in rep.ranking]
    assert rep.gap_after <= 0.5 * rep.gap_before and rep.extras["gap_after_exact"] <= 0.5 * rep.gap_before
    key = {"angle_dependent_friction": "angle_dependent_friction.p1_Nm_per_deg",
           "stiffening_stage": "stiffening_stage.stiffness_Nm_per_deg"}.get(hidden)
    if key:
        assert rep.parameters[key]["value"] == pytest.approx(ORDER_HIDDEN[hidden][key], rel=0.15)


def test_order_tracks_report_lists_what_is_not_ranked():
    """A small order-track set (one load, five speeds) with the candidates restricted: the calibrated
    damping, the ranking and the not-ranked effects with their reasons are in the report (~5–10 s)."""
    from dmflab.diagnosis.orders import simulate_order_tracks
    from dmflab.errors import ParameterError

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
