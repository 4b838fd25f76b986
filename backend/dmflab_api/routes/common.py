"""What the routers share: the app state, the documented problem responses, running a synchronous
analysis in the analysis pool."""

from __future__ import annotations

import asyncio
import logging
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from typing import Annotated

from fastapi import Query, Request
from fastapi.responses import Response

from ..jobs import worker
from ..jobs.executors import BrokenProcessPool
from ..problems import ApiProblem, too_much_work
from ..schemas.common import Problem

log = logging.getLogger("dmflab_api")

_DESCRIPTIONS = {400: "Malformed request", 404: "Unknown resource", 409: "Conflict (job not finished)",
                 413: "Request body too large", 415: "Unsupported media type",
                 422: "Invalid request: the errors name each field and the rule",
                 429: "Too many requests waiting (see Retry-After)",
                 503: "Shutting down, workers busy or lost, or the database unavailable (see Retry-After)"}


def problems(*codes: int) -> dict:
    """OpenAPI responses for these error codes (served as application/problem+json)."""
    return {c: {"model": Problem, "description": _DESCRIPTIONS.get(c, "Error")} for c in codes}


@dataclass
class AppState:
    settings: object
    store: object = None
    jobs: object = None
    analysis_pool: object = None
    kernels_warm: bool = False
    status: str = "starting"
    extras: dict = field(default_factory=dict)


def state(request: Request) -> AppState:
    return request.app.state.dmf


#: a synchronous computation still running this long past its limit is stopped by killing its worker
#: (the core checks its cancel signal between periods and chunks, and one period of an extreme
#: request can take longer than the limit); counted from when the worker started it. Only that
#: computation's worker is killed — never the pool (a wait in the queue is answered 503 instead)
RUN_MARGIN_S = 1.0
POLL_S = 0.05


def _started(mark: Path) -> int | None:
    try:
        return int(mark.read_text() or 0) or None
    except (OSError, ValueError):
        return None


def _lane_for(st, name: str, req):
    """(lane, units, estimate [s]) of a request, or the 422 that sends it to its job route (lanes.py)."""
    from ..lanes import too_heavy

    lanes = st.extras.get("lanes")
    cost = st.extras.get("cost")
    if not lanes or cost is None:
        return None, 0.0, 0.0
    u, est = cost.estimate(name, req)
    s = st.settings
    if est > s.sync_max_cost_s:
        raise too_heavy(name, est, s.sync_max_cost_s)
    lane = lanes["cheap"] if est <= s.sync_cheap_cost_s else lanes["heavy"]
    return lane, u, est


async def run_sync(request: Request, name: str, req) -> Response:
    """Run a registered synchronous analysis in its lane's workers; JSON bytes come back ready to send.
    Bounded: too heavy → 422 naming the job route; lane full → 429 Retry-After; not started within the
    lane's allowance → 503 Retry-After (taken off the queue, no worker harmed)."""
    st = state(request)
    limit = st.settings.sync_timeout_s
    lane, u, est = _lane_for(st, name, req)
    pool = lane.pool if lane is not None else st.analysis_pool
    if lane is not None:
        lane.admit(est)
    payload = req.model_dump(mode="json", exclude_unset=True)
    loop = asyncio.get_running_loop()
    marks = Path(st.settings.data_dir) / "sync"
    marks.mkdir(parents=True, exist_ok=True)
    allowance = lane.wait_allowance(limit) if lane is not None else limit + 60.0
    try:
        for attempt in range(3):
            mark = marks / uuid.uuid4().hex
            try:
                fut = pool.submit(worker.run_sync, name, payload, limit, str(mark))
            except RuntimeError:
                raise ApiProblem(503, "shutting-down", "Server shutting down", "no new work is accepted",
                                 headers={"Retry-After": "5"}) from None
            afut = asyncio.wrap_future(fut)
            submitted, started, pid = loop.time(), None, None
            try:
                while not afut.done():
                    await asyncio.wait({afut}, timeout=POLL_S)
                    if afut.done():
                        break
                    now = loop.time()
                    if pid is None:
                        pid = _started(mark)
                        if pid is not None:
                            started = now
                    if started is None and now - submitted > allowance:
                        if fut.cancel():  # still queued: nothing runs it, nobody is killed
                            log.warning("%s: not started within %.3g s; answered 503", name, allowance)
                            raise ApiProblem(503, "too-busy", "Analysis workers busy",
                                             f"the request waited {allowance:.3g} s without a free worker; retry",
                                             headers={"Retry-After": str(int(min(60, max(1, limit))))})
                    if started is not None and now - started > limit + RUN_MARGIN_S:
                        log.warning("%s: computation ignored its %.3g s limit; worker %s stopped", name, limit, pid)
                        pool.kill(pid)  # this computation's worker alone
                        afut.cancel()
                        raise too_much_work(limit)
                kind, out = afut.result()
                if started is not None and kind == "ok" and st.extras.get("cost") is not None:
                    st.extras["cost"].observe(name, req, u, loop.time() - started)
                break
            except BrokenProcessPool:
                # the worker was lost under this request (a crash): run it again
                if attempt == 2:
                    raise ApiProblem(503, "worker-lost", "Worker process lost", "an analysis worker died; retry",
                                     headers={"Retry-After": "1"}) from None
            finally:
                mark.unlink(missing_ok=True)
    finally:
        if lane is not None:
            lane.release(est)
    if kind == "problem":
        raise ApiProblem.from_dict(out)
    return Response(content=out, media_type="application/json")


#: page size of the list endpoints: default and most
PAGE_DEFAULT = 50
PAGE_MAX = 200
#: the paged lists' query parameters (datasets, workspaces)
PageLimit = Annotated[int, Query(ge=1, le=PAGE_MAX, description=f"most items in the page [-], range 1 … {PAGE_MAX}")]
PageOffset = Annotated[int, Query(ge=0, le=10_000_000, description="items skipped [-], range 0 … 10000000")]


def page_info(request: Request, *, total: int, limit: int, offset: int) -> dict:
    """The `page` object of a list answer: `next` keeps the request's other query parameters."""
    nxt = None
    if offset + limit < total:
        nxt = str(request.url.include_query_params(limit=limit, offset=offset + limit))
        nxt = nxt[nxt.index(request.url.path):] if request.url.path in nxt else nxt
    return {"total": total, "limit": limit, "offset": offset, "next": nxt}


async def require_json(request: Request) -> None:
    """415 for a body that is declared as something other than JSON."""
    ct = request.headers.get("content-type")
    if ct is None:
        return
    media = ct.split(";", 1)[0].strip().lower()
    if media != "application/json" and not media.endswith("+json"):
        raise ApiProblem(415, "unsupported-media-type", "Unsupported media type",
                         f"expected application/json, got {media or 'nothing'}",
                         errors=[{"field": "header.content-type", "rule": "must be application/json"}])
