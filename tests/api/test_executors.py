"""Executors: jobs on a Dask cluster through the same interface, and the hard kill of a worker that
ignores its cancel flag (only that worker is replaced)."""

from __future__ import annotations

import time

import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app

from .conftest import ARC, wait_job


def test_jobs_on_a_dask_local_cluster(settings, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        s = settings.with_(data_dir=tmp_path, dask_scheduler=cluster.scheduler_address, analysis_workers=1,
                           warmup=False)
        with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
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
            assert c.post(f"/api/jobs/{jid}/cancel").json()["status"] == "cancelled"
            st = c.app.state.dmf
            end = time.monotonic() + 5
            while st.jobs.n_running and time.monotonic() < end:
                time.sleep(0.02)
            assert st.jobs.n_running == 0


def _sleep_ignoring_cancel(seconds):  # runs in the worker: a computation that never polls cancel
    time.sleep(seconds)
    return {"status": "succeeded", "bytes": 0}


def test_dynamic_stiffness_series_fan_out_on_dask(settings, tmp_path):
    """On a Dask cluster the sweep's independent series run as cluster tasks (the job's own task
    secedes while they run, so one single-threaded worker does not deadlock); same numbers as the
    core computes serially."""
    distributed = pytest.importorskip("distributed")
    import math

    import numpy as np

    from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
    from dmflab.models.presets import get_preset

    body = {"model": ARC, "frequencies_Hz": [1, 2], "amplitudes_deg": [10, 20], "speed_rpm": 0, "samples": 64}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        s = settings.with_(data_dir=tmp_path, dask_scheduler=cluster.scheduler_address, analysis_workers=1,
                           warmup=False)
        with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
            jid = c.post("/api/jobs/dynamic-stiffness", json=body).json()["id"]
            assert wait_job(c, jid, 120)["status"] == "succeeded"
            out = c.get(f"/api/jobs/{jid}/result").json()
        # inside a Dask task the sweep gets the cluster's executor; outside, none (serial)
        from dmflab_api import operations

        with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
            name = client.submit(operations._with_sweep_executor, lambda ex: type(ex).__name__, pure=False).result(60)
        assert name == "ClientExecutor"
        assert operations._with_sweep_executor(lambda ex: ex) is None
    ref = dynamic_stiffness_sweep(get_preset("arc-spring-5-mass").build(), frequencies=[1, 2],
                                  amplitudes=np.radians([10, 20]), speed=0.0, samples=64)
    np.testing.assert_allclose(np.array(out["dynamic_stiffness_Nm_per_deg"], dtype=float),
                               ref.dynamic_stiffness * math.pi / 180, rtol=1e-6)


def _pid_then_sleep(path, seconds):  # runs in the worker: says who it is, then ignores everything
    import os
    import pathlib

    pathlib.Path(path).write_text(str(os.getpid()))
    time.sleep(seconds)
    return os.getpid()


def test_isolated_pool_loses_only_the_killed_worker(tmp_path):
    """The analysis pool: killing the worker of an overdue computation fails that computation alone;
    the other worker's task completes on its unchanged process, and the pool answers afterwards."""
    from dmflab_api.jobs.executors import BrokenProcessPool, IsolatedPool

    pool = IsolatedPool(2, initializer=None)
    try:
        a_file, b_file = tmp_path / "a", tmp_path / "b"
        a = pool.submit(_pid_then_sleep, str(a_file), 60)
        b = pool.submit(_pid_then_sleep, str(b_file), 4)
        end = time.monotonic() + 60
        while not (a_file.exists() and b_file.exists()) and time.monotonic() < end:
            time.sleep(0.05)
        time.sleep(0.1)
        pid_a, pid_b = int(a_file.read_text()), int(b_file.read_text())
        assert {pid_a, pid_b} == pool.pids()
        assert not pool.kill(1) and pool.kill(pid_a)  # only its own workers
        with pytest.raises(BrokenProcessPool):
            a.result(timeout=30)
        assert b.result(timeout=30) == pid_b  # untouched
        assert pool.submit(_sleep_ignoring_cancel, 0).result(timeout=60)["status"] == "succeeded"
        assert pid_b in pool.pids() and pid_a not in pool.pids()
    finally:
        pool.shutdown()
