"""What the routers share: the app state, the documented problem responses, running a synchronous
analysis in the analysis pool."""

from __future__ import annotations

import asyncio
import logging
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from fastapi import Request
from fastapi.responses import Response

from ..jobs import worker
from ..jobs.executors import BrokenProcessPool
from ..problems import ApiProblem, too_much_work
from ..schemas.common import Problem

log = logging.getLogger("dmflab_api")

_DESCRIPTIONS = {400: "Malformed request", 404: "Unknown resource", 409: "Conflict (job not finished)",
                 413: "Request body too large", 415: "Unsupported media type",
                 422: "Invalid request: the errors name each field and the rule",
                 429: "Job queue full (see Retry-After)", 503: "Shutting down or a worker was lost"}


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
#: request can take longer than the limit); counted from when the worker started it
RUN_MARGIN_S = 1.0
#: a request not even started this long after submission stops waiting (all workers stuck)
QUEUE_MARGIN_S = 60.0
POLL_S = 0.05


def _started(mark: Path) -> int | None:
    try:
        return int(mark.read_text() or 0) or None
    except (OSError, ValueError):
        return None


async def run_sync(request: Request, name: str, req) -> Response:
    """Run a registered synchronous analysis in the analysis pool; JSON bytes come back ready to send."""
    st = state(request)
    limit = st.settings.sync_timeout_s
    payload = req.model_dump(mode="json", exclude_unset=True)
    loop = asyncio.get_running_loop()
    marks = Path(st.settings.data_dir) / "sync"
    marks.mkdir(parents=True, exist_ok=True)
    for attempt in range(3):
        mark = marks / uuid.uuid4().hex
        try:
            fut = st.analysis_pool.submit(worker.run_sync, name, payload, limit, str(mark))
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
                overdue = started is not None and now - started > limit + RUN_MARGIN_S
                if overdue or (started is None and now - submitted > limit + QUEUE_MARGIN_S):
                    log.warning("%s: computation ignored its %.3g s limit; %s", name, limit,
                                f"worker {pid} stopped" if overdue else "analysis workers restarted")
                    # kills only this computation's worker (the pool is rebuilt; requests that
                    # shared it run again below)
                    if not (overdue and st.analysis_pool.kill(pid)):
                        st.analysis_pool.kill_all()
                    afut.cancel()
                    raise too_much_work(limit)
            kind, out = afut.result()
            break
        except BrokenProcessPool:
            # a worker was lost under this request (another one's hard stop, a crash): run it again
            if attempt == 2:
                raise ApiProblem(503, "worker-lost", "Worker process lost", "an analysis worker died; retry",
                                 headers={"Retry-After": "1"}) from None
        finally:
            mark.unlink(missing_ok=True)
    if kind == "problem":
        raise ApiProblem.from_dict(out)
    return Response(content=out, media_type="application/json")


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
