"""The one layer that knows both the HTTP schemas and the core's domain objects.

Requests come in engineering units (rpm, °, Hz, N·m/°; preset parameters in their own unit) and
leave here as SI arguments of the core; results leave as JSON-able dicts in the units their field
names carry. Every ParameterError of the core that can be traced to a request field is re-raised
naming that field (body.model.parameters.J_pri, body.signals.3, ...).
"""

from __future__ import annotations

import math
from pathlib import Path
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
    from dmflab.errors import ParameterError

    try:
        driven, held = rig_sides(preset.build())
        meta["rig"] = {"driven": driven, "held": held}
    except ParameterError:
        # a single-rotor model (the duffing preset) has no primary/secondary pair to put on a rig
        meta["rig"] = None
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
                metrics={"loop_area_J": _finite(m.loop_area),
                         "complex_stiffness_Nm_per_deg": _finite(k(m.complex_stiffness)),
                         "dynamic_stiffness_Nm_per_deg": _finite(k(m.dynamic_stiffness)),
                         "lag_deg": _finite(units.rad_to_deg(m.lag_angle)),
                         "secant_stiffness_Nm_per_deg": _finite(k(m.secant_stiffness)),
                         "torque_at_zero_Nm": _finite(m.torque_at_zero),
                         "width_at_zero_Nm": _finite(m.width_at_zero)},
                drive_work_J=_finite(loop.drive_work),
                energy_balance=energy_balance_response(loop.energy),
                steady={"kind": loop.steady_kind, "converged": bool(loop.converged), "periods": int(loop.periods)})


def energy_balance_response(eb) -> dict | None:
    """analyses.energy.EnergyBalance → EnergyBalanceOut (None stays None)."""
    if eb is None:
        return None
    g = eb.groups
    return {"drive_work_J": float(eb.drive_work), "other_input_work_J": float(eb.other_input_work),
            "dissipated_J": float(eb.dissipated), "impact_loss_J": float(eb.impact_loss), "impacts": int(eb.impacts),
            "closure_error": _finite(eb.closure_error),
            "groups": {f"{k}_J": float(g[k]) for k in ("friction", "viscous", "contacts", "fractional",
                                                        "conservative", "other")}}


