"""The `parameter-study` job: a designed set of runs over preset parameters (fractional factorial with
main effects, one-at-a-time, grid; dmflab.calibration.design), each run answered by one analysis; or
003's Table 2 study on `driveline-4cyl` (dmflab.calibration.driveline.factorial_mode_study)."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Schema, integer, num

MAX_RUNS = 256
#: the preset 003's Table 2 design is defined on
TABLE_2_PRESET = "driveline-4cyl"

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
    design: Literal["fractional-factorial", "one-at-a-time", "grid", "table-2"] = Field(
        "fractional-factorial", description="2^(k−p) with `generators` (full factorial without), each factor "
                                            "alone at each of its values, the full grid of values, or 003 "
                                            "Table 2 (2^(4−1) on driveline-4cyl, its own factors)")
    factors: list[Factor] = Field([], max_length=12, description="the parameters varied (at least one; none "
                                                                 "for table-2)")
    static_load_Nm: float = num("table-2: static load (sets the throttle)", "N·m", 100.0, ge=0.0, le=5000.0)
    generators: dict[str, Annotated[str, Field(pattern=r"^[A-La-l]{1,12}$")]] = Field(
        {}, description="generated factor → word of base-factor letters A, B, … (e.g. {\"k_ds_right\": \"ABC\"})")
    response: Annotated[Union[ModesResponseSpec, LoopResponseSpec], Field(discriminator="analysis")]

    @model_validator(mode="after")
    def _levels(self):
        if self.design == "table-2":
            return self._table_2()
        if not self.factors:
            raise field_error("body.factors", "name at least one factor")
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

    def _table_2(self):
        if self.model.preset != TABLE_2_PRESET:
            raise field_error("body.model.preset", f"003 Table 2 is defined on {TABLE_2_PRESET!r}")
        if self.factors:
            raise field_error("body.factors", "the table-2 design has its own factors (003 Table 2): leave empty")
        if self.generators:
            raise field_error("body.generators", "the table-2 design has its own generator (D = ABC)")
        if self.response.analysis != "modes":
            raise field_error("body.response.analysis", "the table-2 design answers with modes")
        sp = self.response.speed_rpm
        if sp is not None and not 600.0 <= sp <= 4500.0:
            raise field_error("body.response.speed_rpm", "must be >= 600 and <= 4500 for table-2")
        return self
