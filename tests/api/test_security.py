"""Issue 18 items 1, 2, 3, 8, 11: API tokens, isolation per user with an admin role, the Host allow-list,
the Origin check, CORS closed by default, generic 500s with a correlation id, the owner columns added
to an old database, and `dmflab serve` refusing a non-loopback bind without authentication."""

from __future__ import annotations

import argparse
import json
import logging
import sqlite3
import subprocess
import sys

import httpx
import pytest
from fastapi.testclient import TestClient

from dmflab_api import auth
from dmflab_api.app import create_app
from dmflab_api.cli_commands import serve_settings
from dmflab_api.handlers import _leaf_routes
from dmflab_api.security import HostPolicy, is_loopback, split_host
from dmflab_api.settings import Settings
from dmflab_api.storage.db import Store

from .conftest import ARC, assert_problem, wait_job

LOCAL = "http://127.0.0.1"
CSV = b"time_s,twist_deg,torque_Nm\n0,0,0\n0.1,1,10\n0.2,2,20\n0.3,1,10\n"
SMALL_HYST = {"model": ARC, "amplitudes_deg": [10], "frequency_Hz": 5, "samples": 32}


def _upload(c, headers=None, name="m.csv"):
    return c.post("/api/datasets", files={"file": (name, CSV, "text/csv")}, data={"kind": "time_series"},
                  headers=headers or {})


# ---------------------------------------------------------------------------------- Host, Origin, CORS
@pytest.mark.parametrize("host", ["attacker.example", "attacker.example:8000", "127.0.0.1.nip.io", "localhost.evil"])
def test_foreign_host_is_misdirected(client, host):
    r = client.get("/api/presets", headers={"Host": host})
    body = assert_problem(r, 421)
    assert "x-request-id" in r.headers and body["request_id"] == r.headers["x-request-id"]
    # health too: a rebinding page learns nothing
    assert_problem(client.get("/api/health", headers={"Host": host}), 421)


@pytest.mark.parametrize("host", ["localhost", "localhost:8000", "127.0.0.1:8000", "[::1]:8000", "LOCALHOST"])
def test_loopback_names_are_served(client, host):
    assert client.get("/api/health", headers={"Host": host}).status_code == 200


@pytest.mark.parametrize("host", ["", "a b", "[::1", "host:port", "host:99999", "user@host"])
def test_malformed_host_is_a_bad_request(client, host):
    assert_problem(client.get("/api/health", headers={"Host": host}), 400)


def test_host_policy_configured_names_bind_host_and_wildcard():
    p = HostPolicy(Settings(allowed_hosts=("dmf.example.com",), bind_host="10.1.2.3"))
    assert p.host_allowed("dmf.example.com") and p.host_allowed("10.1.2.3") and p.host_allowed("::1")
    assert not p.host_allowed("10.1.2.4") and not p.host_allowed("attacker.example")
    # bound to every interface: IP literals are the machine's addresses (no rebinding page can use them)
    w = HostPolicy(Settings(bind_host="0.0.0.0"))
    assert w.host_allowed("192.168.1.20") and w.host_allowed("fe80::1") and not w.host_allowed("attacker.example")
    assert not HostPolicy(Settings()).host_allowed("192.168.1.20")
    assert split_host("[::1]:8000") == ("::1", 8000) and split_host("Example.COM.") == ("example.com", None)


def test_foreign_origin_cannot_change_state(client):
    evil = {"Origin": "http://attacker.example"}
    # the CSRF-able upload of the issue: refused before anything is read or stored
    before = client.get("/api/datasets").json()["datasets"]
    assert_problem(_upload(client, evil), 403)
    assert client.get("/api/datasets").json()["datasets"] == before
    for origin in ("null", "http://127.0.0.1:9999", "https://127.0.0.1.attacker.example", "file://"):
        assert_problem(client.post("/api/jobs/hysteresis", json=SMALL_HYST, headers={"Origin": origin}), 403)
    assert_problem(client.delete("/api/datasets/0123", headers=evil), 403)
    # reading is not state-changing (and without CORS the page cannot read the answer anyway)
    r = client.get("/api/presets", headers=evil)
    assert r.status_code == 200 and "access-control-allow-origin" not in r.headers


