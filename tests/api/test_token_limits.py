"""Token expiry, the limit on failed authentications per remote address, the optional per-user request
rate, and the browser-safety headers (docs/security.md). Runs on SQLite and on a real PostgreSQL server
(tests/api/conftest.py POSTGRES_MODULES): the expiry is a stored column (migrations/versions/0003)."""

from __future__ import annotations

import base64
import datetime as dt
import hashlib
import json
import re
import time
from html.parser import HTMLParser
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from dmflab_api import auth, token_cli
from dmflab_api.app import create_app
from dmflab_api.limits import SlidingWindow
from dmflab_api.static import REPO_FRONTEND

from .conftest import assert_problem

LOCAL = "http://127.0.0.1"
BAD = {"Authorization": "Bearer dmf_" + "x" * 43}


def _app(settings, tmp_path, **kw):
    return create_app(settings.with_(data_dir=tmp_path, auth="token", warmup=False, **kw))


@pytest.fixture(scope="module")
def limited(settings, tmp_path_factory):
    """Authentication on, at most 3 refused tokens per address per 1.5 s, alice with a live token."""
    with TestClient(
        _app(settings, tmp_path_factory.mktemp("limited"), auth_fail_limit=3, auth_fail_window_s=1.5), base_url=LOCAL
    ) as c:
        c.alice = {"Authorization": "Bearer " + auth.create_token(c.app.state.dmf.store, "alice")[0]}
        yield c


# ------------------------------------------------------------------------------------------- expiry
def test_expired_token_is_refused_with_its_instant(limited):
    store = limited.app.state.dmf.store
    live, row = auth.create_token(store, "erin", expires_in=dt.timedelta(hours=1))
    assert row.expires - row.created == dt.timedelta(hours=1)
    assert limited.get("/api/whoami", headers={"Authorization": f"Bearer {live}"}).json()["user"] == "erin"
    # the check is "now >= expires": one microsecond before the stored instant it holds, at it it does not
    stored = store.token_by_hash(auth.hash_token(live)).expires
    assert auth.check_token(store, live, now=stored - dt.timedelta(microseconds=1))[0].user == "erin"
    p, why = auth.check_token(store, live, now=stored)
    assert p is None and why == "expired " + stored.isoformat(timespec="seconds")

    gone, row = auth.create_token(store, "erin", expires_in=dt.timedelta(seconds=-1))
    # from an address of its own: the refusal counts as a failed authentication there
    r = TestClient(limited.app, base_url=LOCAL, client=("10.9.9.1", 1)).get(
        "/api/whoami", headers={"Authorization": f"Bearer {gone}"}
    )
    body = assert_problem(r, 401)
    assert row.expires.isoformat(timespec="seconds") in body["detail"] and "expired" in body["detail"]
    assert 'error="invalid_token"' in r.headers["www-authenticate"]


def test_parse_duration():
    assert auth.parse_duration("30d") == dt.timedelta(days=30)
    assert auth.parse_duration("12h") == dt.timedelta(hours=12)
    assert auth.parse_duration("90m") == dt.timedelta(minutes=90)
    assert auth.parse_duration("2w") == dt.timedelta(days=14)
    assert auth.parse_duration("1.5s") == dt.timedelta(seconds=1.5)
    for bad in ("30", "d", "30x", "-1d", "0s", "11000d", ""):
        with pytest.raises(ValueError, match="--expires-in"):
            auth.parse_duration(bad)


def _cli(argv, capsys):
    from dmflab.cli import build_parser

    args = build_parser().parse_args(["token", *argv])
    token_cli._token_run(args)
    return capsys.readouterr()


