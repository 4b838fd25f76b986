"""Real-browser tests of the dashboard: Debian's chromium driven by Playwright (pytest-playwright's
fixtures, pointed at /usr/bin/chromium since Playwright's own browser download does not work here),
against the real DMF Lab server started by the session on a free loopback port with a temporary data dir.

Screenshots land in artifacts/screenshots/ (kept by CI as test artifacts)."""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CHROMIUM = os.environ.get("DMFLAB_CHROMIUM", "/usr/bin/chromium")
SERVER_START_TIMEOUT_S = float(os.environ.get("DMFLAB_TEST_SERVER_TIMEOUT_S", "180"))  # a cold numba cache compiles


def _missing() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install -e '.[test]')"
    try:
        import dmflab_api.app  # noqa: F401
    except ImportError as exc:
        return f"the server package dmflab_api is not importable: {exc}"
    if not (pathlib.Path(CHROMIUM).exists() or shutil.which("chromium")):
        return f"no chromium at {CHROMIUM} (apt-get install -y chromium)"
    return None


def pytest_collection_modifyitems(config, items):
    reason = _missing()
    here = pathlib.Path(__file__).parent
    for item in items:
        if pathlib.Path(str(item.fspath)).is_relative_to(here):
            item.add_marker(pytest.mark.browser)
            if reason:
                item.add_marker(pytest.mark.skip(reason=reason))


def _free_port() -> int:
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, url: str, proc: subprocess.Popen, data_dir: pathlib.Path, log_path: pathlib.Path):
        self.url = url
        self.proc = proc
        self.data_dir = data_dir
        self.log_path = log_path

    def get(self, path: str) -> bytes:
        with urllib.request.urlopen(self.url + path, timeout=30) as r:
            return r.read()

    def log_tail(self, n: int = 4000) -> str:
        try:
            return self.log_path.read_text(errors="replace")[-n:]
        except OSError:
            return ""


def start_server(extra_env: dict | None = None) -> Server:
    """The real server (uvicorn + the app factory) on a free 127.0.0.1 port with a fresh data dir."""
    port = _free_port()
    data_dir = pathlib.Path(tempfile.mkdtemp(prefix="dmflab-browser-"))
    log_path = data_dir / "server.log"
    env = dict(os.environ, DMFLAB_DATA_DIR=str(data_dir), DMFLAB_FRONTEND_DIR=str(ROOT / "frontend"), **(extra_env or {}))
    # DMFLAB_BROWSER_BACKEND: serve another checkout's backend (e.g. a known-good commit) to the same frontend
    backend = os.environ.get("DMFLAB_BROWSER_BACKEND") or str(ROOT / "backend")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [backend, env.get("PYTHONPATH")]))
    log = open(log_path, "wb")
    proc = subprocess.Popen([sys.executable, "-m", "uvicorn", "dmflab_api.app:create_app", "--factory",
                             "--host", "127.0.0.1", "--port", str(port), "--log-level", "warning"],
                            cwd=str(data_dir), env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"the server exited with {proc.returncode}:\n{log_path.read_text(errors='replace')[-4000:]}")
        try:
            with urllib.request.urlopen(url + "/api/health", timeout=2) as r:
                if r.status == 200:
                    return Server(url, proc, data_dir, log_path)
        except OSError:
            time.sleep(0.3)
    proc.terminate()
    raise RuntimeError(f"the server did not answer /api/health within {SERVER_START_TIMEOUT_S} s")


def stop_server(server: Server) -> None:
    server.proc.terminate()
    try:
        server.proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        server.proc.kill()
        server.proc.wait(timeout=10)
    shutil.rmtree(server.data_dir, ignore_errors=True)


@pytest.fixture(scope="session")
def server():
    reason = _missing()
    if reason:
        pytest.skip(reason)
    s = start_server()
    yield s
    stop_server(s)


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    return {**browser_type_launch_args, "executable_path": CHROMIUM if pathlib.Path(CHROMIUM).exists() else shutil.which("chromium"),
            "headless": True, "args": ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-dev-shm-usage"]}


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args):
    # the smallest screen the dashboard is designed for
    return {**browser_context_args, "viewport": {"width": 1366, "height": 768}, "accept_downloads": True}


@pytest.fixture(scope="session")
def screenshots(artifacts_dir):
    d = artifacts_dir / "screenshots"
    d.mkdir(parents=True, exist_ok=True)
    return d


@pytest.fixture
def dash(page, server, screenshots, request):
    """The dashboard page with its console errors collected; a screenshot is kept after each test."""
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
    page.on("console", lambda m: errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
    page.errors = errors
    page.base_url = server.url
    yield page
    with contextlib.suppress(Exception):
        page.screenshot(path=str(screenshots / f"{request.node.name}.png"), full_page=False)
