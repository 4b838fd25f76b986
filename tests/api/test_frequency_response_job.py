"""Job `frequency-response`: the result equals the core's (and the CLI's JSON form), bad input is a 422
naming the field, a non-smooth model fails with the element named, a running job can be cancelled."""

from __future__ import annotations

import time

import pytest

from dmflab.analyses.frequency_response import frequency_response, frequency_response_json
from dmflab.models import build_preset

from .conftest import assert_problem, wait_job

DUFFING = {"preset": "duffing"}


@pytest.mark.slow
def test_frequency_response_job_matches_the_core(client):
    body = {"model": DUFFING, "signal": "rotor.angle", "from_Hz": 25, "to_Hz": 45, "n_harmonics": 3}
    r = client.post("/api/jobs/frequency-response", json=body)
    assert r.status_code == 202, r.text
    rec = wait_job(client, r.json()["id"], 120.0)
    assert rec["status"] == "succeeded", rec
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    ref = frequency_response_json(
        frequency_response(build_preset("duffing"), signal="rotor.angle", from_hz=25, to_hz=45, n_harmonics=3)
    )
    assert out["model"] == "duffing" and out["method"] == "continuation"
    assert len(out["branches"]) == 1 and len(out["folds"]) == 2
    got = out["branches"][0]["points"]
    assert len(got) == len(ref["branches"][0]["points"])
    assert [p["stable"] for p in got] == [p["stable"] for p in ref["branches"][0]["points"]]
    for a, b in zip(out["folds"], ref["folds"]):
        assert a["frequency_Hz"] == pytest.approx(b["frequency_Hz"], rel=1e-9)
        assert a["amplitude"] == pytest.approx(b["amplitude"], rel=1e-9)


def test_parameter_continuation_job(client):
    body = {
        "model": DUFFING,
        "signal": "rotor.angle",
        "parameter": "F",
        "from_value": 0.05,
        "to_value": 1.0,
        "frequency_Hz": 36.0,
        "n_harmonics": 3,
    }
    rec = wait_job(client, client.post("/api/jobs/frequency-response", json=body).json()["id"], 120.0)
    assert rec["status"] == "succeeded", rec
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    assert out["parameter"] == "F" and out["unit"] == "N·m"
    pts = out["branches"][0]["points"]
    assert pts[0]["value"] == pytest.approx(0.05) and pts[-1]["value"] == pytest.approx(1.0)
    assert all(p["frequency_Hz"] == pytest.approx(36.0) for p in pts)
    assert len(out["folds"]) == 2  # the S-curve in F above the linear resonance


@pytest.mark.parametrize(
    "body, field",
    [
        ({"model": DUFFING, "signal": "rotor.angle", "from_Hz": 45, "to_Hz": 25}, "body.from_Hz"),
        ({"model": DUFFING, "signal": "rotor.angle"}, "body.from_Hz"),
        ({"model": DUFFING, "signal": "rotor", "from_Hz": 25, "to_Hz": 45}, "body.signal"),
        (
            {"model": DUFFING, "signal": "rotor.angle", "parameter": "nope", "from_value": 1, "to_value": 2},
            "body.parameter",
        ),
        (
            {"model": DUFFING, "signal": "rotor.angle", "parameter": "J", "from_value": -1, "to_value": 2},
            "body.from_value",
        ),
        ({"model": DUFFING, "signal": "rotor.angle", "from_Hz": 25, "to_Hz": 45, "n_harmonics": 0}, "body.n_harmonics"),
        (
            {
                "model": DUFFING,
                "signal": "rotor.angle",
                "from_Hz": 25,
                "to_Hz": 45,
                "continuation": False,
                "period_two": True,
            },
            "body.period_two",
        ),
    ],
)
def test_frequency_response_validation(client, body, field):
    assert_problem(client.post("/api/jobs/frequency-response", json=body), 422, field)


def test_period_two_job_without_doubling_says_so(client):
    """period_two reaches the core: the Duffing branch has no period doubling, and the result says so
    (the period-2 branches themselves are checked in tests/analyses/test_continuation_cli_period_two.py)."""
    body = {"model": DUFFING, "signal": "rotor.angle", "from_Hz": 25, "to_Hz": 45, "n_harmonics": 1, "period_two": True}
    rec = wait_job(client, client.post("/api/jobs/frequency-response", json=body).json()["id"], 120.0)
    assert rec["status"] == "succeeded", rec
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    assert [b["period"] for b in out["branches"]] == [1]
    assert any("no period doubling" in n for n in out["notes"])


def test_non_smooth_model_fails_naming_the_element(client):
    body = {"model": {"preset": "arc-spring-5-mass"}, "signal": "primary.angle", "from_Hz": 20, "to_Hz": 40}
    rec = wait_job(client, client.post("/api/jobs/frequency-response", json=body).json()["id"], 60.0)
    assert rec["status"] == "failed", rec
    assert "F1" in str(rec["error"]) and "shooting" in str(rec["error"])


def test_frequency_response_can_be_cancelled(client):
    body = {
        "model": DUFFING,
        "signal": "rotor.angle",
        "from_Hz": 25,
        "to_Hz": 45,
        "continuation": False,
        "points": 1000,
        "n_harmonics": 15,
    }
    rec = client.post("/api/jobs/frequency-response", json=body).json()
    deadline = time.time() + 60
    while time.time() < deadline:
        cur = client.get(f"/api/jobs/{rec['id']}").json()
        if cur["status"] == "running" and cur["progress"] > 0.02:
            break
        time.sleep(0.05)
    r = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    final = wait_job(client, rec["id"], 30.0)
    assert final["status"] == "cancelled" and final["progress"] < 0.9
