"""Fixtures of the API tests: one app for the module-independent route tests (its worker pools start
once), helpers for live uvicorn servers on 127.0.0.1 with a free port and a temporary data dir."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time

import httpx
import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app
from dmflab_api.settings import Settings

ARC = {"preset": "arc-spring-5-mass"}
#: ~70 s of computation: a job that is certainly still running when the test cancels it
LONG_SIM = {"model": {"preset": "driveline-4cyl"}, "duration_s": 300, "output_step_s": 0.01,
            "signals": ["primary.speed"]}


@pytest.fixture(scope="session")
def settings(tmp_path_factory):
    return Settings(data_dir=tmp_path_factory.mktemp("api-data"), workers=2, analysis_workers=1, max_queued=4,
                    max_body_kb=256, max_upload_mb=1, job_timeout_s=120)


@pytest.fixture(scope="session")
def client(settings):
    with TestClient(create_app(settings), base_url="http://127.0.0.1") as c:
        yield c


def wait_job(client, job_id: str, timeout: float = 30.0, until=("succeeded", "failed", "cancelled")) -> dict:
    end = time.monotonic() + timeout
    while True:
        rec = client.get(f"/api/jobs/{job_id}").json()
        if rec["status"] in until:
            return rec
        if time.monotonic() > end:
            raise AssertionError(f"job {job_id} still {rec['status']} after {timeout} s: {rec}")
        time.sleep(0.05)


def assert_problem(resp, status: int, field: str | None = None):
    assert resp.status_code == status, resp.text
    assert resp.headers["content-type"].startswith("application/problem+json"), resp.headers
    body = resp.json()
    assert body["status"] == status and body["type"].startswith("https://dmflab.dev/problems/")
    assert body["title"] and body["detail"]
    if field is not None:
        fields = [e["field"] for e in body.get("errors", [])]
        assert field in fields, body
    return body


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LiveServer:
    """`dmflab serve` in a subprocess (its own session, so cleanup reaches its workers)."""

    def __init__(self, data_dir, port=None, env=None):
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.env = dict(os.environ, DMFLAB_DATA_DIR=str(data_dir), **(env or {}))
        self.proc: subprocess.Popen | None = None

    def start(self, timeout: float = 120.0) -> "LiveServer":
        # `python -m dmflab.cli` would run a second copy of the module, one that extensions do not
        # register with; call the entry point as the `dmflab` script does
        self.proc = subprocess.Popen([sys.executable, "-c", "import sys; from dmflab.cli import main; sys.exit(main())",
                                      "serve", "--host", "127.0.0.1",
                                      "--port", str(self.port), "--log-level", "warning"], env=self.env,
                                     start_new_session=True)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}")
            with contextlib.suppress(httpx.HTTPError):
                r = httpx.get(self.url + "/api/health", timeout=1.0)
                if r.status_code == 200 and r.json()["status"] == "ok":
                    return self
            time.sleep(0.1)
        raise RuntimeError("server did not become healthy")

    def kill(self, sig=signal.SIGKILL) -> None:
        if self.proc and self.proc.poll() is None:
            os.kill(self.proc.pid, sig)
            self.proc.wait(timeout=30)

    def cleanup(self) -> None:
        """Stop the server and anything left in its session (its worker processes)."""
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)


@pytest.fixture
def live_server_factory(tmp_path):
    servers: list[LiveServer] = []

    def make(data_dir=None, **env):
        s = LiveServer(data_dir or tmp_path, env=env)
        servers.append(s)
        return s

    yield make
    for s in servers:
        s.cleanup()
