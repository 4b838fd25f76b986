"""Start-up: the server answers while it warms up and the page says "warming up" (instead of the browser
getting "connection refused" for the ~2 min the kernels take to compile on a first start), and
`dmflab serve` prints its warm-up progress."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time
import urllib.request

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHOTS = ROOT / "docs" / "screenshots"

#: the app as `dmflab serve` makes it (warm-up in the background), with a warm-up that lasts until the test
#: creates the file `release`: the test decides when the server is warm
LAUNCHER = """
import pathlib, sys, time
import uvicorn
from dmflab_api.app import create_app
from dmflab_api.settings import Settings

release = pathlib.Path(sys.argv[2])
def slow_warmup():
    while not release.exists():
        time.sleep(0.05)
    return 0.0

app = create_app(Settings.from_env(), warm_in_background=True, warmup=slow_warmup,
                 progress=lambda line: print("progress:", line, file=sys.stderr, flush=True))
uvicorn.run(app, host="127.0.0.1", port=int(sys.argv[1]), log_level="warning")
"""


def _health(url):
    with urllib.request.urlopen(url + "/api/health", timeout=5) as r:
        return json.loads(r.read())


def _wait_answer(url, proc, timeout=120):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"server exited with {proc.returncode}")
        try:
            return _health(url)
        except OSError:
            time.sleep(0.1)
    raise RuntimeError("no answer")


def _env(tmp_path):
    env = dict(os.environ, DMFLAB_DATA_DIR=str(tmp_path / "data"), DMFLAB_FRONTEND_DIR=str(ROOT / "frontend"),
               DMFLAB_WORKERS="1", DMFLAB_ANALYSIS_WORKERS="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "backend"), env.get("PYTHONPATH")]))
    return env


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


@pytest.mark.slow
def test_page_says_warming_up_until_the_server_is_ready(page, tmp_path):
    from conftest import _free_port

    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    script = tmp_path / "launch.py"
    script.write_text(LAUNCHER)
    release = tmp_path / "release"
    log = open(tmp_path / "server.log", "wb")
    proc = subprocess.Popen([sys.executable, str(script), str(port), str(release)], env=_env(tmp_path),
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        first = _wait_answer(url, proc)
        # the server answers before its kernels are loaded, and says so
        assert first["status"] == "starting" and first["kernels_warm"] is False
        page.goto(url + "/")
        banner = page.wait_for_selector('.js-warming[data-state="warming"]', timeout=30_000)
        assert "warming up" in banner.text_content()
        # the dashboard itself starts meanwhile: presets listed, the panel drawn
        page.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready", timeout=30_000)
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / "startup-warming-up.png"))
        release.write_text("go")
        page.wait_for_selector('.js-warming[data-state="ready"]', state="attached", timeout=60_000)
        assert page.locator(".js-warming").is_hidden()
        h = _health(url)
        assert h["status"] == "ok" and h["kernels_warm"] is True
        text = (tmp_path / "server.log").read_text()
        assert "progress: warming up" in text and "progress: ready in" in text
    finally:
        _stop(proc)


@pytest.mark.slow
def test_dmflab_serve_prints_its_warm_up(tmp_path):
    from conftest import _free_port

    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from dmflab.cli import main; sys.exit(main())",
                             "serve", "--port", str(port), "--log-level", "warning"], env=_env(tmp_path),
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines = []
    try:
        end = time.monotonic() + 180
        while time.monotonic() < end:
            line = proc.stderr.readline()
            if not line:
                break
            lines.append(line.rstrip())
            if "kernels loaded in" in line:
                break
        text = "\n".join(lines)
        assert f"starting on http://127.0.0.1:{port}" in text and "--port" in text
        assert "warming up: loading the compiled kernels" in text
        assert "warming up: kernels loaded in" in text
        # the worker processes are still starting: the server answers, and says it is not ready yet
        # (the rest of the progress, up to "ready in", is checked by the test above)
        h = _health(f"http://127.0.0.1:{port}")
        assert h["status"] == "starting" and h["kernels_warm"] is False
    finally:
        _stop(proc)
