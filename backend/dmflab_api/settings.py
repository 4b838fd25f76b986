"""Server settings, read once from the environment (docs/api.md, "Settings")."""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

_REPO_FRONTEND = Path(__file__).resolve().parents[2] / "frontend"


def _int(env: dict, name: str, default: int, low: int, high: int) -> int:
    raw = env.get(name)
    if raw in (None, ""):
        return default
    try:
        v = int(raw)
    except ValueError:
        raise ValueError(f"{name}={raw!r}: must be an integer in [{low}, {high}]") from None
    if not low <= v <= high:
        raise ValueError(f"{name}={raw!r}: must be an integer in [{low}, {high}]")
    return v


def _float(env: dict, name: str, default: float, low: float, high: float) -> float:
    raw = env.get(name)
    if raw in (None, ""):
        return default
    try:
        v = float(raw)
    except ValueError:
        raise ValueError(f"{name}={raw!r}: must be a number in [{low}, {high}]") from None
    if not low <= v <= high:
        raise ValueError(f"{name}={raw!r}: must be a number in [{low}, {high}]")
    return v


def _list(env: dict, name: str) -> tuple[str, ...]:
    """A comma-separated list (blank items dropped)."""
    return tuple(x.strip() for x in (env.get(name) or "").split(",") if x.strip())


