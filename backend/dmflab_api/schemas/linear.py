"""POST /api/modes and POST /api/campbell: linearised modes of a preset and their Campbell diagram."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Out, Schema, integer, num, onum

Friction = Literal["stuck", "sliding", "equivalent"]
Stiffness = Literal["tangent", "secant"]
AmplitudeSource = Literal["given", "steady-state"]
AmplitudeMeasure = Literal["half-range", "first-harmonic"]

SpeedRpm = Annotated[
    float,
    Field(
        ge=0, le=10_000.0, strict=True, allow_inf_nan=False, description="engine speed [rpm], range >= 0 and <= 10000"
    ),
]
Order = Annotated[
    float, Field(gt=0, le=48.0, strict=True, allow_inf_nan=False, description="engine order [-], range > 0 and <= 48")
]
AmplitudeDeg = Annotated[
    float,
    Field(
        gt=0,
        le=180.0,
        strict=True,
        allow_inf_nan=False,
        description="twist amplitude across the element [°], range > 0 and <= 180",
    ),
]


class _LinearOptions(Schema):
    friction: Friction = Field(
        "stuck",
        description="friction contacts held stuck (their stiffness acts), "
        "sliding (only their viscous part acts), or equivalent: every "
        "friction and clearance element replaced by its describing "
        "function at the twist amplitude amplitude_deg / amplitudes_deg "
        "(friction as the equivalent damper 4F/(π·ω·A) at each mode's "
        "own frequency, plus presliding stiffness for Jenkins/LuGre; "
        "backlash, contacts, end stops, staged springs as their "
        "first-harmonic stiffness about the operating twist)",
    )
    stiffness: Stiffness = Field(
        "tangent",
        description="spring stiffness at the operating point: tangent (local slope) or secant (force/deflection)",
    )
    amplitude_deg: float | None = num(
        "friction='equivalent': twist amplitude across every friction and clearance "
        "element not named in amplitudes_deg",
        "°",
        None,
        gt=0.0,
        le=180.0,
    )
    amplitudes_deg: dict[str, AmplitudeDeg] | None = Field(
        None,
        max_length=200,
        description="friction='equivalent': twist amplitude per element name [°], range > 0 "
        "and <= 180 (overrides amplitude_deg for that element)",
    )
    amplitude_source: AmplitudeSource = Field(
        "given",
        description="friction='equivalent': where each element's twist amplitude comes from — given "
        "(amplitude_deg / amplitudes_deg) or steady-state: the element's own twist in the "
        "periodic steady state of the operating point (the preset's excitation at speed_rpm: "
        "engine throttle or order torques, or a rig preset's drive amplitude and frequency)",
    )
    amplitude_measure: AmplitudeMeasure = Field(
        "half-range",
        description="amplitude_source='steady-state': the element's amplitude as half its "
        "peak-to-peak twist (half-range, the default: it keeps a friction element's "
        "dissipation per period and the twist extremes where contacts engage) or as "
        "its twist's largest harmonic (first-harmonic)",
    )
    f_max_Hz: float = num("highest natural frequency reported", "Hz", 300.0, gt=0.0, le=100_000.0)

    @model_validator(mode="after")
    def _amplitude_with_equivalent(self):
        if self.amplitude_source == "steady-state":
            if self.friction != "equivalent":
                raise field_error(
                    "body.amplitude_source", "amplitude_source='steady-state' only applies to friction='equivalent'"
                )
            if self.amplitude_deg is not None or self.amplitudes_deg:
                field = "body.amplitude_deg" if self.amplitude_deg is not None else "body.amplitudes_deg"
                raise field_error(field, "give a twist amplitude or amplitude_source='steady-state', not both")
            return self
        if "amplitude_measure" in self.model_fields_set:
            raise field_error("body.amplitude_measure", "only applies to amplitude_source='steady-state'")
        if self.friction == "equivalent":
            if self.amplitude_deg is None and not self.amplitudes_deg:
                raise field_error(
                    "body.amplitude_deg",
                    "friction='equivalent' needs a twist amplitude (amplitude_deg, or amplitudes_deg per element)",
                )
        elif self.amplitude_deg is not None or self.amplitudes_deg:
            field = "body.amplitude_deg" if self.amplitude_deg is not None else "body.amplitudes_deg"
            raise field_error(field, "a twist amplitude only applies to friction='equivalent'")
        return self


class ModesRequest(_LinearOptions):
    """Natural frequencies, damping ratios and mode shapes of the model linearised about its static
    equilibrium under the mean loads at `speed_rpm`."""

    model: ModelSpec
    speed_rpm: float | None = num(
        "engine speed of the operating point (default: the preset's speed)", "rpm", None, ge=0.0, le=10_000.0
    )


class ElementAmplitudeOut(Out):
    amplitude_deg: float = onum("twist amplitude the describing function used (by amplitude_measure)", "°", range="> 0")
    twist_deg: float = onum(
        "mean twist the describing function used (mid-range for half-range, mean for first-harmonic)", "°"
    )
    half_range_deg: float = onum("half the peak-to-peak twist over the period", "°", range=">= 0")
    first_harmonic_deg: float = onum("amplitude of the twist's largest harmonic", "°", range=">= 0")
    frequency_Hz: float = onum("frequency of that harmonic", "Hz", range=">= 0")
    mean_deg: float = onum("mean twist over the period", "°")
    mid_deg: float = onum("mid-range twist (max + min)/2", "°")
    capacity_Nm: float | None = onum(
        "friction capacity averaged over the period (null: not friction)", "N·m", range=">= 0"
    )
    slip_speed_deg_per_s: float = onum("largest twist rate over the period", "°/s", range=">= 0")
    stuck: bool = Field(
        ...,
        description="Coulomb friction whose twist rate never leaves its Karnopp band: held stuck in the linearisation",
    )


class SteadyStateOut(Out):
    speed_rpm: float = onum("speed of the operating point", "rpm", range=">= 0")
    period_s: float = onum("forcing period of the steady state", "s", range="> 0")
    measure: AmplitudeMeasure
    kind: Literal["periodic", "period-2", "irregular"] = Field(..., description="what the steady state was found to be")
    converged: bool
    periods_integrated: float = onum("forcing periods simulated to find it", "-", range=">= 0")
    elements: dict[str, ElementAmplitudeOut] = Field(..., description="per friction/clearance element")


class ModeOut(Out):
    index: int = integer("mode number, ascending modal frequency", "-", ge=1)
    modal_frequency_Hz: float = onum(
        "modal frequency |λ|/2π of the eigenvalue λ (the undamped natural frequency of this damped mode)",
        "Hz",
        range="> 0",
    )
    damped_frequency_Hz: float = onum(
        "damped natural frequency Im λ/2π = |λ|·√(1−ζ²)/2π (what the free decay rings at)", "Hz", range=">= 0"
    )
    undamped_frequency_Hz: float | None = onum(
        "frequency of the undamped normal mode (eigenproblem of K, M) "
        "whose shape matches this mode best (MAC); null if none",
        "Hz",
        range="> 0",
    )
    damping_ratio: float = onum("damping ratio −Re λ/|λ|", "-", range="0 … 1")
    label: str = Field(..., description="the inertias that move most in this mode")
    shape: list[float] = Field(
        ..., description="mode shape, real part, one entry per node of `nodes`, largest entry +1 [-], range -1 … 1"
    )
    shape_imag: list[float] = Field(
        ..., description="mode shape, imaginary part (non-proportional damping) [-], range -1 … 1"
    )


class UndampedModeOut(Out):
    undamped_frequency_Hz: float = onum("undamped natural frequency: eigenproblem K·φ = ω²·M·φ", "Hz", range="> 0")
    shape: list[float] = Field(..., description="normal mode, one entry per node, largest entry +1 [-], range -1 … 1")


class ModesResponse(Out):
    model: str = Field(..., description="preset name")
    speed_rpm: float = onum("engine speed of the operating point", "rpm", range=">= 0")
    friction: Friction
    stiffness: Stiffness
    amplitudes_deg: dict[str, float] | None = Field(
        None, description="friction='equivalent': the twist amplitude used per element [°], range (0, 180]"
    )
    steady_state: SteadyStateOut | None = Field(
        None, description="amplitude_source='steady-state': the periodic steady state the amplitudes came from"
    )
    nodes: list[str] = Field(..., description="the free inertias, engine side first")
    modes: list[ModeOut] = Field(..., description="oscillatory modes up to f_max_Hz, ascending modal frequency")
    undamped: list[UndampedModeOut] = Field(..., description="undamped normal modes up to f_max_Hz")


class CampbellRequest(_LinearOptions):
    """Modes at each speed, tracked across speed by the modal assurance criterion, with the engine
    orders' lines f = order·n/60 and their crossings with the mode tracks."""

    model: ModelSpec
    speeds_rpm: list[SpeedRpm] = Field(
        ..., min_length=2, max_length=60, description="engine speeds [rpm], each >= 0 and <= 10000, 2 … 60 of them"
    )
    orders: list[Order] = Field(
        [0.5, 1.0, 1.5, 2.0, 4.0], min_length=1, max_length=24, description="engine orders [-], each > 0 and <= 48"
    )
    n_modes: Integer | None = integer(
        "modes to track (default: as many as the first speed has)", "-", None, ge=1, le=50
    )
    f_max_Hz: float = num("highest natural frequency reported", "Hz", 200.0, gt=0.0, le=100_000.0)
    steady_state_speeds: Integer | None = integer(
        "amplitude_source='steady-state': speeds (spread evenly over speeds_rpm, ends included) at which the "
        "steady state is solved, 0.3–2 s each; the amplitudes between them are interpolated linearly in speed "
        "(default 3)",
        "-",
        None,
        ge=1,
        le=4,
    )

    @model_validator(mode="after")
    def _ascending(self):
        s = self.speeds_rpm
        if any(b <= a for a, b in zip(s, s[1:])):
            raise field_error("body.speeds_rpm", "must be strictly increasing")
        if self.steady_state_speeds is not None and self.amplitude_source != "steady-state":
            raise field_error("body.steady_state_speeds", "only applies to amplitude_source='steady-state'")
        return self