def test_own_origin_and_no_origin_pass(client):
    for headers in ({}, {"Origin": LOCAL}, {"Origin": "http://localhost"}):
        r = _upload(client, headers)
        assert r.status_code == 201, r.text
        assert client.delete(r.headers["location"], headers=headers).status_code == 204


def test_cors_closed_by_default(client):
    pre = client.options("/api/simulate", headers={"Origin": "http://attacker.example",
                                                   "Access-Control-Request-Method": "POST"})
    assert "access-control-allow-origin" not in pre.headers


def test_cors_opened_for_configured_origins_only(tmp_path):
    s = Settings(data_dir=tmp_path, workers=1, analysis_workers=1, warmup=False,
                 cors_origins=("https://tools.example.com",))
    with TestClient(create_app(s), base_url=LOCAL) as c:
        pre = c.options("/api/simulate", headers={"Origin": "https://tools.example.com",
                                                  "Access-Control-Request-Method": "POST",
                                                  "Access-Control-Request-Headers": "authorization,content-type"})
        assert pre.status_code == 200 and pre.headers["access-control-allow-origin"] == "https://tools.example.com"
        assert "access-control-allow-credentials" not in pre.headers
        other = c.options("/api/simulate", headers={"Origin": "http://attacker.example",
                                                    "Access-Control-Request-Method": "POST"})
        assert other.headers.get("access-control-allow-origin") is None
        # a configured origin may also change state
        assert _upload(c, {"Origin": "https://tools.example.com"}).status_code == 201
        assert_problem(_upload(c, {"Origin": "https://other.example.com"}), 403)


# ------------------------------------------------------------------------------------ authentication
@pytest.fixture(scope="module")
def secured(tmp_path_factory):
    """An app with authentication on and three tokens: alice, bob and an admin."""
    s = Settings(data_dir=tmp_path_factory.mktemp("secured"), workers=1, analysis_workers=1, warmup=False,
                 auth="token", max_queued=8)
    with TestClient(create_app(s), base_url=LOCAL) as c:
        store = c.app.state.dmf.store
        tokens = {u: auth.create_token(store, u, admin=(u == "root"))[0] for u in ("alice", "bob", "root")}
        c.tokens = tokens
        c.h = {u: {"Authorization": f"Bearer {t}"} for u, t in tokens.items()}
        yield c


def _operations(app):
    """(method, path with placeholder ids) of every API operation in the published schema."""
    spec = app.openapi()
    for path, item in spec["paths"].items():
        for method in item:
            yield method.upper(), path.replace("{job_id}", "0" * 32).replace("{dataset_id}", "0" * 32).replace(
                "{name}", "arc-spring-5-mass")


def test_every_route_but_health_needs_a_token(secured):
    ops = list(_operations(secured.app))
    assert len(ops) > 15
    for method, path in ops:
        r = secured.request(method, path)
        if path == "/api/health":
            assert r.status_code == 200
            continue
        assert_problem(r, 401)
        assert r.headers["www-authenticate"].startswith("Bearer"), (method, path)
    for path in ("/openapi.json", "/docs"):
        assert secured.get(path).status_code == 401
    # the dashboard's static files hold no data: served, so that it can show its sign-in
    assert secured.get("/").status_code == 200 and secured.get("/js/api.js").status_code == 200


def test_bad_tokens_are_refused(secured):
    for value in ("Bearer", "Bearer dmf_wrong", "Basic YWxpY2U6cHc=", "bearer " + "x" * 300, "Token abc",
                  "Bearer a.b.c"):
        r = secured.get("/api/jobs", headers={"Authorization": value})
        assert_problem(r, 401)
        assert "invalid_token" in r.headers["www-authenticate"]
    # the scheme is case-insensitive
    assert secured.get("/api/jobs", headers={"Authorization": "bearer " + secured.tokens["alice"]}).status_code == 200


