"""POST /api/modes and POST /api/campbell: linearised modes of a preset and their Campbell diagram."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Out, Schema, integer, num, onum

Friction = Literal["stuck", "sliding"]
Stiffness = Literal["tangent", "secant"]

SpeedRpm = Annotated[float, Field(ge=0, le=10_000.0, strict=True, allow_inf_nan=False,
                                  description="engine speed [rpm], range >= 0 and <= 10000")]
Order = Annotated[float, Field(gt=0, le=48.0, strict=True, allow_inf_nan=False,
                               description="engine order [-], range > 0 and <= 48")]


class _LinearOptions(Schema):
    friction: Friction = Field("stuck", description="friction contacts held stuck (their stiffness acts) or "
                                                    "sliding (only their viscous part acts)")
    stiffness: Stiffness = Field("tangent", description="spring stiffness at the operating point: tangent "
                                                        "(local slope) or secant (force/deflection)")
    f_max_Hz: float = num("highest natural frequency reported", "Hz", 300.0, gt=0.0, le=100_000.0)


class ModesRequest(_LinearOptions):
    """Natural frequencies, damping ratios and mode shapes of the model linearised about its static
    equilibrium under the mean loads at `speed_rpm`."""

    model: ModelSpec
    speed_rpm: float | None = num("engine speed of the operating point (default: the preset's speed)", "rpm",
                                  None, ge=0.0, le=10_000.0)


class ModeOut(Out):
    index: int = integer("mode number, ascending frequency", "-", ge=1)
    frequency_Hz: float = onum("damped natural frequency |λ|/2π", "Hz", range="> 0")
    damping_ratio: float = onum("damping ratio −Re λ/|λ|", "-", range="0 … 1")
    label: str = Field(..., description="the inertias that move most in this mode")
    shape: list[float] = Field(..., description="mode shape, real part, one entry per node of `nodes`, "
                                                "largest entry +1 [-], range -1 … 1")
    shape_imag: list[float] = Field(..., description="mode shape, imaginary part (non-proportional damping) [-], "
                                                     "range -1 … 1")


class UndampedModeOut(Out):
    frequency_Hz: float = onum("undamped natural frequency from M and K", "Hz", range="> 0")
    shape: list[float] = Field(..., description="normal mode, one entry per node, largest entry +1 [-], range -1 … 1")


class ModesResponse(Out):
    model: str = Field(..., description="preset name")
    speed_rpm: float = onum("engine speed of the operating point", "rpm", range=">= 0")
    friction: Friction
    stiffness: Stiffness
    nodes: list[str] = Field(..., description="the free inertias, engine side first")
    modes: list[ModeOut] = Field(..., description="oscillatory modes up to f_max_Hz, ascending frequency")
    undamped: list[UndampedModeOut] = Field(..., description="undamped normal modes up to f_max_Hz")


class CampbellRequest(_LinearOptions):
    """Modes at each speed, tracked across speed by the modal assurance criterion, with the engine
    orders' lines f = order·n/60 and their crossings with the mode tracks."""

    model: ModelSpec
    speeds_rpm: list[SpeedRpm] = Field(..., min_length=2, max_length=60,
                                       description="engine speeds [rpm], each >= 0 and <= 10000, 2 … 60 of them")
    orders: list[Order] = Field([0.5, 1.0, 1.5, 2.0, 4.0], min_length=1, max_length=24,
                                description="engine orders [-], each > 0 and <= 48")
    n_modes: Integer | None = integer("modes to track (default: as many as the first speed has)", "-", None,
                                      ge=1, le=50)
    f_max_Hz: float = num("highest natural frequency reported", "Hz", 200.0, gt=0.0, le=100_000.0)

    @model_validator(mode="after")
    def _ascending(self):
        s = self.speeds_rpm
        if any(b <= a for a, b in zip(s, s[1:])):
            raise field_error("body.speeds_rpm", "must be strictly increasing")
        return self


class CrossingOut(Out):
    order: float = onum("engine order", "-", range="> 0")
    mode: int = integer("mode track (index into mode_labels, from 0)", "-", ge=0)
    mode_label: str
    speed_rpm: float = onum("speed where the order line meets the mode", "rpm", range=">= 0")
    frequency_Hz: float = onum("frequency there", "Hz", range=">= 0")


class CampbellResponse(Out):
    model: str = Field(..., description="preset name")
    speeds_rpm: list[float] = Field(..., description="engine speeds [rpm], range >= 0")
    orders: list[float] = Field(..., description="engine orders [-], range > 0")
    frequencies_Hz: list[list[float | None]] = Field(..., description="[speed][mode] natural frequency [Hz], range > 0; "
                                                                      "null where the mode was lost")
    damping_ratios: list[list[float | None]] = Field(..., description="[speed][mode] damping ratio [-], range 0 … 1")
    mac_min: list[float] = Field(..., description="smallest MAC along each track [-], range 0 … 1")
    mode_labels: list[str] = Field(..., description="per track: the inertias that move most at the first speed")
    crossings: list[CrossingOut]
    friction: Friction
    stiffness: Stiffness
