"""Schema migrations (backend/dmflab_api/migrations, Alembic), on SQLite and on a real PostgreSQL server:

* the head of the revision chain is exactly the schema of the models in storage/db.py (Alembic's own
  comparison of a migrated database with the models finds nothing) — a model changed without a revision
  fails here;
* a database made by the server before migrations existed (today's tables made by create_all, as on
  main before the migrations) is upgraded in place, its rows intact and readable through the Store;
* so is one of the first release, before the CSV-option and owner columns, the token and workspace
  tables: the added columns take their server defaults on the old rows;
* upgrading is idempotent, and servers starting together on PostgreSQL migrate one after the other.
"""

from __future__ import annotations

import datetime as dt
import threading

import pytest
import sqlalchemy as sa

from dmflab_api.storage.db import Base, Store

HEAD = "0003"
T0 = dt.datetime(2026, 12, 1, 12, 30, 15, 250000, tzinfo=dt.UTC)


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    if request.param == "postgresql":
        return request.getfixturevalue("pg_cluster").create_database()
    return f"sqlite:///{tmp_path / 'dmflab.db'}"


def _diff(store: Store) -> list:
    from alembic.autogenerate import compare_metadata
    from alembic.migration import MigrationContext

    with store.engine.connect() as c:
        # server defaults are left out of the comparison: SQLite reflects '' as "''" and Alembic calls
        # that a change; the defaults are checked on real rows in test_first_release_database_is_upgraded
        return compare_metadata(MigrationContext.configure(c, opts={"compare_type": True}), Base.metadata)


def _fill(store: Store) -> None:
    store.insert_job(
        id="j1",
        kind="simulate",
        status="succeeded",
        progress=1.0,
        message="done",
        params={"model": {"preset": "arc-spring-5-mass"}, "note": "Verdrehwinkel ±40°"},
        error=None,
        attempts=1,
        created=T0,
        started=T0,
        finished=T0 + dt.timedelta(seconds=3),
        owner="alice",
    )
    store.put_result("j1", "/data/jobs/j1/result.json", 1234)
    store.insert_dataset(
        id="d1",
        name="Prüfstand 1",
        kind="torsion_rig",
        format="csv",
        rows=3,
        columns=["t", "twist_deg"],
        units={"t": "s"},
        channels={"angle": "twist_deg"},
        summary={"t": {"min": 0.0}},
        path="/data/datasets/d1.npz",
        bytes=99,
        created=T0,
        csv_delimiter=";",
        csv_decimal=",",
        csv_unit_row=True,
        owner="alice",
    )
    store.insert_token(id="tok1", token_hash="ab" * 32, user="alice", admin=True, note="ci", created=T0)


def _check_filled(store: Store) -> None:
    job = store.get_job("j1")
    assert (job.status, job.owner, job.params["note"]) == ("succeeded", "alice", "Verdrehwinkel ±40°")
    assert job.created == T0 and job.finished - job.started == dt.timedelta(seconds=3)
    assert store.get_result("j1").bytes == 1234
    ds = store.get_dataset("d1")
    assert (ds.name, ds.csv_delimiter, ds.csv_decimal, ds.csv_unit_row, ds.owner) == (
        "Prüfstand 1",
        ";",
        ",",
        True,
        "alice",
    )
    assert store.token_by_hash("ab" * 32).user == "alice"


def test_head_revision_is_the_models_schema(db_url):
    store = Store(db_url)
    try:
        store.create_all()
        assert store.schema_revision() == HEAD
        assert _diff(store) == []
        # migrating again changes nothing
        store.create_all()
        assert store.schema_revision() == HEAD
    finally:
        store.dispose()


def test_todays_pre_migration_database_is_upgraded_with_its_data(db_url):
    old = Store(db_url)
    old._create_all_without_migrations()  # what the server did before migrations existed
    _fill(old)
    old.insert_workspace(
        id="w1", name="loops", state={"preset": "arc-spring-5-mass"}, bytes=30, created=T0, updated=T0, owner="alice"
    )
    old.dispose()
    store = Store(db_url)
    try:
        assert store.schema_revision() is None
        store.create_all()
        assert store.schema_revision() == HEAD
        assert _diff(store) == []
        _check_filled(store)
        assert store.get_workspace("w1").state == {"preset": "arc-spring-5-mass"}
        # the upgraded database takes new rows as a new one does
        store.insert_job(
            id="j2",
            kind="hysteresis",
            status="queued",
            progress=0.0,
            message="",
            params={},
            attempts=0,
            created=T0 + dt.timedelta(days=1),
        )
        assert [j.id for j in store.list_jobs()] == ["j2", "j1"]
    finally:
        store.dispose()


