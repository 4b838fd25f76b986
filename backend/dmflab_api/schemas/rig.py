"""POST /api/rig/back-calculation: the rig of 000 (Fig 4) back-calculated from the torque-meter torque
and the primary speed, measured (given here) or simulated on the model (000 eqs 2–8)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from dmflab.models.presets import PRESETS

from ..problems import field_error
from .common import Integer, Out, Schema, integer, model_spec_of, num, onum

MAX_SAMPLES = 20_000
#: the rig's parameters of 000 (Fig 4, eqs 5–8); a preset with all of them is a rig preset
RIG_PARAMETER_NAMES = ("j_tm", "k_fw1", "k_tm", "j_prop", "k_prop")
RIG_PRESETS = tuple(n for n, p in PRESETS.items() if set(RIG_PARAMETER_NAMES) <= {q.name for q in p.parameters})


class RigMeasurement(Schema):
    """Uniform samples covering whole revolutions of the primary at its mean speed."""

    time_s: list[Annotated[float, Field(ge=0.0, le=1e6, strict=True, allow_inf_nan=False)]] = Field(
        ...,
        min_length=18,
        max_length=MAX_SAMPLES,
        description=f"sample times [s], range each >= 0 and <= 1e6; uniform, increasing, 18 … {MAX_SAMPLES} samples",
    )
    torque_meter_Nm: list[Annotated[float, Field(ge=-1e7, le=1e7, strict=True, allow_inf_nan=False)]] = Field(
        ...,
        min_length=18,
        max_length=MAX_SAMPLES,
        description="torque-meter torque [N·m], range each >= -1e7 and <= 1e7 (positive when it drives the DMF side)",
    )
    primary_speed_rpm: list[Annotated[float, Field(gt=0.0, le=20_000.0, strict=True, allow_inf_nan=False)]] = Field(
        ...,
        min_length=18,
        max_length=MAX_SAMPLES,
        description="primary flywheel speed [rpm], range each > 0 and <= 20000",
    )

    @model_validator(mode="after")
    def _consistent(self):
        n = len(self.time_s)
        for name in ("torque_meter_Nm", "primary_speed_rpm"):
            if len(getattr(self, name)) != n:
                raise field_error(f"body.measurement.{name}", f"must have as many samples as time_s ({n})")
        t = self.time_s
        dt = [b - a for a, b in zip(t, t[1:])]
        if min(dt) <= 0:
            raise field_error("body.measurement.time_s", "must be strictly increasing")
        mean = (t[-1] - t[0]) / (n - 1)
        if max(abs(d - mean) for d in dt) > 1e-6 * max(mean, 1e-300) + 1e-12:
            raise field_error("body.measurement.time_s", "must be uniformly sampled")
        return self


class BackCalculationRequest(Schema):
    """The rig's parameters (j_tm, k_fw1, k_tm, j_prop, k_prop) come from the model, which must be a
    rig preset (heavy-duty-rig). Without `measurement`, the model's periodic steady state at
    `speed_rpm` is simulated and back-calculated (a round trip: the result should match the
    simulated rig)."""

    # only rig presets, stated in the schema (the mapper's check stays for callers without the schema)
    model: model_spec_of(RIG_PRESETS)  # type: ignore[valid-type]
    speed_rpm: float | None = num(
        "primary speed of the simulated steady state (default: the preset's); ignored with a measurement",
        "rpm",
        None,
        ge=10.0,
        le=10_000.0,
    )
    measurement: RigMeasurement | None = Field(None, description="measured steady state (default: simulate it)")
    harmonics: Integer = integer("orders kept in the Fourier series (000 eq 2)", "-", 8, ge=1, le=64)

    @model_validator(mode="after")
    def _enough_samples(self):
        if self.measurement is not None and len(self.measurement.time_s) < 4 * self.harmonics + 2:
            raise field_error(
                "body.measurement.time_s",
                f"needs at least {4 * self.harmonics + 2} samples for {self.harmonics} harmonics",
            )
        return self


class BackCalculationResponse(Out):
    model: str = Field(..., description="preset name")
    source: str = Field(..., description="measured | simulated")
    mean_speed_rpm: float = onum("mean primary speed", "rpm", range="> 0")
    harmonics: int = integer("orders kept", "-", ge=1)
    time_s: list[float] = Field(..., description="sample times [s], range >= 0")
    phi_fw1_deg: list[float] = Field(..., description="primary flywheel angle deviation [°], range any finite value")
    phi_tm_deg: list[float] = Field(
        ..., description="torque-meter flange angle deviation (000 eq 5) [°], range any finite value"
    )
    phi_prop_deg: list[float] = Field(
        ..., description="propeller-shaft angle deviation (000 eq 6) [°], range any finite value"
    )
    phi_joint_deg: list[float] = Field(..., description="joint angle deviation (000 eq 7) [°], range any finite value")
    tau_prop_Nm: list[float] = Field(..., description="propeller-shaft torque (000 eq 8) [N·m], range any finite value")
    tau_tm_Nm: list[float] = Field(
        ..., description="torque-meter torque as its Fourier series [N·m], range any finite value"
    )
