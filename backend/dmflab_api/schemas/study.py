"""The `parameter-study` job: a designed set of runs over preset parameters (fractional factorial with
main effects, one-at-a-time, grid; dmflab.calibration.design), each run answered by one analysis."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Schema, integer, num

MAX_RUNS = 256

Value = Annotated[float, Field(strict=True, allow_inf_nan=False,
                               description="parameter value [the parameter's own unit], range: its accepted range")]


class Factor(Schema):
    name: str = Field(..., max_length=64, description="preset parameter (GET /api/presets/{name})")
    low: float | None = num("low level (two-level designs)", "the parameter's own unit", None)
    high: float | None = num("high level (two-level designs)", "the parameter's own unit", None)
    values: list[Value] | None = Field(None, min_length=1, max_length=64,
                                       description="levels (grid and one-at-a-time designs) [the parameter's own unit]")


class ModesResponseSpec(Schema):
    analysis: Literal["modes"]
    speed_rpm: float | None = num("speed of the operating point (default: the preset's)", "rpm", None, ge=0.0,
                                  le=10_000.0)
    n_modes: Integer = integer("lowest natural frequencies reported per run", "-", 4, ge=1, le=20)
    friction: Literal["stuck", "sliding"] = "stuck"
    f_max_Hz: float = num("highest natural frequency considered", "Hz", 1000.0, gt=0.0, le=100_000.0)


class LoopResponseSpec(Schema):
    analysis: Literal["hysteresis"]
    amplitude_deg: float = num("twist amplitude", "°", ge=0.01, le=90.0)
    frequency_Hz: float = num("rig frequency", "Hz", ge=0.05, le=200.0)
    pretwist_deg: float = num("mean twist", "°", 0.0, ge=-90.0, le=90.0)
    speed_rpm: float = num("DMF speed", "rpm", 0.0, ge=0.0, le=10_000.0)
    samples: Integer = integer("samples per loop", "-", 256, ge=16, le=4096)


class ParameterStudyRequest(Schema):
    """Runs of a design over preset parameters (the others as in `model`); per run the response's
    outputs; for two-level designs the main effects mean(y | +) − mean(y | −) (003 Table 2)."""

    model: ModelSpec
    design: Literal["fractional-factorial", "one-at-a-time", "grid"] = Field(
        "fractional-factorial", description="2^(k−p) with `generators` (full factorial without), each factor "
                                            "alone at each of its values, or the full grid of values")
    factors: list[Factor] = Field(..., min_length=1, max_length=12, description="the parameters varied")
    generators: dict[str, Annotated[str, Field(pattern=r"^[A-La-l]{1,12}$")]] = Field(
        {}, description="generated factor → word of base-factor letters A, B, … (e.g. {\"k_ds_right\": \"ABC\"})")
    response: Annotated[Union[ModesResponseSpec, LoopResponseSpec], Field(discriminator="analysis")]

    @model_validator(mode="after")
    def _levels(self):
        names = [f.name for f in self.factors]
        if len(set(names)) != len(names):
            raise field_error("body.factors", "factor names must differ")
        runs = 1
        for i, f in enumerate(self.factors):
            if self.design == "fractional-factorial":
                if f.low is None or f.high is None or f.low == f.high:
                    raise field_error(f"body.factors.{i}", "a two-level design needs different low and high")
            elif not f.values:
                raise field_error(f"body.factors.{i}.values", f"the {self.design} design needs values")
        for g in self.generators:
            if g not in names:
                raise field_error(f"body.generators.{g}", "must name one of the factors")
        if self.design == "fractional-factorial":
            runs = 2 ** (len(self.factors) - len(self.generators))
        elif self.design == "grid":
            for f in self.factors:
                runs *= len(f.values)
        else:
            runs = 1 + sum(len(f.values) for f in self.factors)
        if runs > MAX_RUNS:
            raise field_error("body.factors", f"the design has {runs} runs; at most {MAX_RUNS}")
        return self
