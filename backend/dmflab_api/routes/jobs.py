"""Jobs: 202 + record, status, SSE progress, result, cancel/delete (docs/api.md, "Jobs")."""

# no `from __future__ import annotations`: the generated endpoints' body types must be real classes

import asyncio
import json

from typing import Annotated

from fastapi import APIRouter, Depends, Path, Query, Request, Response
from fastapi.encoders import jsonable_encoder
from fastapi.responses import FileResponse, StreamingResponse

from .. import mappers
from ..jobs.kinds import KINDS
from ..problems import ApiProblem
from ..schemas.jobs import JobKindsResponse, JobListResponse, JobResponse
from ..auth import check_dataset_refs, owner_filter, principal, visible
from ..limits import check_quota
from .common import PAGE_DEFAULT, PAGE_MAX, page_info, problems, require_json, state

router = APIRouter(tags=["jobs"])

JobId = Path(..., max_length=64, description="job id")
PING_S = 15.0
#: one server-sent event; `data` is JSON: {"progress", "message", "status"} or the final job record
SSE_EVENT = {"type": "object", "required": ["event", "data"],
             "properties": {"event": {"type": "string", "enum": ["progress", "status"]},
                            "data": {"type": "string", "description": "JSON text"}}}


def _not_found(job_id: str) -> ApiProblem:
    return ApiProblem(404, "not-found", "Unknown job", f"no job {job_id!r}",
                      errors=[{"field": "path.job_id", "rule": "must name an existing job"}])


async def _owned_job(request: Request) -> None:
    """Every route of this router with a {job_id}: another user's job is answered as an unknown one
    (404, the same body), so its existence does not leak; an admin sees all (docs/security.md)."""
    jid = request.path_params.get("job_id")
    p = principal(request)
    if jid is None or p.sees_all:
        return
    row = await asyncio.to_thread(state(request).store.get_job, jid)
    if row is not None and not visible(p, row.owner):
        raise _not_found(jid)


# appended before the routes below are declared: each of them gets the check
router.dependencies.append(Depends(_owned_job))


def _make_submit(kind: str, schema):
    async def submit(body: schema, request: Request, response: Response):
        payload = body.model_dump(mode="json", exclude_unset=True)
        await check_dataset_refs(request, payload)
        # results count against the storage quota: a user already past it stores no new ones (413)
        await check_quota(state(request), 0, principal(request).owner)
        row = await state(request).jobs.submit(kind, payload, owner=principal(request).owner)
        rec = mappers.job_response(row)
        response.headers["Location"] = rec["links"]["self"]
        return rec

    submit.__name__ = f"submit_{kind.replace('-', '_')}_job"
    return submit


def submit_router() -> APIRouter:
    """POST /api/jobs/<kind> for every registered kind, then the 404 for any other kind."""
    r = APIRouter(tags=["jobs"])
    for name, op in KINDS.items():
        r.add_api_route(
            f"/api/jobs/{name}", _make_submit(name, op.request), methods=["POST"], status_code=202,
            response_model=JobResponse, dependencies=[Depends(require_json)],
            summary=f"Start a {name} job: {op.summary}",
            responses={**problems(413, 415, 422, 429, 503),
                       202: {"description": "Accepted: the job record; Location is its URL",
                             "headers": {"Location": {"schema": {"type": "string"}, "description": "job URL"}}}})
    # POST to /api/jobs/<anything else> is a 405 whose problem names the known kinds (handlers.py)
    return r


Limit = Annotated[int, Query(ge=1, le=PAGE_MAX, description=f"most items in the page [-], range 1 … {PAGE_MAX}")]
Offset = Annotated[int, Query(ge=0, le=10_000_000, description="items skipped [-], range 0 … 10000000")]


@router.get("/api/jobs", response_model=JobListResponse, responses=problems(422),
            summary="Jobs, newest first, one page at a time (limit/offset; `page.next` links the next)")
