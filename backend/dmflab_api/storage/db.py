"""SQL store of job records, result metadata and dataset metadata (SQLAlchemy 2, sync engine; the
server calls it from worker threads). SQLite runs in WAL mode with foreign keys enforced."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    String,
    Text,
    TypeDecorator,
    create_engine,
    delete,
    event,
    false,
    inspect,
    select,
    update,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, Session, mapped_column, sessionmaker
from sqlalchemy.schema import CreateColumn

RUNNING_STATES = ("queued", "running")
FINISHED_STATES = ("succeeded", "failed", "cancelled")


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


class UTCDateTime(TypeDecorator):
    """Timezone-aware UTC datetimes on every backend (SQLite stores them naive)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value, dialect):
        if value is not None and value.tzinfo is not None:
            value = value.astimezone(dt.UTC)
            if dialect.name == "sqlite":
                value = value.replace(tzinfo=None)
        return value

    def process_result_value(self, value, dialect):
        if value is not None and value.tzinfo is None:
            value = value.replace(tzinfo=dt.UTC)
        return value


class Base(DeclarativeBase):
    pass


class JobRow(Base):
    __tablename__ = "jobs"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    kind: Mapped[str] = mapped_column(String(64), index=True)
    status: Mapped[str] = mapped_column(String(16), index=True)
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    message: Mapped[str] = mapped_column(Text, default="")
    params: Mapped[Any] = mapped_column(JSON)
    error: Mapped[Any] = mapped_column(JSON, nullable=True)
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime, index=True)
    started: Mapped[dt.datetime | None] = mapped_column(UTCDateTime, nullable=True)
    finished: Mapped[dt.datetime | None] = mapped_column(UTCDateTime, nullable=True)
    # the user who submitted it (None: made without authentication; only an admin sees it then)
    owner: Mapped[str | None] = mapped_column(String(128), nullable=True, index=True)


class ResultRow(Base):
    __tablename__ = "results"
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True)
    path: Mapped[str] = mapped_column(Text)
    bytes: Mapped[int] = mapped_column(Integer)
    media_type: Mapped[str] = mapped_column(String(64), default="application/json")
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime)


class DatasetRow(Base):
    __tablename__ = "datasets"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    name: Mapped[str] = mapped_column(String(256))
    kind: Mapped[str] = mapped_column(String(32))
    format: Mapped[str] = mapped_column(String(16))
    rows: Mapped[int] = mapped_column(Integer)
    columns: Mapped[Any] = mapped_column(JSON)
    units: Mapped[Any] = mapped_column(JSON)
    channels: Mapped[Any] = mapped_column(JSON)
    summary: Mapped[Any] = mapped_column(JSON)
    path: Mapped[str] = mapped_column(Text)
    bytes: Mapped[int] = mapped_column(Integer)
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime, index=True)
    # how the CSV was parsed (the diagnosis re-reads the original file with them)
    csv_delimiter: Mapped[str] = mapped_column(String(1), default=",", server_default=",")
    csv_decimal: Mapped[str] = mapped_column(String(1), default=".", server_default=".")
    csv_unit_row: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    owner: Mapped[str | None] = mapped_column(String(128), nullable=True, index=True)


class TokenRow(Base):
    """An API token (docs/security.md). Only the SHA-256 of the token is stored: the token is 256 random
    bits, so a fast hash is as good as a slow KDF here (no dictionary to try, 2^256 guesses to invert)
    and lets every request be checked with one indexed lookup."""

    __tablename__ = "api_tokens"
    id: Mapped[str] = mapped_column(String(16), primary_key=True)  # public handle (list, revoke)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True, index=True)
    user: Mapped[str] = mapped_column(String(128), index=True)
    admin: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    note: Mapped[str] = mapped_column(Text, default="", server_default="")
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime)
    revoked: Mapped[dt.datetime | None] = mapped_column(UTCDateTime, nullable=True)
    # after this instant the token is refused (None: it does not expire; migrations/versions/0003)
    expires: Mapped[dt.datetime | None] = mapped_column(UTCDateTime, nullable=True)


class WorkspaceRow(Base):
    """A saved dashboard workspace: its name and the dashboard's state (preset, parameters, view options,
    dataset ids, pins) as the frontend wrote it; the server checks only its size and shape."""

    __tablename__ = "workspaces"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    name: Mapped[str] = mapped_column(String(256))
    state: Mapped[Any] = mapped_column(JSON)
    bytes: Mapped[int] = mapped_column(Integer)
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime, index=True)
    updated: Mapped[dt.datetime] = mapped_column(UTCDateTime)
    owner: Mapped[str | None] = mapped_column(String(128), nullable=True, index=True)


