"""Job kinds of the sweeps: `dynamic-stiffness` (002 §4.2), `order-track` (stepped steady states),
`run-up` (a simulated slow run-up, 003) and `observer` (001 eqs 18, engine launch)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Out, Schema, integer, num, onum

AmplitudeDeg = Annotated[float, Field(ge=0.01, le=90.0, strict=True, allow_inf_nan=False,
                                      description="twist amplitude [°], range >= 0.01 and <= 90")]
PretwistDeg = Annotated[float, Field(ge=-90.0, le=90.0, strict=True, allow_inf_nan=False,
                                     description="mean twist [°], range >= -90 and <= 90")]
FrequencyHz = Annotated[float, Field(ge=0.05, le=500.0, strict=True, allow_inf_nan=False,
                                     description="rig frequency [Hz], range >= 0.05 and <= 500")]
SpeedRpm = Annotated[float, Field(ge=10.0, le=10_000.0, strict=True, allow_inf_nan=False,
                                  description="engine speed [rpm], range >= 10 and <= 10000")]
Order = Annotated[float, Field(gt=0, le=48.0, strict=True, allow_inf_nan=False,
                               description="engine order [-], range > 0 and <= 48")]
Load = Annotated[float, Field(strict=True, allow_inf_nan=False,
                              description="value of the load parameter [its own unit], range: that parameter's")]

_SIG = r"[A-Za-z0-9_]{1,64}\.(angle|speed|acceleration|torque|twist|twist_rate|capacity|state)"
#: one signal, or the difference of two (e.g. "secondary.angle - primary.angle")
TrackSignal = Annotated[str, Field(pattern=rf"^{_SIG}( - {_SIG})?$", max_length=140,
                                   description="<node>.angle|speed|acceleration|torque, <element>.torque|twist|"
                                               "twist_rate|capacity|state, or 'a - b' of two of them")]
TorqueSignal = Annotated[str, Field(pattern=rf"^[A-Za-z0-9_]{{1,64}}\.torque$", max_length=80,
                                    description="a torque signal <name>.torque")]


# ------------------------------------------------------------------------- dynamic stiffness
class DynamicStiffnessRequest(Schema):
    """For each pretwist × amplitude, a frequency sweep of steady-state torsion-rig loops (002 §4.2,
    SAE J1085): k_dyn = |k_T|·cos ψ and the lag angle ψ (002 eqs 25–26)."""

    model: ModelSpec
    frequencies_Hz: list[FrequencyHz] = Field(..., min_length=1, max_length=400,
                                              description="rig frequencies [Hz], each >= 0.05 and <= 500, ≤ 400")
    amplitudes_deg: list[AmplitudeDeg] = Field(..., min_length=1, max_length=40,
                                               description="twist amplitudes [°], each >= 0.01 and <= 90")
    pretwists_deg: list[PretwistDeg] = Field([0.0], min_length=1, max_length=40,
                                             description="mean twists [°], each >= -90 and <= 90; "
                                                         "amplitudes × pretwists <= 40 series")
    speed_rpm: float | None = num("DMF speed during the sweep (default: the preset's)", "rpm", None, ge=0.0,
                                  le=10_000.0)
    method: Literal["auto", "harmonic-balance", "integration", "receptance"] = Field(
        "auto", description="receptance (a direct complex solve) for linear models and harmonic balance for other "
                            "smooth models (auto), or integration until the loop repeats")
    samples: Integer = integer("samples per loop", "-", 256, ge=32, le=2048)
    driven: str | None = Field(None, max_length=64, description="node to drive (default: the preset's rig side)")
    held: str | None = Field(None, max_length=64, description="node to hold (default: the preset's rig side)")

    @model_validator(mode="after")
    def _bounded(self):
        n = len(self.amplitudes_deg) * len(self.pretwists_deg)
        if n > 40:
            raise field_error("body.pretwists_deg", f"{len(self.pretwists_deg)} pretwists × {len(self.amplitudes_deg)} "
                              f"amplitudes = {n} series; at most 40")
        return self


Grid = list[list[list[float | None]]]


class AnalyticStiffnessOut(Out):
    dynamic_stiffness_Nm_per_deg: list[float | None] = Field(..., description="Re K*(iω) per frequency [N·m/°], "
                                                                                "range any finite value")
    phase_deg: list[float | None] = Field(..., description="arg K*(iω) per frequency [°], range -180 … 180")


class DynamicStiffnessResponse(Out):
    model: str = Field(..., description="preset name")
    frequencies_Hz: list[float] = Field(..., description="rig frequencies, ascending [Hz], range > 0")
    amplitudes_deg: list[float] = Field(..., description="twist amplitudes [°], range > 0")
    pretwists_deg: list[float] = Field(..., description="mean twists [°], range -90 … 90")
    speed_rpm: float = onum("DMF speed", "rpm", range=">= 0")
    driven: str
    held: str
    method: str = Field(..., description="harmonic-balance | integration | mixed | receptance")
    dynamic_stiffness_Nm_per_deg: Grid = Field(..., description="[pretwist][amplitude][frequency] k_dyn = |k_T|·cos ψ "
                                                                "[N·m/°], range any finite value; null if undefined")
    complex_stiffness_Nm_per_deg: Grid = Field(..., description="[p][a][f] |k_T| = T0/θ0 [N·m/°], range >= 0")
    storage_stiffness_Nm_per_deg: Grid = Field(..., description="[p][a][f] Re(T1/θ1) [N·m/°], range any finite value")
    lag_deg: Grid = Field(..., description="[p][a][f] lag angle ψ [°], range 0 … 90")
    phase_deg: Grid = Field(..., description="[p][a][f] arg(T1/θ1) [°], range -180 … 180")
    loop_area_J: Grid = Field(..., description="[p][a][f] loop area |∮ T_held dθ| (not the dissipation) [J], "
                                               "range >= 0")
    drive_work_J: Grid = Field(..., description="[p][a][f] drive work ∮ T_in dθ_in of the driven side per cycle [J], "
                                                "range any finite value")
    kinds: list[list[list[str]]] = Field(..., description="[p][a][f] periodic | period-2 | irregular")
    periods: Grid = Field(..., description="[p][a][f] periods integrated (0: harmonic balance) [-], range >= 0")
    analytic: AnalyticStiffnessOut | None = Field(None, description="the linear model's K*(iω) (linear models only)")


# ------------------------------------------------------------------------------ order tracks
class _TrackOptions(Schema):
    orders: list[Order] = Field([2.0], min_length=1, max_length=24, description="engine orders [-], each > 0 and <= 48")
    signals: list[TrackSignal] = Field(["secondary.speed"], min_length=1, max_length=12,
                                       description="signals to analyse (GET /api/presets/{name}/signals)")
    normalise: TorqueSignal | None = Field(None, description="torque signal whose mean divides the tracks "
                                                             "(003 §3: the brake torque); amplitudes then per N·m")


class OrderTrackRequest(_TrackOptions):
    """Stepped-speed order tracks: the periodic steady state at each speed (warm-started from the
    previous one), its orders by least squares over one forcing period. With `loads`, the tracks are
    computed once per value of the load parameter."""

    model: ModelSpec
    speeds_rpm: list[SpeedRpm] = Field(..., min_length=1, max_length=400,
                                       description="engine speeds [rpm], each >= 10 and <= 10000, ≤ 400")
    load_parameter: str | None = Field(None, max_length=64,
                                       description="preset parameter that sets the load (default: the preset's "
                                                   "first N·m parameter of group 'excitation', e.g. T_mean)")
    loads: list[Load] | None = Field(None, min_length=1, max_length=8,
                                     description="values of the load parameter [its own unit], ≤ 8; speeds × loads "
                                                 "<= 800")

    @model_validator(mode="after")
    def _bounded(self):
        n = len(self.speeds_rpm) * len(self.loads or [None])
        if n > 800:
            raise field_error("body.loads", f"{len(self.speeds_rpm)} speeds × {len(self.loads)} loads = {n} steady "
                              "states; at most 800")
        return self


class RunUpRequest(_TrackOptions):
    """A simulated run-up at a constant rate (003: 14 rpm/s), analysed in the angle domain in windows
    of `window_revs` revolutions (half a window apart), each reported at its mean speed."""

    model: ModelSpec
    from_rpm: float = num("start speed", "rpm", ge=10.0, le=10_000.0)
    to_rpm: float = num("end speed (> from_rpm)", "rpm", ge=10.0, le=10_000.0)
    rate_rpm_per_s: float = num("speed ramp; (to − from)/rate <= 600 s simulated", "rpm/s", 14.0, gt=0.0, le=10_000.0)
    window_revs: Integer = integer("revolutions per analysis window", "-", 8, ge=2, le=64)

    @model_validator(mode="after")
    def _bounded(self):
        if self.to_rpm <= self.from_rpm:
            raise field_error("body.to_rpm", "must be > from_rpm")
        dur = (self.to_rpm - self.from_rpm) / self.rate_rpm_per_s
        if dur > 600:
            raise field_error("body.rate_rpm_per_s", f"the run-up would last {dur:.0f} s simulated; at most 600 s")
        return self


class TrackOut(Out):
    signal: str
    order: float = onum("engine order", "-", range="> 0")
    load: float | None = Field(None, description="value of the load parameter [its own unit], range any finite "
                                                 "value; null without loads")
    unit: str = Field(..., description="unit of `amplitude` (SI: rad, rad/s, N·m; per N·m when normalised)")
    amplitude: list[float | None] = Field(..., description="peak order amplitude per speed [`unit`], range >= 0")
    phase_deg: list[float | None] = Field(..., description="order phase per speed [°], range -180 … 180")
    mean: list[float | None] = Field(..., description="mean of the signal per speed [the signal's SI unit], "
                                                      "range any finite value")


class SteadyByLoad(Out):
    load: float | None = Field(None, description="value of the load parameter [its own unit], range any finite value")
    kinds: list[str] = Field(..., description="per speed: periodic | period-2 | irregular | run-up")
    periods: list[float] = Field(..., description="per speed: periods integrated [-], range >= 0")
    normalisation_Nm: list[float | None] | None = Field(None, description="mean torque dividing the tracks per speed "
                                                                          "[N·m], range >= 0")


class OrderTrackResponse(Out):
    model: str = Field(..., description="preset name")
    method: str
    speeds_rpm: list[float] = Field(..., description="engine speeds [rpm], range > 0 (run-up: window mean speeds)")
    orders: list[float] = Field(..., description="engine orders [-], range > 0")
    signals: list[str]
    units: dict[str, str] = Field(..., description="signal → unit of its amplitudes")
    load_parameter: str | None = None
    loads: list[float] | None = Field(None, description="load parameter values [its own unit], range any finite value")
    tracks: list[TrackOut] = Field(..., description="one per signal × order (× load)")
    steady: list[SteadyByLoad] = Field(..., description="the steady states behind the tracks, per load")


# ---------------------------------------------------------------------------------- observer
class ObserverRequest(Schema):
    """An engine launch of the model from `from_rpm` to `to_rpm` in `duration_s`, observed by the linear
    torque observer (001 eqs 18a–d) from the primary and secondary speeds and the DMF twist; the
    estimates are compared with the simulated engine and clutch torques."""

    model: ModelSpec
    from_rpm: float = num("launch start speed", "rpm", 900.0, ge=10.0, le=10_000.0)
    to_rpm: float = num("launch end speed (> from_rpm)", "rpm", 4500.0, ge=10.0, le=10_000.0)
    duration_s: float = num("launch duration", "s", 4.0, ge=0.6, le=60.0)
    engine_torque_Nm: float = num("mean engine torque", "N·m", 150.0, ge=0.0, le=5000.0)
    second_order_Nm: float = num("2nd-order engine torque amplitude", "N·m", 120.0, ge=0.0, le=5000.0)
    c_Nm_per_deg: float | None = num("DMF stiffness the observer assumes (default: the model's secant stiffness)",
                                     "N·m/°", None, gt=0.0, le=1e5)
    max_samples: Integer = integer("samples returned per signal (the 1 ms record decimated)", "-", 4000,
                                   ge=100, le=60_001)

    @model_validator(mode="after")
    def _ordered(self):
        if self.to_rpm <= self.from_rpm:
            raise field_error("body.to_rpm", "must be > from_rpm")
        return self


class SpeedBandError(Out):
    from_rpm: float = onum("band start", "rpm", range="> 0")
    to_rpm: float = onum("band end", "rpm", range="> 0")
    rms_Nm: float = onum("RMS clutch-torque error in the band", "N·m", range=">= 0")
    relative: float = onum("RMS error / mean |clutch torque|", "-", range=">= 0")


class StiffnessAtSpeed(Out):
    speed_rpm: float = onum("band centre", "rpm", range="> 0")
    k_Nm_per_deg: float | None = onum("small-cycle stiffness of the DMF at the launch's mean twist", "N·m/°")


class ObserverResponse(Out):
    model: str = Field(..., description="preset name")
    time_s: list[float] = Field(..., description="sample times [s], range >= 0")
    speed_rpm: list[float] = Field(..., description="primary speed [rpm], range any finite value")
    true_clutch_Nm: list[float] = Field(..., description="simulated clutch torque [N·m], range any finite value")
    est_clutch_Nm: list[float] = Field(..., description="observer's clutch torque [N·m], range any finite value")
    true_engine_Nm: list[float] = Field(..., description="simulated engine torque [N·m], range any finite value")
    est_engine_Nm: list[float] = Field(..., description="observer's engine torque [N·m], range any finite value")
    rms_error_clutch_Nm: float = onum("RMS clutch-torque error after 0.5 s", "N·m", range=">= 0")
    rms_error_engine_Nm: float = onum("RMS engine-torque error after 0.5 s", "N·m", range=">= 0")
    c_Nm_per_deg: float = onum("DMF stiffness the observer assumed", "N·m/°", range="> 0")
    error_by_speed: list[SpeedBandError]
    stiffness_by_speed: list[StiffnessAtSpeed]
