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


#: the background prober refreshes the database's state this often [s]
DB_PROBE_TTL_S = 0.5
#: a cached "ok" older than this is not trusted (the prober is late: starved or stuck) [s]
DB_PROBE_STALE_S = 2.0


async def _probe(st) -> tuple[str, str]:
    try:
        await asyncio.wait_for(asyncio.to_thread(st.store.ping, DB_PROBE_S), DB_PROBE_S + 0.5)
        return "ok", ""
    except TimeoutError:
        return "unavailable", f"no answer within {DB_PROBE_S:g} s"
    except Exception as exc:  # noqa: BLE001 - any failure of the probe means unavailable
        return "unavailable", type(exc).__name__


async def _shared_probe(st) -> tuple[str, str]:
    """One probe in flight, however many ask; its answer is cached with the loop time it was taken."""
    loop = asyncio.get_running_loop()
    task = st.extras.get("db_probe_task")
    if task is None or task.done():
        task = st.extras["db_probe_task"] = asyncio.ensure_future(_probe(st))
    res = await asyncio.shield(task)
    st.extras["db_probe"] = (loop.time(), res)
    return res


async def probe_loop(st) -> None:
    """Background task (started with the app): keep `st.extras["db_probe"]` at most DB_PROBE_TTL_S old,
    so that a health request answers from memory instead of waiting for a database round trip and a
    thread hand-off — which under CPU contention (every core computing, other processes on the
    machine) cost the health check tens to hundreds of milliseconds."""
    while True:
        try:
            await _shared_probe(st)
        except asyncio.CancelledError:
            raise
        except Exception:  # noqa: BLE001 - the prober must outlive anything; health probes itself then
            pass
        await asyncio.sleep(DB_PROBE_TTL_S)


async def _database(st) -> dict:
    """The database's state: the background probe's if it is recent, "ok" and nothing points to a
    fault; otherwise a probe now. A failed final job write (`jobs.pending`) or a failed last probe makes
    every health request probe afresh, so an outage shows at once and recovery at the next request."""
    loop = asyncio.get_running_loop()
    jobs = st.jobs
    cached = st.extras.get("db_probe")
    fresh = (
        cached is not None
        and cached[1][0] == "ok"
        and loop.time() - cached[0] <= DB_PROBE_STALE_S
        and not getattr(jobs, "pending", None)
    )
    status, detail = cached[1] if fresh else await _shared_probe(st)
    return {
        "status": status,
        "detail": detail,
        "pending_writes": len(getattr(jobs, "pending", ())),
        "repaired": int(getattr(jobs, "repaired", 0)),
    }


@router.get(
    "/api/health",
    response_model=HealthResponse,
    responses={
        503: {"model": HealthResponse, "description": "the database does not answer; the body is the health report"}
    },
    summary="Server health: database, executor, job queue, synchronous lanes (503 when the database is down)",
)
async def health(request: Request):
    st = state(request)
    jobs = st.jobs
    ex = jobs.executor
    db = await _database(st)
    status = st.status if db["status"] == "ok" else "unavailable"
    body = {
        "status": status,
        "version": dmflab.__version__,
        "kernels_warm": st.kernels_warm,
        "executor": ex.kind,
        "workers": int(getattr(ex, "max_workers", 0)),
        "jobs": {"queued": jobs.n_queued, "running": jobs.n_running, "capacity": jobs.capacity},
        "database": db,
    }
    lanes = st.extras.get("lanes")
    if lanes:
        body["sync"] = {name: lane.report() for name, lane in lanes.items()}
    if status == "unavailable":
        return JSONResponse(
            jsonable_encoder(HealthResponse.model_validate(body)),
            status_code=503,
            headers={"Retry-After": "2", "Cache-Control": "no-store"},
        )
    return body
