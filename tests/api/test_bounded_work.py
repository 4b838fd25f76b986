"""Issue 18 item 4: bounded synchronous work. Too heavy for a synchronous answer → 422 naming the job
route; a full lane → 429 with Retry-After; a cheap request is answered by its own lane while the heavy
one is busy; no analysis worker is killed for waiting; the header timeout of `dmflab serve`."""

from __future__ import annotations

import socket
import threading
import time

import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app

from .conftest import ARC, assert_problem, free_port

#: ~1.5–2 s of computation, estimated 1.6 s: the heavy lane
HEAVY = {"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 0.1}   # ≈ 1.2 s estimated: the heavy lane
#: twelve loops at 0.05 Hz: about a minute
TOO_HEAVY = {"model": ARC, "amplitudes_deg": [90, 80, 70, 60], "frequency_Hz": 0.05,
             "speeds_rpm": [10000, 9000, 8000], "samples": 4096}


@pytest.fixture(scope="module")
def lanes_client(tmp_path_factory, settings):
    s = settings.with_(data_dir=tmp_path_factory.mktemp("lanes"), analysis_workers=1, sync_cheap_workers=1,
                       sync_queue=0)
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        assert c.post("/api/modes", json={"model": ARC}).status_code == 200
        yield c


def test_too_heavy_is_sent_to_the_job_route(lanes_client):
    t0 = time.monotonic()
    body = assert_problem(lanes_client.post("/api/hysteresis", json=TOO_HEAVY), 422)
    assert time.monotonic() - t0 < 1.0, "refused before any computation"
    assert body["type"].endswith("/too-much-work") and body["job_route"] == "/api/jobs/hysteresis"
    assert "POST /api/jobs/hysteresis" in body["detail"] and body["estimated_s"] > body["max_s"]
    # the job route takes it
    r = lanes_client.post("/api/jobs/hysteresis", json=TOO_HEAVY)
    assert r.status_code == 202, r.text
    lanes_client.delete(f"/api/jobs/{r.json()['id']}")


def test_full_lane_is_429_and_cheap_requests_do_not_wait(lanes_client):
    st = lanes_client.app.state.dmf
    pids = st.analysis_pool.pids()
    out = {}

    def heavy():
        out["heavy"] = lanes_client.post("/api/hysteresis", json=HEAVY)

    t = threading.Thread(target=heavy)
    t.start()
    end = time.monotonic() + 5
    while st.extras["lanes"]["heavy"].in_flight == 0 and time.monotonic() < end:
        time.sleep(0.01)
    # the heavy lane (1 worker, no queue) is full: 429 at once, with Retry-After
    t0 = time.monotonic()
    r = lanes_client.post("/api/hysteresis", json=HEAVY)
    body = assert_problem(r, 429)
    assert time.monotonic() - t0 < 0.5 and int(r.headers["retry-after"]) >= 1 and body["lane"] == "heavy"
    # a cheap request goes by its own lane
    t0 = time.monotonic()
    assert lanes_client.post("/api/modes", json={"model": ARC}).status_code == 200
    cheap_s = time.monotonic() - t0
    assert st.extras["lanes"]["heavy"].in_flight == 1, "the heavy request was still running"
    assert cheap_s < 0.5, cheap_s
    h = lanes_client.get("/api/health").json()["sync"]
    assert h["heavy"] == {"workers": 1, "in_flight": 1, "capacity": 1}
    t.join(30)
    assert out["heavy"].status_code == 200, out["heavy"].text
    assert st.analysis_pool.pids() == pids, "no worker was killed"
    assert st.extras["lanes"]["heavy"].in_flight == 0


def test_header_timeout_closes_a_slow_client():
    """serving.header_timeout_protocol under a real uvicorn: a connection that sends half its headers
    is closed after the timeout; a normal request on another connection is answered meanwhile."""
    import asyncio

    import uvicorn

    from dmflab_api.serving import header_timeout_protocol

    async def app(scope, receive, send):
        if scope["type"] != "http":
            return
        await send({"type": "http.response.start", "status": 200, "headers": [(b"content-length", b"2")]})
        await send({"type": "http.response.body", "body": b"ok"})

    port = free_port()
    cfg = uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", lifespan="off",
                         http=header_timeout_protocol(0.5), limit_concurrency=50, timeout_keep_alive=5)
    server = uvicorn.Server(cfg)
    th = threading.Thread(target=lambda: asyncio.run(server.serve()), daemon=True)
    th.start()
    try:
        end = time.monotonic() + 10
        while not server.started and time.monotonic() < end:
            time.sleep(0.02)
        slow = socket.create_connection(("127.0.0.1", port), timeout=5)
        slow.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        t0 = time.monotonic()
        with socket.create_connection(("127.0.0.1", port), timeout=5) as ok:
            ok.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            got = b""
            while not got.endswith(b"ok"):
                got += ok.recv(100)
            assert got.startswith(b"HTTP/1.1 200")
            # a kept-alive connection gets the header timeout again for its next request
            ok.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            t1 = time.monotonic()
            assert ok.recv(100) == b"" and 0.3 < time.monotonic() - t1 < 2.0
        assert slow.recv(100) == b""       # closed by the server
        took = time.monotonic() - t0
        assert 0.3 < took < 2.0, took
        slow.close()
    finally:
        server.should_exit = True
        th.join(10)


def test_cost_model_orders_requests_and_learns_within_bounds():
    from dmflab_api.lanes import CostModel, Lane
    from dmflab_api.problems import ApiProblem
    from dmflab_api.schemas.hysteresis import HysteresisRequest

    cm = CostModel()
    req = lambda **kw: HysteresisRequest.model_validate({"model": ARC, "amplitudes_deg": [10],  # noqa: E731
                                                         "frequency_Hz": 1.0, **kw})
    _, one = cm.estimate("hysteresis", req())
    _, slow = cm.estimate("hysteresis", req(frequency_Hz=0.05))
    _, many = cm.estimate("hysteresis", req(speeds_rpm=[0, 1000, 2000]))
    assert one < slow and many == pytest.approx(3 * one)
    _, heavy_duty = cm.estimate("hysteresis", HysteresisRequest.model_validate(
        {"model": {"preset": "heavy-duty-sliding-shoe"}, "amplitudes_deg": [10], "frequency_Hz": 1.0}))
    assert heavy_duty > 10 * one
    # an observation moves the estimate, a wild one at most ×4 × LEARN
    u, est = cm.estimate("hysteresis", req())
    cm.observe("hysteresis", req(), u, 1000.0)
    _, after = cm.estimate("hysteresis", req())
    assert est < after <= est * (0.7 + 0.3 * 4) + 1e-12
    lane = Lane("heavy", None, workers=1, queue=1)
    lane.admit(3.0)
    lane.admit(3.0)
    with pytest.raises(ApiProblem) as e:
        lane.admit(3.0)
    assert e.value.status == 429 and e.value.headers["Retry-After"] == "6"
    lane.release(3.0)
    lane.admit(1.0)