#: the Alembic revisions (a package directory shipped with dmflab_api)
MIGRATIONS_DIR = Path(__file__).resolve().parents[1] / "migrations"
#: pg_advisory_xact_lock key of the schema upgrade (any constant; "dmfl" in ASCII)
MIGRATION_LOCK_KEY = 0x646D666C

#: columns added after the first release, for SQLite without Alembic: (table, column) added to an
#: older database (with Alembic, migrations/versions/0001_baseline.py adopts it)
ADDED_COLUMNS = (
    ("datasets", "csv_delimiter"),
    ("datasets", "csv_decimal"),
    ("datasets", "csv_unit_row"),
    ("jobs", "owner"),
    ("datasets", "owner"),
    ("api_tokens", "expires"),
)
#: indexes on added columns (create_all makes the indexes of new tables only)
ADDED_INDEXES = (("ix_jobs_owner", "jobs", "owner"), ("ix_datasets_owner", "datasets", "owner"))


class Snapshot:
    """A detached copy of a row (safe to use after its session closed, from any thread)."""

    def __init__(self, row):
        for c in row.__table__.columns:
            setattr(self, c.key, getattr(row, c.key))

    def __repr__(self):
        return f"Snapshot({self.__dict__!r})"


class Store:
    """Repository of the three tables. Every method is one short transaction."""

    def __init__(self, url: str, *, busy_timeout_s: float = 30.0):
        self.url = url
        sqlite = url.startswith("sqlite")
        kwargs: dict = {"pool_pre_ping": not sqlite}
        if sqlite:
            # threads share the file through the pool; a writer waits for a lock instead of failing
            kwargs["connect_args"] = {"check_same_thread": False, "timeout": busy_timeout_s}
        self.engine = create_engine(url, **kwargs)
        if sqlite:

            @event.listens_for(self.engine, "connect")
            def _pragmas(dbapi_conn, _record):
                cur = dbapi_conn.cursor()
                cur.execute("PRAGMA journal_mode=WAL")
                cur.execute("PRAGMA foreign_keys=ON")
                # WAL + NORMAL survives a killed process (only an OS crash may drop the last commits)
                cur.execute("PRAGMA synchronous=NORMAL")
                cur.close()

        self._session = sessionmaker(self.engine, expire_on_commit=False)

    def create_all(self) -> None:
        """Bring the schema to the newest revision: `alembic upgrade head` over migrations/ (docs/api.md,
        "Database"). A database made before migrations existed is adopted by the first revision. On
        PostgreSQL an advisory lock makes servers starting together migrate one after the other.

        Without Alembic installed (the `postgres` extra) SQLite still gets today's tables the old way
        (create_all + ADD COLUMN of ADDED_COLUMNS, no revision recorded; the next start with Alembic
        adopts it); any other database refuses to start with a message naming the extra."""
        try:
            from alembic import command
            from alembic.config import Config
        except ImportError:
            if not self.url.startswith("sqlite"):
                raise RuntimeError(
                    f"database {self.engine.url.get_backend_name()}: schema migrations need "
                    "Alembic — pip install 'dmflab[postgres]'"
                ) from None
            self._create_all_without_migrations()
            return
        cfg = Config()
        cfg.set_main_option("script_location", str(MIGRATIONS_DIR))
        with self.engine.begin() as conn:
            if conn.dialect.name == "postgresql":
                # held to the end of this transaction (the whole upgrade)
                conn.exec_driver_sql(f"SELECT pg_advisory_xact_lock({MIGRATION_LOCK_KEY})")
            cfg.attributes["connection"] = conn
            command.upgrade(cfg, "head")
            # a model added without its revision (tests/api/test_migrations.py fails then) still gets
            # its table, so the server runs; normally there is nothing left to create
            Base.metadata.create_all(conn)

    def schema_revision(self) -> str | None:
        """The Alembic revision the database is at (None: not migrated, or no Alembic)."""
        with self.engine.connect() as c:
            if not inspect(c).has_table("alembic_version"):
                return None
            return c.exec_driver_sql("SELECT version_num FROM alembic_version").scalar()

    def _create_all_without_migrations(self) -> None:
        Base.metadata.create_all(self.engine)
        # a database made by an earlier server lacks the columns added since: each is nullable or has a
        # server default, so ADD COLUMN is enough
        have = {t: {c["name"] for c in inspect(self.engine).get_columns(t)} for t in {t for t, _ in ADDED_COLUMNS}}
        with self.engine.begin() as c:
            for table, col in ADDED_COLUMNS:
                if col not in have[table]:
                    ddl = CreateColumn(Base.metadata.tables[table].c[col]).compile(dialect=self.engine.dialect)
                    c.exec_driver_sql(f"ALTER TABLE {table} ADD COLUMN {ddl}")
            for name, table, col in ADDED_INDEXES:
                c.exec_driver_sql(f"CREATE INDEX IF NOT EXISTS {name} ON {table} ({col})")

    def dispose(self) -> None:
        self.engine.dispose()

    def pragma(self, name: str):
        with self.engine.connect() as c:
            return c.exec_driver_sql(f"PRAGMA {name}").scalar()

    # ----------------------------------------------------------------------------- jobs
    def insert_job(self, **fields) -> Snapshot:
        with self._session.begin() as s:
            row = JobRow(**fields)
            s.add(row)
            s.flush()
            return Snapshot(row)

    def update_job(self, job_id: str, **fields) -> None:
        with self._session.begin() as s:
            s.execute(update(JobRow).where(JobRow.id == job_id).values(**fields))

    def get_job(self, job_id: str) -> Snapshot | None:
        with self._session() as s:
            row = s.get(JobRow, job_id)
            return Snapshot(row) if row is not None else None

    def list_jobs(self, limit: int = 200, *, owner: str | None = None) -> list[Snapshot]:
        """Newest first; `owner` given: that user's jobs only."""
        with self._session() as s:
            q = select(JobRow)
            if owner is not None:
                q = q.where(JobRow.owner == owner)
            rows = s.scalars(q.order_by(JobRow.created.desc()).limit(limit)).all()
            return [Snapshot(r) for r in rows]

    def delete_job(self, job_id: str) -> bool:
        with self._session.begin() as s:
            return s.execute(delete(JobRow).where(JobRow.id == job_id)).rowcount > 0

    def fail_stale_jobs(self, reason_problem: dict) -> list[str]:
        """Mark jobs left queued/running by a dead server as failed; returns their ids."""
        with self._session.begin() as s:
            ids = list(s.scalars(select(JobRow.id).where(JobRow.status.in_(RUNNING_STATES))).all())
            if ids:
                s.execute(
                    update(JobRow)
                    .where(JobRow.id.in_(ids))
                    .values(status="failed", finished=utcnow(), error=reason_problem, message=reason_problem["detail"])
                )
            return ids

    def put_result(self, job_id: str, path: str, nbytes: int, media_type: str = "application/json") -> None:
        with self._session.begin() as s:
            s.merge(ResultRow(job_id=job_id, path=path, bytes=nbytes, media_type=media_type, created=utcnow()))

    def get_result(self, job_id: str) -> Snapshot | None:
        with self._session() as s:
            row = s.get(ResultRow, job_id)
            return Snapshot(row) if row is not None else None

    # ------------------------------------------------- rows kept by id: datasets, workspaces
    def _insert(self, model, fields) -> Snapshot:
        with self._session.begin() as s:
            row = model(**fields)
            s.add(row)
            s.flush()
            return Snapshot(row)

    def _get(self, model, row_id: str) -> Snapshot | None:
        with self._session() as s:
            row = s.get(model, row_id)
            return Snapshot(row) if row is not None else None

    def _update(self, model, row_id: str, fields) -> Snapshot | None:
        with self._session.begin() as s:
            row = s.get(model, row_id)
            if row is None:
                return None
            for k, v in fields.items():
                setattr(row, k, v)
            s.flush()
            return Snapshot(row)

    def _delete(self, model, row_id: str) -> bool:
        with self._session.begin() as s:
            return s.execute(delete(model).where(model.id == row_id)).rowcount > 0

    # ------------------------------------------------------------------------- datasets
    def insert_dataset(self, **fields) -> Snapshot:
        return self._insert(DatasetRow, fields)

    def get_dataset(self, dataset_id: str) -> Snapshot | None:
        return self._get(DatasetRow, dataset_id)

    def list_datasets(self, limit: int = 1000, *, owner: str | None = None) -> list[Snapshot]:
        """Newest first; `owner` given: that user's datasets only."""
        with self._session() as s:
            q = select(DatasetRow)
            if owner is not None:
                q = q.where(DatasetRow.owner == owner)
            rows = s.scalars(q.order_by(DatasetRow.created.desc()).limit(limit)).all()
            return [Snapshot(r) for r in rows]

    def delete_dataset(self, dataset_id: str) -> bool:
        return self._delete(DatasetRow, dataset_id)

    def update_dataset(self, dataset_id: str, **fields) -> Snapshot | None:
        return self._update(DatasetRow, dataset_id, fields)

    # ----------------------------------------------------------------------- workspaces
    def insert_workspace(self, **fields) -> Snapshot:
        return self._insert(WorkspaceRow, fields)

    def get_workspace(self, workspace_id: str) -> Snapshot | None:
        return self._get(WorkspaceRow, workspace_id)

    def update_workspace(self, workspace_id: str, **fields) -> Snapshot | None:
        return self._update(WorkspaceRow, workspace_id, fields)

    def delete_workspace(self, workspace_id: str) -> bool:
        return self._delete(WorkspaceRow, workspace_id)

    # ------------------------------------------------- pages, usage, repair, retention, health
    def page(self, table: str, *, limit: int, offset: int, owner: str | None = None) -> tuple[list[Snapshot], int]:
        """(rows newest first, total) of "jobs" or "datasets"; `owner` given: that user's rows only."""
        from sqlalchemy import func

        model = {"jobs": JobRow, "datasets": DatasetRow, "workspaces": WorkspaceRow}[table]
        with self._session() as s:
            q = select(model)
            n = select(func.count()).select_from(model)
            if owner is not None and hasattr(model, "owner"):
                q, n = q.where(model.owner == owner), n.where(model.owner == owner)
            rows = s.scalars(q.order_by(model.created.desc(), model.id).limit(limit).offset(offset)).all()
            return [Snapshot(r) for r in rows], int(s.scalar(n) or 0)

    def usage_bytes(self, owner: str | None = None) -> int:
        """Bytes stored: datasets' columns plus job results (of `owner` when given)."""
        from sqlalchemy import func

        with self._session() as s:
            qd = select(func.coalesce(func.sum(DatasetRow.bytes), 0))
            qr = select(func.coalesce(func.sum(ResultRow.bytes), 0)).join(JobRow, JobRow.id == ResultRow.job_id)
            if owner is not None:
                if hasattr(DatasetRow, "owner"):
                    qd = qd.where(DatasetRow.owner == owner)
                if hasattr(JobRow, "owner"):
                    qr = qr.where(JobRow.owner == owner)
            return int(s.scalar(qd) or 0) + int(s.scalar(qr) or 0)

    def running_job_ids(self) -> list[str]:
        with self._session() as s:
            return list(s.scalars(select(JobRow.id).where(JobRow.status.in_(RUNNING_STATES))).all())

    def fail_jobs(self, ids: list[str], reason_problem: dict) -> int:
        """Mark these jobs failed if they are still queued/running (a finished record is left alone)."""
        with self._session.begin() as s:
            return s.execute(
                update(JobRow)
                .where(JobRow.id.in_(ids), JobRow.status.in_(RUNNING_STATES))
                .values(status="failed", finished=utcnow(), error=reason_problem, message=reason_problem["detail"])
            ).rowcount

    def finished_job_ids_before(self, cutoff: dt.datetime) -> list[str]:
        with self._session() as s:
            return list(
                s.scalars(select(JobRow.id).where(JobRow.status.in_(FINISHED_STATES), JobRow.finished < cutoff)).all()
            )

    def ping(self, timeout_s: float = 1.0) -> None:
        """Raise unless the database takes a write now: SQLite — the write lock within `timeout_s`
        (readers go on under a writer's lock in WAL mode, so SELECT 1 would say ok); others — SELECT 1."""
        if self.url.startswith("sqlite"):
            import sqlite3

            con = sqlite3.connect(self.engine.url.database, timeout=timeout_s, isolation_level=None)
            try:
                con.execute("BEGIN IMMEDIATE")
                con.execute("ROLLBACK")
            finally:
                con.close()
            return
        with self.engine.connect() as c:
            c.exec_driver_sql("SELECT 1")

    # --------------------------------------------------------------------------- tokens
    def insert_token(self, **fields) -> Snapshot:
        with self._session.begin() as s:
            row = TokenRow(**fields)
            s.add(row)
            s.flush()
            return Snapshot(row)

    def token_by_hash(self, token_hash: str) -> Snapshot | None:
        """The token with this hash that is not revoked (an expired one included: the caller says why
        it is refused)."""
        with self._session() as s:
            row = s.scalars(
                select(TokenRow).where(TokenRow.token_hash == token_hash, TokenRow.revoked.is_(None))
            ).first()
            return Snapshot(row) if row is not None else None

    def list_tokens(self, *, include_revoked: bool = False) -> list[Snapshot]:
        with self._session() as s:
            q = select(TokenRow)
            if not include_revoked:
                q = q.where(TokenRow.revoked.is_(None))
            return [Snapshot(r) for r in s.scalars(q.order_by(TokenRow.created)).all()]

    def revoke_tokens(self, *, token_id: str | None = None, user: str | None = None) -> list[str]:
        """Revoke one token (by id) or all of a user's; returns the ids revoked now."""
        with self._session.begin() as s:
            q = select(TokenRow.id).where(TokenRow.revoked.is_(None))
            q = q.where(TokenRow.id == token_id) if token_id is not None else q.where(TokenRow.user == user)
            ids = list(s.scalars(q).all())
            if ids:
                s.execute(update(TokenRow).where(TokenRow.id.in_(ids)).values(revoked=utcnow()))
            return ids


__all__ = [
    "Store",
    "JobRow",
    "ResultRow",
    "DatasetRow",
    "TokenRow",
    "WorkspaceRow",
    "utcnow",
    "RUNNING_STATES",
    "FINISHED_STATES",
    "Session",
]
