"""Saved workspaces: create, list (paged), read, replace, rename, delete; owner isolation (another
user's workspace is a 404 like an unknown one); input limits (name, size, counts, finite numbers)."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from dmflab_api import auth
from dmflab_api.app import create_app
from dmflab_api.schemas.workspaces import MAX_PINS, MAX_STATE_BYTES
from dmflab_api.settings import Settings

from .conftest import assert_problem

LOCAL = "http://127.0.0.1"
STATE = {"preset": "arc-spring-5-mass", "parameters": {"speed": 1500.0, "J_pri": 0.12}, "view": "hysteresis",
         "view_options": {"hysteresis": {"amplitudes_deg": [10, 30], "frequency_Hz": 1.0}, "units": "deg"},
         "datasets": ["0123abcd"], "dataset_columns": {"0123abcd": {"angle": "twist", "torque": "T"}},
         "pins": [{"label": "baseline", "view": "hysteresis", "x": [0, 1, 2], "y": [0.5, 1.5, -2.0]}]}


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    """Authentication on, three users: alice, bob and an admin (root)."""
    s = Settings(data_dir=tmp_path_factory.mktemp("ws"), workers=1, analysis_workers=1, warmup=False, auth="token")
    with TestClient(create_app(s), base_url=LOCAL) as c:
        store = c.app.state.dmf.store
        c.h = {u: {"Authorization": f"Bearer {auth.create_token(store, u, admin=(u == 'root'))[0]}"}
               for u in ("alice", "bob", "root")}
        yield c


def _create(c, user="alice", name="ws", state=STATE):
    return c.post("/api/workspaces", json={"name": name, "state": state}, headers=c.h[user])


def test_save_and_reopen_round_trip(app):
    r = _create(app, name="arc spring, 1500 rpm")
    assert r.status_code == 201, r.text
    ws = r.json()
    assert r.headers["location"] == f"/api/workspaces/{ws['id']}"
    got = app.get(r.headers["location"], headers=app.h["alice"]).json()
    # everything the dashboard wrote comes back as written (the server does not reinterpret it)
    assert got["state"] == STATE and got["name"] == "arc spring, 1500 rpm" and got["preset"] == "arc-spring-5-mass"
    assert got["bytes"] > 100 and got["created"] == got["updated"]


def test_replace_rename_delete(app):
    ws = _create(app, name="before").json()
    url = f"/api/workspaces/{ws['id']}"
    new_state = {**STATE, "parameters": {"speed": 3000.0}, "pins": []}
    r = app.put(url, json={"name": "after", "state": new_state}, headers=app.h["alice"])
    assert r.status_code == 200 and r.json()["state"]["parameters"] == {"speed": 3000.0}
    assert r.json()["updated"] > r.json()["created"]
    r = app.patch(url, json={"name": "renamed"}, headers=app.h["alice"])
    # a rename keeps the state
    assert r.status_code == 200 and r.json()["name"] == "renamed" and r.json()["state"]["parameters"] == {"speed": 3000.0}
    assert app.delete(url, headers=app.h["alice"]).status_code == 204
    assert_problem(app.get(url, headers=app.h["alice"]), 404, "path.workspace_id")
    assert_problem(app.delete(url, headers=app.h["alice"]), 404)


def test_owner_isolation(app):
    ws = _create(app, user="alice", name="alice's").json()
    url = f"/api/workspaces/{ws['id']}"
    unknown = f"/api/workspaces/{'0' * 32}"
    # bob gets exactly the answer of an unknown id, for every operation
    for method, kw in (("GET", {}), ("PUT", {"json": {"name": "x", "state": STATE}}),
                       ("PATCH", {"json": {"name": "x"}}), ("DELETE", {})):
        mine = app.request(method, url, headers=app.h["bob"], **kw)
        none = app.request(method, unknown, headers=app.h["bob"], **kw)
        assert mine.status_code == none.status_code == 404
        assert mine.json()["title"] == none.json()["title"]
    bob_ids = {w["id"] for w in app.get("/api/workspaces", headers=app.h["bob"]).json()["workspaces"]}
    assert ws["id"] not in bob_ids
    assert app.get(url, headers=app.h["alice"]).status_code == 200
    assert app.get(url, headers=app.h["root"]).status_code == 200  # the admin sees all
    assert app.get(url).status_code == 401
    # a bad body on alice's workspace tells bob nothing either: 404 as for an unknown id, not 422
    for method in ("PUT", "PATCH"):
        mine = app.request(method, url, headers=app.h["bob"], json={"name": ""})
        none = app.request(method, unknown, headers=app.h["bob"], json={"name": ""})
        assert mine.status_code == none.status_code == 404


def test_list_is_paged_newest_first(app):
    ids = [_create(app, user="bob", name=f"p{i}").json()["id"] for i in range(5)]
    first = app.get("/api/workspaces?limit=2", headers=app.h["bob"]).json()
    assert first["page"]["total"] == 5 and [w["id"] for w in first["workspaces"]] == ids[::-1][:2]
    assert "state" not in first["workspaces"][0]  # the list is light: summaries only
    seen = []
    nxt = "/api/workspaces?limit=2"
    while nxt:
        page = app.get(nxt, headers=app.h["bob"]).json()
        seen += [w["id"] for w in page["workspaces"]]
        nxt = page["page"]["next"]
    assert seen == ids[::-1]
    assert_problem(app.get("/api/workspaces?limit=0", headers=app.h["bob"]), 422, "query.limit")


@pytest.mark.parametrize("body, field", [
    ({"name": "", "state": STATE}, "body.name"),
    ({"name": "a\x00b", "state": STATE}, "body.name"),
    ({"name": "x" * 201, "state": STATE}, "body.name"),
    ({"name": "x", "state": {**STATE, "parameters": {"speed": "fast"}}}, "body.state.parameters.speed"),
    ({"name": "x", "state": {**STATE, "unknown": 1}}, "body.state.unknown"),
    ({"name": "x", "state": {k: v for k, v in STATE.items() if k != "preset"}}, "body.state.preset"),
    ({"name": "x", "state": {**STATE, "pins": [{}] * (MAX_PINS + 1)}}, "body.state.pins"),
    ({"name": "x"}, "body.state"),
])
def test_bad_input_names_the_field(app, body, field):
    assert_problem(app.post("/api/workspaces", json=body, headers=app.h["alice"]), 422, field)


def test_non_finite_numbers_are_refused(app):
    # JSON has no NaN; Python's parser reads the literal, so the server must refuse it itself
    raw = '{"name": "x", "state": {"preset": "p", "pins": [{"y": NaN}]}}'
    r = app.post("/api/workspaces", content=raw, headers={**app.h["alice"], "Content-Type": "application/json"})
    assert r.status_code == 422, r.text


def test_state_size_limit(app):
    # one pin of MAX_STATE_BYTES characters: its state is certainly over the limit, and the body is under the
    # request limit of the app (2 MiB by default), so the workspace rule answers, naming the field
    big = {**STATE, "pins": [{"label": "x" * MAX_STATE_BYTES}]}
    body = assert_problem(_create(app, state=big), 413, "body.state")
    assert str(MAX_STATE_BYTES) in body["detail"]
    ok = {**STATE, "pins": [{"label": "x" * (MAX_STATE_BYTES - 2000)}]}
    assert _create(app, state=ok).status_code == 201


def test_json_only(app):
    r = app.post("/api/workspaces", content=b"name=x", headers={**app.h["alice"], "Content-Type": "text/plain"})
    assert_problem(r, 415, "header.content-type")