def test_whoami_and_revocation(secured):
    me = secured.get("/api/whoami", headers=secured.h["alice"]).json()
    assert me == {"auth": "token", "user": "alice", "admin": False, "via": "token"}
    assert secured.get("/api/whoami", headers=secured.h["root"]).json()["admin"] is True
    store = secured.app.state.dmf.store
    token, row = auth.create_token(store, "carol")
    h = {"Authorization": f"Bearer {token}"}
    assert secured.get("/api/whoami", headers=h).status_code == 200
    assert store.revoke_tokens(token_id=row.id) == [row.id]
    assert_problem(secured.get("/api/whoami", headers=h), 401)


def test_tokens_are_stored_hashed(secured):
    store = secured.app.state.dmf.store
    db = store.engine.url.database
    raw = open(db, "rb").read() + b"".join(open(db + s, "rb").read() for s in ("-wal",) if _exists(db + s))
    for token in secured.tokens.values():
        assert token.encode() not in raw
        assert store.token_by_hash(auth.hash_token(token)) is not None


def _exists(p):
    import os

    return os.path.exists(p)


# -------------------------------------------------------------------------------------------- isolation
def test_users_see_only_their_own_datasets_and_jobs(secured):
    c, h = secured, secured.h
    ds = _upload(c, h["alice"]).json()
    job = c.post("/api/jobs/hysteresis", json=SMALL_HYST, headers=h["alice"]).json()
    assert wait_job_as(c, job["id"], h["alice"])["status"] == "succeeded"

    def ids(path, user, key):
        return [x["id"] for x in c.get(path, headers=h[user]).json()[key]]

    assert ds["id"] in ids("/api/datasets", "alice", "datasets") and job["id"] in ids("/api/jobs", "alice", "jobs")
    assert ds["id"] not in ids("/api/datasets", "bob", "datasets") and job["id"] not in ids("/api/jobs", "bob", "jobs")
    assert ds["id"] in ids("/api/datasets", "root", "datasets") and job["id"] in ids("/api/jobs", "root", "jobs")

    # every route naming one of alice's objects answers bob exactly as for an unknown id
    unknown_ds, unknown_job = "f" * 32, "e" * 32
    checked = 0
    for route in _leaf_routes(c.app.routes):
        path = getattr(route, "path", "")
        for method in sorted(getattr(route, "methods", None) or ()):
            if method == "HEAD" or ("{job_id}" not in path and "{dataset_id}" not in path):
                continue
            real = path.replace("{job_id}", job["id"]).replace("{dataset_id}", ds["id"])
            fake = path.replace("{job_id}", unknown_job).replace("{dataset_id}", unknown_ds)
            r, r0 = c.request(method, real, headers=h["bob"]), c.request(method, fake, headers=h["bob"])
            b, b0 = assert_problem(r, 404), assert_problem(r0, 404)
            strip = lambda d: json.dumps({k: v for k, v in d.items() if k != "request_id"}).replace(  # noqa: E731
                job["id"], "ID").replace(ds["id"], "ID").replace(unknown_job, "ID").replace(unknown_ds, "ID")
            assert strip(b) == strip(b0), (method, path)
            checked += 1
    assert checked >= 7
    # nothing was cancelled or deleted by bob
    assert c.get(f"/api/datasets/{ds['id']}", headers=h["alice"]).status_code == 200
    assert c.get(f"/api/jobs/{job['id']}/result", headers=h["alice"]).status_code == 200
    # a job of bob cannot read alice's dataset; the refusal is that of an unknown dataset
    diag = {"dataset": ds["id"], "kind": "torsion_rig"}
    r = c.post("/api/jobs/diagnose", json=diag, headers=h["bob"])
    r0 = c.post("/api/jobs/diagnose", json=dict(diag, dataset=unknown_ds), headers=h["bob"])
    e, e0 = assert_problem(r, 422, "body.dataset")["errors"], assert_problem(r0, 422, "body.dataset")["errors"]
    assert json.dumps(e).replace(ds["id"], "ID") == json.dumps(e0).replace(unknown_ds, "ID")
    # the admin reads and deletes anyone's objects
    assert c.get(f"/api/jobs/{job['id']}", headers=h["root"]).json()["id"] == job["id"]
    assert c.delete(f"/api/datasets/{ds['id']}", headers=h["root"]).status_code == 204
    assert c.delete(f"/api/jobs/{job['id']}", headers=h["alice"]).status_code == 204