AUTH_MODES = ("none", "token")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Everything the server can be told. Sizes in their unit's name; times in seconds."""

    data_dir: Path = Path("./data")
    database_url: str | None = None          # None: SQLite file data_dir/dmflab.db (WAL)
    workers: int = 2                         # job worker processes
    analysis_workers: int = 2                # worker processes for the synchronous analyses
    dask_scheduler: str | None = None        # e.g. tcp://127.0.0.1:8786: jobs run on that cluster
    job_timeout_s: float = 600.0             # hard limit of one job's run time [s]
    max_queued: int = 8                      # queued + running jobs; beyond: 429
    sync_timeout_s: float = 10.0             # compute limit of one synchronous analysis [s]
    max_body_kb: int = 2048                  # JSON request body limit [KiB]
    max_upload_mb: int = 50                  # dataset upload limit [MiB]
    frontend_dir: Path = field(default=_REPO_FRONTEND)
    warmup: bool = True                      # load the compiled kernels at start-up
    # bounded work and storage (docs/api.md, "Limits")
    sync_queue: int = 4                      # synchronous requests waiting per lane beyond its workers; beyond: 429
    sync_cheap_workers: int = 1              # workers of the cheap lane (light requests never queue behind heavy)
    sync_max_cost_s: float = 8.0             # estimated compute above which a request is sent to its job route [s]
    sync_cheap_cost_s: float = 1.0           # estimated compute up to which a request takes the cheap lane [s]
    limit_concurrency: int = 200             # open connections + tasks uvicorn serves; beyond: 503
    timeout_keep_alive_s: int = 5            # idle keep-alive connection closed after [s]
    header_timeout_s: float = 10.0           # a request's line and headers must arrive within [s]
    db_busy_timeout_s: float = 5.0           # SQLite: a writer waits this long for the lock [s]
    max_csv_columns: int = 64                # CSV upload: columns
    max_csv_rows: int = 2_000_000            # CSV upload: data rows
    max_cell_chars: int = 100                # CSV upload: characters of one cell (header names included)
    quota_mb: int = 1024                     # storage per user (datasets + results); 0: no quota [MiB]
    result_retention_days: float = 30.0      # finished jobs and their results are deleted after; 0: kept [days]
    # security (docs/security.md)
    auth: str = "none"                       # "none" | "token": Bearer tokens (API tokens, OIDC JWTs) required
    allowed_hosts: tuple[str, ...] = ()      # Host names accepted besides the loopback names and the bind host
    cors_origins: tuple[str, ...] = ()       # origins granted CORS (and trusted for state-changing requests)
    bind_host: str | None = None             # the address `dmflab serve` listens on (its Host is accepted)
    oidc_jwks: str | None = None             # JWKS file path or https URL: OIDC bearer JWTs accepted too
    oidc_issuer: str | None = None           # required `iss` of those JWTs
    oidc_audience: str | None = None         # required `aud` of those JWTs
    oidc_user_claim: str = "sub"             # claim naming the user
    oidc_admin_claim: str | None = None      # "claim=value": a JWT whose claim holds (or lists) value is admin

    def __post_init__(self):
        object.__setattr__(self, "data_dir", Path(self.data_dir))
        object.__setattr__(self, "frontend_dir", Path(self.frontend_dir))
        if self.auth not in AUTH_MODES:
            raise ValueError(f"DMFLAB_AUTH / --auth {self.auth!r}: must be one of {', '.join(AUTH_MODES)}")
        object.__setattr__(self, "allowed_hosts", tuple(h.strip().lower() for h in self.allowed_hosts if h.strip()))
        object.__setattr__(self, "cors_origins", tuple(o.strip().rstrip("/") for o in self.cors_origins if o.strip()))

    @classmethod
    def from_env(cls, env: dict | None = None) -> "Settings":
        env = dict(os.environ if env is None else env)
        return cls(
            data_dir=Path(env.get("DMFLAB_DATA_DIR") or "./data"),
            database_url=env.get("DMFLAB_DATABASE_URL") or None,
            workers=_int(env, "DMFLAB_WORKERS", 2, 1, 256),
            analysis_workers=_int(env, "DMFLAB_ANALYSIS_WORKERS", 2, 1, 256),
            dask_scheduler=env.get("DMFLAB_DASK_SCHEDULER") or None,
            job_timeout_s=_float(env, "DMFLAB_JOB_TIMEOUT_S", 600.0, 0.1, 7 * 86400.0),
            max_queued=_int(env, "DMFLAB_MAX_QUEUED", 8, 1, 100_000),
            sync_timeout_s=_float(env, "DMFLAB_SYNC_TIMEOUT_S", 10.0, 0.1, 3600.0),
            max_body_kb=_int(env, "DMFLAB_MAX_BODY_KB", 2048, 1, 1_048_576),
            max_upload_mb=_int(env, "DMFLAB_MAX_UPLOAD_MB", 50, 1, 100_000),
            frontend_dir=Path(env.get("DMFLAB_FRONTEND_DIR") or _REPO_FRONTEND),
            sync_queue=_int(env, "DMFLAB_SYNC_QUEUE", 4, 0, 10_000),
            sync_cheap_workers=_int(env, "DMFLAB_SYNC_CHEAP_WORKERS", 1, 1, 64),
            sync_max_cost_s=_float(env, "DMFLAB_SYNC_MAX_COST_S", 8.0, 0.001, 1e6),
            sync_cheap_cost_s=_float(env, "DMFLAB_SYNC_CHEAP_COST_S", 1.0, 0.0, 1e6),
            limit_concurrency=_int(env, "DMFLAB_LIMIT_CONCURRENCY", 200, 4, 1_000_000),
            timeout_keep_alive_s=_int(env, "DMFLAB_TIMEOUT_KEEP_ALIVE_S", 5, 1, 3600),
            header_timeout_s=_float(env, "DMFLAB_HEADER_TIMEOUT_S", 10.0, 0.1, 3600.0),
            db_busy_timeout_s=_float(env, "DMFLAB_DB_BUSY_TIMEOUT_S", 5.0, 0.01, 600.0),
            max_csv_columns=_int(env, "DMFLAB_MAX_CSV_COLUMNS", 64, 1, 10_000),
            max_csv_rows=_int(env, "DMFLAB_MAX_CSV_ROWS", 2_000_000, 1, 1_000_000_000),
            max_cell_chars=_int(env, "DMFLAB_MAX_CELL_CHARS", 100, 8, 100_000),
            quota_mb=_int(env, "DMFLAB_QUOTA_MB", 1024, 0, 100_000_000),
            result_retention_days=_float(env, "DMFLAB_RESULT_RETENTION_DAYS", 30.0, 0.0, 36_500.0),
            auth=(env.get("DMFLAB_AUTH") or "none").strip().lower(),
            allowed_hosts=_list(env, "DMFLAB_ALLOWED_HOSTS"),
            cors_origins=_list(env, "DMFLAB_CORS_ORIGINS"),
            oidc_jwks=env.get("DMFLAB_OIDC_JWKS") or None,
            oidc_issuer=env.get("DMFLAB_OIDC_ISSUER") or None,
            oidc_audience=env.get("DMFLAB_OIDC_AUDIENCE") or None,
            oidc_user_claim=env.get("DMFLAB_OIDC_USER_CLAIM") or "sub",
            oidc_admin_claim=env.get("DMFLAB_OIDC_ADMIN_CLAIM") or None,
        )

    def with_(self, **changes) -> "Settings":
        return replace(self, **changes)

    @property
    def auth_on(self) -> bool:
        return self.auth != "none"

    @property
    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'dmflab.db').resolve()}"
