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

    def __post_init__(self):
        object.__setattr__(self, "data_dir", Path(self.data_dir))
        object.__setattr__(self, "frontend_dir", Path(self.frontend_dir))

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
        )

    def with_(self, **changes) -> "Settings":
        return replace(self, **changes)

    @property
    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.data_dir / 'dmflab.db').resolve()}"
