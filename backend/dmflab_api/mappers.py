"""The one layer that knows both the HTTP schemas and the core's domain objects.

Requests come in engineering units (rpm, °, Hz, N·m/°; preset parameters in their own unit) and
leave here as SI arguments of the core; results leave as JSON-able dicts in the units their field
names carry. Every ParameterError of the core that can be traced to a request field is re-raised
naming that field (body.model.parameters.J_pri, body.signals.3, ...).
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from dmflab import units
from dmflab.errors import ParameterError
from dmflab.models.presets import PRESETS, get_preset
from dmflab.solvers.assembly import assemble

from .problems import ApiProblem, field_error
from .schemas.common import hard_bounds

SIGNAL_UNITS = {"angle": "rad", "speed": "rad/s", "acceleration": "rad/s²", "torque": "N·m", "twist": "rad",
                "twist_rate": "rad/s", "capacity": "N·m", "state": "-"}


def _finite_list(a) -> list:
    """Array → list of floats with non-finite entries as None (responses carry finite numbers only)."""
    arr = np.asarray(a, dtype=float)
    out = arr.tolist()
    if not np.all(np.isfinite(arr)):
        bad = ~np.isfinite(arr)
        for i in np.flatnonzero(bad):
            out[int(i)] = None
    return out


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


# ----------------------------------------------------------------------------------- presets
def preset_not_found(name: str) -> ApiProblem:
    return ApiProblem(404, "not-found", "Unknown preset", f"no preset {name!r}; known: {', '.join(PRESETS)}",
                      errors=[{"field": "path.name", "rule": f"must be one of {', '.join(PRESETS)}"}])


def lookup_preset(name: str):
    if name not in PRESETS:
        raise preset_not_found(name)
    return PRESETS[name]


def preset_response(preset) -> dict:
    from dmflab.analyses.rig import rig_sides

    meta = preset.metadata()
    specs = {p.name: p for p in preset.parameters}
    for p in meta["parameters"]:
        b = hard_bounds(specs[p["name"]])
        p["accepted_min"] = b.get("ge", b.get("gt"))
        p["accepted_max"] = b.get("le")
    driven, held = rig_sides(preset.build())
    meta["rig"] = {"driven": driven, "held": held}
    return meta


def preset_signals(preset) -> dict:
    model = preset.build()
    asm = assemble(model)
    return {"nodes": list(model.node_names), "elements": [e.name for e in model.elements],
            "signals": list(asm.signal_columns())}


def model_from_spec(spec, *, field: str = "body.model"):
    """(preset, parameter values in their units, Model) of a validated ModelSpec."""
    preset = get_preset(spec.preset)
    overrides = spec.parameters.model_dump(exclude_unset=True)
    overrides = {k: v for k, v in overrides.items() if v is not None}
    try:
        values = preset.values(overrides)
        model = preset.build(overrides)
    except ParameterError as exc:
        name = exc.parameter if exc.parameter in preset.names else None
        raise field_error(f"{field}.parameters.{name}" if name else field, exc.rule, detail=str(exc)) from None
    return preset, values, model


# ---------------------------------------------------------------------------------- simulate
def simulate_inputs(req):
    """Assembled model, signal names to return, the core's keyword arguments and the parameter values."""
    preset, values, model = model_from_spec(req.model)
    asm = assemble(model)
    known = set(asm.signal_columns())
    names = list(req.signals) if req.signals is not None else [s for s in preset.signals if s in known]
    for i, n in enumerate(names):
        if n not in known:
            raise field_error(f"body.signals.{i}", f"unknown signal {n!r} of preset {preset.name!r} "
                              f"(GET /api/presets/{preset.name}/signals)")
    step = req.output_step_s if req.output_step_s is not None else req.duration_s / 1000
    kwargs = dict(duration=float(req.duration_s), output_step=float(step), method=req.method, rtol=float(req.rtol))
    return asm, names, kwargs, values


