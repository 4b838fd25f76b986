from __future__ import annotations

import asyncio

from fastapi import APIRouter, Request
from fastapi.encoders import jsonable_encoder
from fastapi.responses import JSONResponse

import dmflab

from ..schemas.health import HealthResponse
from .common import state

router = APIRouter(tags=["health"])


#: the database probe's limit: health answers within about this long even when the database hangs [s]
DB_PROBE_S = 1.0


#: an "ok" probe serves the health requests of this long; one probe in flight, however many ask [s]
DB_PROBE_TTL_S = 0.5


async def _probe(st) -> tuple[str, str]:
    try:
        await asyncio.wait_for(asyncio.to_thread(st.store.ping, DB_PROBE_S), DB_PROBE_S + 0.5)
        return "ok", ""
    except asyncio.TimeoutError:
        return "unavailable", f"no answer within {DB_PROBE_S:g} s"
    except Exception as exc:  # noqa: BLE001 - any failure of the probe means unavailable
        return "unavailable", type(exc).__name__


async def _database(st) -> dict:
    loop = asyncio.get_running_loop()
    cached = st.extras.get("db_probe")
    if cached is None or loop.time() - cached[0] > DB_PROBE_TTL_S:
        task = st.extras.get("db_probe_task")
        if task is None or task.done():
            task = st.extras["db_probe_task"] = asyncio.ensure_future(_probe(st))
        res = await asyncio.shield(task)
        cached = (loop.time(), res)
        # only a good answer is reused: recovery shows at the next call
        st.extras["db_probe"] = cached if res[0] == "ok" else None
    status, detail = cached[1]
    jobs = st.jobs
    return {"status": status, "detail": detail, "pending_writes": len(getattr(jobs, "pending", ())),
            "repaired": int(getattr(jobs, "repaired", 0))}


@router.get("/api/health", response_model=HealthResponse,
            responses={503: {"model": HealthResponse, "description": "the database does not answer; the body is "
                                                                     "the health report"}},
            summary="Server health: database, executor, job queue, synchronous lanes (503 when the database is down)")
async def health(request: Request):
    st = state(request)
    jobs = st.jobs
    ex = jobs.executor
    db = await _database(st)
    status = st.status if db["status"] == "ok" else "unavailable"
    body = {"status": status, "version": dmflab.__version__, "kernels_warm": st.kernels_warm,
            "executor": ex.kind, "workers": int(getattr(ex, "max_workers", 0)),
            "jobs": {"queued": jobs.n_queued, "running": jobs.n_running, "capacity": jobs.capacity},
            "database": db}
    lanes = st.extras.get("lanes")
    if lanes:
        body["sync"] = {name: lane.report() for name, lane in lanes.items()}
    if status == "unavailable":
        return JSONResponse(jsonable_encoder(HealthResponse.model_validate(body)), status_code=503,
                            headers={"Retry-After": "2", "Cache-Control": "no-store"})
    return body
