"""The compute limit of the synchronous analyses (docs/api.md): past DMFLAB_SYNC_TIMEOUT_S the answer
is 422 too-much-work, promptly — timed from when a worker started the computation, so requests
queued behind it or behind a worker restart are not cut short — and the pool serves the next one."""

from __future__ import annotations

import time

from fastapi.testclient import TestClient

from dmflab_api.app import create_app

from .conftest import ARC, assert_problem

#: one 20 s period of the rig at 10 000 rpm with 4096 samples, 12 times: far beyond half a second
SLOW = {"model": ARC, "amplitudes_deg": [90, 80, 70, 60], "frequency_Hz": 0.05, "speeds_rpm": [10000, 9000, 8000],
        "samples": 4096}


def test_sync_limit_answers_promptly_and_the_pool_recovers(settings, tmp_path):
    # the cost estimate would refuse SLOW before it runs (test_bounded_work.py); admitted here, it
    # exercises the compute limit behind the estimate
    s = settings.with_(data_dir=tmp_path, sync_timeout_s=0.5, analysis_workers=1, sync_max_cost_s=1e6)
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        assert c.post("/api/modes", json={"model": ARC}).status_code == 200  # the worker is up
        t0 = time.monotonic()
        body = assert_problem(c.post("/api/hysteresis", json=SLOW), 422)
        took = time.monotonic() - t0
        assert body["type"].endswith("/too-much-work") and "job" in body["detail"]
        # the limit, the kill margin (1 s) and polling; not the 20 s of a queueing allowance
        assert took < 0.5 + 1.0 + 2.0, took
        # a fresh worker answers the next request (its start-up is not counted against the limit)
        r = c.post("/api/modes", json={"model": ARC})
        assert r.status_code == 200, r.text
        assert not list((tmp_path / "sync").iterdir()), "start marks are cleaned up"
