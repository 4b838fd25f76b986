"""Datasets renamed (PATCH) and deleted (DELETE): the data, the other datasets and the jobs that used
them are untouched; another user's dataset is an unknown one (404)."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from dmflab_api import auth
from dmflab_api.app import create_app
from dmflab_api.settings import Settings
from dmflab_api.storage.db import utcnow

from .conftest import assert_problem

LOCAL = "http://127.0.0.1"
CSV = b"time,twist,torque\n0,0.0,0.0\n0.1,1.0,10.0\n0.2,2.0,20.5\n"


@pytest.fixture(scope="module")
def app(client):
    """The shared app of the API tests (authentication off: everything is visible)."""
    client.h = {"alice": {}}
    return client


@pytest.fixture(scope="module")
def secured(tmp_path_factory):
    """Authentication on, alice and bob; alice's dataset is written to the store directly (no import worker
    is started for this module: only the ownership rule is under test)."""
    s = Settings(data_dir=tmp_path_factory.mktemp("dsrd"), workers=1, analysis_workers=1, warmup=False, auth="token")
    with TestClient(create_app(s), base_url=LOCAL) as c:
        store = c.app.state.dmf.store
        c.h = {u: {"Authorization": f"Bearer {auth.create_token(store, u)[0]}"} for u in ("alice", "bob")}
        c.ds = store.insert_dataset(id="a1" * 16, name="rig.csv", kind="time_series", format="csv", rows=3,
                                    columns=["time", "twist"], units={"time": "", "twist": ""}, channels={},
                                    summary={}, path=str(s.data_dir / "none.npz"), bytes=10, created=utcnow(),
                                    owner="alice")
        yield c


def _upload(c, user="alice", name="rig.csv"):
    r = c.post("/api/datasets", files={"file": (name, CSV, "text/csv")}, data={"kind": "time_series"},
               headers=c.h[user])
    assert r.status_code == 201, r.text
    return r.json()


def test_rename_keeps_the_data(app):
    ds = _upload(app)
    url = f"/api/datasets/{ds['id']}"
    before = app.get(url + "/data", headers=app.h["alice"]).json()
    r = app.patch(url, json={"name": "Rig run 3, 20 °C"}, headers=app.h["alice"])
    assert r.status_code == 200 and r.json()["name"] == "Rig run 3, 20 °C"
    again = app.get(url, headers=app.h["alice"]).json()
    assert again["name"] == "Rig run 3, 20 °C"
    # everything but the name is what the upload made
    assert {k: v for k, v in again.items() if k != "name"} == {k: v for k, v in ds.items() if k != "name"}
    assert app.get(url + "/data", headers=app.h["alice"]).json() == before
    assert before["columns"]["torque"] == [0.0, 10.0, 20.5]


@pytest.mark.parametrize("body, field", [({"name": ""}, "body.name"), ({"name": "a\tb"}, "body.name"),
                                         ({"name": "x" * 201}, "body.name"), ({}, "body.name"),
                                         ({"name": "ok", "kind": "torsion_rig"}, "body.kind")])
def test_rename_bad_input(app, body, field):
    ds = _upload(app)
    assert_problem(app.patch(f"/api/datasets/{ds['id']}", json=body, headers=app.h["alice"]), 422, field)


def test_delete_removes_that_one_only(app):
    keep, gone = _upload(app, name="keep.csv"), _upload(app, name="gone.csv")
    assert app.delete(f"/api/datasets/{gone['id']}", headers=app.h["alice"]).status_code == 204
    assert_problem(app.get(f"/api/datasets/{gone['id']}", headers=app.h["alice"]), 404, "path.dataset_id")
    assert_problem(app.get(f"/api/datasets/{gone['id']}/data", headers=app.h["alice"]), 404)
    assert_problem(app.patch(f"/api/datasets/{gone['id']}", json={"name": "x"}, headers=app.h["alice"]), 404)
    assert app.get(f"/api/datasets/{keep['id']}/data", headers=app.h["alice"]).json()["columns"]["twist"] == [0.0, 1.0, 2.0]
    ids = [d["id"] for d in app.get("/api/datasets?limit=200", headers=app.h["alice"]).json()["datasets"]]
    assert keep["id"] in ids and gone["id"] not in ids


def test_other_users_dataset_is_unknown(secured):
    url = f"/api/datasets/{secured.ds.id}"
    assert_problem(secured.patch(url, json={"name": "mine now"}, headers=secured.h["bob"]), 404, "path.dataset_id")
    assert_problem(secured.delete(url, headers=secured.h["bob"]), 404, "path.dataset_id")
    assert secured.get(url, headers=secured.h["alice"]).json()["name"] == "rig.csv"
    r = secured.patch(url, json={"name": "run 1"}, headers=secured.h["alice"])
    assert r.status_code == 200 and r.json()["name"] == "run 1"
