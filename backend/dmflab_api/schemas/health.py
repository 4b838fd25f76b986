"""GET /api/health."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import Out, integer


class JobCounts(Out):
    queued: int = integer("jobs waiting", "-", ge=0)
    running: int = integer("jobs running", "-", ge=0)
    capacity: int = integer("queued + running jobs accepted before 429", "-", ge=1)


class HealthResponse(Out):
    status: Literal["ok", "starting", "shutting-down"]
    version: str
    kernels_warm: bool = Field(..., description="compiled kernels loaded in the server process")
    executor: Literal["process", "dask"]
    workers: int = integer("job worker processes", "-", ge=0)
    jobs: JobCounts