def stats_dict(st) -> dict:
    """The response's stats of the core's IntegrationStats (`impacts`: located events; newer cores
    count contact closings and stick/slip changes together as `events`)."""
    impacts = getattr(st, "impacts", None)
    if impacts is None:
        impacts = getattr(st, "events", 0)
    return {"method": st.method, "steps": int(st.steps), "rejected": int(st.rejected), "impacts": int(impacts),
            "wall_time_s": float(st.wall_time)}


def simulate_response(res, names: Iterable[str], values: dict, *, time=None, columns=None, stats=None) -> dict:
    """SimulateResponse dict of a SimulationResult (or of concatenated segments: time, columns, stats)."""
    names = list(names)
    t = res.time if time is None else time
    cols = {n: res.signal(n) for n in names} if columns is None else columns
    st = stats_dict(res.stats) if stats is None else stats
    return {"model": res.model_name, "time_s": _finite_list(t),
            "signals": {n: _finite_list(cols[n]) for n in names},
            "units": {n: SIGNAL_UNITS.get(n.rsplit(".", 1)[-1], "") for n in names},
            "stats": st,
            "parameters": {k: float(v) for k, v in values.items()}}


# -------------------------------------------------------------------------------- hysteresis
def hysteresis_cases(req):
    """The rig loops to run: (model, kwargs of hysteresis_loop in SI, echo of the request in its units)."""
    preset, values, model = model_from_spec(req.model)
    from dmflab.analyses.rig import rig_sides

    try:
        driven, held = rig_sides(model, req.driven, req.held)
    except ParameterError as exc:
        raise field_error(f"body.{exc.parameter}", exc.rule, detail=str(exc)) from None
    cases = []
    for speed in req.speeds_rpm:
        for amp in req.amplitudes_deg:
            kw = dict(amplitude=float(units.deg_to_rad(amp)), frequency=float(req.frequency_Hz),
                      pretwist=float(units.deg_to_rad(req.pretwist_deg)), speed=float(units.rpm_to_rad_s(speed)),
                      driven=driven, held=held, samples=int(req.samples))
            echo = dict(speed_rpm=float(speed), amplitude_deg=float(amp), frequency_Hz=float(req.frequency_Hz),
                        pretwist_deg=float(req.pretwist_deg))
            cases.append((kw, echo))
    return preset, model, cases


def loop_response(loop, echo: dict) -> dict:
    m = loop.metrics
    k = units.nm_per_rad_to_nm_per_deg
    return dict(echo,
                twist_deg=_finite_list(units.rad_to_deg(np.asarray(loop.twist))),
                torque_Nm=_finite_list(loop.torque),
                metrics={"dissipated_energy_J": _finite(m.dissipated_energy),
                         "complex_stiffness_Nm_per_deg": _finite(k(m.complex_stiffness)),
                         "dynamic_stiffness_Nm_per_deg": _finite(k(m.dynamic_stiffness)),
                         "lag_deg": _finite(units.rad_to_deg(m.lag_angle)),
                         "secant_stiffness_Nm_per_deg": _finite(k(m.secant_stiffness)),
                         "torque_at_zero_Nm": _finite(m.torque_at_zero),
                         "width_at_zero_Nm": _finite(m.width_at_zero)},
                steady={"kind": loop.steady_kind, "converged": bool(loop.converged), "periods": int(loop.periods)})


# ---------------------------------------------------------------------------------- datasets
def dataset_response(row) -> dict:
    return {"id": row.id, "name": row.name, "kind": row.kind, "format": row.format, "rows": row.rows,
            "columns": list(row.columns), "units": dict(row.units), "channels": dict(row.channels),
            "created": row.created, "summary": dict(row.summary)}


# -------------------------------------------------------------------------------------- jobs
def job_response(row) -> dict:
    base = f"/api/jobs/{row.id}"
    return {"id": row.id, "kind": row.kind, "status": row.status, "progress": float(min(1.0, max(0.0, row.progress))),
            "message": row.message or "", "created": row.created, "started": row.started, "finished": row.finished,
            "error": row.error, "links": {"self": base, "events": base + "/events", "result": base + "/result"}}
