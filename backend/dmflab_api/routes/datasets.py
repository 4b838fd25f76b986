"""Measured datasets: upload (multipart), metadata, columns, delete (docs/api.md, "Datasets")."""

from __future__ import annotations

import asyncio
import json
import uuid
from pathlib import Path as FsPath
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Depends, File, Form, Query, Request, Response, UploadFile
from fastapi import Path as PathParam

from .. import mappers
from ..auth import owner_filter, principal, visible
from ..datasets.readers import import_dataset, is_mdf, source_path
from ..limits import check_csv_width, check_name, check_quota
from ..problems import ApiProblem, field_error
from ..schemas.datasets import DatasetDataResponse, DatasetKind, DatasetListResponse, DatasetResponse
from ..schemas.workspaces import DatasetPatch
from ..storage.db import utcnow
from ..storage.files import read_arrays
from .common import PAGE_DEFAULT, PageLimit, PageOffset, page_info, problems, require_json, state

router = APIRouter(tags=["datasets"])

DatasetId = PathParam(..., max_length=64, description="dataset id")


async def require_multipart(request: Request) -> None:
    media = (request.headers.get("content-type") or "").split(";", 1)[0].strip().lower()
    if media != "multipart/form-data":
        raise ApiProblem(415, "unsupported-media-type", "Unsupported media type",
                         f"expected multipart/form-data, got {media or 'nothing'}",
                         errors=[{"field": "header.content-type", "rule": "must be multipart/form-data"}])


def _not_found(dataset_id: str) -> ApiProblem:
    return ApiProblem(404, "not-found", "Unknown dataset", f"no dataset {dataset_id!r}",
                      errors=[{"field": "path.dataset_id", "rule": "must name an existing dataset"}])


async def _owned_dataset(request: Request) -> None:
    """Every route of this router with a {dataset_id}: another user's dataset is answered as an unknown
    one (404, the same body), so its existence does not leak; an admin sees all (docs/security.md)."""
    ds = request.path_params.get("dataset_id")
    p = principal(request)
    if ds is None:
        return
    if p.sees_all and request.method != "PATCH":
        return
    row = await asyncio.to_thread(state(request).store.get_dataset, ds)
    # an unknown dataset is a 404 before its PATCH body is read: a bad body on another user's dataset must
    # get the same answer as on none at all
    if row is None and request.method == "PATCH":
        raise _not_found(ds)
    if row is not None and not visible(p, row.owner):
        raise _not_found(ds)


# appended before the routes below are declared: each of them gets the check
router.dependencies.append(Depends(_owned_dataset))


@router.post("/api/datasets", status_code=201, response_model=DatasetResponse,
             dependencies=[Depends(require_multipart)],
             responses={**problems(413, 415, 422, 503),
                        201: {"description": "Created; Location is the dataset's URL",
                              "headers": {"Location": {"schema": {"type": "string"}}}}},
             summary="Upload a measurement (CSV, or MDF4 with the mdf extra)")
async def upload_dataset(
    request: Request,
    response: Response,
    file: Annotated[UploadFile, File(description="CSV text or an MDF4 (.mf4) file")],
    kind: Annotated[DatasetKind, Form(description="what the data is (the diagnosis's measurement kinds, or "
                                                  "time_series)")] = "time_series",
    delimiter: Annotated[Literal[",", ";", "\t"], Form(description="CSV field delimiter")] = ",",
    decimal: Annotated[Literal[".", ","], Form(description="CSV decimal mark")] = ".",
    unit_row: Annotated[bool, Form(description="the second CSV line holds the units")] = False,
    name: Annotated[str | None, Form(max_length=200, description="display name (default: the file name)")] = None,
    channels: Annotated[str | None, Form(max_length=4000, description='JSON role → column, e.g. '
                                                                     '{"angle": "twist", "torque": "T"}')] = None,
):
    st = state(request)
    mapping = None
    if channels not in (None, ""):
        try:
            mapping = json.loads(channels)
        except ValueError:
            raise field_error("body.channels", "must be a JSON object of role → column name") from None
        if not isinstance(mapping, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in mapping.items()):
            raise field_error("body.channels", "must be a JSON object of role → column name (strings)")
    if delimiter == decimal:
        raise field_error("body.decimal", "must differ from the delimiter")
    check_name("body.name", name)
    check_name("body.file.filename", file.filename)
    limit = st.settings.max_upload_mb * 1024 * 1024
    data = await file.read(limit + 1)
    if len(data) > limit:
        raise ApiProblem(413, "body-too-large", "Upload too large", f"the limit is {st.settings.max_upload_mb} MB")
    await check_quota(st, len(data), principal(request).owner)
    if not is_mdf(file.filename, data[:8]):
        check_csv_width(data, delimiter, st.settings.max_csv_columns)
    dataset_id = uuid.uuid4().hex
    ddir = FsPath(st.settings.data_dir) / "datasets"
    ddir.mkdir(parents=True, exist_ok=True)
    out_path = ddir / f"{dataset_id}.npz"
    try:
        fut = st.analysis_pool.submit(import_dataset, data, file.filename, kind=kind, delimiter=delimiter,
                                      decimal=decimal, unit_row=unit_row, channels=mapping, out_path=str(out_path),
                                      limits={"columns": st.settings.max_csv_columns, "rows": st.settings.max_csv_rows,
                                              "cell": st.settings.max_cell_chars})
        meta = await asyncio.wait_for(asyncio.wrap_future(fut), timeout=300)
    except Exception as exc:  # noqa: BLE001 - a lost worker or a timeout is the server's problem, not the file's
        raise ApiProblem(503, "worker-lost", "Import failed", f"the import worker failed: {type(exc).__name__}",
                         headers={"Retry-After": "1"}) from None
    if isinstance(meta, (tuple, list)):
        if meta[0] == "unsupported":
            raise ApiProblem(415, "unsupported-media-type", "Unsupported file format", meta[1],
                             errors=[{"field": "body.file", "rule": meta[1]}])
        _, message, row, column = meta
        err = {"field": "body.file", "rule": message}
        if row is not None:
            err["row"] = row
        if column is not None:
            err["column"] = column
        raise ApiProblem(422, "malformed-measurement", "Malformed measurement file", message, errors=[err])
    row = await asyncio.to_thread(
        st.store.insert_dataset, id=dataset_id, name=name or file.filename or dataset_id, kind=kind,
        format=meta["format"], rows=meta["rows"], columns=meta["columns"], units=meta["units"],
        channels=meta["channels"], summary=meta["summary"], path=str(out_path),
        bytes=meta["bytes"] + len(data), created=utcnow(),  # columns and the original upload (quota)
        csv_delimiter=delimiter, csv_decimal=decimal, csv_unit_row=bool(unit_row), owner=principal(request).owner)
    response.headers["Location"] = f"/api/datasets/{dataset_id}"
    return mappers.dataset_response(row)


