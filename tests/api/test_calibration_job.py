"""The `calibration` job: a 'measured' loop made by the model with a known spring stiffness is fitted
back (the identified value, its uncertainty, cost before/after, the curves the dashboard draws); bad
parameters and targets are 422s naming the field."""

from __future__ import annotations

import io

import pytest

from .conftest import ARC, assert_problem, wait_job

TRUE_C = 650.0
LOOP = {"amplitudes_deg": [20], "frequency_Hz": 1, "speeds_rpm": [0], "samples": 180}


def _loop_dataset(client, c_spring=TRUE_C):
    body = {"model": {"preset": "arc-spring-5-mass", "parameters": {"c_spring": c_spring}}, **LOOP}
    loop = client.post("/api/hysteresis", json=body).json()["loops"][0]
    text = "twist_deg,torque_Nm\n" + "".join(f"{a:.6f},{t:.6f}\n" for a, t in zip(loop["twist_deg"], loop["torque_Nm"]))
    r = client.post("/api/datasets", files={"file": ("loop.csv", io.BytesIO(text.encode()), "text/csv")},
                    data={"kind": "torsion_rig", "name": "synthetic loop"})
    assert r.status_code == 201, r.text
    return r.json()["id"]


def test_calibration_recovers_a_known_stiffness(client):
    ds = _loop_dataset(client)
    body = {"model": ARC, "parameters": [{"name": "c_spring", "low": 300, "high": 1000}],
            "targets": [{"dataset": ds, "frequency_Hz": 1}], "max_iterations": 20}
    rec = client.post("/api/jobs/calibration", json=body).json()
    done = wait_job(client, rec["id"], 300)
    assert done["status"] == "succeeded", done
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    (p,) = out["parameters"]
    assert p["name"] == "c_spring" and p["unit"] == "N·m/rad" and p["before"] == 500
    assert p["after"] == pytest.approx(TRUE_C, rel=0.01)
    assert out["cost_after"] < 1e-2 * out["cost_before"]
    assert p["ci95"][0] is None or p["ci95"][0] <= p["after"] <= p["ci95"][1]
    assert out["history"] and all(h["cost"] >= 0 for h in out["history"])
    (c,) = out["comparisons"]
    assert {"measured", "before", "after"} <= set(c) and len(c["after"]["twist_deg"]) == len(c["after"]["torque_Nm"])


def test_calibration_validation(client):
    ds = "0" * 32
    base = {"model": ARC, "parameters": [{"name": "c_spring", "low": 300, "high": 1000}], "targets": [{"dataset": ds}]}
    assert_problem(client.post("/api/jobs/calibration", json={**base, "parameters": []}), 422, "body.parameters")
    assert_problem(client.post("/api/jobs/calibration", json={**base, "parameters": [{"name": "c_spring", "low": 9,
                                                                                      "high": 1}]}),
                   422, "body.parameters.0.high")
    assert_problem(client.post("/api/jobs/calibration", json={**base, "targets": [{"dataset": "x/y"}]}), 422,
                   "body.targets.0.dataset")
    assert_problem(client.post("/api/jobs/calibration", json={**base, "max_iterations": 0}), 422, "body.max_iterations")
    for change, field in (({"targets": [{"dataset": ds}]}, "body.targets.0.dataset"),
                          ({"parameters": [{"name": "nope", "low": 1, "high": 2}]}, "body.parameters.0.name")):
        rec = client.post("/api/jobs/calibration", json={**base, **change}).json()
        done = wait_job(client, rec["id"], 60)
        assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == field, done
