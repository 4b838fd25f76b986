"""POST /api/hysteresis (≤ 12 loops) and the `hysteresis` job (≤ 60 loops)."""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field, model_validator

from ..problems import field_error
from .common import Integer, ModelSpec, Out, Schema, integer, num, onum

AmplitudeDeg = Annotated[
    float,
    Field(
        ge=0.01, le=90.0, strict=True, allow_inf_nan=False, description="twist amplitude [°], range >= 0.01 and <= 90"
    ),
]
SpeedRpm = Annotated[
    float,
    Field(ge=0, le=10_000.0, strict=True, allow_inf_nan=False, description="DMF speed [rpm], range >= 0 and <= 10000"),
]


class HysteresisRequest(Schema):
    """Torsion-rig loops: one side driven with pretwist + amplitude·sin(2π f t), the other held, the
    whole DMF spinning at each speed; one loop per speed × amplitude."""

    MAX_LOOPS: ClassVar[int] = 12

    model: ModelSpec
    amplitudes_deg: list[AmplitudeDeg] = Field(
        ..., min_length=1, max_length=12, description="twist amplitudes [°], each >= 0.01 and <= 90"
    )
    frequency_Hz: float = num("rig frequency (one period at most 20 s)", "Hz", ge=0.05, le=200.0)
    pretwist_deg: float = num("mean twist of the driven side", "°", 0.0, ge=-90.0, le=90.0)
    speeds_rpm: list[SpeedRpm] = Field(
        [0.0],
        min_length=1,
        max_length=12,
        description="DMF speeds [rpm], each >= 0 and <= 10000; speeds × amplitudes <= 12 loops",
    )
    samples: Integer = integer("samples per loop (one period)", "-", 360, ge=16, le=4096)
    driven: str | None = Field(None, max_length=64, description="node to drive (default: the preset's rig side)")
    held: str | None = Field(None, max_length=64, description="node to hold (default: the preset's rig side)")
    energy_balance: bool = Field(
        True,
        strict=True,
        description="also integrate each loop's period once more for the energy balance per "
        "element group (energy_balance of each loop; drive_work_J then comes "
        "from it); false: energy_balance is null and drive_work_J is the "
        "trapezoid ∮ T_in dθ_in over the loop's samples (about 3× faster)",
    )

    @model_validator(mode="after")
    def _bounded(self):
        n = len(self.amplitudes_deg) * len(self.speeds_rpm)
        if n > self.MAX_LOOPS:
            raise field_error(
                "body.speeds_rpm",
                f"{len(self.speeds_rpm)} speeds × {len(self.amplitudes_deg)} amplitudes "
                f"= {n} loops; at most {self.MAX_LOOPS}"
                + ("; more: POST /api/jobs/hysteresis" if self.MAX_LOOPS < 60 else ""),
            )
        return self


class HysteresisJobRequest(HysteresisRequest):
    """The `hysteresis` job: as POST /api/hysteresis with up to 60 loops."""

    MAX_LOOPS: ClassVar[int] = 60

    amplitudes_deg: list[AmplitudeDeg] = Field(
        ..., min_length=1, max_length=60, description="twist amplitudes [°], each >= 0.01 and <= 90"
    )
    speeds_rpm: list[SpeedRpm] = Field(
        [0.0],
        min_length=1,
        max_length=60,
        description="DMF speeds [rpm], each >= 0 and <= 10000; speeds × amplitudes <= 60 loops",
    )


class LoopMetricsOut(Out):
    loop_area_J: float | None = onum(
        "loop area |∮ T_held dθ| of the measured loop (not the dissipation: see drive_work_J and energy_balance)",
        "J",
        range=">= 0",
    )
    complex_stiffness_Nm_per_deg: float | None = onum("|k_T| = T0/θ0", "N·m/°", range=">= 0; null if undefined")
    dynamic_stiffness_Nm_per_deg: float | None = onum("k_d = |k_T|·cos ψ", "N·m/°", range="any; null if undefined")
    lag_deg: float | None = onum("lag angle ψ", "°", range="0 … 90; null if undefined")
    secant_stiffness_Nm_per_deg: float | None = onum(
        "secant stiffness between the twist extremes", "N·m/°", range="any; null if undefined"
    )
    torque_at_zero_Nm: float | None = onum("mean of both branches at zero twist (or the loop centre)", "N·m")
    width_at_zero_Nm: float | None = onum("loading minus unloading branch at zero twist", "N·m")


class EnergyGroupsOut(Out):
    friction_J: float = onum("dissipated in friction elements (LuGre, Jenkins, Coulomb) per period", "J")
    viscous_J: float = onum("dissipated in viscous dampers per period", "J")
    contacts_J: float = onum("dissipated in contacts, end stops and backlash, impacts included, per period", "J")
    fractional_J: float = onum("dissipated in fractional dampers per period", "J")
    conservative_J: float = onum("net work into springs per period (zero up to the quadrature error)", "J")
    other_J: float = onum("net work into the other elements (absorbers, joints, pendulums) per period", "J")


class EnergyBalanceOut(Out):
    drive_work_J: float = onum("∮ T_in dθ_in of the driven side per period, impulses included", "J")
    other_input_work_J: float = onum("work of every other input per period (held side, applied torques, ground)", "J")
    dissipated_J: float = onum("sum of the groups: energy dissipated per period", "J")
    impact_loss_J: float = onum("of contacts_J: the rigid-contact impacts' loss per period", "J", range=">= 0")
    impacts: int = integer("rigid-contact impacts in the period", "-", ge=0)
    closure_error: float | None = onum("(inputs − dissipated)/|inputs|", "-", range="any; null if no input")
    groups: EnergyGroupsOut


class SteadyInfo(Out):
    kind: Literal["periodic", "period-2", "irregular"]
    converged: bool
    periods: int = integer("periods integrated to reach the steady state", "-", ge=0)


class LoopOut(Out):
    speed_rpm: float = onum("DMF speed", "rpm", range=">= 0")
    amplitude_deg: float = onum("twist amplitude", "°", range="> 0")
    frequency_Hz: float = onum("rig frequency", "Hz", range="> 0")
    pretwist_deg: float = onum("mean twist", "°")
    twist_deg: list[float] = Field(..., description="twist driven − held over one period [°], range any finite value")
    torque_Nm: list[float] = Field(..., description="torque at the held side [N·m], range any finite value")
    metrics: LoopMetricsOut
    drive_work_J: float | None = onum(
        "drive work ∮ T_in dθ_in of the driven side per cycle", "J", range="any finite value; null if undefined"
    )
    energy_balance: EnergyBalanceOut | None = Field(
        None, description="energy balance per element group over the loop's period"
    )
    steady: SteadyInfo


class HysteresisResponse(Out):
    model: str
    loops: list[LoopOut]
    unused_parameters: list[str] = Field(
        [],
        description="the preset's inertia parameters that cannot change these "
        "loops at the request's values: those of the rig's driven "
        "and held nodes, whose motions are prescribed",
    )
