"""Measured datasets (POST/GET/DELETE /api/datasets...)."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import Field, model_serializer

from .common import Out, Page, integer

#: the core's measurement kinds (dmflab.diagnosis: torsion_rig, dynamic_stiffness, order_tracks) plus
#: time_series; the hyphenated names of earlier servers are refused at upload (422 naming these) and
#: mapped on read for datasets stored before (readers.LEGACY_KINDS)
DatasetKind = Literal["torsion_rig", "dynamic_stiffness", "order_tracks", "time_series"]


class ColumnSummary(Out):
    min: float | None = Field(None, description="smallest value [the column's unit], range any finite value")
    max: float | None = Field(None, description="largest value [the column's unit], range any finite value")
    mean: float | None = Field(None, description="mean [the column's unit], range any finite value")
    labels: list[str] | None = Field(
        None, description="a text column's labels in the order of its codes 0, 1, … (at most 1000) [-]"
    )

    @model_serializer(mode="wrap")
    def _labels_only_for_text_columns(self, handler):
        # a numeric column has no labels: left out rather than null, as before the field existed
        out = handler(self)
        if out.get("labels") is None:
            out.pop("labels", None)
        return out


class DatasetResponse(Out):
    id: str
    name: str
    kind: DatasetKind
    format: Literal["csv", "mdf4"]
    rows: int = integer("data rows", "-", ge=0)
    columns: list[str]
    units: dict[str, str] = Field(..., description="column → unit ('' when the file gives none)")
    channels: dict[str, str] = Field(..., description="role (angle, torque, speed, time) → column")
    delimiter: Literal[",", ";", "\t"] = Field(
        ..., description="CSV field delimiter of the upload (kept for the analyses that re-read the original file)"
    )
    decimal: Literal[".", ","] = Field(..., description="CSV decimal mark of the upload")
    unit_row: bool = Field(..., description="the upload's second line holds the units")
    created: datetime
    summary: dict[str, ColumnSummary] = Field(..., description="column → min/max/mean")


class DatasetListResponse(Out):
    datasets: list[DatasetResponse] = Field(..., description="newest first, one page (see `page`)")
    page: Page


class DatasetDataResponse(Out):
    rows: int = integer("rows returned", "-", ge=0)
    total_rows: int = integer("rows in the dataset", "-", ge=0)
    columns: dict[str, list[float | None]] = Field(
        ...,
        description="column → values [the column's unit, see the dataset's "
        "units], range any finite value; null: empty cell",
    )
