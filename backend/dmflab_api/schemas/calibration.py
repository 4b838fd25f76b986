"""The `calibration` job: identify preset parameters from measured datasets (dmflab.calibration.identify:
optional global search, bounded least squares, uncertainty from the Jacobian)."""

from __future__ import annotations

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Schema, integer, num


class CalibrationParameter(Schema):
    name: str = Field(..., max_length=64, description="preset parameter to identify")
    low: float = num("lower bound", "the parameter's own unit")
    high: float = num("upper bound (> low)", "the parameter's own unit")
    initial: float | None = num("start value (default: the model's value, clipped into the bounds)",
                                "the parameter's own unit", None)


class CalibrationTarget(Schema):
    """A measured torsion-rig loop (columns twist|angle and torque, one or more periods) or a dynamic
    stiffness table (columns frequency, k_dyn|stiffness, lag|phase; amplitude and pretwist columns or
    the fields here)."""

    dataset: str = Field(..., pattern=r"^[0-9a-f]{1,64}$", description="id of an uploaded dataset")
    frequency_Hz: float = num("rig frequency of a loop", "Hz", 0.5, ge=0.05, le=200.0)
    speed_rpm: float = num("DMF speed during the test", "rpm", 0.0, ge=0.0, le=10_000.0)
    amplitude_deg: float | None = num("amplitude of a stiffness table without an amplitude column", "°", None,
                                      ge=0.01, le=90.0)
    pretwist_deg: float = num("pretwist of a stiffness table without a pretwist column", "°", 0.0, ge=-90.0,
                              le=90.0)
    weight: float = num("relative weight of this target's residuals", "-", 1.0, gt=0.0, le=1000.0)


class CalibrationRequest(Schema):
    """Residuals: a loop's torque on its loading and unloading branches at 32 twists each, divided by
    the measured torque range; a stiffness table's relative k_dyn and lag errors (002 eq 27)."""

    model: ModelSpec
    parameters: list[CalibrationParameter] = Field(..., min_length=1, max_length=6)
    targets: list[CalibrationTarget] = Field(..., min_length=1, max_length=8)
    max_iterations: Integer = integer("least-squares evaluations at most (each runs every target once)", "-", 30,
                                      ge=1, le=500)
    global_search: bool = Field(False, description="a differential-evolution search over the bounds first "
                                                   "(10·n members per generation, max_iterations generations)")
    seed: Integer = integer("seed of the global search", "-", 0, ge=0, le=2**31 - 1)

    @model_validator(mode="after")
    def _bounds(self):
        names = [p.name for p in self.parameters]
        if len(set(names)) != len(names):
            raise field_error("body.parameters", "parameter names must differ")
        for i, p in enumerate(self.parameters):
            if not p.high > p.low:
                raise field_error(f"body.parameters.{i}.high", "must be > low")
            if p.initial is not None and not p.low <= p.initial <= p.high:
                raise field_error(f"body.parameters.{i}.initial", "must lie within low … high")
        return self
