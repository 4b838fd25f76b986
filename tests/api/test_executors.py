"""Executors: jobs on a Dask cluster through the same interface, and the hard kill of a worker that
ignores its cancel flag (the pool is rebuilt, other jobs run again)."""

from __future__ import annotations

import time

import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app
from dmflab_api.jobs.executors import ProcessPool

from .conftest import ARC, wait_job


def test_jobs_on_a_dask_local_cluster(settings, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        s = settings.with_(data_dir=tmp_path, dask_scheduler=cluster.scheduler_address, analysis_workers=1,
                           warmup=False)
        with TestClient(create_app(s)) as c:
            h = c.get("/api/health").json()
            assert h["executor"] == "dask" and h["workers"] == 1
            body = {"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 5, "samples": 64}
            ids = [c.post("/api/jobs/hysteresis", json=body).json()["id"] for _ in range(2)]
            for jid in ids:  # equal requests both run (pure=False) and both succeed
                assert wait_job(c, jid, 60)["status"] == "succeeded"
                assert len(c.get(f"/api/jobs/{jid}/result").json()["loops"]) == 1
            # cancel reaches a Dask worker through the job's directory too
            long = {"model": {"preset": "driveline-4cyl"}, "duration_s": 300, "signals": ["primary.speed"]}
            jid = c.post("/api/jobs/simulate", json=long).json()["id"]
            wait_job(c, jid, 30, until=("running",))
            time.sleep(0.3)
            assert c.delete(f"/api/jobs/{jid}").json()["status"] == "cancelled"
            st = c.app.state.dmf
            end = time.monotonic() + 5
            while st.jobs.n_running and time.monotonic() < end:
                time.sleep(0.02)
            assert st.jobs.n_running == 0


def _sleep_ignoring_cancel(seconds):  # runs in the worker: a computation that never polls cancel
    time.sleep(seconds)
    return {"status": "succeeded", "bytes": 0}


def test_pool_kill_and_rebuild():
    pool = ProcessPool(1, initializer=None)
    try:
        fut = pool.submit(_sleep_ignoring_cancel, 30)
        end = time.monotonic() + 30
        while not pool.pids() and time.monotonic() < end:
            time.sleep(0.02)
        time.sleep(0.5)
        (pid,) = pool.pids()
        assert not pool.kill(1) and pool.kill(pid)  # only its own workers
        with pytest.raises(Exception):
            fut.result(timeout=30)
        assert pool.submit(_sleep_ignoring_cancel, 0).result(timeout=60)["status"] == "succeeded"
    finally:
        pool.shutdown()
