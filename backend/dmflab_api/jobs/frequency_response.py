"""Job kind `frequency-response`: nonlinear frequency response by harmonic-balance continuation.

POST /api/jobs/frequency-response with a model, a signal and a frequency range (or a preset parameter
and its range) runs dmflab.analyses.frequency_response.frequency_response in a worker with progress
(points done / max_points) and cancel; the result is frequency_response_json — the same JSON the
`dmflab frequency-response --json` command prints.
"""

from __future__ import annotations

import dataclasses
from typing import Annotated

from pydantic import Field, model_validator

from dmflab.models.presets import get_preset

from ..problems import field_error
from ..schemas.common import Integer, ModelSpec, Schema, integer, num
from .kinds import register_kind

RPM = 3.141592653589793 / 30

_SIG = r"[A-Za-z0-9_]{1,64}\.(angle|speed|acceleration|torque|twist|twist_rate|capacity|state)"
Signal = Annotated[
    str,
    Field(
        pattern=rf"^{_SIG}$",
        max_length=80,
        description="<node>.angle|speed|acceleration|torque or <element>.torque|twist|"
        "twist_rate|capacity|state: its first-harmonic amplitude is reported [SI]",
    ),
]


class FrequencyResponseRequest(Schema):
    """Periodic responses of a smooth model by harmonic balance: continued through folds by
    pseudo-arclength (continuation = true) or a plain up-sweep, each point's stability by Hill's method.
    Without `parameter` the excitation frequency runs from_Hz → to_Hz (an order-excited model: its
    speed, at frequency = order × speed); with `parameter` that preset parameter runs from_value →
    to_value at frequency_Hz (or speed_rpm for an order-excited model)."""

    model: ModelSpec
    signal: Signal
    from_Hz: float | None = num(
        "start of the frequency range (below to_Hz; required without parameter)", "Hz", None, gt=0.0, le=10_000.0
    )
    to_Hz: float | None = num("end of the frequency range", "Hz", None, gt=0.0, le=10_000.0)
    continuation: bool = Field(True, description="pseudo-arclength continuation through folds (false: a plain sweep)")
    parameter: str | None = Field(
        None,
        max_length=64,
        description="preset parameter to continue in instead of the frequency (one of the preset's parameter names)",
    )
    from_value: float | None = num(
        "start of the parameter range (below to_value, within the parameter's rule)", "the parameter's unit", None
    )
    to_value: float | None = num("end of the parameter range", "the parameter's unit", None)
    frequency_Hz: float | None = num(
        "excitation frequency for a parameter continuation (default: the model's)", "Hz", None, gt=0.0, le=10_000.0
    )
    speed_rpm: float | None = num(
        "mean speed of the model (order-excited models: the operating point)", "rpm", None, ge=0.0, le=10_000.0
    )
    n_harmonics: Integer = integer("harmonics retained", "-", 5, ge=1, le=15)
    max_points: Integer = integer("most points of a continued branch", "-", 200, ge=2, le=1000)
    points: Integer = integer("points of a plain sweep", "-", 101, ge=2, le=1000)
    period_two: bool = Field(
        False,
        description="with continuation: at every period doubling on the branch also "
        "follow the period-2 branch born there (a branch with period 2, "
        "label 'period 2'; its amplitude is the ω/2 component)",
    )

    @model_validator(mode="after")
    def _check(self):
        if self.period_two and not self.continuation:
            raise field_error("body.period_two", "needs continuation = true (a sweep does not locate period doublings)")
        if self.parameter is None:
            if self.from_Hz is None or self.to_Hz is None:
                raise field_error("body.from_Hz", "a frequency response needs from_Hz and to_Hz [Hz]")
            if not self.from_Hz < self.to_Hz:
                raise field_error("body.from_Hz", "must be below to_Hz")
            for f in ("from_value", "to_value", "frequency_Hz"):
                if getattr(self, f) is not None:
                    raise field_error(f"body.{f}", "is used only with parameter")
        else:
            preset = get_preset(self.model.preset)
            if self.parameter not in preset.names:
                raise field_error(
                    "body.parameter", f"unknown parameter of {preset.name}; choose one of {', '.join(preset.names)}"
                )
            if self.from_value is None or self.to_value is None:
                raise field_error("body.from_value", "a parameter continuation needs from_value and to_value")
            if not self.from_value < self.to_value:
                raise field_error("body.from_value", "must be below to_value")
            spec = preset.parameter(self.parameter)
            for f in ("from_value", "to_value"):
                try:
                    spec.check(getattr(self, f))
                except ValueError as exc:
                    raise field_error(f"body.{f}", getattr(exc, "rule", str(exc))) from None
        return self


def run_frequency_response(req: FrequencyResponseRequest, progress=None, cancel=None) -> dict:
    from dmflab.analyses.frequency_response import frequency_response, frequency_response_json, is_order_excited

    from ..mappers import model_from_spec

    preset, values, model = model_from_spec(req.model)
    overrides = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}

    def with_speed(m):
        return dataclasses.replace(m, speed=req.speed_rpm * RPM) if req.speed_rpm is not None else m

    kw = dict(
        signal=req.signal,
        continuation=req.continuation,
        n_harmonics=req.n_harmonics,
        max_points=req.max_points,
        n_sweep=req.points,
        period_two=req.period_two,
        progress=progress,
        cancel=cancel,
    )
    if req.parameter is None:
        if req.speed_rpm is not None and is_order_excited(model):
            raise field_error(
                "body.speed_rpm",
                "an order-excited model's frequency response is a sweep in speed "
                "(frequency = order × speed): give speed_rpm only with parameter",
            )
        res = frequency_response(with_speed(model), from_hz=req.from_Hz, to_hz=req.to_Hz, **kw)
    else:

        def model_for(value):
            return with_speed(preset.build({**overrides, req.parameter: value}))

        res = frequency_response(
            model_for(req.from_value),
            parameter=req.parameter,
            value_range=(req.from_value, req.to_value),
            model_for=model_for,
            frequency_hz=req.frequency_Hz,
            speed_rpm=req.speed_rpm,
            **kw,
        )
        res = dataclasses.replace(res, unit=preset.parameter(req.parameter).unit)
    out = frequency_response_json(res)
    out["model"] = preset.name
    out["parameters"] = values
    return out


register_kind(
    "frequency-response",
    FrequencyResponseRequest,
    run_frequency_response,
    "nonlinear frequency response of a smooth model: harmonic balance continued through folds, "
    "Hill stability (≤ 1000 points)",
)
