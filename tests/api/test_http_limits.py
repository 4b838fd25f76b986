"""Issue 18 items 7 and 9: the published schema is OpenAPI 3.1 with JSON Schema keywords only and its
documented bounds are the enforced ones; cancel is its own idempotent action and DELETE deletes
(a repeat is 404); lists are paginated; uploads are checked (width, rows, cells, names, quota) before
anything is stored; finished jobs expire after the retention."""

from __future__ import annotations

import asyncio
import datetime as dt
import json
import re

import pytest
from fastapi.testclient import TestClient

from dmflab.models.presets import PRESETS
from dmflab_api.app import create_app
from dmflab_api.schemas.common import PRESET_SPECS, hard_bounds

from .conftest import ARC, LONG_SIM, assert_problem, wait_job

QUICK = {"model": ARC, "duration_s": 0.05, "signals": ["primary.speed"]}


def upload(client, content: bytes, filename="data.csv", **form):
    return client.post("/api/datasets", files={"file": (filename, content, "text/csv")}, data=form)


# ----------------------------------------------------------------------------------- OpenAPI
def test_openapi_is_valid_openapi_3_1(client):
    from openapi_spec_validator import validate
    from openapi_spec_validator.validation.validators import OpenAPIV31SpecValidator

    doc = client.get("/openapi.json").json()
    assert doc["openapi"].startswith("3.1")
    validate(doc, cls=OpenAPIV31SpecValidator)


def test_openapi_uses_json_schema_keywords_only(client):
    doc = client.get("/openapi.json").json()
    bad = []

    def walk(node, where, names=False):
        if isinstance(node, dict):
            for k, v in node.items():
                if not names and k in ("ge", "le", "gt", "lt", "min_length", "max_length") and not isinstance(v, dict):
                    bad.append(f"{where}.{k}")
                walk(v, f"{where}/{k}", names=k in ("properties", "schemas", "paths", "responses", "content"))
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{where}[{i}]")

    walk(doc, "")
    assert not bad, bad
    n_modes = doc["components"]["schemas"]["CampbellRequest"]["properties"]["n_modes"]["anyOf"][0]
    assert n_modes["minimum"] == 1 and n_modes["maximum"] == 50


_ACCEPTED = re.compile(r"accepted (?:(>=|>) (\S+?))?(?: and )?(?:(<=|<) (\S+?))?;")


def test_documented_bounds_are_the_enforced_ones(client):
    """Every preset parameter: the bound in its description reads back as exactly the schema's bound,
    and a request at exactly that bound is accepted (stick_time ≥ 1e-07 used to refuse 1e-07)."""
    doc = client.get("/openapi.json").json()["components"]["schemas"]
    checked = 0
    for name, preset in PRESETS.items():
        model = PRESET_SPECS[name]
        props = next(v for k, v in doc.items() if k.endswith("Parameters") and set(v.get("properties", {}))
                     == {p.name for p in preset.parameters})["properties"]
        for p in preset.parameters:
            b = hard_bounds(p)
            m = _ACCEPTED.search(props[p.name]["description"])
            assert m, props[p.name]["description"]
            if m.group(2) is not None:
                key = "minimum" if m.group(1) == ">=" else "exclusiveMinimum"
                assert float(m.group(2)) == props[p.name][key] == b.get("ge", b.get("gt")), (name, p.name)
            if m.group(4) is not None:
                assert float(m.group(4)) == props[p.name]["maximum"] == b["le"], (name, p.name)
            for key in ("ge", "le"):
                if key in b:  # exactly the documented bound, typed as a client would
                    model.model_validate({"preset": name, "parameters": {p.name: float(repr(b[key]))}})
                    checked += 1
    assert checked > 50
    r = client.post("/api/modes", json={"model": {"preset": "arc-spring-5-mass", "parameters": {"stick_time": 1e-7}}})
    assert r.status_code == 200, r.text


# ------------------------------------------------------------------------------ cancel/delete
def test_cancel_is_idempotent_and_delete_cancels_then_deletes(client):
    rec = client.post("/api/jobs/simulate", json=LONG_SIM).json()
    wait_job(client, rec["id"], 60, until=("running",))
    first = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert first.status_code == 200 and first.json()["status"] == "cancelled"
    done = wait_job(client, rec["id"], 10)
    again = client.post(f"/api/jobs/{rec['id']}/cancel")
    assert again.status_code == 200 and again.json() == done
    assert_problem(client.post("/api/jobs/nope/cancel"), 404, "path.job_id")

    run = client.post("/api/jobs/simulate", json=LONG_SIM).json()
    wait_job(client, run["id"], 60, until=("running",))
    assert client.delete(f"/api/jobs/{run['id']}").status_code == 204  # running: cancelled, then deleted
    assert_problem(client.get(f"/api/jobs/{run['id']}"), 404)
    assert_problem(client.delete(f"/api/jobs/{run['id']}"), 404)       # the repeat: documented 404
    jobs = client.app.state.dmf.jobs
    for _ in range(100):
        if run["id"] not in jobs.active:
            break
        asyncio.run(asyncio.sleep(0.05))
    assert run["id"] not in jobs.active and jobs.n_running == 0
    assert_problem(client.get(f"/api/jobs/{run['id']}"), 404)          # its late end wrote nothing back
    client.delete(f"/api/jobs/{rec['id']}")


