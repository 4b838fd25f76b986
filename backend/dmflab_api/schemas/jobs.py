"""Job records (POST/GET/DELETE /api/jobs...)."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import Field

from .common import Out, Page, Problem, onum

JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]


class JobLinks(Out):
    self: str
    events: str
    result: str


class JobResponse(Out):
    id: str
    kind: str
    status: JobStatus
    progress: float = onum("fraction done", "-", range="0 … 1")
    message: str = Field("", description="what the job is doing")
    created: datetime
    started: datetime | None = None
    finished: datetime | None = None
    error: Problem | None = Field(None, description="the problem (RFC 9457) when failed or cancelled")
    links: JobLinks


class JobListResponse(Out):
    jobs: list[JobResponse] = Field(..., description="newest first, one page (see `page`)")
    page: Page


class JobKindInfo(Out):
    kind: str
    summary: str
    request_schema: str = Field(..., description="name of the request schema in the OpenAPI components")


class JobKindsResponse(Out):
    kinds: list[JobKindInfo]
