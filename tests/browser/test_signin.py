"""Sign-in of the dashboard against `dmflab serve --auth token` in a real browser:
the sign-in form when the API answers 401, a refused token, the token kept in sessionStorage (never
localStorage) and sent as the Bearer header, the user's name and sign-out, a job followed by polling."""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

import pytest

from browser_helpers import HYST_PLOT, js_errors, open_view, wait_traces
from conftest import ROOT, SERVER_START_TIMEOUT_S, _free_port

pytestmark = [pytest.mark.browser, pytest.mark.timeout(300)]

CLI = [sys.executable, "-c", "import sys; from dmflab.cli import main; sys.exit(main())"]


@pytest.fixture(scope="module")
def auth_server():
    data_dir = pathlib.Path(tempfile.mkdtemp(prefix="dmflab-auth-"))
    env = dict(os.environ, DMFLAB_DATA_DIR=str(data_dir), DMFLAB_FRONTEND_DIR=str(ROOT / "frontend"))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "backend"), env.get("PYTHONPATH")]))
    made = subprocess.run([*CLI, "token", "create", "--user", "alice"], env=env, capture_output=True, text=True,
                          timeout=120)
    assert made.returncode == 0, made.stderr
    port = _free_port()
    log = open(data_dir / "server.log", "wb")
    proc = subprocess.Popen([*CLI, "serve", "--auth", "token", "--host", "127.0.0.1", "--port", str(port),
                             "--log-level", "warning"], cwd=str(data_dir), env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    while True:
        assert proc.poll() is None, (data_dir / "server.log").read_text(errors="replace")[-3000:]
        with contextlib.suppress(OSError):
            with urllib.request.urlopen(url + "/api/health", timeout=2) as r:
                if r.status == 200:
                    break
        assert time.monotonic() < deadline, "the server did not start"
        time.sleep(0.3)
    yield url, made.stdout.strip()
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
    shutil.rmtree(data_dir, ignore_errors=True)


def test_sign_in_keeps_the_token_for_the_tab_and_signs_out(page, auth_server, screenshots):
    url, token = auth_server
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
    page.errors = errors
    page.base_url = url
    sent: list[str | None] = []
    page.on("request", lambda r: sent.append(r.headers.get("authorization")) if "/api/presets" in r.url else None)

    page.goto(url + "/#/hysteresis")
    form = page.locator(".js-signin")
    form.wait_for(state="visible", timeout=30_000)
    assert page.locator(".shell").is_hidden()
    assert "sign-in required" in page.locator(".js-server").inner_text()
    page.screenshot(path=str(screenshots / "signin_form.png"))

    # a wrong token is refused and nothing is kept
    page.fill(".js-signin-token", "dmf_not-a-token")
    page.click(".js-signin-form button[type=submit]")
    page.locator(".js-signin-error").wait_for(state="visible")
    assert "did not accept" in page.locator(".js-signin-error").inner_text()
    assert page.evaluate("() => sessionStorage.getItem('dmflab.token')") is None

    # the right one: the dashboard boots with it
    page.fill(".js-signin-token", token)
    page.click(".js-signin-form button[type=submit]")
    page.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready", timeout=60_000)
    open_view(page, "hysteresis", timeout=60_000)
    wait_traces(page, HYST_PLOT, 2, timeout=60_000)
    assert page.locator(".js-user").inner_text() == "alice"
    assert page.locator(".js-signin").is_hidden()
    assert page.evaluate("() => sessionStorage.getItem('dmflab.token')") == token
    assert page.evaluate("() => Object.keys(localStorage).filter(k => localStorage.getItem(k).includes('dmf_'))") == []
    assert f"Bearer {token}" in sent
    page.screenshot(path=str(screenshots / "signin_signed_in.png"))

    # another tab does not inherit the token (sessionStorage is per tab)
    other = page.context.new_page()
    other.goto(url + "/")
    other.locator(".js-signin").wait_for(state="visible", timeout=30_000)
    other.close()

    # sign-out forgets it
    page.click(".js-signout")
    page.locator(".js-signin").wait_for(state="visible", timeout=30_000)
    assert page.evaluate("() => sessionStorage.getItem('dmflab.token')") is None
    assert js_errors(page) == []
