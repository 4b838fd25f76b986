"""Saved dashboard workspaces (POST/GET/PUT/PATCH/DELETE /api/workspaces...) and the dataset rename
(PATCH /api/datasets/{id})."""

from __future__ import annotations

import json
from datetime import datetime
from typing import Annotated

from pydantic import Field, JsonValue, field_validator

from .common import Out, Page, Schema, integer

#: the dashboard state of one workspace, serialised as JSON, is at most this long [bytes]: pins carry
#: their curves (a few thousand points each), so this holds a few dozen of them
MAX_STATE_BYTES = 512 * 1024
MAX_PINS = 50
MAX_DATASETS = 50
MAX_PARAMETERS = 200
#: most workspaces one user keeps (each GET of the list pages through them)
MAX_WORKSPACES_PER_OWNER = 1000

Name = Field(..., min_length=1, max_length=200, description="display name, 1 … 200 characters, no control characters")


class WorkspaceState(Schema):
    """What the dashboard restores: the preset, its parameter overrides (each in the preset's own unit,
    GET /api/presets), the open view and its options, the datasets in use and the pinned results."""

    preset: str = Field(..., min_length=1, max_length=64, description="preset name (GET /api/presets)")
    parameters: dict[str, Annotated[float, Field(strict=True, allow_inf_nan=False)]] = Field(default_factory=dict, max_length=MAX_PARAMETERS,
                                         description="parameter → value [the parameter's own unit], range any "
                                                     "finite value (the analyses check the preset's bounds)")
    view: str | None = Field(None, max_length=64, description="the open view (tab name)")
    view_options: dict[str, JsonValue] = Field(default_factory=dict, max_length=200,
                                               description="view → its options (amplitudes, speeds, units, …)")
    datasets: list[str] = Field(default_factory=list, max_length=MAX_DATASETS,
                                description="ids of the datasets the workspace uses (GET /api/datasets)")
    dataset_columns: dict[str, dict[str, str]] = Field(default_factory=dict, max_length=MAX_DATASETS,
                                                       description="dataset id → role → column chosen for the "
                                                                   "overlays")
    pins: list[dict[str, JsonValue]] = Field(default_factory=list, max_length=MAX_PINS,
                                             description="pinned results as the dashboard stores them")

    @field_validator("parameters")
    @classmethod
    def _parameter_names(cls, v: dict[str, float]) -> dict[str, float]:
        for k in v:
            if not (0 < len(k) <= 64):
                raise ValueError("parameter names have 1 … 64 characters")
        return v

    @field_validator("datasets")
    @classmethod
    def _dataset_ids(cls, v: list[str]) -> list[str]:
        for d in v:
            if not (0 < len(d) <= 64):
                raise ValueError("dataset ids have 1 … 64 characters")
        return v


def state_bytes(state: WorkspaceState) -> int:
    """Length of the state as stored [bytes]; non-finite numbers (which JSON cannot carry) raise ValueError."""
    return len(json.dumps(state.model_dump(mode="json"), allow_nan=False, separators=(",", ":")).encode())


class WorkspaceRequest(Schema):
    name: str = Name
    state: WorkspaceState


class WorkspacePatch(Schema):
    """Rename a workspace and/or replace its state; omitted fields are kept."""

    name: str | None = Field(None, min_length=1, max_length=200,
                             description="new display name, 1 … 200 characters, no control characters")
    state: WorkspaceState | None = None


class WorkspaceSummary(Out):
    id: str
    name: str
    preset: str = Field(..., description="preset of the saved state")
    bytes: int = integer("stored state", "bytes", ge=0)
    created: datetime
    updated: datetime


class WorkspaceResponse(WorkspaceSummary):
    state: WorkspaceState


class WorkspaceListResponse(Out):
    workspaces: list[WorkspaceSummary] = Field(..., description="newest first, one page (see `page`)")
    page: Page


class DatasetPatch(Schema):
    """Rename a dataset (its data and the jobs that used it are untouched)."""

    name: str = Name