#: the tables of the first release: no CSV options, no owners, no tokens, no workspaces
FIRST_RELEASE = """
CREATE TABLE jobs (id VARCHAR(32) NOT NULL PRIMARY KEY, kind VARCHAR(64) NOT NULL, status VARCHAR(16) NOT NULL,
  progress FLOAT NOT NULL, message TEXT NOT NULL, params JSON NOT NULL, error JSON, attempts INTEGER NOT NULL,
  created {ts} NOT NULL, started {ts}, finished {ts});
CREATE INDEX ix_jobs_created ON jobs (created);
CREATE INDEX ix_jobs_status ON jobs (status);
CREATE INDEX ix_jobs_kind ON jobs (kind);
CREATE TABLE results (job_id VARCHAR(32) NOT NULL, path TEXT NOT NULL, bytes INTEGER NOT NULL,
  media_type VARCHAR(64) NOT NULL, created {ts} NOT NULL, PRIMARY KEY (job_id),
  FOREIGN KEY (job_id) REFERENCES jobs (id) ON DELETE CASCADE);
CREATE TABLE datasets (id VARCHAR(32) NOT NULL PRIMARY KEY, name VARCHAR(256) NOT NULL, kind VARCHAR(32) NOT NULL,
  format VARCHAR(16) NOT NULL, rows INTEGER NOT NULL, columns JSON NOT NULL, units JSON NOT NULL,
  channels JSON NOT NULL, summary JSON NOT NULL, path TEXT NOT NULL, bytes INTEGER NOT NULL, created {ts} NOT NULL);
CREATE INDEX ix_datasets_created ON datasets (created);
INSERT INTO jobs VALUES ('old', 'sweep', 'succeeded', 1.0, 'done', '{{"speeds_rpm": [1000, 2000]}}', NULL, 1,
  '2026-11-01 08:00:00', '2026-11-01 08:00:01', '2026-11-01 08:00:09');
INSERT INTO results VALUES ('old', '/data/jobs/old/result.json', 77, 'application/json', '2026-11-01 08:00:09');
INSERT INTO datasets VALUES ('dold', 'run-up.csv', 'time_series', 'csv', 5, '["t", "speed_rpm"]', '{{}}', '{{}}',
  '{{}}', '/data/datasets/dold.npz', 120, '2026-11-02 09:00:00');
"""


def test_first_release_database_is_upgraded(db_url):
    engine = sa.create_engine(db_url)
    ts = "TIMESTAMP WITH TIME ZONE" if engine.dialect.name == "postgresql" else "DATETIME"
    with engine.begin() as c:
        for stmt in filter(str.strip, FIRST_RELEASE.format(ts=ts).split(";")):
            c.exec_driver_sql(stmt)
    engine.dispose()
    store = Store(db_url)
    try:
        store.create_all()
        assert store.schema_revision() == HEAD
        assert _diff(store) == []
        job, ds = store.get_job("old"), store.get_dataset("dold")
        assert (job.kind, job.params, job.owner) == ("sweep", {"speeds_rpm": [1000, 2000]}, None)
        assert job.finished == dt.datetime(2026, 11, 1, 8, 0, 9, tzinfo=dt.UTC)
        assert store.get_result("old").bytes == 77
        # the columns added since take their server defaults on the rows already there
        assert (ds.name, ds.csv_delimiter, ds.csv_decimal, ds.csv_unit_row, ds.owner) == (
            "run-up.csv",
            ",",
            ".",
            False,
            None,
        )
        # the tables added since exist and work
        _fill(store)
        _check_filled(store)
        assert store.page("jobs", limit=10, offset=0, owner="alice")[1] == 1
        # the foreign key survived the upgrade: deleting the job deletes its result
        assert store.delete_job("old") and store.get_result("old") is None
    finally:
        store.dispose()


def test_servers_starting_together_migrate_once(pg_cluster):
    url = pg_cluster.create_database()
    stores = [Store(url) for _ in range(3)]
    errors: list[BaseException] = []

    def start(s):
        try:
            s.create_all()
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=start, args=(s,)) for s in stores]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    try:
        assert not errors, errors
        assert all(s.schema_revision() == HEAD for s in stores)
        assert _diff(stores[0]) == []
    finally:
        for s in stores:
            s.dispose()