class CrossingOut(Out):
    order: float = onum("engine order", "-", range="> 0")
    mode: int = integer("mode track (index into mode_labels, from 0)", "-", ge=0)
    mode_label: str
    speed_rpm: float = onum("speed where the order line meets the mode", "rpm", range=">= 0")
    modal_frequency_Hz: float = onum("modal frequency |λ|/2π there (= order·speed/60)", "Hz", range=">= 0")


class CampbellResponse(Out):
    model: str = Field(..., description="preset name")
    speeds_rpm: list[float] = Field(..., description="engine speeds [rpm], range >= 0")
    orders: list[float] = Field(..., description="engine orders [-], range > 0")
    modal_frequencies_Hz: list[list[float | None]] = Field(
        ...,
        description="[speed][mode] modal frequency |λ|/2π "
        "[Hz], range > 0; null where the mode "
        "was lost (the tracks and crossings)",
    )
    damped_frequencies_Hz: list[list[float | None]] = Field(
        ..., description="[speed][mode] damped natural frequency Im λ/2π [Hz], range >= 0; null where the mode was lost"
    )
    damping_ratios: list[list[float | None]] = Field(..., description="[speed][mode] damping ratio [-], range 0 … 1")
    mac_min: list[float] = Field(..., description="smallest MAC along each track [-], range 0 … 1")
    mode_labels: list[str] = Field(..., description="per track: the inertias that move most at the first speed")
    crossings: list[CrossingOut]
    friction: Friction
    stiffness: Stiffness
    amplitudes_deg: dict[str, float] | None = Field(
        None, description="friction='equivalent': the twist amplitude used per element [°], range (0, 180]"
    )
    steady_states: list[SteadyStateOut] | None = Field(
        None, description="amplitude_source='steady-state': the steady states solved, ascending speed"
    )
