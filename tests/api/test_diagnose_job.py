"""The `diagnose` job: the discrepancy workflow on an uploaded dataset or CSV text names the effect
hidden in the example measurement (examples/diagnosis, made by make_datasets.py) and shrinks the gap;
bad input is a 422 naming the field."""

from __future__ import annotations

import json
import pathlib

from .conftest import assert_problem, wait_job

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "diagnosis"
DYN = EXAMPLES / "dynamic_stiffness_hidden_effect.csv"


def _upload(client, path, kind):
    r = client.post("/api/datasets", files={"file": (path.name, path.read_bytes(), "text/csv")}, data={"kind": kind})
    assert r.status_code == 201, r.text
    return r.json()


def test_diagnose_an_uploaded_dataset_names_the_hidden_effect(client):
    truth = json.loads(DYN.with_suffix(".truth.json").read_text())
    ds = _upload(client, DYN, "dynamic-stiffness")
    body = {"model": {"preset": "equivalent-fractional"}, "dataset": ds["id"], "baseline": truth["baseline"]}
    rec = client.post("/api/jobs/diagnose", json=body).json()
    done = wait_job(client, rec["id"], 240)
    assert done["status"] == "succeeded", done
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    assert out["missing_effect"] == truth["hidden"]
    assert out["effect"]["name"] == truth["hidden"] and out["effect"]["evidence"]
    assert 0 <= out["gap_after"] < out["gap_before"]
    # what the dashboard draws: per test with regions, curves measured / before / after
    assert out["tests"] and all({"name", "gap_before", "gap_after", "regions"} <= set(t) for t in out["tests"])
    c = out["comparisons"][0]
    assert {"measured", "before", "after"} <= set(c) and c["measured"]["k_dyn_Nm_per_deg"]


def test_diagnose_csv_text_and_labels_in_uploads(client):
    # rig tests carry text test ids: the upload keeps them (as codes, unit "label") and the original file
    rig = EXAMPLES / "rig_tests_hidden_effect.csv"
    ds = _upload(client, rig, "torsion-rig")
    assert ds["units"]["test_id"] == "label" and ds["rows"] == 10000
    # inline CSV, one candidate, one step: the quick way to check a single hypothesis
    body = {"csv": DYN.read_text(), "baseline": ["coulomb_friction"], "candidates": ["fractional_damping"],
            "max_steps": 1}
    rec = client.post("/api/jobs/diagnose", json=body).json()
    done = wait_job(client, rec["id"], 240)
    assert done["status"] == "succeeded", done
    assert client.get(f"/api/jobs/{rec['id']}/result").json()["effects_added"] == ["fractional_damping"]


def test_diagnose_validation(client):
    csv = DYN.read_text()
    assert_problem(client.post("/api/jobs/diagnose", json={}), 422, "body.dataset")
    assert_problem(client.post("/api/jobs/diagnose", json={"csv": csv, "dataset": "ab"}), 422, "body.dataset")
    assert_problem(client.post("/api/jobs/diagnose", json={"csv": csv, "bins": 30}), 422, "body.bins")
    assert_problem(client.post("/api/jobs/diagnose", json={"csv": csv, "baseline": ["magic"]}), 422, "body.baseline.0")
    assert_problem(client.post("/api/jobs/diagnose", json={"dataset": "../etc"}), 422, "body.dataset")
    # found in the worker: a dataset that does not exist, a file that is not a measurement
    for body, field in (({"dataset": "0" * 32}, "body.dataset"), ({"csv": "a,b,c\n1,2,3\n"}, "body.csv")):
        rec = client.post("/api/jobs/diagnose", json=body).json()
        done = wait_job(client, rec["id"], 60)
        assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == field, done
