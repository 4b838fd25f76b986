"""Persistence across a crash: a real `dmflab serve` on 127.0.0.1 is killed with SIGKILL during a job
and restarted on the same data directory. Datasets and finished results survive, the job that was
running is marked failed with the reason, and its orphaned worker stops by itself."""

from __future__ import annotations

import os
import time

import httpx

from .conftest import LONG_SIM

HYST = {"model": {"preset": "arc-spring-5-mass"}, "amplitudes_deg": [20], "frequency_Hz": 5, "samples": 64}


def _wait(c: httpx.Client, jid: str, until, timeout=60.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rec = c.get(f"/api/jobs/{jid}").json()
        if rec["status"] in until:
            return rec
        time.sleep(0.05)
    raise AssertionError(f"job {jid} not {until} after {timeout} s")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (exited, not yet reaped by its new parent) is not computing anything
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_sigkill_during_job_loses_nothing(live_server_factory, tmp_path):
    server = live_server_factory(tmp_path, DMFLAB_WORKERS="1", DMFLAB_ANALYSIS_WORKERS="1").start()
    with httpx.Client(base_url=server.url, timeout=30) as c:
        ds = c.post("/api/datasets", files={"file": ("rig.csv", b"time,angle,torque\n0,0,0\n0.1,1,10\n0.2,2,20\n")},
                    data={"kind": "torsion_rig"})
        assert ds.status_code == 201, ds.text
        ds = ds.json()
        done = c.post("/api/jobs/hysteresis", json=HYST).json()
        assert _wait(c, done["id"], ("succeeded",))["status"] == "succeeded"
        result = c.get(f"/api/jobs/{done['id']}/result").content
        running = c.post("/api/jobs/simulate", json=LONG_SIM).json()
        _wait(c, running["id"], ("running",))
        pid_file = tmp_path / "jobs" / running["id"] / "worker.pid"
        end = time.monotonic() + 30
        while not pid_file.exists() and time.monotonic() < end:
            time.sleep(0.05)
        worker_pid = int(pid_file.read_text())

    server.kill()  # SIGKILL: no shutdown code runs

    # the orphaned worker notices that its server is gone and stops computing
    end = time.monotonic() + 10
    while _alive(worker_pid) and time.monotonic() < end:
        time.sleep(0.05)
    assert not _alive(worker_pid), "the worker kept computing for a dead server"

    server2 = live_server_factory(tmp_path, DMFLAB_WORKERS="1", DMFLAB_ANALYSIS_WORKERS="1").start()
    with httpx.Client(base_url=server2.url, timeout=30) as c:
        assert c.get(f"/api/datasets/{ds['id']}").json() == ds
        assert c.get(f"/api/datasets/{ds['id']}/data").json()["columns"]["torque"] == [0, 10, 20]
        rec = c.get(f"/api/jobs/{done['id']}").json()
        assert rec["status"] == "succeeded"
        assert c.get(f"/api/jobs/{done['id']}/result").content == result
        lost = c.get(f"/api/jobs/{running['id']}").json()
        assert lost["status"] == "failed" and lost["finished"]
        assert lost["error"]["detail"] == "server restarted while the job was running"
        assert c.get("/api/health").json()["jobs"]["running"] == 0
