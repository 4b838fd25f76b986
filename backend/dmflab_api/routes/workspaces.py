"""Saved dashboard workspaces: create, list (paged), read, replace, rename, delete — each user sees
only their own (another user's workspace is answered as an unknown one, 404), like datasets and jobs."""

from __future__ import annotations

import asyncio
import uuid

from fastapi import APIRouter, Depends, Request, Response
from fastapi import Path as PathParam

from ..auth import owner_filter, principal, visible
from ..limits import check_name
from ..problems import ApiProblem, field_error
from ..schemas.workspaces import (
    MAX_STATE_BYTES,
    MAX_WORKSPACES_PER_OWNER,
    WorkspaceListResponse,
    WorkspacePatch,
    WorkspaceRequest,
    WorkspaceResponse,
    WorkspaceState,
    state_bytes,
)
from ..storage.db import utcnow
from .common import PAGE_DEFAULT, PageLimit, PageOffset, page_info, problems, require_json, state

router = APIRouter(tags=["workspaces"])

WorkspaceId = PathParam(..., max_length=64, description="workspace id")


def _not_found(workspace_id: str) -> ApiProblem:
    return ApiProblem(404, "not-found", "Unknown workspace", f"no workspace {workspace_id!r}",
                      errors=[{"field": "path.workspace_id", "rule": "must name an existing workspace"}])


async def _owned(request: Request) -> None:
    """Another user's workspace is answered as an unknown one (404, the same body), so its existence
    does not leak; an admin (or a server without authentication) sees all (docs/security.md)."""
    wid = request.path_params.get("workspace_id")
    if wid is None:
        return
    p = principal(request)
    row = await asyncio.to_thread(state(request).store.get_workspace, wid)
    # unknown: 404 before a PUT/PATCH body is read, so a bad body on another user's workspace gets the
    # same answer as on none at all
    if row is None or not visible(p, row.owner):
        raise _not_found(wid)


router.dependencies.append(Depends(_owned))


def _size(ws_state: WorkspaceState) -> int:
    try:
        n = state_bytes(ws_state)
    except ValueError:
        raise field_error("body.state", "numbers must be finite") from None
    if n > MAX_STATE_BYTES:
        raise ApiProblem(413, "body-too-large", "Workspace too large",
                         f"the workspace's state is {n} bytes as JSON; at most {MAX_STATE_BYTES} are kept "
                         "(unpin some results)", errors=[{"field": "body.state", "rule": f"at most {MAX_STATE_BYTES} bytes"}])
    return n


def _summary(row) -> dict:
    return {"id": row.id, "name": row.name, "preset": (row.state or {}).get("preset", ""), "bytes": row.bytes,
            "created": row.created, "updated": row.updated}


def _response(row) -> dict:
    return {**_summary(row), "state": row.state}


@router.post("/api/workspaces", status_code=201, response_model=WorkspaceResponse,
             dependencies=[Depends(require_json)],
             responses={**problems(413, 415, 422),
                        201: {"description": "Created; Location is the workspace's URL",
                              "headers": {"Location": {"schema": {"type": "string"}}}}},
             summary="Save a workspace (preset, parameters, view options, datasets, pins)")
async def create_workspace(body: WorkspaceRequest, request: Request, response: Response):
    st = state(request)
    check_name("body.name", body.name)
    n = _size(body.state)
    owner = principal(request).owner
    _, total = await asyncio.to_thread(st.store.page, "workspaces", limit=1, offset=0, owner=owner)
    if total >= MAX_WORKSPACES_PER_OWNER:
        raise ApiProblem(413, "quota-exceeded", "Too many workspaces",
                         f"{total} workspaces are saved; at most {MAX_WORKSPACES_PER_OWNER} are kept: delete some first",
                         errors=[{"field": "body", "rule": f"at most {MAX_WORKSPACES_PER_OWNER} workspaces"}])
    now = utcnow()
    row = await asyncio.to_thread(st.store.insert_workspace, id=uuid.uuid4().hex, name=body.name,
                                  state=body.state.model_dump(mode="json"), bytes=n, created=now, updated=now,
                                  owner=owner)
    response.headers["Location"] = f"/api/workspaces/{row.id}"
    return _response(row)


@router.get("/api/workspaces", response_model=WorkspaceListResponse, responses=problems(422),
            summary="Workspaces, newest first, one page at a time (limit/offset; `page.next` links the next)")
async def list_workspaces(request: Request, limit: PageLimit = PAGE_DEFAULT, offset: PageOffset = 0):
    rows, total = await asyncio.to_thread(state(request).store.page, "workspaces", limit=limit, offset=offset,
                                          owner=owner_filter(principal(request)))
    return {"workspaces": [_summary(r) for r in rows],
            "page": page_info(request, total=total, limit=limit, offset=offset)}


@router.get("/api/workspaces/{workspace_id}", response_model=WorkspaceResponse, responses=problems(404, 422),
            summary="A workspace with its state")
async def get_workspace(request: Request, workspace_id: str = WorkspaceId):
    row = await asyncio.to_thread(state(request).store.get_workspace, workspace_id)
    if row is None:
        raise _not_found(workspace_id)
    return _response(row)


@router.put("/api/workspaces/{workspace_id}", response_model=WorkspaceResponse, dependencies=[Depends(require_json)],
            responses=problems(404, 413, 415, 422), summary="Replace a workspace's name and state (save over it)")
async def replace_workspace(body: WorkspaceRequest, request: Request, workspace_id: str = WorkspaceId):
    check_name("body.name", body.name)
    n = _size(body.state)
    row = await asyncio.to_thread(state(request).store.update_workspace, workspace_id, name=body.name,
                                  state=body.state.model_dump(mode="json"), bytes=n, updated=utcnow())
    if row is None:
        raise _not_found(workspace_id)
    return _response(row)


@router.patch("/api/workspaces/{workspace_id}", response_model=WorkspaceResponse,
              dependencies=[Depends(require_json)], responses=problems(404, 413, 415, 422),
              summary="Rename a workspace and/or replace its state (omitted fields are kept)")
async def patch_workspace(body: WorkspacePatch, request: Request, workspace_id: str = WorkspaceId):
    fields: dict = {}
    if body.name is not None:
        check_name("body.name", body.name)
        fields["name"] = body.name
    if body.state is not None:
        fields["bytes"] = _size(body.state)
        fields["state"] = body.state.model_dump(mode="json")
    fields["updated"] = utcnow()
    row = await asyncio.to_thread(state(request).store.update_workspace, workspace_id, **fields)
    if row is None:
        raise _not_found(workspace_id)
    return _response(row)


@router.delete("/api/workspaces/{workspace_id}", status_code=204, responses=problems(404, 422),
               summary="Delete a workspace (its datasets and jobs are kept). A repeated DELETE answers 404")
async def delete_workspace(request: Request, workspace_id: str = WorkspaceId):
    if not await asyncio.to_thread(state(request).store.delete_workspace, workspace_id):
        raise _not_found(workspace_id)
    return Response(status_code=204)
