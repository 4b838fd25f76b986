"""The discrepancy workflow on data in which the effect is hidden.

Measurements come from a richer model (the baseline plus one hidden effect, parameters randomised)
simulated by the core with noise (dmflab.diagnosis.synthetic). The workflow must name the hidden
effect — and "none" when nothing is missing — and the held-out gap must at least halve whenever an
effect was missing. The fast set uses a reduced candidate list; the slow set the whole vocabulary.
"""

import io
import json
from contextlib import redirect_stdout

import pytest

from dmflab.diagnosis import diagnose
from dmflab.diagnosis.effects import ISSUE_VOCABULARY
from dmflab.diagnosis.synthetic import NULL_CASES, hidden_dynamic_dataset, hidden_rig_dataset
from dmflab.errors import Cancelled


def check_named(rep, truth):
    hidden = truth["hidden"]
    assert rep.missing_effect == hidden, (
        rep.missing_effect,
        [(r["name"], r["gap"], r["significance"]) for r in rep.ranking],
    )
    if hidden == "none":
        assert rep.effects_added == () and rep.gap_after == rep.gap_before
        return
    assert rep.effects_added == (hidden,), rep.effects_added  # nothing spurious added after it
    # the gap at least halves — or ends at the noise floor: with the friction's presliding compliance
    # in the baseline a hidden stiction leaves little above the noise to remove
    assert rep.gap_after <= 0.5 * rep.gap_before or rep.gap_after <= 1.1 * rep.gap_noise, (
        rep.gap_before,
        rep.gap_after,
        rep.gap_noise,
    )
    for k, v in truth["values"].items():
        if k.startswith(hidden + "."):
            got = rep.parameters[k]
            # the truth within 5 % or inside the reported 95 % interval (stiction's breakaway and Stribeck
            # speed are correlated: their intervals are the wider ones)
            assert got["value"] == pytest.approx(v, rel=0.05) or got["ci95"][0] <= v <= got["ci95"][1], (k, got, v)


@pytest.fixture(scope="module")
def centrifugal_report():
    text, base, truth = hidden_rig_dataset("centrifugal_friction", seed=11, samples=400)
    rep = diagnose(
        text, baseline=base, candidates=["centrifugal_friction", "viscous_damping", "angle_dependent_friction"]
    )
    return rep, truth


def test_names_hidden_centrifugal_friction(centrifugal_report):
    rep, truth = centrifugal_report
    check_named(rep, truth)
    assert rep.gap_after < 1.5 * rep.gap_noise  # down to what the noise allows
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
    for key in (
        "missing_effect",
        "gap_before",
        "gap_after",
        "parameters",
        "ranking",
        "evidence",
        "tests",
        "effect",
        "comparisons",
    ):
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
        code = main(
            [
                "diagnose",
                str(path),
                "--baseline",
                "",
                "--candidates",
                "coulomb_friction,viscous_damping",
                "--json",
                "--no-curves",
            ]
        )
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
    text, base, truth = hidden_rig_dataset(
        hidden, seed=100 + ISSUE_VOCABULARY.index(hidden) if hidden in ISSUE_VOCABULARY else 200
    )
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


# The order-track diagnoses are in test_order_diagnosis_evidence.py (each runs once, in a module fixture).
