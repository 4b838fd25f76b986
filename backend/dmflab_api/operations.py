"""The analyses behind the routes and job kinds: each is map → call → map, taking a validated request
schema, an optional `progress(fraction, message)` and `cancel()` and returning a JSON-able dict.
They run in worker processes (never on the event loop)."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from dmflab.analyses.hysteresis import hysteresis_loop, hysteresis_loops, rig_unused_parameters
from dmflab.errors import Cancelled, ParameterError
from dmflab.solvers.simulate import simulate

from . import mappers
from .problems import field_error

#: simulated time per simulate() call of a long run: the core checks `cancel` 40 times per call, so
#: this keeps a cancel request answered within a fraction of a second on every preset
SEGMENT_S = 5.0


def _scaled(progress, lo: float, hi: float):
    if progress is None:
        return None
    return lambda f, msg="": progress(lo + (hi - lo) * float(f), msg)


def run_simulate(req, progress=None, cancel=None) -> dict:
    """POST /api/simulate: one simulate() call."""
    asm, names, kw, values = mappers.simulate_inputs(req)
    res = simulate(asm, progress=progress, cancel=cancel, **kw)
    return mappers.simulate_response(res, names, values)


def run_simulate_long(req, progress=None, cancel=None) -> dict:
    """The `simulate` job: the run in segments of SEGMENT_S, each starting from the previous final state,
    so that progress and cancel stay fine-grained for long runs; outputs land on one grid."""
    asm, names, kw, values = mappers.simulate_inputs(req)
    duration, step = kw.pop("duration"), kw.pop("output_step")
    n_total = math.floor(duration / step + 1e-9) + 1
    per_seg = max(1, int(SEGMENT_S / step))
    if n_total <= per_seg + 1:
        res = simulate(asm, duration=duration, output_step=step, progress=progress, cancel=cancel, **kw)
        return mappers.simulate_response(res, names, values)
    times, cols = [], {n: [] for n in names}
    total = None
    y, done, res = None, 0, None
    while done < n_total - 1:
        m = min(per_seg, n_total - 1 - done)
        t0 = done * step
        sub = None if progress is None else (
            lambda f, _msg="", lo=done, m=m: progress((lo + f * m) / (n_total - 1),
                                                      f"simulated {(lo + f * m) * step:.4g} of {duration:.4g} s"))
        res = simulate(asm, duration=m * step, t_start=t0, initial_state=y, n_output=m + 1, progress=sub,
                       cancel=cancel, **kw)
        first = 0 if done == 0 else 1  # the segment's first sample is the previous one's last
        times.append(res.time[first:])
        for n in names:
            cols[n].append(res.signal(n)[first:])
        st = mappers.stats_dict(res.stats)
        if total is None:
            total = st
        else:
            for k in ("steps", "rejected", "impacts", "wall_time_s"):
                total[k] += st[k]
        y = res.final_state
        done += m
    return mappers.simulate_response(res, names, values, time=np.concatenate(times),
                                     columns={n: np.concatenate(v) for n, v in cols.items()}, stats=total)


def run_hysteresis(req, progress=None, cancel=None) -> dict:
    """POST /api/hysteresis and the `hysteresis` job: one steady-state rig loop per speed × amplitude."""
    preset, model, cases = mappers.hysteresis_cases(req)
    if cancel is not None and cancel():
        raise Cancelled("hysteresis cancelled")
    kw = cases[0][0]
    overrides = {k: v for k, v in req.model.parameters.model_dump(exclude_unset=True).items() if v is not None}
    # the check rebuilds the preset once per inertia parameter (0.4 s on driveline-4cyl, whose build
    # computes the engine's curves): on its own thread, beside the loops' GIL-free integrations
    with ThreadPoolExecutor(1) as pool:
        unused_f = pool.submit(rig_unused_parameters, preset, overrides, driven=kw["driven"], held=kw["held"])
        loops = hysteresis_loops(model, [dict(kw, energy=req.energy_balance) for kw, _ in cases], progress=progress,
                                 cancel=cancel)
        unused = unused_f.result()
    return {"model": preset.name, "loops": [mappers.loop_response(loop, echo) for loop, (_, echo) in zip(loops, cases)],
            "unused_parameters": list(unused)}


# ------------------------------------------------------------------------- modes and Campbell
def run_modes(req, progress=None, cancel=None) -> dict:
    """POST /api/modes: linearise about the static equilibrium at the speed, then the modes (with
    amplitude_source='steady-state', each friction/clearance element at its steady-state amplitude)."""
    from dmflab.analyses.linear import linearize, modes, modes_at_steady_state

    preset, model, lin_kw, f_max = mappers.modes_inputs(req)
    if req.amplitude_source == "steady-state":
        res = modes_at_steady_state(model, stiffness=lin_kw["stiffness"], measure=req.amplitude_measure, f_max=f_max,
                                    cancel=cancel)
    else:
        res = modes(linearize(model, **lin_kw), f_max=f_max)
    return mappers.modes_response(preset, model, res)


def run_campbell(req, progress=None, cancel=None) -> dict:
    """POST /api/campbell (one core call: bounded by the schema's 60 speeds, not by cancel)."""
    from dmflab.analyses.linear import campbell

    preset, model, speeds, kw = mappers.campbell_inputs(req)
    return mappers.campbell_response(preset, campbell(model, speeds, cancel=cancel, **kw))


# ------------------------------------------------------------------------ rig back-calculation
def run_back_calculation(req, progress=None, cancel=None) -> dict:
    """POST /api/rig/back-calculation: from the measurement given, or from the model's simulated
    periodic steady state (torque-meter torque and primary speed over one revolution)."""
    from dmflab.analyses.rig import rig_back_calculation
    from dmflab.analyses.steady_state import periodic_steady_state
    from dmflab.solvers.assembly import assemble

    preset, model, rig, meas = mappers.back_calculation_inputs(req)
    if meas is not None:
        t, tau, w = meas
        mean_speed, source = float(np.mean(w)), "measured"
    else:
        ss = periodic_steady_state(assemble(model), 2 * math.pi / model.speed, tol=1e-5, samples=256,
                                   observe=["k_tm.torque", "primary.speed"], cancel=cancel)
        t, tau, w = ss.time[:-1], ss.signal("k_tm.torque")[:-1], ss.signal("primary.speed")[:-1]
        mean_speed, source = float(model.speed), "simulated"
    try:
        bc = rig_back_calculation(t, tau, w, mean_speed=mean_speed, n_harmonics=int(req.harmonics), **rig)
    except ParameterError as exc:
        if exc.parameter != "time" or meas is None:
            raise
        raise field_error("body.measurement.time_s", exc.rule, detail=str(exc)) from None
    return mappers.back_calculation_response(preset, bc, source=source, mean_speed=mean_speed)


# ----------------------------------------------------------------------------------- sweeps
def _in_dask_worker() -> bool:
    try:
        from distributed import get_worker

        get_worker()
        return True
    except (ImportError, ValueError):
        return False


def _with_sweep_executor(fn):
    """Call fn(executor) with the executor the sweep's independent series should use: on a Dask
    worker, the cluster's (the job's task secedes while its series run elsewhere); in a local pool
    worker, None — the pool's processes are the parallelism, a nested pool would oversubscribe."""
    if _in_dask_worker():
        from distributed import worker_client

        with worker_client() as client:
            return fn(client.get_executor(pure=False))
    return fn(None)


def run_dynamic_stiffness(req, progress=None, cancel=None) -> dict:
    """The `dynamic-stiffness` job: dynamic_stiffness_sweep with progress and cancel passed through."""
    from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep

    preset, model, kw = mappers.dynamic_stiffness_inputs(req)
    sw = _with_sweep_executor(lambda ex: dynamic_stiffness_sweep(model, executor=ex, progress=progress,
                                                                 cancel=cancel, **kw))
    return mappers.dynamic_stiffness_response(preset, sw)


def run_order_track(req, progress=None, cancel=None) -> dict:
    """The `order-track` job: stepped steady states at each speed, once per load value (on a Dask
    worker, contiguous runs of speeds in parallel on the cluster)."""
    from dmflab.analyses.order_tracking import order_track

    preset, load_name, cases, kw = mappers.order_track_cases(req)
    n = len(cases)
    results = []
    for i, (load, model) in enumerate(cases):
        if cancel is not None and cancel():
            raise Cancelled("order track cancelled")
        sub = _scaled(progress, i / n, (i + 1) / n)
        if sub is not None and load is not None:
            sub = (lambda f, msg="", s=sub, v=load: s(f, f"{load_name} = {v:g}: {msg}"))
        results.append((load, _with_sweep_executor(
            lambda ex, model=model, sub=sub: order_track(model, progress=sub, cancel=cancel, executor=ex, **kw))))
    return mappers.order_track_response(preset, results, load_parameter=load_name)


def run_run_up(req, progress=None, cancel=None) -> dict:
    """The `run-up` job: one simulated run-up, orders in the angle domain."""
    from dmflab.analyses.order_tracking import run_up

    preset, model, kw = mappers.run_up_inputs(req)
    tr = run_up(model, progress=_scaled(progress, 0.0, 0.95), cancel=cancel, **kw)
    return mappers.order_track_response(preset, [(None, tr)])


def run_observer(req, progress=None, cancel=None) -> dict:
    """The `observer` job: launch_demo (simulated launch, observer estimate, error by speed band)."""
    from dmflab.analyses.observer import launch_demo

    preset, model, kw, max_samples = mappers.observer_inputs(req)
    r = launch_demo(model, progress=_scaled(progress, 0.0, 0.9), cancel=cancel, **kw)
    return mappers.observer_response(preset, r, max_samples)


# ------------------------------------------------------------------------------------ diagnosis
def _datasets_dir():
    from .jobs import worker

    if worker.CURRENT_JOB_DIR is None:
        raise field_error("body.dataset", "datasets are read by jobs only")
    return worker.CURRENT_JOB_DIR.parent.parent / "datasets"


def run_diagnose(req, progress=None, cancel=None) -> dict:
    """The `diagnose` job: dmflab.diagnosis.diagnose on the dataset's original file (or the CSV given);
    on a Dask worker the candidates' cross-validations spread over the cluster."""
    from dmflab.diagnosis import diagnose

    from dmflab.errors import MeasurementError

    from .problems import ApiProblem

    text, kw = mappers.diagnose_inputs(req, _datasets_dir() if req.dataset is not None else None)
    try:
        rep = _with_sweep_executor(lambda ex: diagnose(text, executor=ex, progress=progress, cancel=cancel, **kw))
    except MeasurementError as exc:
        err = {"field": "body.dataset" if req.dataset is not None else "body.csv", "rule": str(exc)}
        if exc.row is not None:
            err["row"] = exc.row
        if exc.column is not None:
            err["column"] = exc.column
        raise ApiProblem(422, "malformed-measurement", "Malformed measurement", str(exc), errors=[err]) from None
    return mappers.diagnose_response(rep)


# ------------------------------------------------------------------------------ parameter study
def _study_run(preset, overrides, spec):
    """(names, units, values) of one run's response."""
    model = preset.build(overrides)
    if spec.analysis == "modes":
        from dmflab.analyses.linear import linearize, modes

        if spec.speed_rpm is not None:
            model = model.with_speed(spec.speed_rpm * math.pi / 30)
        r = modes(linearize(model, friction=spec.friction), f_max=spec.f_max_Hz)
        f = list(r.modal_frequencies[:spec.n_modes]) + [math.nan] * max(0, spec.n_modes - len(r.modal_frequencies))
        return [f"f{i + 1}_Hz" for i in range(spec.n_modes)], ["Hz"] * spec.n_modes, f
    loop = hysteresis_loop(model, amplitude=math.radians(spec.amplitude_deg), frequency=spec.frequency_Hz,
                           pretwist=math.radians(spec.pretwist_deg), speed=spec.speed_rpm * math.pi / 30,
                           samples=spec.samples)
    m = loop.metrics
    k = math.pi / 180
    return (["dynamic_stiffness_Nm_per_deg", "lag_deg", "loop_area_J", "drive_work_J", "secant_stiffness_Nm_per_deg"],
            ["N·m/°", "°", "J", "J", "N·m/°"],
            [m.dynamic_stiffness * k, math.degrees(m.lag_angle), m.loop_area, loop.drive_work,
             m.secant_stiffness * k])


def run_parameter_study(req, progress=None, cancel=None) -> dict:
    """The `parameter-study` job: every run of the design, its response, and the main effects of a
    two-level design (dmflab.calibration.main_effects)."""
    from dmflab.calibration import main_effects

    if req.design == "table-2":
        return _table_2_study(req, progress, cancel)
    preset, base, design = mappers.study_design(req)
    names = units_ = None
    rows = []
    n = len(design.runs)
    for i, run in enumerate(design.runs):
        if cancel is not None and cancel():
            raise Cancelled("parameter study cancelled")
        try:
            names, units_, y = _study_run(preset, {**base, **run}, req.response)
        except ParameterError as exc:
            raise field_error("body.factors", f"run {i + 1} ({run}): {exc.rule}", detail=str(exc)) from None
        rows.append(y)
        if progress is not None:
            progress((i + 1) / n, f"run {i + 1} of {n}")
    effects = main_effects(design, rows) if design.kind.startswith("2^") else None
    return mappers.study_response(preset, design, names, units_, rows, effects)


def _table_2_study(req, progress, cancel) -> dict:
    """003 Table 2 (dmflab.calibration.driveline.factorial_mode_study) over the model's other values."""
    from dmflab.calibration.driveline import factorial_mode_study

    preset, base, kw = mappers.table_2_inputs(req)
    try:
        st = factorial_mode_study(base=base, progress=progress, cancel=cancel, **kw)
    except ParameterError as exc:
        if exc.parameter == "static_load":
            raise field_error("body.static_load_Nm", exc.rule, detail=str(exc)) from None
        raise
    return mappers.table_2_response(preset, st)


def run_calibration(req, progress=None, cancel=None) -> dict:
    """The `calibration` job: dmflab.calibration.identify over the chosen preset parameters with the
    targets' residuals; before/after curves of every target."""
    from dmflab.calibration import identify
    from dmflab.calibration.targets import PresetResiduals, comparison

    preset, base, bounds, x0, targets = mappers.calibration_inputs(req, _datasets_dir())
    res = PresetResiduals(preset, base, targets)
    before = res.simulate(x0)
    if cancel is not None and cancel():
        raise Cancelled("calibration cancelled")
    ident = identify(res, bounds=bounds, x0=x0, global_search="de" if req.global_search else None,
                     maxiter=int(req.max_iterations), max_nfev=int(req.max_iterations), seed=int(req.seed),
                     progress=_scaled(progress, 0.02, 0.95), cancel=cancel)
    after = res.simulate(ident.values)
    comparisons = [comparison(t, b, a) for t, b, a in zip(targets, before, after)]
    return mappers.calibration_response(preset, ident, x0, comparisons)


def run_engine_start(req, progress=None, cancel=None) -> dict:
    """The `engine-start` job: engine start or stop through the DMF resonance."""
    from dmflab.analyses.engine_start import engine_start

    name, kw = mappers.engine_start_inputs(req)
    r = engine_start(name, progress=_scaled(progress, 0.0, 0.97), cancel=cancel, **kw)
    return mappers.engine_start_response(r)