def wait_job_as(c, job_id, headers, timeout=60.0):
    import time

    end = time.monotonic() + timeout
    while True:
        rec = c.get(f"/api/jobs/{job_id}", headers=headers).json()
        if rec["status"] in ("succeeded", "failed", "cancelled") or time.monotonic() > end:
            return rec
        time.sleep(0.05)


def test_objects_made_without_auth_belong_to_the_admin(tmp_path):
    """A server that ran without authentication and is restarted with it: its old objects (no owner)
    are the admin's only."""
    s = Settings(data_dir=tmp_path, workers=1, analysis_workers=1, warmup=False)
    with TestClient(create_app(s), base_url=LOCAL) as c:
        ds = _upload(c).json()["id"]
    with TestClient(create_app(s.with_(auth="token")), base_url=LOCAL) as c:
        store = c.app.state.dmf.store
        user = {"Authorization": "Bearer " + auth.create_token(store, "alice")[0]}
        admin = {"Authorization": "Bearer " + auth.create_token(store, "root", admin=True)[0]}
        assert_problem(c.get(f"/api/datasets/{ds}", headers=user), 404)
        assert c.get(f"/api/datasets/{ds}", headers=admin).status_code == 200


# ----------------------------------------------------------------------------------------- 500 answers
def test_internal_error_leaks_nothing(tmp_path, monkeypatch, caplog):
    secret = ("(psycopg.errors.StringDataRightTruncation) value too long [SQL: INSERT INTO datasets (id, name) "
              "VALUES (%(id)s)] host=db.internal port=5432 path=/var/lib/dmflab/data/datasets/x.npz")

    def boom(*a, **k):
        raise RuntimeError(secret)

    s = Settings(data_dir=tmp_path, workers=1, analysis_workers=1, warmup=False)
    with TestClient(create_app(s), base_url=LOCAL, raise_server_exceptions=False) as c2, \
            caplog.at_level(logging.ERROR, logger="dmflab_api"):
        monkeypatch.setattr(c2.app.state.dmf.store, "get_dataset", boom)
        r = c2.get("/api/datasets/abc")
    body = assert_problem(r, 500)
    rid = r.headers["x-request-id"]
    assert body["request_id"] == rid and rid in body["detail"]
    for leak in ("SQL", "INSERT", "psycopg", "5432", "db.internal", "/var/lib", "RuntimeError", ".npz"):
        assert leak not in r.text, leak
    logged = [rec for rec in caplog.records if rid in rec.getMessage()]
    assert logged, "the details must be logged under the request id"
    record = json.loads(logged[0].getMessage())
    assert record["event"] == "internal_error" and "INSERT INTO datasets" in record["message"]
    assert record["path"] == "/api/datasets/abc"


def test_unknown_error_in_a_worker_is_generic():
    from dmflab_api.problems import from_exception

    p = from_exception(OSError("[Errno 28] No space left on device: '/srv/dmflab/jobs/abc/result.json'"))
    assert p.status == 500 and "/srv" not in p.detail and "Errno" not in p.detail and p.extra["error_id"] in p.detail


