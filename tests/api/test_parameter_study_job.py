"""The `parameter-study` job: designed runs over preset parameters with their responses and main
effects; each run equals the core's analysis at those values; bad factors are 422s naming the field."""

from __future__ import annotations

import numpy as np
import pytest

from dmflab.analyses.linear import linearize, modes
from dmflab.models.presets import get_preset

from .conftest import ARC, assert_problem, wait_job

SHOE = {"preset": "heavy-duty-sliding-shoe"}


def _result(client, body, timeout=120):
    r = client.post("/api/jobs/parameter-study", json=body)
    assert r.status_code == 202, r.text
    rec = wait_job(client, r.json()["id"], timeout)
    assert rec["status"] == "succeeded", rec
    return client.get(f"/api/jobs/{rec['id']}/result").json()


def test_fractional_factorial_modes_and_main_effects(client):
    body = {"model": SHOE, "design": "fractional-factorial", "generators": {"k_4a": "AB"},
            "factors": [{"name": "k_2a", "low": 15000, "high": 30000}, {"name": "k_3a", "low": 8000, "high": 12000},
                        {"name": "k_4a", "low": 15000, "high": 30000}],
            "response": {"analysis": "modes", "n_modes": 3}}
    out = _result(client, body)
    d = out["design"]
    assert d["kind"] == "2^(3-1)" and len(d["runs"]) == 4 and out["response_names"] == ["f1_Hz", "f2_Hz", "f3_Hz"]
    y = np.array(out["responses"], dtype=float)
    assert y.shape == (4, 3)
    # a run is the core's modes at the run's parameter values
    run = d["runs"][2]
    ref = modes(linearize(get_preset("heavy-duty-sliding-shoe").build({k: run[k] for k in ("k_2a", "k_3a", "k_4a")})),
                f_max=1000.0)
    np.testing.assert_allclose(y[2], ref.modal_frequencies[:3], rtol=1e-9)
    # main effect = mean at + minus mean at −, per response
    coded = np.array(d["coded"])
    for j, f in enumerate(d["factors"]):
        expect = y[coded[:, j] > 0].mean(axis=0) - y[coded[:, j] < 0].mean(axis=0)
        np.testing.assert_allclose(out["main_effects"][f], expect, rtol=1e-9, atol=1e-12)
    # the resolution-III generator aliases k_4a with k_2a × k_3a, but its main effect is still a stiffening
    assert sum(out["main_effects"]["k_2a"]) > 0


def test_one_at_a_time_loop_response(client):
    body = {"model": ARC, "design": "one-at-a-time", "factors": [{"name": "c_spring", "values": [300, 800]}],
            "response": {"analysis": "hysteresis", "amplitude_deg": 20, "frequency_Hz": 1, "samples": 128}}
    out = _result(client, body)
    runs = out["design"]["runs"]
    assert [r["c_spring"] for r in runs] == [500, 300, 800] and out["main_effects"] is None
    k = [row[out["response_names"].index("dynamic_stiffness_Nm_per_deg")] for row in out["responses"]]
    # a stiffer arc spring: a stiffer DMF on the rig
    assert k[1] < k[0] < k[2]
    assert out["response_units"][0] == "N·m/°"


def test_parameter_study_validation(client):
    base = {"model": ARC, "factors": [{"name": "c_spring", "low": 300, "high": 800}],
            "response": {"analysis": "modes"}}
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "factors": [{"name": "c_spring", "low": 1,
                                                                                       "high": 1}]}),
                   422, "body.factors.0")
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "design": "grid"}), 422,
                   "body.factors.0.values")
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "generators": {"J_pri": "A"}}), 422,
                   "body.generators.J_pri")
    big = [{"name": f"p{i}", "low": 0, "high": 1} for i in range(9)]
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "factors": big}), 422, "body.factors")
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "response": {"analysis": "fft"}}), 422,
                   "body.response.analysis")
    rec = client.post("/api/jobs/parameter-study", json={**base, "factors": [{"name": "nope", "low": 1, "high": 2}]}).json()
    done = wait_job(client, rec["id"], 60)
    assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == "body.factors.0.name"
    rec = client.post("/api/jobs/parameter-study", json={**base, "factors": [{"name": "J_pri", "low": -1, "high": 2}]}).json()
    done = wait_job(client, rec["id"], 60)
    assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == "body.factors.0"


@pytest.mark.parametrize("kind", ["parameter-study", "diagnose"])
def test_listed(client, kind):
    assert kind in {k["kind"] for k in client.get("/api/jobs/kinds").json()["kinds"]}


def test_table_2_design_is_the_cores_factorial_mode_study(client):
    """design "table-2": 003 Table 2 (2^(4−1), D = ABC) on driveline-4cyl, equal to the core's study."""
    from dmflab.calibration.driveline import factorial_mode_study

    body = {"model": {"preset": "driveline-4cyl", "parameters": {"J_secondary": 0.07}}, "design": "table-2",
            "static_load_Nm": 100, "response": {"analysis": "modes", "speed_rpm": 1000, "f_max_Hz": 150}}
    out = _result(client, body)
    ref = factorial_mode_study(static_load_Nm=100, speed_rpm=1000, f_max=150, base={"J_secondary": 0.07})
    d = out["design"]
    assert d["kind"] == "2^(4-1)" and d["generators"] == {"rig_inertia": "ABC"} and len(d["runs"]) == 8
    assert d["factors"] == ["arc_spring_stiffness", "input_shaft_stiffness", "driveshaft_stiffness", "rig_inertia"]
    np.testing.assert_allclose(np.array(out["responses"], float), ref.frequencies, rtol=1e-9)
    for f, e in ref.effects.items():
        np.testing.assert_allclose(out["main_effects"][f], e, rtol=1e-9, atol=1e-12)
    assert out["response_names"][0] == "f1_Hz" and set(out["response_units"]) == {"Hz"}
    # the model's own values pass through; the design sets the factors' parameters over them
    assert all(ov["J_secondary"] == 0.07 and ov["speed"] == 1000 for ov in out["overrides"])
    assert out["overrides"][0]["k1_arc"] == 6.0 and out["overrides"][-1]["k1_arc"] == 26.0


def test_table_2_validation(client):
    base = {"model": {"preset": "driveline-4cyl"}, "design": "table-2", "response": {"analysis": "modes"}}
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "model": ARC}), 422, "body.model.preset")
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "factors": [{"name": "k1_arc", "low": 6,
                                                                                       "high": 26}]}),
                   422, "body.factors")
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "response": {"analysis": "modes",
                                                                                        "speed_rpm": 100}}),
                   422, "body.response.speed_rpm")
    # the other designs still need a factor
    assert_problem(client.post("/api/jobs/parameter-study", json={**base, "design": "grid"}), 422, "body.factors")