async def list_jobs(request: Request, limit: Limit = PAGE_DEFAULT, offset: Offset = 0):
    rows, total = await state(request).jobs.page(limit=limit, offset=offset, owner=owner_filter(principal(request)))
    return {"jobs": [mappers.job_response(r) for r in rows],
            "page": page_info(request, total=total, limit=limit, offset=offset)}


@router.get("/api/jobs/kinds", response_model=JobKindsResponse, summary="The job kinds this server runs")
async def job_kinds():
    return {"kinds": [{"kind": n, "summary": op.summary, "request_schema": op.request.__name__}
                      for n, op in KINDS.items()]}


@router.get("/api/jobs/{job_id}", response_model=JobResponse, responses=problems(404, 422), summary="A job record")
async def get_job(request: Request, job_id: str = JobId):
    row = await state(request).jobs.record(job_id)
    if row is None:
        raise _not_found(job_id)
    return mappers.job_response(row)


@router.get("/api/jobs/{job_id}/result", responses={**problems(404, 409, 422),
                                                     200: {"description": "the job's result (JSON; its schema is "
                                                                          "the kind's sync response)",
                                                           "content": {"application/json": {"schema": {"type": "object"}}}}},
            summary="The result of a succeeded job")
async def get_result(request: Request, job_id: str = JobId):
    jobs = state(request).jobs
    row = await jobs.record(job_id)
    if row is None:
        raise _not_found(job_id)
    if row.status != "succeeded":
        detail = f"job is {row.status}"
        if row.status == "failed" and row.error:
            detail += f": {row.error.get('detail', '')}"
        raise ApiProblem(409, "job-not-finished" if row.status in ("queued", "running") else "no-result",
                         "No result", detail, status_of_job=row.status)
    res = await jobs.result(job_id)
    if res is None:
        raise ApiProblem(409, "no-result", "No result", "the job has no stored result")
    return FileResponse(res.path, media_type=res.media_type)


@router.post("/api/jobs/{job_id}/cancel", response_model=JobResponse, responses=problems(404, 422),
             summary="Cancel a queued or running job (idempotent: a finished job's record is returned unchanged)")
async def cancel_job(request: Request, job_id: str = JobId):
    row = await state(request).jobs.cancel_job(job_id)
    if row is None:
        raise _not_found(job_id)
    return mappers.job_response(row)


@router.delete("/api/jobs/{job_id}", status_code=204,
               responses={**problems(404, 422), 204: {"description": "the job (cancelled first if it was queued or "
                                                                     "running) is deleted with its result"}},
               summary="Delete a job and its result; a queued or running job is cancelled first. "
                       "A repeated DELETE answers 404 (the state is the same: no such job)")
async def delete_job(request: Request, job_id: str = JobId):
    if not await state(request).jobs.delete_job(job_id):
        raise _not_found(job_id)
    return Response(status_code=204)


def _sse(event: str, data) -> str:
    return f"event: {event}\ndata: {json.dumps(jsonable_encoder(data), allow_nan=False)}\n\n"


@router.get("/api/jobs/{job_id}/events", responses={**problems(404, 422),
                                                     200: {"description": "text/event-stream: `progress` events "
                                                                          "then one `status` event",
                                                           "content": {"text/event-stream": {"schema": SSE_EVENT}}}},
            summary="Server-sent events: progress, then the final status", response_class=StreamingResponse)
async def job_events(request: Request, job_id: str = JobId):
    jobs = state(request).jobs
    row = await jobs.record(job_id)
    if row is None:
        raise _not_found(job_id)

    async def stream():
        last = None
        while True:
            live = jobs.live(job_id)
            if live is None:
                final = await jobs.record(job_id)
                if final is not None:
                    yield _sse("status", mappers.job_response(final))
                return
            now = (live.status, round(live.progress, 4), live.message)
            if now != last:
                last = now
                yield _sse("progress", {"progress": live.progress, "message": live.message, "status": live.status})
            if not await jobs.changes(job_id, PING_S):
                if jobs.live(job_id) is not None:
                    yield ": ping\n\n"

    return StreamingResponse(stream(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
