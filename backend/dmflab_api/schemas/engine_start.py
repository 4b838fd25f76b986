"""Job kind `engine-start`: engine start or stop through the DMF resonance."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, create_model, model_validator

from dmflab.analyses.engine_start import ASSUMED, MAY_BE_ZERO, PRESETS

from ..problems import field_error
from .common import Integer, Schema, integer, model_spec_of, num

Factor = Annotated[
    float,
    Field(
        ge=0.0,
        le=2.0,
        strict=True,
        allow_inf_nan=False,
        description="heat-release factor of one cylinder [-], range >= 0 and <= 2",
    ),
]

#: accepted values: the plausible range widened by this factor on both sides (exploration, not nonsense)
_WIDEN = 3.0


def _settings_fields():
    fields = {}
    for name, (default, low, high, unit, why) in ASSUMED.items():
        lo = 0.0 if name in MAY_BE_ZERO else low / _WIDEN
        hi = min(high * _WIDEN, 1.0) if name == "max_fuel" else high * _WIDEN
        fields[name] = (
            float | None,
            num(f"{why}; default {default:g}, plausible {low:g} … {high:g}", unit, None, ge=lo, le=hi),
        )
    return fields


EngineStartSettings = create_model(
    "EngineStartSettings",
    __base__=Schema,
    __doc__="Assumed values of the start/stop case; omitted ones keep their default (GET the kind's schema "
    "for the plausible ranges).",
    **_settings_fields(),
)


class EngineStartRequest(Schema):
    """Simulate an engine start (starter cranking → firing → idle) or stop (fuel cut at idle → rest) of a
    DMF with the gearbox in neutral; report the peak twist, block impacts and the resonance crossing."""

    # the presets with an engine start, stated in the schema (another preset is refused by pydantic's
    # discriminator with the allowed tags named; the validator below keeps the rule in words for callers
    # that build the model without the schema)
    model: model_spec_of(PRESETS)  # type: ignore[valid-type]
    case: Literal["start", "stop"] = Field("start", description="start or stop")
    settings: EngineStartSettings = Field(
        default_factory=EngineStartSettings,  # type: ignore[valid-type]
        description="assumed values of the load case",
    )
    misfire: Integer | None = integer("misfiring cylinder (none if omitted)", "-", None, ge=1, le=4)
    cylinder_factors: list[Factor] | None = Field(
        None, min_length=4, max_length=4, description="heat-release factor per cylinder 1–4 [-], each >= 0 and <= 2"
    )
    duration_s: float | None = num(
        "simulated time (default 2 s start, fuel cut + 2 s stop)", "s", None, ge=0.2, le=10.0
    )
    output_step_s: float = num("output step", "s", 5e-4, ge=1e-4, le=1e-2)

    @model_validator(mode="after")
    def _check(self):
        if self.model.preset not in PRESETS:
            raise field_error("body.model.preset", f"engine start is defined for {', '.join(PRESETS)}")
        return self
