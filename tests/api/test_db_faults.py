"""Issue 18 item 5: database faults survived. A job that finishes while the database refuses writes
keeps its worker slot free, reports its final state from memory, and its record is written once the
database returns; /api/health answers 503 during the outage; the queue serves new jobs afterwards; the
monitor repairs records left "running" with no worker. Real outages: SQLite locked by another
connection for longer than the busy timeout; PostgreSQL (Debian's server, started by the test) stopped
and started again."""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app
from dmflab_api.storage.db import utcnow

from .conftest import ARC, assert_problem, free_port, wait_job

#: a job of a few seconds: long enough to take the database away while it surely still runs (an
#: arc-spring job of 3 simulated seconds is mostly executor overhead and could finish before the test
#: took the lock when the machine was quiet; heavy-duty's cap contacts cost ≈ 0.3 s per simulated second)
SECOND = {"model": {"preset": "heavy-duty-sliding-shoe"}, "duration_s": 8.0, "output_step_s": 0.004,
          "signals": ["primary.speed"]}
QUICK = {"model": ARC, "duration_s": 0.05, "signals": ["primary.speed"]}


def _until(pred, timeout, step=0.05):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return pred()


def _outage_then_recovery(c, take_down, bring_back, stored_status):
    st = c.app.state.dmf
    jid = c.post("/api/jobs/simulate", json=SECOND).json()["id"]
    wait_job(c, jid, 30, until=("running",))
    take_down()
    try:
        # the job ends during the outage: slot free, final state served from memory, record pending
        assert _until(lambda: jid in st.jobs.pending, 30), "final write did not wait for the database"
        assert st.jobs.n_running == 0 and not st.jobs.active
        r = c.get("/api/health")
        assert r.status_code == 503 and r.json()["status"] == "unavailable", r.text
        assert r.json()["database"]["status"] == "unavailable" and r.json()["database"]["pending_writes"] == 1
        assert r.headers["retry-after"]
        if stored_status is not None:
            assert stored_status(jid) == "running"   # the database has not taken the final write
    finally:
        bring_back()
    # the monitor writes it through once the database is back
    assert _until(lambda: not st.jobs.pending, 30), "pending final write never reached the database"
    assert c.get("/api/health").status_code == 200
    rec = c.get(f"/api/jobs/{jid}").json()
    assert rec["status"] == "succeeded", rec
    if stored_status is not None:
        assert stored_status(jid) == "succeeded"
    assert c.get(f"/api/jobs/{jid}/result").status_code == 200
    # and the queue keeps serving
    nxt = c.post("/api/jobs/simulate", json=QUICK)
    assert nxt.status_code == 202, nxt.text
    assert wait_job(c, nxt.json()["id"], 30)["status"] == "succeeded"


def test_sqlite_locked_longer_than_the_busy_timeout(settings, tmp_path):
    s = settings.with_(data_dir=tmp_path, db_busy_timeout_s=0.2)
    db = tmp_path / "dmflab.db"
    holder = {}

    def lock():
        con = sqlite3.connect(db, timeout=5, isolation_level=None)
        con.execute("BEGIN EXCLUSIVE")       # in WAL mode: readers go on, every writer is refused
        holder["con"] = con

    def unlock():
        con = holder.pop("con", None)
        if con is not None:
            con.execute("ROLLBACK")
            con.close()

    def stored(jid):
        with sqlite3.connect(db, timeout=5) as con:
            return con.execute("SELECT status FROM jobs WHERE id = ?", (jid,)).fetchone()[0]

    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        _outage_then_recovery(c, lock, unlock, stored)
        # submitting while the database refuses writes: 503 problem, nothing half-made
        lock()
        try:
            r = c.post("/api/jobs/simulate", json=QUICK)
            assert_problem(r, 503)
            assert r.json()["type"].endswith("/database-unavailable") and r.headers["retry-after"]
            assert not c.app.state.dmf.jobs.active
        finally:
            unlock()


def test_monitor_repairs_a_stale_running_record(settings, tmp_path):
    with TestClient(create_app(settings.with_(data_dir=tmp_path)), base_url="http://127.0.0.1") as c:
        st = c.app.state.dmf
        st.store.insert_job(id="stale0", kind="simulate", status="running", progress=0.3, message="running",
                            params={}, created=utcnow(), attempts=1)
        assert _until(lambda: c.get("/api/jobs/stale0").json()["status"] == "failed", 5)
        rec = c.get("/api/jobs/stale0").json()
        assert rec["error"]["type"].endswith("/worker-lost") and "repaired" in rec["error"]["detail"]
        assert c.get("/api/health").json()["database"]["repaired"] >= 1