# ---------------------------------------------------------------------------------------- migration
def test_owner_columns_added_to_an_old_database(tmp_path):
    """A database created by the server before the owner columns: opened, the columns and their
    indexes are added, the old rows are kept (owner NULL), and opening again changes nothing."""
    db = tmp_path / "old.db"
    con = sqlite3.connect(db)
    con.executescript("""
        create table jobs (id varchar(32) primary key, kind varchar(64), status varchar(16), progress float,
            message text, params json, error json, attempts integer, created datetime, started datetime,
            finished datetime);
        create table results (job_id varchar(32) primary key references jobs(id) on delete cascade, path text,
            bytes integer, media_type varchar(64), created datetime);
        create table datasets (id varchar(32) primary key, name varchar(256), kind varchar(32), format varchar(16),
            rows integer, columns json, units json, channels json, summary json, path text, bytes integer,
            created datetime, csv_delimiter varchar(1) default ',', csv_decimal varchar(1) default '.',
            csv_unit_row boolean default 0);
        insert into jobs values ('j1', 'simulate', 'succeeded', 1.0, 'done', '{}', null, 1, '2026-01-01 00:00:00',
            null, null);
        insert into datasets values ('d1', 'old', 'time_series', 'csv', 1, '[]', '{}', '{}', '{}', 'p', 1,
            '2026-01-01 00:00:00', ',', '.', 0);
    """)
    con.commit()
    con.close()
    for _ in range(2):
        store = Store(f"sqlite:///{db}")
        store.create_all()
        assert store.get_job("j1").owner is None and store.get_dataset("d1").owner is None
        assert [r.id for r in store.list_jobs(owner="alice")] == [] and len(store.list_jobs()) == 1
        store.dispose()
    con = sqlite3.connect(db)
    idx = {r[1] for r in con.execute("select * from sqlite_master where type='index'")}
    cols = {r[1] for r in con.execute("pragma table_info(jobs)")}
    con.close()
    assert {"ix_jobs_owner", "ix_datasets_owner"} <= idx and "owner" in cols


# ---------------------------------------------------------------------------------- dmflab serve, token
def _serve_args(host, auth=None, insecure=False):
    return argparse.Namespace(host=host, port=8000, log_level="info", auth=auth, insecure=insecure)


def test_serve_refuses_a_public_bind_without_auth(capsys):
    with pytest.raises(SystemExit) as e:
        serve_settings(_serve_args("0.0.0.0"), env={})
    assert e.value.code == 2 and "--auth token" in capsys.readouterr().err
    assert serve_settings(_serve_args("0.0.0.0", auth="token"), env={}).auth_on
    assert serve_settings(_serve_args("192.168.1.5"), env={"DMFLAB_AUTH": "token"}).auth_on
    s = serve_settings(_serve_args("0.0.0.0", insecure=True), env={})
    assert not s.auth_on and "WITHOUT authentication" in capsys.readouterr().err
    assert not serve_settings(_serve_args("127.0.0.1"), env={}).auth_on
    assert serve_settings(_serve_args("127.0.0.1", auth="token"), env={}).auth_on
    assert serve_settings(_serve_args("localhost"), env={}).bind_host == "localhost"
    # a container listens on 0.0.0.0; its deployment says where the port is published
    assert not serve_settings(_serve_args("0.0.0.0"), env={"DMFLAB_PUBLISHED_HOST": "127.0.0.1"}).auth_on
    with pytest.raises(SystemExit):
        serve_settings(_serve_args("0.0.0.0"), env={"DMFLAB_PUBLISHED_HOST": "192.168.1.9"})
    assert "DMFLAB_PUBLISHED_HOST=192.168.1.9" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        serve_settings(_serve_args("127.0.0.1"), env={"DMFLAB_AUTH": "password"})
    assert "DMFLAB_AUTH" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        serve_settings(_serve_args("127.0.0.1", auth="token"), env={"DMFLAB_OIDC_JWKS": "/x.json"})
    assert "DMFLAB_OIDC_ISSUER" in capsys.readouterr().err
    assert is_loopback("127.0.0.2") and is_loopback("::1") and not is_loopback("::") and not is_loopback("10.0.0.1")


