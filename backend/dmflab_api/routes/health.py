from __future__ import annotations

from fastapi import APIRouter, Request

import dmflab

from ..schemas.health import HealthResponse
from .common import state

router = APIRouter(tags=["health"])


@router.get("/api/health", response_model=HealthResponse, summary="Server health, executor and queue")
async def health(request: Request):
    st = state(request)
    jobs = st.jobs
    ex = jobs.executor
    return {"status": st.status, "version": dmflab.__version__, "kernels_warm": st.kernels_warm,
            "executor": ex.kind, "workers": int(getattr(ex, "max_workers", 0)),
            "jobs": {"queued": jobs.n_queued, "running": jobs.n_running, "capacity": jobs.capacity}}
