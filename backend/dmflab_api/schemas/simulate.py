"""POST /api/simulate (bounded) and the `simulate` job (longer runs)."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Out, Schema, SignalName, integer, num, onum


class SimulateRequest(Schema):
    """Time simulation of a preset from its rest state."""

    MAX_DURATION_S: ClassVar[float] = 5.0
    MAX_SAMPLES: ClassVar[int] = 20_000
    MAX_VALUES: ClassVar[int] = 1_000_000

    model: ModelSpec
    duration_s: float = num("simulated time", "s", ge=1e-4, le=5.0)
    output_step_s: float | None = num("output sampling step (default duration_s/1000); at most 20 000 samples",
                                      "s", None, gt=1e-7, le=5.0)
    signals: list[SignalName] | None = Field(None, min_length=1, max_length=50,
                                             description="signals to return (default: the preset's main signals)")
    method: Literal["auto", "dopri5", "rodas4"] = Field("auto", description="integrator")
    rtol: float = num("relative tolerance of the adaptive integrator", "-", 1e-6, ge=1e-10, le=1e-2)

    @model_validator(mode="after")
    def _bounded(self):
        step = self.output_step_s if self.output_step_s is not None else self.duration_s / 1000
        if self.duration_s > self.MAX_DURATION_S:
            raise field_error("body.duration_s", f"must be <= {self.MAX_DURATION_S:g} [s]")
        n = math.floor(self.duration_s / step + 1e-9) + 1
        if n > self.MAX_SAMPLES:
            raise field_error("body.output_step_s", f"gives {n} output samples; at most {self.MAX_SAMPLES} "
                              f"(duration_s/output_step_s + 1){'; longer runs: POST /api/jobs/simulate' if self.MAX_SAMPLES < 500_000 else ''}")
        if self.signals is not None and n * len(self.signals) > self.MAX_VALUES:
            raise field_error("body.signals", f"{len(self.signals)} signals × {n} samples exceed {self.MAX_VALUES} values")
        return self

    @property
    def samples(self) -> int:
        step = self.output_step_s if self.output_step_s is not None else self.duration_s / 1000
        return math.floor(self.duration_s / step + 1e-9) + 1


class SimulateJobRequest(SimulateRequest):
    """The `simulate` job: as POST /api/simulate with longer runs (≤ 600 s, ≤ 500 000 samples, ≤ 5e6 values)."""

    MAX_DURATION_S: ClassVar[float] = 600.0
    MAX_SAMPLES: ClassVar[int] = 500_000
    MAX_VALUES: ClassVar[int] = 5_000_000

    duration_s: float = num("simulated time", "s", ge=1e-4, le=600.0)
    output_step_s: float | None = num("output sampling step (default duration_s/1000); at most 500 000 samples",
                                      "s", None, gt=1e-7, le=600.0)


class SimulationStats(Out):
    method: str = Field(..., description="integrator used: dopri5 | rodas4")
    steps: int = integer("accepted integration steps", "-", ge=0)
    rejected: int = integer("rejected integration steps", "-", ge=0)
    impacts: int = integer("located events: rigid-contact impacts (and, where the core reports them, "
                           "stick/slip changes)", "-", ge=0)
    wall_time_s: float = onum("integration wall time", "s", range=">= 0")


class SimulateResponse(Out):
    model: str = Field(..., description="preset name")
    time_s: list[float] = Field(..., description="sample times [s], range >= 0 (t_start 0)")
    signals: dict[str, list[float]] = Field(..., description="signal name → samples [the signal's unit in `units`], range any finite value")
    units: dict[str, str] = Field(..., description="signal name → unit (SI: rad, rad/s, rad/s², N·m)")
    stats: SimulationStats
    parameters: dict[str, float] = Field(..., description="parameter values used [each in its own unit, see GET "
                                                          "/api/presets], range any finite value")