@router.get("/api/datasets", response_model=DatasetListResponse, responses=problems(422),
            summary="Datasets, newest first, one page at a time (limit/offset; `page.next` links the next)")
async def list_datasets(request: Request, limit: PageLimit = PAGE_DEFAULT, offset: PageOffset = 0):
    rows, total = await asyncio.to_thread(state(request).store.page, "datasets", limit=limit, offset=offset,
                                          owner=owner_filter(principal(request)))
    return {"datasets": [mappers.dataset_response(r) for r in rows],
            "page": page_info(request, total=total, limit=limit, offset=offset)}


@router.get("/api/datasets/{dataset_id}", response_model=DatasetResponse, responses=problems(404, 422),
            summary="Dataset metadata")
async def get_dataset(request: Request, dataset_id: str = DatasetId):
    row = await asyncio.to_thread(state(request).store.get_dataset, dataset_id)
    if row is None:
        raise _not_found(dataset_id)
    return mappers.dataset_response(row)


@router.patch("/api/datasets/{dataset_id}", response_model=DatasetResponse, dependencies=[Depends(require_json)],
               responses=problems(404, 415, 422),
               summary="Rename a dataset (its data, and the jobs and workspaces that name it by id, are unchanged)")
async def rename_dataset(body: DatasetPatch, request: Request, dataset_id: str = DatasetId):
    check_name("body.name", body.name)
    row = await asyncio.to_thread(state(request).store.update_dataset, dataset_id, name=body.name)
    if row is None:
        raise _not_found(dataset_id)
    return mappers.dataset_response(row)


def _load_columns(path: str, names: list[str] | None, max_rows: int):
    arrays = read_arrays(FsPath(path))
    total = int(next(iter(arrays.values())).size) if arrays else 0
    idx = None
    if total > max_rows:
        # evenly spaced rows keep the first and the last sample
        idx = np.unique(np.round(np.linspace(0, total - 1, max_rows)).astype(int))
    out = {}
    for n in (names or list(arrays)):
        a = arrays[n] if idx is None else arrays[n][idx]
        out[n] = [None if not np.isfinite(v) else float(v) for v in a.tolist()]
    return total, out


@router.get("/api/datasets/{dataset_id}/data", response_model=DatasetDataResponse, responses=problems(404, 422),
            summary="Columns of a dataset (evenly decimated to max_rows)")
async def get_dataset_data(request: Request, dataset_id: str = DatasetId,
                           columns: Annotated[str | None, Query(max_length=4000,
                                                                description="comma-separated column names "
                                                                            "(default: all)")] = None,
                           max_rows: Annotated[int, Query(ge=1, le=1_000_000,
                                                          description="most rows returned [-], range 1 … 1000000")]
                           = 10_000):
    row = await asyncio.to_thread(state(request).store.get_dataset, dataset_id)
    if row is None:
        raise _not_found(dataset_id)
    names = None
    if columns:
        names = [c.strip() for c in columns.split(",") if c.strip()]
        for n in names:
            if n not in row.columns:
                raise field_error("query.columns", f"unknown column {n!r}; columns: {', '.join(row.columns)}")
    total, out = await asyncio.to_thread(_load_columns, row.path, names, max_rows)
    n = len(next(iter(out.values()))) if out else 0
    return {"rows": n, "total_rows": total, "columns": out}


@router.delete("/api/datasets/{dataset_id}", status_code=204, responses=problems(404, 422),
               summary="Delete a dataset and its data")
async def delete_dataset(request: Request, dataset_id: str = DatasetId):
    st = state(request)
    row = await asyncio.to_thread(st.store.get_dataset, dataset_id)
    if row is None:
        raise _not_found(dataset_id)
    await asyncio.to_thread(st.store.delete_dataset, dataset_id)
    for path in (FsPath(row.path), source_path(row.path), FsPath(row.path).with_suffix(".meta.json")):
        try:
            path.unlink()
        except OSError:
            pass
    return Response(status_code=204)
