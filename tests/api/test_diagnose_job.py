"""The `diagnose` job: the discrepancy workflow on an uploaded dataset or CSV text names the effect
hidden in the example measurement (examples/diagnosis, made by make_datasets.py) and shrinks the gap;
bad input is a 422 naming the field."""

from __future__ import annotations

import json
import pathlib

from .conftest import assert_problem, wait_job

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "diagnosis"
DYN = EXAMPLES / "dynamic_stiffness_hidden_effect.csv"


RIG = EXAMPLES / "rig_tests_hidden_effect.csv"


def _upload(client, path, kind, content=None, **form):
    r = client.post("/api/datasets", files={"file": (path.name, content or path.read_bytes(), "text/csv")},
                    data={"kind": kind, **form})
    assert r.status_code == 201, r.text
    return r.json()


def test_diagnose_an_uploaded_dataset_names_the_hidden_effect(client):
    truth = json.loads(DYN.with_suffix(".truth.json").read_text())
    ds = _upload(client, DYN, "dynamic_stiffness")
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
    ds = _upload(client, rig, "torsion_rig")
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


def _german(text: str, *, unit_row: bool = False) -> bytes:
    """The CSV as a German-locale export writes it: ';' between fields, ',' as the decimal mark."""
    lines = text.splitlines()
    out = [lines[0].replace(",", ";")]
    if unit_row:
        out.append(";".join("-" for _ in lines[0].split(",")))
    out += [";".join(f.replace(".", ",") for f in ln.split(",")) for ln in lines[1:]]
    return ("\r\n".join(out) + "\r\n").encode("cp1252")


def test_german_locale_upload_is_diagnosed_as_uploaded(client):
    """A ';' / ',' upload (with a unit row) is re-read by the diagnosis with its own delimiter and decimal
    mark: the same effect and gaps as the plain file."""
    truth = json.loads(DYN.with_suffix(".truth.json").read_text())
    ds = _upload(client, DYN, "dynamic_stiffness", _german(DYN.read_text(), unit_row=True), delimiter=";",
                 decimal=",", unit_row="true")
    assert (ds["delimiter"], ds["decimal"], ds["unit_row"]) == (";", ",", True)
    body = {"dataset": ds["id"], "baseline": truth["baseline"], "candidates": [truth["hidden"], "viscous_damping"],
            "max_steps": 1}
    rec = client.post("/api/jobs/diagnose", json=body).json()
    done = wait_job(client, rec["id"], 240)
    assert done["status"] == "succeeded", done
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    plain = client.post("/api/jobs/diagnose", json={**{k: v for k, v in body.items() if k != "dataset"},
                                                     "csv": DYN.read_text()}).json()
    assert wait_job(client, plain["id"], 240)["status"] == "succeeded"
    ref = client.get(f"/api/jobs/{plain['id']}/result").json()
    assert out["kind"] == "dynamic_stiffness" and out["missing_effect"] == truth["hidden"] == ref["missing_effect"]
    assert out["gap_before"] == ref["gap_before"] and out["gap_after"] == ref["gap_after"]


def test_diagnose_passes_baseline_kind_model_and_csv_options(client, monkeypatch, tmp_path):
    """What reaches dmflab.diagnosis.diagnose: the request's baseline and preset, the dataset's kind,
    delimiter and decimal mark, the text without its unit row."""
    from dmflab_api import mappers
    from dmflab_api.schemas.diagnosis import DiagnoseRequest

    rig = _upload(client, RIG, "torsion_rig", _german(RIG.read_text()[:4000].rsplit("\n", 1)[0], unit_row=True),
                  delimiter=";", decimal=",", unit_row="true")
    ddir = pathlib.Path(client.app.state.dmf.settings.data_dir) / "datasets"
    req = DiagnoseRequest.model_validate({"dataset": rig["id"], "baseline": ["coulomb_friction"]})
    text, kw = mappers.diagnose_inputs(req, ddir)
    assert (kw["delimiter"], kw["decimal"], kw["kind"]) == (";", ",", "torsion_rig")
    assert kw["baseline"] == ("coulomb_friction",) and kw["model"] is None
    assert text.splitlines()[0].startswith("test_id;speed_rpm") and text.splitlines()[1].startswith("T01;0;")
    req = DiagnoseRequest.model_validate({"dataset": rig["id"], "kind": "dynamic_stiffness",
                                          "model": {"preset": "driveline-4cyl"}})
    _, kw = mappers.diagnose_inputs(req, ddir)
    assert kw["kind"] == "dynamic_stiffness" and kw["model"] == "driveline-4cyl"
    _, kw = mappers.diagnose_inputs(DiagnoseRequest.model_validate({"csv": DYN.read_text()}), None)
    assert (kw["delimiter"], kw["decimal"], kw["kind"]) == (",", ".", None)
    # the job request keeps them too (what the dashboard sends)
    assert_problem(client.post("/api/jobs/diagnose", json={"csv": DYN.read_text(), "kind": "torsion-rig"}), 422,
                   "body.kind")


def test_diagnosis_vocabulary(client):
    r = client.get("/api/diagnosis/vocabulary")
    assert r.status_code == 200, r.text
    out = r.json()
    names = [e["name"] for e in out["effects"]]
    assert names[:9] == ["viscous_damping", "coulomb_friction", "centrifugal_friction", "angle_dependent_friction",
                         "clearance", "stiffening_stage", "stiction", "fractional_damping", "spring_mass"]
    cf = out["effects"][2]
    assert cf["parameters"] == [{"name": "torque_at_1000rpm_Nm", "unit": "N·m",
                                 "description": "friction torque at 1000 rpm (∝ speed²)"}]
    assert out["kinds"] == ["torsion_rig", "dynamic_stiffness", "order_tracks"]
    assert out["default_order_track_preset"] == "driveline-4cyl" and "driveline-4cyl" in out["order_track_presets"]
