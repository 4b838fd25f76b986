"""The `diagnose` job: the discrepancy workflow (docs/diagnosis.md) on a measured dataset."""

from __future__ import annotations

from typing import Literal

from pydantic import ConfigDict, Field, model_validator

from dmflab.diagnosis import VOCABULARY

from ..problems import field_error
from .common import Integer, ModelSpec, Out, Schema, integer

Effect = Literal[tuple(VOCABULARY)]  # type: ignore[valid-type]


class DiagnoseRequest(Schema):
    """Find where the model disagrees with the measurement, name the missing effect, add it and show
    the gap before and after. The measurement is an uploaded dataset (`dataset`, POST /api/datasets)
    or CSV text (`csv`) in one of the formats of docs/diagnosis.md: torsion-rig tests
    (test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm), a dynamic
    stiffness table (frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg) or order tracks
    (load,signal,order,speed_rpm,amplitude). Exactly one of `dataset` and `csv` is given (a string; null
    counts as not given)."""

    # "exactly one of dataset and csv" in JSON Schema: each branch holds when its field is present as a
    # string, and oneOf requires exactly one branch (null is "not given", as the validator reads it)
    model_config = ConfigDict(
        json_schema_extra={
            "oneOf": [
                {"required": ["dataset"], "properties": {"dataset": {"type": "string"}}},
                {"required": ["csv"], "properties": {"csv": {"type": "string"}}},
            ]
        }
    )

    model: ModelSpec | None = Field(
        None,
        description="preset the order tracks are compared with (its name is "
        "used; rig tests and stiffness tables are fitted with the "
        "workflow's own spring + effects model)",
    )
    dataset: str | None = Field(None, pattern=r"^[0-9a-f]{1,64}$", description="id of an uploaded dataset")
    csv: str | None = Field(None, min_length=10, max_length=1_500_000, description="the measurement as CSV text")
    kind: Literal["torsion_rig", "dynamic_stiffness", "order_tracks"] | None = Field(
        None, description="measurement type (default: from the header)"
    )
    baseline: list[Effect] = Field(
        [], max_length=8, description="effects the model already has (default: a linear spring only)"
    )
    candidates: list[Effect] | None = Field(
        None,
        min_length=1,
        max_length=len(VOCABULARY),
        description="effects to consider (default: the whole vocabulary)",
    )
    max_steps: Integer = integer("effects named one after another at most", "-", 2, ge=1, le=4)
    folds: Integer = integer("cross-validation folds", "-", 4, ge=2, le=10)
    bins: Integer = integer("phase bins per loop (a multiple of 4)", "-", 64, ge=16, le=256, multiple_of=4)
    seed: Integer = integer("random seed of the folds and the global search", "-", 0, ge=0, le=2**31 - 1)

    @model_validator(mode="after")
    def _one_source(self):
        if (self.dataset is None) == (self.csv is None):
            raise field_error("body.dataset", "give exactly one of dataset and csv")
        if self.bins % 4:
            raise field_error("body.bins", "must be a multiple of 4")
        return self


class EffectParameterInfo(Out):
    name: str = Field(..., description="parameter name (the report's key is <effect>.<name>)")
    unit: str = Field(..., description="engineering unit of the fitted value")
    description: str


class EffectInfo(Out):
    name: str = Field(..., description="vocabulary name, as `baseline` and `candidates` take it")
    title: str
    description: str
    source: str = Field(..., description="paper and equation")
    signature: str = Field(..., description="where and how the effect shows in the measurement")
    requires: list[str] = Field(..., description="effects it builds on (added with it when missing)")
    parameters: list[EffectParameterInfo]


class DiagnosisVocabularyResponse(Out):
    effects: list[EffectInfo] = Field(..., description="every effect the diagnosis can name or take as baseline")
    kinds: list[str] = Field(..., description="measurement kinds of the diagnosis (the dataset kinds it reads)")
    order_track_presets: list[str] = Field(
        ...,
        description="presets order tracks can be diagnosed against (`model.preset`; they have a throttle parameter)",
    )
    default_order_track_preset: str | None