def test_final_record_survives_a_restart_during_the_outage(settings, tmp_path):
    """A final record still pending when the server stops is kept in the job's final.json and
    written at the next start (not overwritten by "server restarted")."""
    s = settings.with_(data_dir=tmp_path, db_busy_timeout_s=0.2)
    db = tmp_path / "dmflab.db"
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        jid = c.post("/api/jobs/simulate", json=SECOND).json()["id"]
        wait_job(c, jid, 30, until=("running",))
        con = sqlite3.connect(db, timeout=5, isolation_level=None)
        con.execute("BEGIN EXCLUSIVE")
        try:
            assert _until(lambda: jid in c.app.state.dmf.jobs.pending, 30)
            assert (tmp_path / "jobs" / jid / "final.json").is_file()
            c.app.state.dmf.jobs.pending.clear()     # as if the server died now
        finally:
            con.execute("ROLLBACK")
            con.close()
    with sqlite3.connect(db) as con:   # the stopped server could not have written it
        con.execute("UPDATE jobs SET status = 'running', finished = NULL WHERE id = ?", (jid,))
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        assert c.get(f"/api/jobs/{jid}").json()["status"] == "succeeded"
        assert not (tmp_path / "jobs" / jid / "final.json").exists()


# ------------------------------------------------------------------------------------ PostgreSQL
def _pg_bin() -> Path | None:
    for d in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (d / "initdb").is_file() and (d / "pg_ctl").is_file():
            return d
    return None


@pytest.fixture
def postgres(tmp_path):
    """A throwaway PostgreSQL cluster on 127.0.0.1 (Debian's postgresql package), run as an
    unprivileged user when the tests run as root (initdb refuses root). In CI (DMFLAB_CI=1) a missing
    PostgreSQL is a failure, not a skip."""
    miss = pytest.fail if os.environ.get("DMFLAB_CI") == "1" else pytest.skip
    try:
        import psycopg  # noqa: F401
    except ImportError:
        miss("the PostgreSQL driver (psycopg) is not installed")
    bindir = _pg_bin()
    if bindir is None:
        miss("no PostgreSQL server binaries (apt-get install postgresql)")
    import tempfile

    pre: list[str] = []
    base = Path(tempfile.mkdtemp(prefix="dmflab-pg-"))   # pytest's tmp dirs are private to root
    if os.geteuid() == 0:
        if shutil.which("runuser") is None:
            miss("running as root without runuser: initdb cannot run")
        try:
            shutil.chown(base, "postgres")
        except (LookupError, OSError):
            miss("running as root and there is no postgres user for initdb")
        pre = ["runuser", "-u", "postgres", "--"]
    pgdata = base / "pg"
    port = free_port()
    sock = base / "sock"
    sock.mkdir()
    if pre:
        shutil.chown(sock, "postgres")
    run = lambda *a, **kw: subprocess.run(pre + [str(bindir / a[0]), *a[1:]], check=True, capture_output=True,  # noqa: E731
                                          timeout=60, **kw)
    try:
        run("initdb", "-D", str(pgdata), "-U", "dmflab", "--auth=trust", "-E", "UTF8")
    except (subprocess.CalledProcessError, OSError) as exc:
        miss(f"initdb failed here: {getattr(exc, 'stderr', exc)!r}")
    opts = f"-p {port} -k {sock} -c listen_addresses=127.0.0.1 -c fsync=off"
    log = base / "pg.log"

    class PG:
        url = f"postgresql+psycopg://dmflab@127.0.0.1:{port}/postgres?connect_timeout=2"

        def start(self):
            run("pg_ctl", "-D", str(pgdata), "-o", opts, "-l", str(log), "-w", "start")

        def stop(self):
            run("pg_ctl", "-D", str(pgdata), "-m", "fast", "-w", "stop")

        def status(self, jid):
            import psycopg

            with psycopg.connect(f"host=127.0.0.1 port={port} user=dmflab dbname=postgres") as con:
                return con.execute("SELECT status FROM jobs WHERE id = %s", (jid,)).fetchone()[0]

    pg = PG()
    pg.start()
    yield pg
    try:
        pg.stop()
    except subprocess.CalledProcessError:
        pass
    shutil.rmtree(base, ignore_errors=True)


def test_postgresql_stopped_and_started_again(settings, tmp_path, postgres):
    s = settings.with_(data_dir=tmp_path / "data", database_url=postgres.url)
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        _outage_then_recovery(c, postgres.stop, postgres.start, None)
        assert postgres.status(c.get("/api/jobs", params={"limit": 1}).json()["jobs"][0]["id"]) == "succeeded"