# --------------------------------------------------------------------------------- pagination
def test_lists_are_paginated(client):
    ids = [client.post("/api/jobs/simulate", json=QUICK).json()["id"] for _ in range(3)]
    for i in ids:
        wait_job(client, i)
    page = client.get("/api/jobs", params={"limit": 2}).json()
    assert len(page["jobs"]) == 2 and page["page"]["total"] >= 3 and page["page"]["limit"] == 2
    nxt = page["page"]["next"]
    assert nxt.startswith("/api/jobs?") and "offset=2" in nxt
    rest = client.get(nxt).json()
    assert rest["page"]["offset"] == 2 and not {j["id"] for j in rest["jobs"]} & {j["id"] for j in page["jobs"]}
    last = client.get("/api/jobs", params={"limit": 200}).json()
    assert last["page"]["next"] is None
    assert_problem(client.get("/api/jobs", params={"limit": 0}), 422, "query.limit")
    assert_problem(client.get("/api/jobs", params={"limit": 201}), 422, "query.limit")
    d = client.get("/api/datasets", params={"limit": 1}).json()
    assert set(d["page"]) == {"total", "limit", "offset", "next"}
    for i in ids:
        client.delete(f"/api/jobs/{i}")


# ------------------------------------------------------------------------------- input limits
def _stored(settings) -> set:
    ddir = settings.data_dir / "datasets"
    return set(ddir.iterdir()) if ddir.is_dir() else set()


def test_csv_width_rows_and_cells_are_limited_before_storing(client, settings):
    before = _stored(settings)
    wide = (",".join(f"c{j}" for j in range(65)) + "\n" + ",".join("1" for _ in range(65)) + "\n").encode()
    body = assert_problem(upload(client, wide), 422, "body.file")
    err = body["errors"][0]
    assert err["row"] == 1 and err["column"] == "#65" and "at most 64" in err["rule"]
    # the file: 1 row × 1 000 000 columns (about 6 MB here; the test server takes 1 MB, so a
    # tenth of it) is refused at its header
    huge = (",".join("x" * 5 for _ in range(100_000)) + "\n").encode()
    err = assert_problem(upload(client, huge), 422, "body.file")["errors"][0]
    assert err["row"] == 1 and "100000 columns" in err["rule"]
    cell = ("t,v\n0," + "1" * 101 + "\n").encode()
    err = assert_problem(upload(client, cell), 422, "body.file")["errors"][0]
    assert err["row"] == 2 and err["column"] == "v" and "at most 100" in err["rule"]
    assert _stored(settings) == before, "nothing was stored"


def test_csv_row_limit(settings, tmp_path):
    with TestClient(create_app(settings.with_(data_dir=tmp_path, max_csv_rows=3, warmup=False)), base_url="http://127.0.0.1") as c:
        assert upload(c, b"t,v\n0,1\n1,2\n2,3\n").status_code == 201
        err = assert_problem(upload(c, b"t,v\n0,1\n1,2\n2,3\n3,4\n"), 422, "body.file")["errors"][0]
        assert err["row"] == 5 and "more than 3 data rows" in err["rule"]


@pytest.mark.parametrize("field,form,filename,rule", [
    ("body.name", {"name": "bad\x00name"}, "data.csv", "control characters (U+0000"),
    ("body.name", {"name": "tab\tname"}, "data.csv", "control characters (U+0009"),
    ("body.file.filename", {}, "x" * 201 + ".csv", "at most 200 characters"),
    ("body.file.filename", {}, "a\x1bb.csv", "control characters (U+001B"),
])
def test_names_are_checked(client, settings, field, form, filename, rule):
    before = _stored(settings)
    body = assert_problem(upload(client, b"t,v\n0,1\n", filename=filename, **form), 422, field)
    assert rule in body["errors"][0]["rule"]
    assert _stored(settings) == before


def test_storage_quota(settings, tmp_path):
    with TestClient(create_app(settings.with_(data_dir=tmp_path, quota_mb=1, max_upload_mb=1, warmup=False)), base_url="http://127.0.0.1") as c:
        rows = "".join(f"{i},{i * 0.5:.6f}\n" for i in range(30_000)).encode()
        data = b"t,v\n" + rows     # ~0.5 MB of text, ~0.5 MB of columns
        assert upload(c, data).status_code == 201
        body = assert_problem(upload(c, data), 413)
        assert body["type"].endswith("/quota-exceeded") and body["quota_bytes"] == 1024 * 1024
        # results count too: past the quota no job is accepted
        c.app.state.dmf.store.insert_dataset(id="big", name="big", kind="time_series", format="csv", rows=1,
                                             columns=["t"], units={"t": ""}, channels={}, summary={},
                                             path=str(tmp_path / "none.npz"), bytes=2 * 1024 * 1024,
                                             created=dt.datetime.now(dt.timezone.utc))
        r = c.post("/api/jobs/simulate", json=QUICK)
        assert assert_problem(r, 413)["type"].endswith("/quota-exceeded")


def test_retention_deletes_old_finished_jobs(settings, tmp_path):
    with TestClient(create_app(settings.with_(data_dir=tmp_path, result_retention_days=1.0)), base_url="http://127.0.0.1") as c:
        jid = c.post("/api/jobs/simulate", json=QUICK).json()["id"]
        wait_job(c, jid)
        jobs = c.app.state.dmf.jobs
        portal = c.portal
        assert portal.call(jobs.cleanup) == 0  # younger than a day
        later = dt.datetime.now(dt.timezone.utc) + dt.timedelta(days=2)
        assert portal.call(lambda: jobs.cleanup(now=later)) == 1
        assert_problem(c.get(f"/api/jobs/{jid}"), 404)
        assert not (tmp_path / "jobs" / jid).exists()


def test_health_reports_database(client):
    h = client.get("/api/health")
    assert h.status_code == 200
    body = h.json()
    assert body["database"]["status"] == "ok" and body["database"]["pending_writes"] == 0
    assert set(body["sync"]) == {"cheap", "heavy"}
    json.dumps(body)
