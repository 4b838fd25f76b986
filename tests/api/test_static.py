"""The dashboard is served after the API: index.html at / without caching, versioned files cached
for a year, API paths never shadowed by the static catch-all."""

from __future__ import annotations

from fastapi.testclient import TestClient

from dmflab_api.app import create_app


def test_static_cache_headers(settings, tmp_path):
    front = tmp_path / "frontend"
    (front / "vendor").mkdir(parents=True)
    (front / "index.html").write_text("<!doctype html><title>DMF Lab</title>")
    (front / "app.js").write_text("export {}")
    (front / "vendor" / "plotly-cartesian-4.1.1.min.js").write_text("/* plotly */")
    (front / "api").mkdir()  # a directory named like the API must not shadow it
    s = settings.with_(data_dir=tmp_path / "data", frontend_dir=front, warmup=False)
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        r = c.get("/")
        assert r.status_code == 200 and "DMF Lab" in r.text and r.headers["cache-control"] == "no-cache"
        assert c.get("/index.html").headers["cache-control"] == "no-cache"
        assert c.get("/app.js").headers["cache-control"] == "no-cache"
        v = c.get("/vendor/plotly-cartesian-4.1.1.min.js")
        assert v.status_code == 200 and "max-age=31536000" in v.headers["cache-control"]
        assert "etag" in v.headers
        assert c.get("/api/health").status_code == 200
        r = c.get("/nothing.js")
        assert r.status_code == 404 and r.headers["content-type"].startswith("application/problem+json")


def test_placeholder_without_frontend(settings, tmp_path):
    s = settings.with_(data_dir=tmp_path / "data", frontend_dir=tmp_path / "missing", warmup=False)
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        r = c.get("/")
        assert r.status_code == 200 and "/docs" in r.text


def test_sqlite_wal_and_foreign_keys(settings, tmp_path):
    from dmflab_api.storage.db import Store, utcnow

    store = Store(f"sqlite:///{tmp_path / 'x.db'}")
    store.create_all()
    assert store.pragma("journal_mode") == "wal" and store.pragma("foreign_keys") == 1
    store.insert_job(id="j1", kind="simulate", status="succeeded", progress=1.0, message="", params={},
                     created=utcnow(), attempts=1)
    store.put_result("j1", "/tmp/r.json", 10)
    assert store.get_job("j1").created.tzinfo is not None
    store.delete_job("j1")
    assert store.get_result("j1") is None  # ON DELETE CASCADE needs foreign_keys=ON
    store.dispose()


def test_settings_from_env(tmp_path):
    import pytest

    from dmflab_api.settings import Settings

    s = Settings.from_env({"DMFLAB_DATA_DIR": str(tmp_path), "DMFLAB_WORKERS": "3", "DMFLAB_MAX_QUEUED": "5",
                           "DMFLAB_JOB_TIMEOUT_S": "12.5", "DMFLAB_MAX_BODY_KB": "64"})
    assert (s.workers, s.max_queued, s.job_timeout_s, s.max_body_kb) == (3, 5, 12.5, 64)
    assert s.resolved_database_url == f"sqlite:///{(tmp_path / 'dmflab.db').resolve()}"
    assert Settings.from_env({"DMFLAB_DATABASE_URL": "postgresql+psycopg://u@h/db"}).resolved_database_url.startswith(
        "postgresql")
    with pytest.raises(ValueError, match="DMFLAB_WORKERS"):
        Settings.from_env({"DMFLAB_WORKERS": "zero"})


def test_cli_registers_serve():
    from dmflab.cli import COMMANDS, build_parser

    parser = build_parser()
    assert "serve" in COMMANDS
    args = parser.parse_args(["serve"])
    assert (args.host, args.port) == ("127.0.0.1", 8000)
