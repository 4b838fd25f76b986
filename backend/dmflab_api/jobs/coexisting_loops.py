"""Job kind `coexisting-loops`: every steady torsion-rig loop a multi-start search finds at one amplitude
and frequency (dmflab.analyses.hysteresis.coexisting_loops, docs/coexisting-solutions.md).

A friction DMF's free angle and stick–slip let the rig settle on several loops at one operating point;
the starts (rest, linear solutions scaled, states across the free angle, sliding starts) are integrated
to their periodic orbits and clustered. Each loop comes with its stability from the orbit's Floquet
multipliers (None: reached by integration only), the count of neutral multipliers (> 0: one member of
a continuous family, e.g. a spring that sticks anywhere in its free angle) and the starts that reached it.
"""

from __future__ import annotations

from pydantic import Field

from dmflab import units
from dmflab.errors import ParameterError

from ..problems import field_error
from ..schemas.common import ModelSpec, Schema, num
from .kinds import register_kind


class CoexistingLoopsRequest(Schema):
    """Torsion rig: the driven side at pretwist + amplitude·sin(2π f t), the other side held, the DMF
    spinning at speed_rpm; every distinct steady loop the multi-start search reaches."""

    model: ModelSpec
    amplitude_deg: float = num("twist amplitude of the driven side", "°", ge=0.01, le=90.0)
    frequency_Hz: float = num("rig frequency (one period at most 20 s)", "Hz", ge=0.05, le=200.0)
    pretwist_deg: float = num("mean twist of the driven side", "°", 0.0, ge=-90.0, le=90.0)
    speed_rpm: float = num("DMF speed", "rpm", 0.0, ge=0.0, le=10_000.0)
    free_angle_deg: float = num("spread of the starts across the free angle", "°", 5.0, ge=0.0, le=90.0)
    driven: str | None = Field(None, max_length=64, description="node to drive (default: the preset's rig side)")
    held: str | None = Field(None, max_length=64, description="node to hold (default: the preset's rig side)")


def run_coexisting_loops(req: CoexistingLoopsRequest, progress=None, cancel=None) -> dict:
    # the analyses load numba kernels: imported in the worker, not when the server starts
    from dmflab.analyses.hysteresis import coexisting_loops
    from dmflab.analyses.rig import rig_sides

    from ..mappers import _finite, _finite_list, model_from_spec

    preset, values, model = model_from_spec(req.model)
    try:
        driven, held = rig_sides(model, req.driven, req.held)
    except ParameterError as exc:
        raise field_error(f"body.{exc.parameter}", exc.rule, detail=str(exc)) from None
    if progress:
        progress(0.05, "integrating the starts")
    loops = coexisting_loops(model, amplitude=float(units.deg_to_rad(req.amplitude_deg)), frequency=float(req.frequency_Hz),
                             pretwist=float(units.deg_to_rad(req.pretwist_deg)), speed=float(units.rpm_to_rad_s(req.speed_rpm)),
                             driven=driven, held=held, free_angle=float(units.deg_to_rad(req.free_angle_deg)))
    k = units.nm_per_rad_to_nm_per_deg
    out = []
    for lp in loops:
        m = lp.metrics
        out.append({"twist_deg": _finite_list(units.rad_to_deg(lp.twist)), "torque_Nm": _finite_list(lp.torque),
                    "stable": lp.stable, "neutral": int(lp.neutral), "basin_hits": int(lp.basin_hits),
                    "starts": list(lp.starts), "method": lp.method,
                    "metrics": {"loop_area_J": _finite(m.loop_area),
                                "dynamic_stiffness_Nm_per_deg": _finite(k(m.dynamic_stiffness)),
                                "lag_deg": _finite(units.rad_to_deg(m.lag_angle))}})
    return {"model": preset.name, "parameters": values, "driven": driven, "held": held,
            "amplitude_deg": req.amplitude_deg, "frequency_Hz": req.frequency_Hz, "pretwist_deg": req.pretwist_deg,
            "speed_rpm": req.speed_rpm, "loops": out}


register_kind("coexisting-loops", CoexistingLoopsRequest, run_coexisting_loops,
              "every steady torsion-rig loop a multi-start search finds at one amplitude and frequency, with stability")
