"""GET /api/health."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import Out, integer


class JobCounts(Out):
    queued: int = integer("jobs waiting", "-", ge=0)
    running: int = integer("jobs running", "-", ge=0)
    capacity: int = integer("queued + running jobs accepted before 429", "-", ge=1)


class DatabaseHealth(Out):
    status: Literal["ok", "unavailable"] = Field(..., description="the database took a write lock (SQLite) or "
                                                                   "answered SELECT 1 within the probe's timeout")
    detail: str = Field("", description="why it is unavailable")
    pending_writes: int = integer("final job records waiting for the database", "-", ge=0)
    repaired: int = integer("stale job records repaired by the monitor since start", "-", ge=0)


class SyncLane(Out):
    workers: int = integer("worker processes of the lane", "-", ge=0)
    in_flight: int = integer("requests running or waiting", "-", ge=0)
    capacity: int = integer("requests running or waiting accepted before 429", "-", ge=1)


class HealthResponse(Out):
    status: Literal["ok", "starting", "shutting-down", "unavailable"] = Field(
        ..., description="unavailable (with HTTP 503): the database does not answer")
    database: DatabaseHealth | None = None
    sync: dict[str, SyncLane] | None = Field(None, description="lanes of the synchronous analyses (cheap, heavy)")
    version: str
    kernels_warm: bool = Field(..., description="compiled kernels loaded in the server process")
    executor: Literal["process", "dask"]
    workers: int = integer("job worker processes", "-", ge=0)
    jobs: JobCounts