def test_token_cli_expires_in_and_list(settings, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("DMFLAB_DATA_DIR", str(tmp_path))
    monkeypatch.setenv("DMFLAB_DATABASE_URL", settings.with_(data_dir=tmp_path).resolved_database_url)
    made = json.loads(_cli(["create", "--user", "dora", "--expires-in", "30d", "--json"], capsys).out)
    created, expires = dt.datetime.fromisoformat(made["created"]), dt.datetime.fromisoformat(made["expires"])
    assert abs((expires - created) - dt.timedelta(days=30)) < dt.timedelta(seconds=1)
    forever = json.loads(_cli(["create", "--user", "dora", "--json"], capsys).out)
    assert forever["expires"] is None
    listed = {t["id"]: t for t in json.loads(_cli(["list", "--json"], capsys).out)["tokens"]}
    assert listed[made["id"]]["expires"] == made["expires"] and listed[made["id"]]["expired"] is False
    assert listed[forever["id"]]["expires"] is None
    text = _cli(["list"], capsys).out
    assert f"expires {made['expires']}" in text and "no expiry" in text
    with pytest.raises(SystemExit) as exc:
        _cli(["create", "--user", "dora", "--expires-in", "30 days"], capsys)
    assert exc.value.code == 2 and "--expires-in" in capsys.readouterr().err


# ---------------------------------------------------------------------------------- failed attempts
def test_sliding_window_counts_exactly():
    w = SlidingWindow(3, 10.0)
    for t in (0.0, 1.0, 2.0):
        assert w.retry_after("a", t) == 0.0
        w.record("a", t)
    assert w.retry_after("a", 2.5) == pytest.approx(7.5)  # the first leaves the window at 10
    assert w.retry_after("b", 2.5) == 0.0  # per key
    assert w.retry_after("a", 10.0) == 0.0  # (0, 10]: the event at 0 has left
    w.record("a", 10.0)
    assert w.retry_after("a", 10.5) == pytest.approx(0.5)  # now 1, 2 and 10: the next frees at 11
    with pytest.raises(ValueError, match="limit"):
        SlidingWindow(0, 1.0)
    small = SlidingWindow(1, 5.0, max_keys=2)
    for k in ("x", "y", "z"):
        small.record(k, 0.0)
    assert small.retry_after("x", 1.0) == 0.0 and small.retry_after("z", 1.0) > 0  # the oldest key dropped


def test_failed_authentications_are_limited_per_address(limited):
    c = TestClient(limited.app, base_url=LOCAL, client=("10.0.0.7", 4000))
    other = TestClient(limited.app, base_url=LOCAL, client=("10.0.0.8", 4000))
    # accepted requests and requests without a token do not count
    for _ in range(10):
        assert c.get("/api/jobs", headers=limited.alice).status_code == 200
        assert_problem(c.get("/api/jobs"), 401)
    for _ in range(3):
        assert_problem(c.get("/api/jobs", headers=BAD), 401)
    r = c.get("/api/jobs", headers=BAD)
    body = assert_problem(r, 429)
    assert body["type"].endswith("/too-many-failed-authentications")
    assert 1 <= int(r.headers["retry-after"]) <= 2
    # while the address is blocked no token is looked up, a valid one neither (that would answer a guess)
    assert_problem(c.get("/api/jobs", headers=limited.alice), 429)
    assert_problem(c.get("/api/jobs"), 401)
    assert c.get("/api/health").status_code == 200
    # another address is not affected
    assert other.get("/api/jobs", headers=limited.alice).status_code == 200
    assert_problem(other.get("/api/jobs", headers=BAD), 401)
    time.sleep(1.6)
    assert c.get("/api/jobs", headers=limited.alice).status_code == 200


def test_per_user_request_rate(settings, tmp_path):
    with TestClient(_app(settings, tmp_path, token_rate_per_min=5), base_url=LOCAL) as c:
        store = c.app.state.dmf.store
        h = {u: {"Authorization": "Bearer " + auth.create_token(store, u)[0]} for u in ("ann", "ben")}
        for _ in range(5):
            assert c.get("/api/jobs", headers=h["ann"]).status_code == 200
        r = c.get("/api/jobs", headers=h["ann"])
        assert assert_problem(r, 429)["type"].endswith("/rate-limited")
        assert 1 <= int(r.headers["retry-after"]) <= 60
        assert c.get("/api/jobs", headers=h["ben"]).status_code == 200
        assert c.get("/api/health", headers=h["ann"]).status_code == 200


def test_no_rate_limit_by_default(limited):
    # token_rate_per_min 0: 30 requests in a row all pass
    assert all(limited.get("/api/presets", headers=limited.alice).status_code == 200 for _ in range(30))


# ---------------------------------------------------------------------------------- security headers
CSP_DIRECTIVE = re.compile(r"\s*([a-z-]+)\s*([^;]*)")


def _csp(value: str) -> dict[str, list[str]]:
    return {m.group(1): m.group(2).split() for m in CSP_DIRECTIVE.finditer(value) if m.group(1)}


def test_security_headers_on_dashboard_api_and_refusals(limited):
    for path, headers, status in (
        ("/", {}, 200),
        ("/js/main.js", {}, 200),
        ("/api/health", {}, 200),
        ("/api/jobs", {}, 401),
        ("/api/jobs", {"Host": "attacker.example"}, 421),
    ):
        r = limited.get(path, headers=headers)
        assert r.status_code == status, (path, r.status_code)
        assert r.headers["x-content-type-options"] == "nosniff"
        assert r.headers["referrer-policy"] == "no-referrer"
        assert r.headers["x-frame-options"] == "DENY"
        csp = _csp(r.headers["content-security-policy"])
        assert csp["frame-ancestors"] == ["'none'"], path
        if path.startswith("/api"):
            assert csp["default-src"] == ["'none'"]
        else:
            assert csp["default-src"] == ["'self'"] and csp["script-src"] == ["'self'"]
            # 'self' and the hash of the empty string (plotly's empty <style>, filled through the CSSOM)
            empty = "'sha256-" + base64.b64encode(hashlib.sha256(b"").digest()).decode() + "'"
            assert csp["style-src"] == ["'self'", empty] and csp["object-src"] == ["'none'"]
            # the one relaxation: inline style attributes (plotly writes them); scripts, <style> elements
            # and everything else stay 'self' or 'none'
            assert csp["style-src-attr"] == ["'unsafe-inline'"]
            rest = {k: v for k, v in csp.items() if k != "style-src-attr"}
            assert not any("unsafe" in v or v == "*" for vs in rest.values() for v in vs)


class _Inline(HTMLParser):
    """Everything in an HTML page that a CSP without 'unsafe-inline' would block."""

    def __init__(self):
        super().__init__()
        self.found = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "script" and not a.get("src"):
            self.found.append("inline <script>")
        if tag == "style":
            self.found.append("<style> element")
        for name, value in attrs:
            if name == "style" or name.startswith("on"):
                self.found.append(f"<{tag} {name}=...>")
            if name in ("href", "src") and (value or "").lower().startswith("javascript:"):
                self.found.append(f"<{tag} {name}=javascript:>")


def test_dashboard_has_no_inline_script_or_style():
    pages = [p for p in Path(REPO_FRONTEND).rglob("*.html") if "vendor" not in p.parts]
    assert any(p.name == "index.html" for p in pages)
    for page in pages:
        parser = _Inline()
        parser.feed(page.read_text(encoding="utf-8"))
        assert parser.found == [], (page, parser.found)