# ------------------------------------------------------------------------- modes and Campbell
def _grid(a) -> list:
    """Nested arrays → nested lists with non-finite entries as None."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim <= 1:
        return _finite_list(arr)
    return [_grid(x) for x in arr]


def _linear_kw(req, model) -> dict:
    """linearize keywords of a modes/Campbell request: friction, stiffness and, for
    friction='equivalent', the twist amplitudes in rad (element names checked against the model)."""
    kw = dict(friction=req.friction, stiffness=req.stiffness)
    if req.friction != "equivalent" or req.amplitude_source == "steady-state":
        return kw   # steady-state amplitudes: the core measures them (operations.run_modes / campbell_inputs)
    from dmflab.analyses.linear import equivalent_elements

    names = equivalent_elements(model)
    per = dict(req.amplitudes_deg or {})
    for n in per:
        if n not in names:
            raise field_error(f"body.amplitudes_deg.{n}", "names no friction or clearance element of the model "
                                                          f"(those are: {', '.join(names) or 'none'})")
    missing = [n for n in names if n not in per]
    if missing and req.amplitude_deg is None:
        raise field_error("body.amplitude_deg", f"needed for the elements without an amplitude: {', '.join(missing)}")
    kw["amplitude"] = None if req.amplitude_deg is None else float(units.deg_to_rad(req.amplitude_deg))
    kw["amplitudes"] = {n: float(units.deg_to_rad(a)) for n, a in per.items()}
    return kw


def _amplitudes_deg(res):
    return None if res.amplitudes is None else {k: float(units.rad_to_deg(v)) for k, v in res.amplitudes.items()}


def modes_inputs(req):
    """(preset, Model at the requested speed, linearize keywords, f_max [Hz])."""
    preset, _, model = model_from_spec(req.model)
    if req.speed_rpm is not None:
        model = model.with_speed(float(units.rpm_to_rad_s(req.speed_rpm)))
    return preset, model, _linear_kw(req, model), float(req.f_max_Hz)


def modes_response(preset, model, res) -> dict:
    from dmflab.analyses.linear import mac, mode_label

    nodes = list(res.nodes)

    def undamped_match(shape):
        if len(res.undamped_frequencies) == 0:
            return None
        m = [mac(shape, u) for u in res.undamped_shapes]
        return float(res.undamped_frequencies[int(np.argmax(m))])

    modes = [{"index": i + 1, "modal_frequency_Hz": float(f), "damped_frequency_Hz": float(fd),
              "undamped_frequency_Hz": undamped_match(res.shapes[i]),
              "damping_ratio": float(min(1.0, max(0.0, z))),
              "label": mode_label(res.shapes[i], res.nodes),
              "shape": _finite_list(res.shapes[i].real), "shape_imag": _finite_list(res.shapes[i].imag)}
             for i, (f, fd, z) in enumerate(zip(res.modal_frequencies, res.damped_frequencies, res.damping_ratios))]
    undamped = [{"undamped_frequency_Hz": float(f), "shape": _finite_list(res.undamped_shapes[i])}
                for i, f in enumerate(res.undamped_frequencies)]
    return {"model": preset.name, "speed_rpm": float(units.rad_s_to_rpm(model.speed)), "friction": res.friction,
            "stiffness": res.stiffness, "amplitudes_deg": _amplitudes_deg(res), "nodes": nodes, "modes": modes,
            "undamped": undamped,
            "steady_state": None if res.steady_state is None else res.steady_state.as_dict()}


def campbell_inputs(req):
    preset, _, model = model_from_spec(req.model)
    kw = dict(orders=tuple(float(q) for q in req.orders), f_max=float(req.f_max_Hz), n_modes=req.n_modes,
              **_linear_kw(req, model))
    if req.amplitude_source == "steady-state":
        kw.update(amplitude_source="steady-state", measure=req.amplitude_measure,
                  steady_state_speeds=min(req.steady_state_speeds or 3, len(req.speeds_rpm)))
    return preset, model, np.asarray(units.rpm_to_rad_s(np.asarray(req.speeds_rpm, float))), kw


def campbell_response(preset, c) -> dict:
    labels = list(c.mode_labels)
    return {"model": preset.name, "speeds_rpm": _finite_list(units.rad_s_to_rpm(c.speeds)),
            "orders": [float(q) for q in c.orders], "modal_frequencies_Hz": _grid(c.modal_frequencies),
            "damped_frequencies_Hz": _grid(c.damped_frequencies),
            "damping_ratios": _grid(np.clip(c.damping_ratios, 0.0, 1.0)), "mac_min": _finite_list(c.mac_min),
            "mode_labels": labels,
            "crossings": [{"order": float(o), "mode": int(m), "mode_label": labels[m] if m < len(labels) else f"mode {m + 1}",
                           "speed_rpm": float(s), "modal_frequency_Hz": float(f)} for o, m, s, f in c.crossings],
            "friction": c.friction, "stiffness": c.stiffness, "amplitudes_deg": _amplitudes_deg(c),
            "steady_states": None if c.steady_states is None else [op.as_dict() for op in c.steady_states]}


# ------------------------------------------------------------------------ rig back-calculation
RIG_PARAMETERS = ("j_tm", "k_fw1", "k_tm", "j_prop", "k_prop")


def back_calculation_inputs(req):
    """(preset, Model, rig parameters in SI, measurement arrays in SI or None)."""
    preset, _, model = model_from_spec(req.model)
    missing = [n for n in RIG_PARAMETERS if n not in preset.names]
    if missing:
        raise field_error("body.model.preset", f"must be a rig preset with {', '.join(RIG_PARAMETERS)} "
                          "(heavy-duty-rig)")
    overrides = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
    si = preset.si_values(overrides)
    rig = {n: float(si[n]) for n in RIG_PARAMETERS}
    meas = None
    if req.measurement is not None:
        m = req.measurement
        meas = (np.asarray(m.time_s, float), np.asarray(m.torque_meter_Nm, float),
                np.asarray(units.rpm_to_rad_s(np.asarray(m.primary_speed_rpm, float))))
    elif req.speed_rpm is not None:
        model = model.with_speed(float(units.rpm_to_rad_s(req.speed_rpm)))
    if meas is None and not model.speed > 0:
        # the simulated steady state is one revolution long: no revolution at standstill
        field = "body.speed_rpm" if req.speed_rpm is not None else "body.model.parameters.speed"
        raise field_error(field, "must be > 0 to simulate the rig's steady state (or send a measurement)")
    return preset, model, rig, meas


def back_calculation_response(preset, bc, *, source: str, mean_speed: float) -> dict:
    deg = lambda a: _finite_list(units.rad_to_deg(np.asarray(a)))  # noqa: E731
    return {"model": preset.name, "source": source, "mean_speed_rpm": float(units.rad_s_to_rpm(mean_speed)),
            "harmonics": int(bc.n_harmonics), "time_s": _finite_list(bc.time - bc.time[0]),
            "phi_fw1_deg": deg(bc.phi_fw1), "phi_tm_deg": deg(bc.phi_tm), "phi_prop_deg": deg(bc.phi_prop),
            "phi_joint_deg": deg(bc.phi_joint), "tau_prop_Nm": _finite_list(bc.tau_prop),
            "tau_tm_Nm": _finite_list(bc.tau_tm)}


# ---------------------------------------------------------------------------- dynamic stiffness
def _rig_sides(model, driven, held):
    from dmflab.analyses.rig import rig_sides

    try:
        return rig_sides(model, driven, held)
    except ParameterError as exc:
        raise field_error(f"body.{exc.parameter}", exc.rule, detail=str(exc)) from None


def dynamic_stiffness_inputs(req):
    """(preset, keyword arguments of dynamic_stiffness_sweep in SI)."""
    preset, _, model = model_from_spec(req.model)
    driven, held = _rig_sides(model, req.driven, req.held)
    kw = dict(frequencies=np.asarray(req.frequencies_Hz, float),
              amplitudes=np.asarray(units.deg_to_rad(np.asarray(req.amplitudes_deg, float))),
              pretwists=np.asarray(units.deg_to_rad(np.asarray(req.pretwists_deg, float))),
              speed=None if req.speed_rpm is None else float(units.rpm_to_rad_s(req.speed_rpm)),
              driven=driven, held=held, method=req.method, samples=int(req.samples))
    return preset, model, kw


def dynamic_stiffness_response(preset, sw) -> dict:
    k = units.nm_per_rad_to_nm_per_deg
    out = {"model": preset.name, "frequencies_Hz": _finite_list(sw.frequencies),
           "amplitudes_deg": _finite_list(units.rad_to_deg(sw.amplitudes)),
           "pretwists_deg": _finite_list(units.rad_to_deg(sw.pretwists)),
           "speed_rpm": float(units.rad_s_to_rpm(sw.speed)), "driven": sw.driven, "held": sw.held, "method": sw.method,
           "dynamic_stiffness_Nm_per_deg": _grid(k(sw.dynamic_stiffness)),
           "complex_stiffness_Nm_per_deg": _grid(k(sw.complex_stiffness)),
           "storage_stiffness_Nm_per_deg": _grid(k(sw.storage_stiffness)),
           "lag_deg": _grid(units.rad_to_deg(sw.lag_angle)), "phase_deg": _grid(units.rad_to_deg(sw.phase)),
           "loop_area_J": _grid(sw.loop_area), "drive_work_J": _grid(sw.drive_work), "kinds": np.asarray(sw.kinds).tolist(), "periods": _grid(sw.periods),
           "analytic": None}
    if sw.analytic is not None:
        out["analytic"] = {"dynamic_stiffness_Nm_per_deg": _finite_list(k(sw.analytic.real)),
                           "phase_deg": _finite_list(np.degrees(np.angle(sw.analytic)))}
    return out


# --------------------------------------------------------------------------------- order tracks
def _signal_unit(spec: str, normalised: bool) -> str:
    q = spec.split(" - ")[0].rsplit(".", 1)[-1]
    u = SIGNAL_UNITS.get(q, "")
    return f"{u}/N·m" if normalised else u


def _check_signals(model, req):
    """Unknown signals named by their field (the core's ParameterError only says 'signals')."""
    known = set(assemble(model).signal_columns())
    for i, spec in enumerate(req.signals):
        for part in spec.split(" - "):
            if part not in known:
                raise field_error(f"body.signals.{i}", f"unknown signal {part!r} of this preset "
                                  "(GET /api/presets/{name}/signals)")
    if req.normalise and req.normalise not in known:
        raise field_error("body.normalise", f"unknown signal {req.normalise!r} of this preset")


def default_load_parameter(preset) -> str | None:
    for p in preset.parameters:
        if p.group == "excitation" and p.unit == "N·m":
            return p.name
    return None


def order_track_cases(req):
    """(preset, load parameter, [(load value or None, Model)], core keyword arguments in SI)."""
    preset, values, model = model_from_spec(req.model)
    _check_signals(model, req)
    cases = [(None, model)]
    load_name = None
    if req.loads:
        load_name = req.load_parameter or default_load_parameter(preset)
        if load_name is None:
            raise field_error("body.load_parameter", f"preset {preset.name!r} has no N·m excitation parameter; "
                              f"name one of {', '.join(preset.names)}")
        if load_name not in preset.names:
            raise field_error("body.load_parameter", f"must be a parameter of {preset.name!r}: "
                              f"{', '.join(preset.names)}")
        cases = []
        base = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
        for i, v in enumerate(req.loads):
            try:
                cases.append((float(v), preset.build({**base, load_name: float(v)})))
            except ParameterError as exc:
                raise field_error(f"body.loads.{i}", exc.rule, detail=str(exc)) from None
    elif req.load_parameter is not None and req.load_parameter not in preset.names:
        raise field_error("body.load_parameter", f"must be a parameter of {preset.name!r}")
    kw = dict(speeds=np.asarray(units.rpm_to_rad_s(np.asarray(req.speeds_rpm, float))),
              orders=tuple(float(q) for q in req.orders), signals=tuple(req.signals), normalise=req.normalise)
    return preset, load_name, cases, kw


def run_up_inputs(req):
    preset, _, model = model_from_spec(req.model)
    _check_signals(model, req)
    kw = dict(speed_start=float(units.rpm_to_rad_s(req.from_rpm)), speed_end=float(units.rpm_to_rad_s(req.to_rpm)),
              rate=float(units.rpm_to_rad_s(req.rate_rpm_per_s)), orders=tuple(float(q) for q in req.orders),
              signals=tuple(req.signals), window_revs=int(req.window_revs), normalise=req.normalise)
    return preset, model, kw


def order_track_response(preset, results, *, load_parameter: str | None = None) -> dict:
    """OrderTrackResponse of [(load or None, OrderTrack)] (one per load; all on the same speeds)."""
    first = results[0][1]
    normalised = first.normalisation is not None
    tracks, steady = [], []
    for load, tr in results:
        for s in tr.signals:
            for k, q in enumerate(tr.orders):
                tracks.append({"signal": s, "order": float(q), "load": load, "unit": _signal_unit(s, normalised),
                               "amplitude": _finite_list(tr.amplitudes[s][:, k]),
                               "phase_deg": _finite_list(units.rad_to_deg(tr.phases[s][:, k])),
                               "mean": _finite_list(tr.means[s])})
        steady.append({"load": load, "kinds": [str(x) for x in tr.kinds], "periods": _finite_list(tr.periods),
                       "normalisation_Nm": None if tr.normalisation is None else _finite_list(tr.normalisation)})
    loads = [ld for ld, _ in results] if results[0][0] is not None else None
    return {"model": preset.name, "method": first.method, "speeds_rpm": _finite_list(units.rad_s_to_rpm(first.speeds)),
            "orders": [float(q) for q in first.orders], "signals": list(first.signals),
            "units": {s: _signal_unit(s, normalised) for s in first.signals},
            "load_parameter": load_parameter if loads else None, "loads": loads, "tracks": tracks, "steady": steady}


# ------------------------------------------------------------------------------------- observer
def observer_inputs(req):
    preset, _, model = model_from_spec(req.model)
    for role in ("primary", "secondary"):
        if role not in model.node_names:
            raise field_error("body.model.preset", f"the observer needs a model with nodes 'primary' and "
                              f"'secondary' (e.g. arc-spring-5-mass); {preset.name!r} has {', '.join(model.node_names)}")
    kw = dict(start_rpm=float(req.from_rpm), end_rpm=float(req.to_rpm), duration=float(req.duration_s),
              engine_torque=float(req.engine_torque_Nm), second_order=float(req.second_order_Nm),
              c=None if req.c_Nm_per_deg is None else float(units.nm_per_deg_to_nm_per_rad(req.c_Nm_per_deg)))
    return preset, model, kw, int(req.max_samples)


def observer_response(preset, r, max_samples: int) -> dict:
    k = max(1, math.ceil(len(r.time) / max_samples))
    sl = slice(None, None, k)
    kd = units.nm_per_rad_to_nm_per_deg
    return {"model": preset.name, "time_s": _finite_list(r.time[sl]), "speed_rpm": _finite_list(r.speed_rpm[sl]),
            "true_clutch_Nm": _finite_list(r.true_clutch[sl]), "est_clutch_Nm": _finite_list(r.est_clutch[sl]),
            "true_engine_Nm": _finite_list(r.true_engine[sl]), "est_engine_Nm": _finite_list(r.est_engine[sl]),
            "rms_error_clutch_Nm": float(r.rms_error_clutch), "rms_error_engine_Nm": float(r.rms_error_engine),
            "c_Nm_per_deg": float(kd(r.c)),
            "error_by_speed": [{"from_rpm": float(a), "to_rpm": float(b), "rms_Nm": float(e), "relative": float(q)}
                               for a, b, e, q in r.error_by_speed],
            "stiffness_by_speed": [{"speed_rpm": float(a), "k_Nm_per_deg": _finite(kd(b))}
                                   for a, b in r.stiffness_by_speed]}


# ---------------------------------------------------------------------------------- datasets
def dataset_response(row) -> dict:
    from .datasets.readers import LEGACY_KINDS

    return {"id": row.id, "name": row.name, "kind": LEGACY_KINDS.get(row.kind, row.kind), "format": row.format,
            "rows": row.rows, "columns": list(row.columns), "units": dict(row.units), "channels": dict(row.channels),
            "delimiter": getattr(row, "csv_delimiter", None) or ",", "decimal": getattr(row, "csv_decimal", None) or ".",
            "unit_row": bool(getattr(row, "csv_unit_row", False)), "created": row.created, "summary": dict(row.summary)}


# -------------------------------------------------------------------------------------- jobs
def job_response(row) -> dict:
    base = f"/api/jobs/{row.id}"
    return {"id": row.id, "kind": row.kind, "status": row.status, "progress": float(min(1.0, max(0.0, row.progress))),
            "message": row.message or "", "created": row.created, "started": row.started, "finished": row.finished,
            "error": row.error, "links": {"self": base, "events": base + "/events", "result": base + "/result"}}


# ------------------------------------------------------------------------------------ diagnosis
DIAGNOSIS_KINDS = ("torsion_rig", "dynamic_stiffness", "order_tracks")


def diagnose_inputs(req, datasets_dir):
    """(measurement CSV text, keyword arguments of dmflab.diagnosis.diagnose). A dataset is re-read as it
    was uploaded: its delimiter and decimal mark go to the core's readers, a unit row is dropped, and its
    kind (when one of the diagnosis's) is the measurement kind unless the request names one."""
    from .datasets.readers import read_meta, source_path

    kind, delimiter, decimal = req.kind, ",", "."
    if req.csv is not None:
        text = req.csv
    else:
        columns_path = Path(datasets_dir) / f"{req.dataset}.npz"
        src = source_path(columns_path)
        try:
            raw = src.read_bytes()
        except OSError:
            raise field_error("body.dataset", f"no stored file of dataset {req.dataset!r} (unknown, deleted, or "
                              "uploaded before originals were kept: upload it again)") from None
        text = raw.decode("utf-8-sig", errors="replace")
        meta = read_meta(columns_path)
        if meta.get("format", "csv") != "csv":
            raise field_error("body.dataset", f"dataset {req.dataset!r} is {meta['format']}; the diagnosis reads CSV "
                              "measurements (docs/diagnosis.md)")
        delimiter, decimal = meta["delimiter"], meta["decimal"]
        if meta["unit_row"]:
            head, _, rest = text.partition("\n")
            text = head + "\n" + rest.partition("\n")[2]
        if kind is None and meta.get("kind") in DIAGNOSIS_KINDS:
            kind = meta["kind"]
    kw = dict(baseline=tuple(req.baseline), kind=kind, delimiter=delimiter, decimal=decimal,
              model=None if req.model is None else req.model.preset,
              max_steps=int(req.max_steps), folds=int(req.folds), bins=int(req.bins), seed=int(req.seed),
              candidates=None if req.candidates is None else tuple(req.candidates))
    return text, kw


def json_safe(x):
    """Nested dicts/lists/arrays with non-finite floats as None (responses carry finite numbers only)."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_safe(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return _finite(x)
    return x


def diagnose_response(report) -> dict:
    return json_safe(report.as_dict())


# ------------------------------------------------------------------------------ parameter study
def study_design(req):
    """(preset, base overrides, Design) of a parameter-study request; factor names and levels are
    checked against the preset (422 naming the factor)."""
    from dmflab.calibration import fractional_factorial, grid, one_at_a_time

    preset, values, _ = model_from_spec(req.model)
    base = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
    for i, f in enumerate(req.factors):
        if f.name not in preset.names:
            raise field_error(f"body.factors.{i}.name", f"must be a parameter of {preset.name!r}: "
                              f"{', '.join(preset.names)}")
        for lv in ([f.low, f.high] if req.design == "fractional-factorial" else f.values):
            try:
                preset.parameter(f.name).check(lv)
            except ParameterError as exc:
                raise field_error(f"body.factors.{i}", exc.rule, detail=str(exc)) from None
    try:
        if req.design == "fractional-factorial":
            design = fractional_factorial({f.name: (f.low, f.high) for f in req.factors}, req.generators or None)
        elif req.design == "grid":
            design = grid({f.name: tuple(f.values) for f in req.factors})
        else:
            design = one_at_a_time({f.name: values[f.name] for f in req.factors},
                                   {f.name: tuple(f.values) for f in req.factors})
    except ParameterError as exc:
        raise field_error("body." + exc.parameter.replace("levels", "factors"), exc.rule, detail=str(exc)) from None
    return preset, base, design


def study_response(preset, design, names, unit_list, responses, effects) -> dict:
    return {"model": preset.name, "design": json_safe(design.as_dict()), "response_names": list(names),
            "response_units": list(unit_list), "responses": [json_safe(list(r)) for r in responses],
            "main_effects": None if effects is None else {k: json_safe(np.asarray(v, float).tolist())
                                                          for k, v in effects.items()}}


def table_2_inputs(req):
    """(preset, base overrides, keywords of factorial_mode_study) of a table-2 parameter study."""
    preset, _, _ = model_from_spec(req.model)
    base = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
    speed = 1000.0 if req.response.speed_rpm is None else float(req.response.speed_rpm)
    return preset, base, dict(static_load_Nm=float(req.static_load_Nm), speed_rpm=speed,
                              f_max=float(req.response.f_max_Hz))


def table_2_response(preset, st) -> dict:
    """The parameter-study result of a ModeStudy: every mode below f_max per run (f1_Hz …), the main
    effects per mode, and per run the preset values the design set (`overrides`)."""
    n = st.frequencies.shape[1]
    out = study_response(preset, st.design, [f"f{i + 1}_Hz" for i in range(n)], ["Hz"] * n, st.frequencies.tolist(),
                         st.effects)
    out["overrides"] = [json_safe(dict(ov)) for ov in st.overrides]
    out["static_load_Nm"] = float(st.static_load_Nm)
    out["speed_rpm"] = float(st.speed_rpm)
    return out


# ---------------------------------------------------------------------------------- calibration
def _pick(names, pattern):
    import re

    return next((n for n in names if re.search(pattern, n, re.I)), None)


def _in_deg(name: str, units: dict) -> float:
    u = str(units.get(name) or ("rad" if name.endswith("_rad") else "")).lower()
    return 180 / math.pi if u.startswith("rad") else 1.0


def load_target(datasets_dir, i: int, target) -> dict:
    """A calibration target from its dataset's stored columns: {"kind": "loop", twist_deg, torque_Nm}
    or {"kind": "stiffness", frequency_Hz, k_dyn_Nm_per_deg, lag_deg, amplitude_deg, pretwist_deg}."""
    import json

    from .storage.files import read_arrays

    field = f"body.targets.{i}.dataset"
    path = Path(datasets_dir) / f"{target.dataset}.npz"
    try:
        cols = read_arrays(path)
    except OSError:
        raise field_error(field, f"no dataset {target.dataset!r}") from None
    try:
        units = json.loads(path.with_suffix(".meta.json").read_text()).get("units", {})
    except (OSError, ValueError):
        units = {}
    names = list(cols)
    f, k, lag = _pick(names, r"freq"), _pick(names, r"k_?dyn|stiff"), _pick(names, r"lag|phase|psi")
    if f and k and lag:
        n = cols[f].size
        amp_c, pre_c = _pick(names, r"amplitude|^amp"), _pick(names, r"pretwist")
        if amp_c is None and target.amplitude_deg is None:
            raise field_error(f"body.targets.{i}.amplitude_deg", "the table has no amplitude column: give it here")
        ku = str(units.get(k) or k).lower()
        return {"kind": "stiffness", "name": f"target {i + 1}", "frequency_Hz": cols[f],
                "k_dyn_Nm_per_deg": cols[k] * (math.pi / 180 if "rad" in ku else 1.0),
                "lag_deg": cols[lag] * _in_deg(lag, units),
                "amplitude_deg": cols[amp_c] * _in_deg(amp_c, units) if amp_c else np.full(n, target.amplitude_deg),
                "pretwist_deg": cols[pre_c] * _in_deg(pre_c, units) if pre_c else np.full(n, target.pretwist_deg)}
    tw, tq = _pick(names, r"twist|angle|theta"), _pick(names, r"torque|moment|_nm$")
    if tw and tq:
        ok = np.isfinite(cols[tw]) & np.isfinite(cols[tq])
        if ok.sum() < 16:
            raise field_error(field, "a loop needs at least 16 finite samples")
        return {"kind": "loop", "name": f"target {i + 1}", "twist_deg": cols[tw][ok] * _in_deg(tw, units),
                "torque_Nm": cols[tq][ok]}
    raise field_error(field, "needs a loop (twist and torque columns) or a stiffness table (frequency, k_dyn, "
                      f"lag columns); has {', '.join(names)}")


def calibration_inputs(req, datasets_dir):
    """(preset, base overrides, bounds, x0, targets) in the parameters' own units."""
    preset, values, _ = model_from_spec(req.model)
    base = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
    bounds, x0 = {}, {}
    for i, p in enumerate(req.parameters):
        if p.name not in preset.names:
            raise field_error(f"body.parameters.{i}.name", f"must be a parameter of {preset.name!r}: "
                              f"{', '.join(preset.names)}")
        for side, v in (("low", p.low), ("high", p.high)):
            try:
                preset.parameter(p.name).check(v)
            except ParameterError as exc:
                raise field_error(f"body.parameters.{i}.{side}", exc.rule, detail=str(exc)) from None
        bounds[p.name] = (float(p.low), float(p.high))
        x0[p.name] = float(p.initial) if p.initial is not None else float(min(p.high, max(p.low, values[p.name])))
    targets = [load_target(datasets_dir, i, t) for i, t in enumerate(req.targets)]
    for t, spec in zip(targets, req.targets):
        t.update(frequency=float(spec.frequency_Hz), speed_rpm=float(spec.speed_rpm), weight=float(spec.weight))
    return preset, base, bounds, x0, targets


def calibration_response(preset, ident, x0, comparisons) -> dict:
    specs = {p.name: p for p in preset.parameters}
    d = json_safe(ident.as_dict())
    params = [dict(name=q["name"], unit=specs[q["name"]].unit, before=x0[q["name"]],
                   after=q["value"], low=q["low"], high=q["high"], stderr=q["stderr"], ci95=q["ci95"],
                   at_bound=q["at_bound"]) for q in d["parameters"]]
    return {"model": preset.name, "parameters": params,
            "history": [dict(iteration=i + 1, stage=h["stage"], cost=h["cost"]) for i, h in enumerate(d["history"])],
            "cost_before": d["initial_cost"], "cost_after": d["cost"], "comparisons": json_safe(comparisons),
            "identification": d}


# ------------------------------------------------------------------------------ engine start
def engine_start_inputs(req):
    """(preset name, the core's keyword arguments) of an EngineStartRequest."""
    from dmflab.analyses.engine_start import StartSettings

    preset, values, _model = model_from_spec(req.model)
    overrides = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
    kw = {k: v for k, v in req.settings.model_dump(exclude_unset=True).items() if v is not None}
    if req.cylinder_factors is not None:
        kw["cylinder_factors"] = tuple(req.cylinder_factors)
    if req.misfire is not None:
        kw["misfire"] = req.misfire
    try:
        settings = StartSettings(**kw)
    except ParameterError as exc:
        raise field_error(f"body.settings.{exc.parameter}", exc.rule, detail=str(exc)) from None
    return preset.name, dict(case=req.case, settings=settings, overrides=overrides, duration=req.duration_s,
                             output_step=req.output_step_s)


def engine_start_response(result) -> dict:
    """The core's one serializer (EngineStartResult.as_dict), non-finite numbers as null."""
    from dmflab.cli import _jsonable

    return _jsonable(result.as_dict(histories=True))

