"""Job lifecycle: 202 + Location, progress, SSE, result, cancel that stops the computation, the bounded
queue (429), the hard timeout, delete."""

from __future__ import annotations

import json
import time

import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app

from .conftest import ARC, LONG_SIM, assert_problem, wait_job

SMALL_HYST = {"model": ARC, "amplitudes_deg": [10, 20], "frequency_Hz": 5, "samples": 64}


def test_job_lifecycle_and_result(client):
    r = client.post("/api/jobs/hysteresis", json=SMALL_HYST)
    assert r.status_code == 202, r.text
    rec = r.json()
    assert r.headers["location"] == f"/api/jobs/{rec['id']}" == rec["links"]["self"]
    assert rec["status"] == "queued" and rec["progress"] == 0.0 and rec["kind"] == "hysteresis"
    done = wait_job(client, rec["id"])
    assert done["status"] == "succeeded" and done["progress"] == 1.0
    assert done["started"] and done["finished"] and done["error"] is None
    res = client.get(f"/api/jobs/{rec['id']}/result")
    assert res.status_code == 200 and res.headers["content-type"].startswith("application/json")
    assert [lp["amplitude_deg"] for lp in res.json()["loops"]] == [10, 20]
    assert rec["id"] in [j["id"] for j in client.get("/api/jobs").json()["jobs"]]
    # a finished job is deleted with its result
    assert client.delete(f"/api/jobs/{rec['id']}").status_code == 204
    assert_problem(client.get(f"/api/jobs/{rec['id']}"), 404)
    assert_problem(client.get(f"/api/jobs/{rec['id']}/result"), 404)
    assert_problem(client.delete(f"/api/jobs/{rec['id']}"), 404)


def test_simulate_job_longer_than_sync_limit(client):
    body = {"model": ARC, "duration_s": 12, "output_step_s": 0.001, "signals": ["primary.speed"]}
    assert_problem(client.post("/api/simulate", json=body), 422, "body.duration_s")
    rec = client.post("/api/jobs/simulate", json=body).json()
    assert wait_job(client, rec["id"], 60)["status"] == "succeeded"
    out = client.get(f"/api/jobs/{rec['id']}/result").json()
    t = out["time_s"]
    # segments join on one grid: no duplicate or missing sample at the seams
    assert len(t) == 12001 and t[-1] == pytest.approx(12.0)
    assert max(b - a for a, b in zip(t, t[1:])) == pytest.approx(0.001, rel=1e-6)
    assert len(out["signals"]["primary.speed"]) == 12001


def test_job_validation_errors(client):
    assert_problem(client.post("/api/jobs/simulate", json={"model": ARC, "duration_s": 601}), 422, "body.duration_s")
    body = dict(SMALL_HYST, amplitudes_deg=[5] * 31, speeds_rpm=[0, 1000])
    assert_problem(client.post("/api/jobs/hysteresis", json=body), 422, "body.speeds_rpm")
    body = dict(SMALL_HYST, amplitudes_deg=[5] * 30, speeds_rpm=[0, 1000])  # 60 loops: the job's cap
    rec = client.post("/api/jobs/hysteresis", json=body)
    assert rec.status_code == 202
    client.delete(f"/api/jobs/{rec.json()['id']}")


def test_job_failure_is_a_problem(client):
    body = {"model": ARC, "duration_s": 1, "signals": ["nowhere.speed"]}
    rec = client.post("/api/jobs/simulate", json=body).json()  # the signal is checked against the model in the worker
    done = wait_job(client, rec["id"])
    assert done["status"] == "failed"
    assert done["error"]["status"] == 422 and done["error"]["errors"][0]["field"] == "body.signals.0"
    assert_problem(client.get(f"/api/jobs/{rec['id']}/result"), 409)


