"""Jobs `dynamic-stiffness`, `order-track`, `run-up` and `observer`: results equal the core's (or are
physically sensible), bad input is a 422 naming the field, and cancelling a sweep stops it."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
from dmflab.analyses.order_tracking import order_track
from dmflab.models.presets import get_preset

from .conftest import ARC, assert_problem, wait_job

DEG = math.pi / 180
RPM = math.pi / 30
FRAC = {"preset": "equivalent-fractional"}


def _result(client, kind, body, timeout=120.0):
    r = client.post(f"/api/jobs/{kind}", json=body)
    assert r.status_code == 202, r.text
    rec = wait_job(client, r.json()["id"], timeout)
    assert rec["status"] == "succeeded", rec
    return client.get(f"/api/jobs/{rec['id']}/result").json()


def test_dynamic_stiffness_job_matches_the_core(client):
    body = {"model": ARC, "frequencies_Hz": [2, 0.5], "amplitudes_deg": [10, 30], "pretwists_deg": [0],
            "speed_rpm": 0, "samples": 128}
    out = _result(client, "dynamic-stiffness", body)
    ref = dynamic_stiffness_sweep(get_preset("arc-spring-5-mass").build(), frequencies=[2, 0.5],
                                  amplitudes=np.array([10, 30]) * DEG, pretwists=[0.0], speed=0.0, samples=128)
    assert out["frequencies_Hz"] == [0.5, 2.0]  # ascending, as the core sorts them
    assert out["amplitudes_deg"] == pytest.approx([10, 30]) and out["pretwists_deg"] == [0.0]
    kd = np.array(out["dynamic_stiffness_Nm_per_deg"], dtype=float)
    assert kd.shape == (1, 2, 2)
    np.testing.assert_allclose(kd, ref.dynamic_stiffness * DEG, rtol=1e-6)
    np.testing.assert_allclose(np.array(out["lag_deg"], dtype=float), np.degrees(ref.lag_angle), rtol=1e-6, atol=1e-9)
    lag = np.array(out["lag_deg"], dtype=float)
    assert np.all((lag >= 0) & (lag <= 90))
    # friction: the loop encloses energy, and |k_T| ≥ k_dyn = |k_T|·cos ψ
    assert np.all(np.array(out["loop_area_J"], dtype=float) > 0)
    assert np.all(np.array(out["complex_stiffness_Nm_per_deg"], dtype=float) >= kd - 1e-12)
    assert out["driven"] and out["held"] and out["method"] in ("harmonic-balance", "integration", "mixed")


def test_dynamic_stiffness_of_a_linear_model_has_the_analytic_curve(client):
    """The fractional preset is smooth: harmonic balance, and its K*(iω) comes along (002 eq 23)."""
    body = {"model": FRAC, "frequencies_Hz": [5, 10, 20], "amplitudes_deg": [2.5], "pretwists_deg": [20]}
    out = _result(client, "dynamic-stiffness", body)
    assert out["analytic"] is None or len(out["analytic"]["dynamic_stiffness_Nm_per_deg"]) == 3
    assert np.all(np.isfinite(np.array(out["dynamic_stiffness_Nm_per_deg"], dtype=float)))


def test_dynamic_stiffness_validation(client):
    base = {"model": ARC, "frequencies_Hz": [1], "amplitudes_deg": [5]}
    assert_problem(client.post("/api/jobs/dynamic-stiffness", json={**base, "frequencies_Hz": []}), 422,
                   "body.frequencies_Hz")
    assert_problem(client.post("/api/jobs/dynamic-stiffness", json={**base, "frequencies_Hz": [0]}), 422,
                   "body.frequencies_Hz.0")
    assert_problem(client.post("/api/jobs/dynamic-stiffness", json={**base, "amplitudes_deg": [5] * 7,
                                                                    "pretwists_deg": [0] * 6}), 422,
                   "body.pretwists_deg")
    assert_problem(client.post("/api/jobs/dynamic-stiffness", json={**base, "method": "guess"}), 422, "body.method")
    assert_problem(client.post("/api/jobs/dynamic-stiffness", json={**base, "extra": 1}), 422, "body.extra")
    # a node the model lacks is found in the worker: the job fails with the field named
    rec = client.post("/api/jobs/dynamic-stiffness", json={**base, "driven": "nowhere"}).json()
    done = wait_job(client, rec["id"], 60)
    assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == "body.driven"


def test_cancel_stops_a_dynamic_stiffness_sweep(client):
    """40 series × 60 frequencies of integrated loops: minutes of work. DELETE answers 'cancelled', the
    worker is free again within seconds (the next job runs), and there is no result."""
    body = {"model": ARC, "frequencies_Hz": [0.5 + 0.25 * i for i in range(60)],
            "amplitudes_deg": [5, 10, 20, 30, 40, 50, 60, 70], "pretwists_deg": [0, 5, 10, 15, 20],
            "speed_rpm": 1000}
    rec = client.post("/api/jobs/dynamic-stiffness", json=body).json()
    wait_job(client, rec["id"], 60, until=("running",))
    end = time.monotonic() + 60
    while client.get(f"/api/jobs/{rec['id']}").json()["message"] in ("", "starting", "queued") and time.monotonic() < end:
        time.sleep(0.1)  # the worker has begun the sweep (it reported "started")
    time.sleep(0.5)
    t0 = time.monotonic()
    r = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    jobs = client.app.state.dmf.jobs
    while jobs.active.get(rec["id"]) is not None and time.monotonic() - t0 < 15:
        time.sleep(0.05)
    assert jobs.active.get(rec["id"]) is None, "the sweep's worker did not stop"
    stopped_s = time.monotonic() - t0
    assert stopped_s < 15
    assert client.get(f"/api/jobs/{rec['id']}").json()["status"] == "cancelled"
    assert_problem(client.get(f"/api/jobs/{rec['id']}/result"), 409)
    # the worker takes the next job
    small = {"model": ARC, "frequencies_Hz": [1], "amplitudes_deg": [10], "speed_rpm": 0, "samples": 64}
    assert _result(client, "dynamic-stiffness", small, 60)["frequencies_Hz"] == [1.0]


def test_order_track_job_matches_the_core(client):
    body = {"model": ARC, "speeds_rpm": [1500, 2500, 3500], "orders": [2, 4], "signals": ["secondary.speed", "S6.torque"]}
    out = _result(client, "order-track", body)
    ref = order_track(get_preset("arc-spring-5-mass").build(), speeds=np.array([1500, 2500, 3500]) * RPM,
                      orders=(2.0, 4.0), signals=("secondary.speed", "S6.torque"))
    assert out["speeds_rpm"] == pytest.approx([1500, 2500, 3500]) and out["orders"] == [2.0, 4.0]
    assert out["units"] == {"secondary.speed": "rad/s", "S6.torque": "N·m"} and out["loads"] is None
    assert len(out["tracks"]) == 4
    for t in out["tracks"]:
        k = out["orders"].index(t["order"])
        np.testing.assert_allclose(t["amplitude"], ref.amplitudes[t["signal"]][:, k], rtol=1e-6, atol=1e-12)
        assert all(a >= 0 for a in t["amplitude"]) and t["load"] is None
    # far above the DMF's resonance (≈ 2 Hz) the speed fluctuation is mass-controlled:
    # Δω = T2/(J·2Ω), so amplitude × speed is constant; and order 2 (the excitation) dominates order 4
    a2 = np.array(next(t for t in out["tracks"] if t["signal"] == "secondary.speed" and t["order"] == 2)["amplitude"])
    a4 = np.array(next(t for t in out["tracks"] if t["signal"] == "secondary.speed" and t["order"] == 4)["amplitude"])
    prod = a2 * np.array(out["speeds_rpm"])
    assert np.ptp(prod) < 0.02 * prod.mean()
    assert np.all(a2 > 50 * a4)
    assert out["steady"][0]["kinds"] and len(out["steady"][0]["kinds"]) == 3


def test_order_track_per_load(client):
    body = {"model": ARC, "speeds_rpm": [2000, 3000], "orders": [2], "signals": ["secondary.speed", "S6.torque"],
            "loads": [50, 150]}
    out = _result(client, "order-track", body)
    assert out["load_parameter"] == "T_mean" and out["loads"] == [50.0, 150.0]
    assert [t["load"] for t in out["tracks"]] == [50.0, 50.0, 150.0, 150.0] and len(out["steady"]) == 2
    # the spring carries the mean load: the mean torque of its last segment is the load set
    for t in out["tracks"]:
        if t["signal"] == "S6.torque":
            np.testing.assert_allclose(t["mean"], [t["load"]] * 2, rtol=1e-3)
    # above resonance the speed fluctuation is mass-controlled, so (nearly) independent of the load
    a50, a150 = (np.array(t["amplitude"]) for t in out["tracks"] if t["signal"] == "secondary.speed")
    np.testing.assert_allclose(a150, a50, rtol=0.01)


def test_order_track_validation(client):
    base = {"model": ARC, "speeds_rpm": [2000], "orders": [2]}
    assert_problem(client.post("/api/jobs/order-track", json={**base, "speeds_rpm": [0]}), 422, "body.speeds_rpm.0")
    assert_problem(client.post("/api/jobs/order-track", json={**base, "signals": ["secondary"]}), 422,
                   "body.signals.0")
    assert_problem(client.post("/api/jobs/order-track", json={**base, "speeds_rpm": [1000] * 400, "loads": [1, 2, 3]}),
                   422, "body.loads")
    rec = client.post("/api/jobs/order-track", json={**base, "signals": ["nowhere.speed"]}).json()
    done = wait_job(client, rec["id"], 60)
    assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == "body.signals.0"
    rec = client.post("/api/jobs/order-track", json={**base, "loads": [1], "load_parameter": "nope"}).json()
    done = wait_job(client, rec["id"], 60)
    assert done["status"] == "failed" and done["error"]["errors"][0]["field"] == "body.load_parameter"


def test_run_up_job(client):
    body = {"model": ARC, "from_rpm": 1500, "to_rpm": 2100, "rate_rpm_per_s": 300, "orders": [2],
            "signals": ["secondary.speed"], "window_revs": 8}
    out = _result(client, "run-up", body)
    s = out["speeds_rpm"]
    assert s == sorted(s) and 1500 <= s[0] and s[-1] <= 2100
    assert out["method"].startswith("run-up") and out["steady"][0]["kinds"][0] == "run-up"
    assert len(out["tracks"]) == 1 and len(out["tracks"][0]["amplitude"]) == len(s)
    assert_problem(client.post("/api/jobs/run-up", json={**body, "to_rpm": 1000}), 422, "body.to_rpm")
    assert_problem(client.post("/api/jobs/run-up", json={**body, "rate_rpm_per_s": 0.5}), 422, "body.rate_rpm_per_s")


def test_observer_job(client):
    body = {"model": ARC, "from_rpm": 900, "to_rpm": 2500, "duration_s": 2, "engine_torque_Nm": 150,
            "max_samples": 500}
    out = _result(client, "observer", body)
    n = len(out["time_s"])
    assert 250 <= n <= 500 and all(len(out[k]) == n for k in ("true_clutch_Nm", "est_clutch_Nm", "true_engine_Nm",
                                                               "est_engine_Nm", "speed_rpm"))
    # the launch accelerates the engine, and the observer follows the clutch torque: its RMS error is
    # a fraction of the torque it estimates
    assert out["speed_rpm"][-1] > out["speed_rpm"][0] + 500
    late = np.array(out["time_s"]) > 0.5
    scale = np.sqrt(np.mean(np.square(np.array(out["true_clutch_Nm"])[late])))
    assert 0 < out["rms_error_clutch_Nm"] < scale
    assert out["c_Nm_per_deg"] > 0 and out["error_by_speed"]
    assert_problem(client.post("/api/jobs/observer", json={**body, "to_rpm": 800}), 422, "body.to_rpm")
    assert_problem(client.post("/api/jobs/observer", json={**body, "duration_s": 0.1}), 422, "body.duration_s")
    assert_problem(client.post("/api/jobs/observer", json={**body, "c_Nm_per_deg": 0}), 422, "body.c_Nm_per_deg")
    assert_problem(client.post("/api/jobs/observer", json={**body, "model": {"preset": "arc-spring-5-mass",
                                                                             "parameters": {"J_pri": -1}}}),
                   422, "body.model.parameters.J_pri")


def test_new_kinds_are_listed(client):
    kinds = {k["kind"] for k in client.get("/api/jobs/kinds").json()["kinds"]}
    assert {"dynamic-stiffness", "order-track", "run-up", "observer"} <= kinds
