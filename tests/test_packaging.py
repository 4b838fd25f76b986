"""The wheel: it ships the dashboard, and `dmflab serve` from a fresh install serves it (not the
placeholder page of a checkout without frontend/).

Offline: the wheel is built without build isolation (setuptools from this environment), installed
with --no-deps into a new virtual environment, whose dependencies come from this environment's
site-packages through a .pth line — a .pth inside that directory (this checkout's editable install)
is not processed there, so the fresh environment imports dmflab from the wheel only."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import sysconfig
import time
import urllib.request
import venv
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
FRONTEND = ROOT / "frontend"
# what a fresh checkout holds that the wheel needs (the tree may hold others' untracked work too)
SOURCES = ("pyproject.toml", "setup.py", "README.md", "backend", "frontend")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    for name in SOURCES:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "node_modules"))
        else:
            shutil.copy2(p, src / name)
    out = tmp_path_factory.mktemp("dist")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            str(out),
            str(src),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    (whl,) = out.glob("dmflab-*.whl")
    return whl


@pytest.fixture(scope="module")
def fresh_env(tmp_path_factory, wheel) -> Path:
    env = tmp_path_factory.mktemp("venv")
    venv.EnvBuilder(with_pip=False).create(env)
    py = env / "bin" / "python"
    purelib = Path(
        subprocess.check_output(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], text=True
        ).strip()
    )
    # the dependencies (numpy, fastapi, ...) from this environment, after the fresh one's own packages
    (purelib / "_dmflab_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(py),
            "install",
            "--no-deps",
            "--no-index",
            "--no-compile",
            "-q",
            str(wheel),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return env


def test_wheel_ships_the_dashboard_and_types(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {n.removeprefix("dmflab_api/frontend/") for n in names if n.startswith("dmflab_api/frontend/")}
    expected = {
        p.relative_to(FRONTEND).as_posix()
        for p in FRONTEND.rglob("*")
        if p.is_file() and p.relative_to(FRONTEND).parts[0] in ("index.html", "css", "js", "vendor", "gallery")
    }
    assert expected and expected <= shipped
    assert {"dmflab/py.typed", "dmflab_api/py.typed"} <= names
    # the version is written once, in dmflab/__init__.py (read here without importing numba)
    (version,) = re.findall(r'^__version__ = "([^"]+)"', (ROOT / "backend/dmflab/__init__.py").read_text(), re.M)
    assert any(n.startswith(f"dmflab-{version}.dist-info/") for n in names)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str) -> tuple[int, bytes, str]:
    with urllib.request.urlopen(url, timeout=5) as r:
        return r.status, r.read(), r.headers.get("Content-Type", "")


def test_fresh_install_serves_the_dashboard(fresh_env, wheel, tmp_path):
    py = fresh_env / "bin" / "python"
    # compared with the wheel's copy: the checkout's frontend/ may be edited while this runs
    shipped = zipfile.ZipFile(wheel)
    where = subprocess.check_output(
        [str(py), "-c", "import dmflab, dmflab_api; print(dmflab.__file__);print(dmflab_api.__file__)"],
        text=True,
        cwd=tmp_path,
    ).split()
    assert all(str(fresh_env) in w for w in where), where  # the wheel's code, not this checkout's
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("DMFLAB_")}
    env.update(
        DMFLAB_DATA_DIR=str(tmp_path / "data"), DMFLAB_WARMUP="0", DMFLAB_WORKERS="1", DMFLAB_ANALYSIS_WORKERS="1"
    )
    proc = subprocess.Popen(
        [str(fresh_env / "bin" / "dmflab"), "serve", "--port", str(port)],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                status, index, ctype = _get(base + "/")
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"dmflab serve did not answer: {proc.stdout.read() if proc.poll() is not None else ''}")
                time.sleep(0.2)
        assert status == 200 and "text/html" in ctype
        # the dashboard itself, not the placeholder page
        assert index == shipped.read("dmflab_api/frontend/index.html") and b'type="module"' in index
        status, js, ctype = _get(base + "/js/main.js")
        assert status == 200 and "javascript" in ctype and js == shipped.read("dmflab_api/frontend/js/main.js")
        vendor = next(n for n in shipped.namelist() if n.startswith("dmflab_api/frontend/vendor/plotly-"))
        status, body, _ = _get(base + vendor.removeprefix("dmflab_api/frontend"))
        assert status == 200 and body == shipped.read(vendor)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_every_setting_is_documented():
    """docs/api.md's settings table names the variable of every Settings field."""
    from dmflab_api.settings import ENV_PREFIX, Settings

    doc = (ROOT / "docs" / "api.md").read_text()
    table = doc[doc.index("## Settings (environment)") :]
    missing = [n for n in Settings.model_fields if n != "bind_host" and f"`{ENV_PREFIX}{n.upper()}`" not in table]
    assert not missing, f"undocumented settings: {missing}"


def test_settings_read_the_environment_only_through_from_env(monkeypatch):
    """pydantic-settings keeps the variables' behaviour: an empty variable is the default, lists are
    comma-separated, a bad value names the variable and its rule; Settings(...) ignores the
    environment and the bind host comes only from `dmflab serve --host`."""
    from dmflab_api.settings import Settings

    monkeypatch.setenv("DMFLAB_WORKERS", "7")
    monkeypatch.setenv("DMFLAB_BIND_HOST", "10.0.0.1")
    assert Settings().workers == 2 and Settings.from_env().workers == 7
    assert Settings.from_env().bind_host is None
    s = Settings.from_env(
        {
            "DMFLAB_MAX_QUEUED": "",
            "DMFLAB_ALLOWED_HOSTS": " A.example , b.example,",
            "DMFLAB_CORS_ORIGINS": "https://x.example/",
            "DMFLAB_AUTH": " Token ",
            "DMFLAB_WARMUP": "0",
        }
    )
    assert (s.max_queued, s.allowed_hosts, s.cors_origins) == (8, ("a.example", "b.example"), ("https://x.example",))
    assert (s.auth, s.warmup) == ("token", False)
    with pytest.raises(ValueError, match=r"DMFLAB_SYNC_TIMEOUT_S='0\.01': must be a number in \[0\.1, 3600\.0\]"):
        Settings.from_env({"DMFLAB_SYNC_TIMEOUT_S": "0.01"})
    with pytest.raises(ValueError, match="DMFLAB_AUTH / --auth 'basic': must be one of none, token"):
        Settings.from_env({"DMFLAB_AUTH": "basic"})
    with pytest.raises(ValueError, match="must be one of none, token"):
        Settings().with_(auth="basic")