def test_sse_progress_then_status(client):
    rec = client.post("/api/jobs/hysteresis", json=dict(SMALL_HYST, amplitudes_deg=[10, 20, 30])).json()
    events = []
    with client.stream("GET", f"/api/jobs/{rec['id']}/events") as s:
        assert s.headers["content-type"].startswith("text/event-stream")
        ev = None
        for line in s.iter_lines():
            if line.startswith("event: "):
                ev = line[7:]
            elif line.startswith("data: "):
                events.append((ev, json.loads(line[6:])))
    kinds = [e for e, _ in events]
    assert kinds[-1] == "status" and kinds.count("status") == 1 and "progress" in kinds
    fractions = [d["progress"] for e, d in events if e == "progress"]
    assert fractions == sorted(fractions) and all(0 <= f <= 1 for f in fractions)
    assert events[-1][1]["status"] == "succeeded" and events[-1][1]["id"] == rec["id"]
    # a finished job's stream is just its status
    with client.stream("GET", f"/api/jobs/{rec['id']}/events") as s:
        lines = [ln for ln in s.iter_lines() if ln]
    assert lines[0] == "event: status" and len(lines) == 2


def test_cancel_stops_a_long_simulation(client):
    st = client.app.state.dmf
    rec = client.post("/api/jobs/simulate", json=LONG_SIM).json()
    wait_job(client, rec["id"], 60, until=("running",))
    end = time.monotonic() + 30
    while client.get(f"/api/jobs/{rec['id']}").json()["progress"] <= 0 and time.monotonic() < end:
        time.sleep(0.05)  # the worker is computing (its progress moved)
    pids = st.jobs.executor.pids()
    t0 = time.monotonic()
    r = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    # the computation stopped: the worker is free again within about a second, without being killed
    while st.jobs.n_running and time.monotonic() - t0 < 5:
        time.sleep(0.02)
    stopped = time.monotonic() - t0
    assert st.jobs.n_running == 0 and stopped < 1.5, stopped
    assert st.jobs.executor.pids() == pids
    final = client.get(f"/api/jobs/{rec['id']}").json()
    assert final["status"] == "cancelled" and final["progress"] < 0.5
    assert_problem(client.get(f"/api/jobs/{rec['id']}/result"), 409)
    # cancel is idempotent: a finished job's record comes back unchanged
    again = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert again.status_code == 200 and again.json() == final
    assert client.delete(f"/api/jobs/{rec['id']}").status_code == 204
    assert_problem(client.delete(f"/api/jobs/{rec['id']}"), 404)


def test_queue_full_is_429_and_queued_jobs_cancel(client):
    ids = []
    try:
        for _ in range(4):  # capacity 4: two run, two wait
            r = client.post("/api/jobs/simulate", json=LONG_SIM)
            assert r.status_code == 202, r.text
            ids.append(r.json()["id"])
        r = client.post("/api/jobs/simulate", json=LONG_SIM)
        body = assert_problem(r, 429)
        assert int(r.headers["retry-after"]) >= 1 and "capacity 4" in body["detail"]
        h = client.get("/api/health").json()["jobs"]
        assert h["running"] == 2 and h["queued"] == 2
        queued = ids[-1]
        assert client.get(f"/api/jobs/{queued}").json()["status"] == "queued"
        assert_problem(client.get(f"/api/jobs/{queued}/result"), 409)
        r = client.post(f"/api/jobs/{queued}/cancel")
        assert r.json()["status"] == "cancelled"
    finally:
        for i in ids:
            client.delete(f"/api/jobs/{i}")
    end = time.monotonic() + 10
    while client.get("/api/health").json()["jobs"]["running"] and time.monotonic() < end:
        time.sleep(0.05)
    assert client.get("/api/health").json()["jobs"] == {"queued": 0, "running": 0, "capacity": 4}


def test_job_timeout(settings, tmp_path):
    s = settings.with_(data_dir=tmp_path, workers=1, analysis_workers=1, job_timeout_s=1.0, warmup=False)
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        rec = c.post("/api/jobs/simulate", json=LONG_SIM).json()
        wait_job(c, rec["id"], 60, until=("running",))
        t0 = time.monotonic()
        done = wait_job(c, rec["id"], 30)
        assert done["status"] == "failed" and done["error"]["type"].endswith("/job-timeout")
        assert "1 s" in done["error"]["detail"]
        assert time.monotonic() - t0 < 10
