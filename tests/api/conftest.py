"""Fixtures of the API tests: one app for the module-independent route tests (its worker pools start
once), helpers for live uvicorn servers on 127.0.0.1 with a free port and a temporary data dir.

Database backends: the modules in POSTGRES_MODULES run twice, on SQLite and on a real PostgreSQL server
the tests start (`pg_cluster`: Debian's postgresql binaries, initdb into a temporary directory, a free
loopback port). In the PostgreSQL run every data directory gets a database of its own, as it has a
SQLite file of its own otherwise (`settings.with_(data_dir=...)` and `live_server_factory(data_dir)`).
With DMFLAB_CI=1 a missing PostgreSQL is a failure, not a skip."""

from __future__ import annotations

import contextlib
import itertools
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import ClassVar

import httpx
import pytest
from fastapi.testclient import TestClient

from dmflab_api.app import create_app
from dmflab_api.settings import Settings

ARC = {"preset": "arc-spring-5-mass"}
#: ~70 s of computation: a job that is certainly still running when the test cancels it
LONG_SIM = {"model": {"preset": "driveline-4cyl"}, "duration_s": 300, "output_step_s": 0.01,
            "signals": ["primary.speed"]}


#: test modules whose tests run on SQLite and on PostgreSQL: the ones that store and read back (jobs,
#: datasets, restart after SIGKILL, owner isolation and tokens, names/quota/retention/pagination,
#: workspaces). The whole API suite twice would add more than the CI budget allows; test_db_faults
#: starts its own PostgreSQL outage and test_migrations has both backends of its own.
POSTGRES_MODULES = {"test_jobs", "test_datasets", "test_restart", "test_security", "test_http_limits", "test_workspaces",
                    "test_token_limits"}


def pytest_generate_tests(metafunc):
    if "db_backend" in metafunc.fixturenames and metafunc.module.__name__.rsplit(".", 1)[-1] in POSTGRES_MODULES:
        metafunc.parametrize("db_backend", ["sqlite", "postgresql"], indirect=True, scope="session")


def _pg_bindir() -> Path | None:
    for d in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (d / "initdb").is_file() and (d / "pg_ctl").is_file() and (d / "postgres").is_file():
            return d
    found = shutil.which("pg_ctl")
    return Path(found).parent if found and (Path(found).parent / "initdb").is_file() else None


class PostgresCluster:
    """A throwaway PostgreSQL cluster on 127.0.0.1: initdb into a fresh temporary directory, trust
    authentication for the superuser `dmflab`, TCP on a free loopback port only, fsync off (a test
    cluster: speed over durability). PostgreSQL refuses to run as root, so as root the server runs as
    the `postgres` user Debian's package creates (else `nobody`) through runuser."""

    def __init__(self, bindir: Path):
        self.bindir = bindir
        self.base = Path(tempfile.mkdtemp(prefix="dmflab-pg-"))   # pytest's tmp dirs are private to root
        self.pgdata = self.base / "pgdata"
        self.log = self.base / "postgres.log"
        self.port = free_port()
        self.prefix: list[str] = []
        if os.geteuid() == 0:
            user = next((u for u in ("postgres", "nobody") if _user_exists(u)), None)
            if user is None or shutil.which("runuser") is None:
                raise RuntimeError("running as root, but neither a postgres/nobody user nor runuser exists")
            shutil.chown(self.base, user)
            self.prefix = ["runuser", "-u", user, "--"]
        self._names = itertools.count(1)
        self._databases: dict[str, str] = {}

    def _run(self, prog: str, *args: str) -> None:
        out = subprocess.run([*self.prefix, str(self.bindir / prog), *args], capture_output=True, text=True,
                             timeout=120)
        if out.returncode != 0:
            tail = self.log.read_text(errors="replace")[-2000:] if self.log.exists() else ""
            raise RuntimeError(f"{prog} failed ({out.returncode}): {out.stderr.strip()}\n{tail}")

    def start(self) -> "PostgresCluster":
        if not self.pgdata.exists():
            self._run("initdb", "-D", str(self.pgdata), "-U", "dmflab", "--auth=trust", "-E", "UTF8",
                      "--locale=C", "--no-sync")
        # no Unix socket (an empty list): clients reach it over TCP on loopback only
        opts = (f"-p {self.port} -c listen_addresses=127.0.0.1 -c unix_socket_directories='' "
                "-c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=200")
        self._run("pg_ctl", "-D", str(self.pgdata), "-o", opts, "-l", str(self.log), "-w", "-t", "60", "start")
        return self

    def stop(self) -> None:
        self._run("pg_ctl", "-D", str(self.pgdata), "-m", "fast", "-w", "-t", "60", "stop")

    def url(self, database: str = "postgres") -> str:
        return f"postgresql+psycopg://dmflab@127.0.0.1:{self.port}/{database}?connect_timeout=5"

    def create_database(self) -> str:
        """A new empty database; returns its SQLAlchemy URL."""
        import psycopg

        name = f"dmflab_{next(self._names)}"
        with psycopg.connect(f"host=127.0.0.1 port={self.port} user=dmflab dbname=postgres",
                             autocommit=True) as con:
            con.execute(f"CREATE DATABASE {name}")
        return self.url(name)

    def database_for(self, data_dir) -> str:
        """The database of a data directory (the same one each time it is asked for)."""
        key = str(Path(data_dir).resolve())
        if key not in self._databases:
            self._databases[key] = self.create_database()
        return self._databases[key]

    def cleanup(self) -> None:
        with contextlib.suppress(RuntimeError, subprocess.TimeoutExpired):
            self.stop()
        shutil.rmtree(self.base, ignore_errors=True)


