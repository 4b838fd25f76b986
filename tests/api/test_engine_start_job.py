"""Job `engine-start`: the result equals the core's, bad input is a 422 naming the
field, a running start can be cancelled."""

from __future__ import annotations

import time

import pytest

from dmflab.analyses.engine_start import StartSettings, engine_start

from .conftest import assert_problem, wait_job

DRIVELINE = {"preset": "driveline-4cyl"}


def test_engine_start_job_matches_the_core(client):
    body = {"model": DRIVELINE, "case": "stop", "settings": {"fuel_cut_s": 0.3}, "duration_s": 1.5,
            "output_step_s": 1e-3}
    r = client.post("/api/jobs/engine-start", json=body)
    assert r.status_code == 202, r.text
    rec = wait_job(client, r.json()["id"], 120.0)
    assert rec["status"] == "succeeded", rec
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    ref = engine_start("driveline-4cyl", case="stop", settings=StartSettings(fuel_cut_s=0.3), duration=1.5,
                       output_step=1e-3)
    assert out["preset"] == "driveline-4cyl" and out["case"] == "stop"
    # the job integrates in chunks (progress, cancel), which restarts the step size: not bit-identical
    assert out["peak_twist_deg"] == pytest.approx(ref.as_dict()["peak_twist_deg"], rel=1e-3)
    assert out["predicted_crossing_rpm"] == pytest.approx(ref.as_dict()["predicted_crossing_rpm"], rel=1e-9)
    assert len(out["time_s"]) == len(out["twist_deg"]) == len(out["primary_speed_rpm"]) == ref.time.size
    assert out["assumed"]["fuel_cut_s"]["value"] == 0.3


@pytest.mark.parametrize("body, field", [
    ({"model": {"preset": "equivalent-fractional"}}, "body.model.preset"),
    ({"model": DRIVELINE, "case": "crank"}, "body.case"),
    ({"model": DRIVELINE, "misfire": 5}, "body.misfire"),
    ({"model": DRIVELINE, "cylinder_factors": [1, 1, 1]}, "body.cylinder_factors"),
    ({"model": DRIVELINE, "settings": {"idle_rpm": 5000}}, "body.settings.idle_rpm"),
    ({"model": DRIVELINE, "settings": {"bogus": 1}}, "body.settings.bogus"),
])
def test_engine_start_validation(client, body, field):
    assert_problem(client.post("/api/jobs/engine-start", json=body), 422, field)


def test_engine_start_can_be_cancelled(client):
    body = {"model": {"preset": "arc-spring-5-mass"}, "duration_s": 10.0, "output_step_s": 1e-3}
    rec = client.post("/api/jobs/engine-start", json=body).json()
    deadline = time.time() + 60
    while time.time() < deadline:
        cur = client.get(f"/api/jobs/{rec['id']}").json()
        if cur["status"] == "running" and cur["progress"] > 0.03:
            break
        time.sleep(0.1)
    r = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    final = wait_job(client, rec["id"], 30.0)
    assert final["status"] == "cancelled" and final["progress"] < 0.9