def _dmflab(*args, env):
    return subprocess.run([sys.executable, "-c", "import sys; from dmflab.cli import main; sys.exit(main())", *args],
                          env=env, capture_output=True, text=True, timeout=120)


def test_token_cli_and_a_live_server_with_auth(tmp_path, live_server_factory):
    """The contract of item 11 end to end: `dmflab token create --user NAME` (DMFLAB_DATA_DIR), then
    `dmflab serve` with DMFLAB_AUTH=token; 401 without the token, 200 with it, 421 for a foreign Host,
    403 for a foreign Origin; `token list` and `token revoke`."""
    import os

    # the CLI and the server share the data dir's database (PostgreSQL in that run: tests/api/conftest.py)
    env = dict(os.environ, DMFLAB_DATA_DIR=str(tmp_path), **live_server_factory.database_env(tmp_path))
    out = _dmflab("token", "create", "--user", "alice", env=env)
    assert out.returncode == 0, out.stderr
    token = out.stdout.strip()
    assert token.startswith("dmf_") and len(token) >= 40 and "\n" not in token
    listed = json.loads(_dmflab("token", "list", "--json", env=env).stdout)["tokens"]
    assert [t["user"] for t in listed] == ["alice"] and token not in json.dumps(listed)

    server = live_server_factory(tmp_path, DMFLAB_AUTH="token").start()
    h = {"Authorization": f"Bearer {token}"}
    with httpx.Client(base_url=server.url, timeout=30) as c:
        assert c.get("/api/health").status_code == 200
        r = c.get("/api/jobs")
        assert r.status_code == 401 and r.headers["www-authenticate"].startswith("Bearer")
        assert r.headers["content-type"].startswith("application/problem+json")
        assert c.get("/api/jobs", headers=h).status_code == 200
        assert c.get("/api/jobs", headers={**h, "Host": "attacker.example"}).status_code == 421
        assert c.post("/api/datasets", headers={**h, "Origin": "http://attacker.example"},
                      files={"file": ("m.csv", CSV, "text/csv")}).status_code == 403
        up = c.post("/api/datasets", headers=h, files={"file": ("m.csv", CSV, "text/csv")})
        assert up.status_code == 201, up.text
        assert _dmflab("token", "revoke", listed[0]["id"], env=env).returncode == 0
        assert c.get("/api/jobs", headers=h).status_code == 401


def test_job_errors_do_not_leak_executor_text(tmp_path, caplog):
    """A job the executor refuses fails with a generic problem; the executor's text (a scheduler
    address, a path) is only in the log."""
    import asyncio

    from dmflab_api.jobs.manager import JobManager

    class Refusing:
        kind, max_workers = "test", 1

        def submit(self, *a, **k):
            raise RuntimeError("scheduler tcp://10.9.8.7:8786 refused /srv/dmflab/jobs")

        def kill(self, pid):
            return False

    async def run():
        store = Store(f"sqlite:///{tmp_path / 'j.db'}")
        store.create_all()
        m = JobManager(Settings(data_dir=tmp_path), store, Refusing())
        await m.start()
        row = await m.submit("simulate", {}, owner="alice")
        for _ in range(200):
            rec = await m.record(row.id)
            if rec.status == "failed":
                break
            await asyncio.sleep(0.02)
        await m.stop()
        store.dispose()
        return rec

    with caplog.at_level(logging.ERROR):
        rec = asyncio.run(run())
    assert rec.status == "failed" and rec.owner == "alice"
    assert "10.9.8.7" not in json.dumps(rec.error) and "/srv" not in json.dumps(rec.error), rec.error
    assert any("10.9.8.7" in (r.exc_text or "") or "10.9.8.7" in str(r.exc_info) for r in caplog.records)