def _user_exists(name: str) -> bool:
    import pwd

    try:
        pwd.getpwnam(name)
        return True
    except KeyError:
        return False


@pytest.fixture(scope="session")
def pg_cluster():
    """The session's PostgreSQL cluster (started on first use, stopped at the end)."""
    ci = os.environ.get("DMFLAB_CI") == "1"
    miss = pytest.fail if ci else pytest.skip
    try:
        import psycopg  # noqa: F401
    except ImportError:
        miss("the PostgreSQL driver is not installed (pip install 'dmflab[postgres]')")
    bindir = _pg_bindir()
    if bindir is None:
        miss("no PostgreSQL server binaries (apt-get install postgresql)")
    cluster = PostgresCluster(bindir)
    try:
        cluster.start()
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as exc:
        cluster.cleanup()
        miss(f"PostgreSQL did not start here: {exc}")
    yield cluster
    cluster.cleanup()


class PostgresSettings(Settings):
    """Settings of the PostgreSQL run: a data directory given to `with_` gets its own database (the
    fields are Settings'; `cluster` is a class attribute, not a setting)."""

    cluster: ClassVar[object] = None

    def with_(self, **changes) -> "Settings":
        if "data_dir" in changes and "database_url" not in changes:
            changes["database_url"] = self.cluster.database_for(changes["data_dir"])
        return super().with_(**changes)


@pytest.fixture(scope="session")
def db_backend(request):
    """"sqlite" or "postgresql" (parametrised for POSTGRES_MODULES, SQLite elsewhere)."""
    return getattr(request, "param", "sqlite")


@pytest.fixture(scope="session")
def settings(tmp_path_factory, db_backend, request):
    kw = dict(data_dir=tmp_path_factory.mktemp(f"api-data-{db_backend}"), workers=2, analysis_workers=1,
              max_queued=4, max_body_kb=256, max_upload_mb=1, job_timeout_s=120)
    if db_backend == "postgresql":
        cluster = request.getfixturevalue("pg_cluster")
        PostgresSettings.cluster = cluster
        return PostgresSettings(database_url=cluster.database_for(kw["data_dir"]), **kw)
    return Settings(**kw)


@pytest.fixture(scope="session")
def client(settings):
    with TestClient(create_app(settings), base_url="http://127.0.0.1") as c:
        yield c


def wait_job(client, job_id: str, timeout: float = 30.0, until=("succeeded", "failed", "cancelled")) -> dict:
    end = time.monotonic() + timeout
    while True:
        rec = client.get(f"/api/jobs/{job_id}").json()
        if rec["status"] in until:
            return rec
        if time.monotonic() > end:
            raise AssertionError(f"job {job_id} still {rec['status']} after {timeout} s: {rec}")
        time.sleep(0.05)


def assert_problem(resp, status: int, field: str | None = None):
    assert resp.status_code == status, resp.text
    assert resp.headers["content-type"].startswith("application/problem+json"), resp.headers
    body = resp.json()
    assert body["status"] == status and body["type"].startswith("https://dmflab.dev/problems/")
    assert body["title"] and body["detail"]
    if field is not None:
        fields = [e["field"] for e in body.get("errors", [])]
        assert field in fields, body
    return body


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LiveServer:
    """`dmflab serve` in a subprocess (its own session, so cleanup reaches its workers)."""

    def __init__(self, data_dir, port=None, env=None):
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.env = dict(os.environ, DMFLAB_DATA_DIR=str(data_dir), **(env or {}))
        self.proc: subprocess.Popen | None = None

    def start(self, timeout: float = 120.0) -> "LiveServer":
        # `python -m dmflab.cli` would run a second copy of the module, one that extensions do not
        # register with; call the entry point as the `dmflab` script does
        self.proc = subprocess.Popen([sys.executable, "-c", "import sys; from dmflab.cli import main; sys.exit(main())",
                                      "serve", "--host", "127.0.0.1",
                                      "--port", str(self.port), "--log-level", "warning"], env=self.env,
                                     start_new_session=True)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}")
            with contextlib.suppress(httpx.HTTPError):
                r = httpx.get(self.url + "/api/health", timeout=1.0)
                if r.status_code == 200 and r.json()["status"] == "ok":
                    return self
            time.sleep(0.1)
        raise RuntimeError("server did not become healthy")

    def kill(self, sig=signal.SIGKILL) -> None:
        if self.proc and self.proc.poll() is None:
            os.kill(self.proc.pid, sig)
            self.proc.wait(timeout=30)

    def cleanup(self) -> None:
        """Stop the server and anything left in its session (its worker processes)."""
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)


class LiveServerFactory:
    """`factory(data_dir, **env)` makes a LiveServer (not started); in the PostgreSQL run its
    DMFLAB_DATABASE_URL is the data directory's database, which `database_env(data_dir)` also gives
    to other processes of the test (e.g. `dmflab token create`)."""

    def __init__(self, default_dir, cluster):
        self.default_dir, self.cluster, self.servers = default_dir, cluster, []

    def database_env(self, data_dir) -> dict:
        return {} if self.cluster is None else {"DMFLAB_DATABASE_URL": self.cluster.database_for(data_dir)}

    def __call__(self, data_dir=None, **env) -> LiveServer:
        data_dir = data_dir or self.default_dir
        s = LiveServer(data_dir, env={**self.database_env(data_dir), **env})
        self.servers.append(s)
        return s


@pytest.fixture
def live_server_factory(tmp_path, db_backend, request):
    cluster = request.getfixturevalue("pg_cluster") if db_backend == "postgresql" else None
    factory = LiveServerFactory(tmp_path, cluster)
    yield factory
    for s in factory.servers:
        s.cleanup()
