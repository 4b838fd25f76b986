"""CLI commands of the analyses: engineering-unit options, one JSON object out."""

from __future__ import annotations

import math

import numpy as np

from ..cli import add_model_args, model_from_args, register
from ..errors import ParameterError
from ..units import DEG, RPM


def parse_values(text: str, name: str) -> np.ndarray:
    """'1,2,5' or 'start:stop:step' (inclusive) → array."""
    try:
        if ":" in text:
            a, b, c = (float(x) for x in text.split(":"))
            if c <= 0 or b < a:
                raise ValueError
            n = int(math.floor((b - a) / c + 1e-9)) + 1
            if n > 100_000:
                raise ValueError
            return a + c * np.arange(n)
        vals = np.array([float(x) for x in text.split(",") if x.strip()])
    except ValueError:
        raise ParameterError(name, "expects comma-separated numbers or start:stop:step", text) from None
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        raise ParameterError(name, "expects finite numbers", text)
    return vals


def _loop_dict(loop):
    m = loop.metrics
    return dict(
        speed_rpm=loop.speed / RPM,
        amplitude_deg=loop.amplitude / DEG,
        frequency_Hz=loop.frequency,
        pretwist_deg=loop.pretwist / DEG,
        twist_deg=(loop.twist / DEG).tolist(),
        torque_Nm=loop.torque.tolist(),
        metrics=dict(
            loop_area_J=m.loop_area,
            complex_stiffness_Nm_per_deg=m.complex_stiffness * DEG,
            dynamic_stiffness_Nm_per_deg=m.dynamic_stiffness * DEG,
            lag_deg=m.lag_angle / DEG,
            phase_deg=m.phase / DEG,
            secant_stiffness_Nm_per_deg=m.secant_stiffness * DEG,
            torque_at_zero_Nm=m.torque_at_zero,
            width_at_zero_Nm=m.width_at_zero,
        ),
        drive_work_J=loop.drive_work,
        energy_balance=None if loop.energy is None else loop.energy.as_dict(),
        steady=dict(kind=loop.steady_kind, converged=loop.converged, periods=loop.periods),
    )


# ---------------------------------------------------------------- hysteresis
def _hyst_args(p):
    add_model_args(p)
    p.add_argument("--amplitude-deg", type=float, required=True)
    p.add_argument("--frequency-hz", type=float, required=True)
    p.add_argument("--pretwist-deg", type=float, default=0.0)
    p.add_argument("--speed-rpm", default=None, help="one speed or a list (loops overlaid); default: the model's")
    p.add_argument("--driven", default=None)
    p.add_argument("--held", default=None)
    p.add_argument("--samples", type=int, default=360)


def _hyst_run(args):
    from .hysteresis import hysteresis_loop

    _, _, model = model_from_args(args)
    speeds = parse_values(args.speed_rpm, "--speed-rpm") if args.speed_rpm else [model.speed / RPM]
    loops = [
        hysteresis_loop(
            model,
            amplitude=args.amplitude_deg * DEG,
            frequency=args.frequency_hz,
            pretwist=args.pretwist_deg * DEG,
            speed=float(s) * RPM,
            driven=args.driven,
            held=args.held,
            samples=args.samples,
        )
        for s in speeds
    ]
    return {"model": model.name, "loops": [_loop_dict(l) for l in loops]}


register("hysteresis", "torque–twist loop(s) on the torsion rig (002 §4.1, 001 §III)", _hyst_args, _hyst_run)


def _run_loop_args(p):
    add_model_args(p)
    p.add_argument("--speed-rpm", type=float, default=None)
    p.add_argument("--max-order", type=float, default=12.0, help="order filter (000 Fig 8: 12); 0 = none")


def _run_loop_run(args):
    from .hysteresis import running_loop

    _, _, model = model_from_args(args)
    loop = running_loop(
        model, speed=None if args.speed_rpm is None else args.speed_rpm * RPM, max_order=args.max_order or None
    )
    return {"model": model.name, "loop": _loop_dict(loop)}


register(
    "running-loop",
    "loop of the running DMF: torque into the secondary vs relative displacement (000 Fig 8)",
    _run_loop_args,
    _run_loop_run,
)


# ---------------------------------------------------------------- dynamic stiffness
def _ds_args(p):
    add_model_args(p)
    p.add_argument("--frequencies-hz", default="1:30:1")
    p.add_argument("--amplitudes-deg", default="2.5,3.5,5")
    p.add_argument("--pretwists-deg", default="20")
    p.add_argument("--speed-rpm", type=float, default=None)
    p.add_argument("--method", default="auto", choices=["auto", "harmonic-balance", "integration", "receptance"])


def _ds_run(args):
    from .dynamic_stiffness import dynamic_stiffness_sweep

    _, _, model = model_from_args(args)
    sw = dynamic_stiffness_sweep(
        model,
        frequencies=parse_values(args.frequencies_hz, "--frequencies-hz"),
        amplitudes=parse_values(args.amplitudes_deg, "--amplitudes-deg") * DEG,
        pretwists=parse_values(args.pretwists_deg, "--pretwists-deg") * DEG,
        speed=None if args.speed_rpm is None else args.speed_rpm * RPM,
        method=args.method,
    )
    out = dict(
        model=model.name,
        frequencies_Hz=sw.frequencies,
        amplitudes_deg=sw.amplitudes / DEG,
        pretwists_deg=sw.pretwists / DEG,
        k_dyn_Nm_per_deg=sw.dynamic_stiffness * DEG,
        k_complex_Nm_per_deg=sw.complex_stiffness * DEG,
        lag_deg=sw.lag_angle / DEG,
        phase_deg=sw.phase / DEG,
        kinds=sw.kinds.tolist(),
        method=sw.method,
        mean_periods_per_point=sw.mean_periods_per_point,
    )
    if sw.analytic is not None:
        out["analytic_k_dyn_Nm_per_deg"] = sw.analytic.real * DEG
        out["analytic_phase_deg"] = np.degrees(np.angle(sw.analytic))
    return out


register("dynamic-stiffness", "dynamic stiffness and lag angle sweeps (002 §4.2, SAE J1085)", _ds_args, _ds_run)


# ---------------------------------------------------------------- order tracks
def _ot_args(p):
    add_model_args(p)
    p.add_argument("--speeds-rpm", required=True, help="e.g. 100:1200:25")
    p.add_argument("--orders", default="2")
    p.add_argument("--signals", default="secondary.speed", help="';'-separated; a difference 'a - b' is allowed")
    p.add_argument("--normalise", default=None, help="torque signal whose mean normalises the tracks (003 §3)")


def _ot_run(args):
    from .order_tracking import order_track

    _, _, model = model_from_args(args)
    sigs = [s.strip() for s in args.signals.split(";") if s.strip()]
    tr = order_track(
        model,
        speeds=parse_values(args.speeds_rpm, "--speeds-rpm") * RPM,
        orders=parse_values(args.orders, "--orders"),
        signals=sigs,
        normalise=args.normalise,
    )
    return dict(model=model.name, **tr.as_dict())


register("order-track", "stepped-speed order tracks from periodic steady states", _ot_args, _ot_run)


def _ru_args(p):
    add_model_args(p)
    p.add_argument("--from-rpm", type=float, required=True)
    p.add_argument("--to-rpm", type=float, required=True)
    p.add_argument("--rate-rpm-per-s", type=float, default=14.0, help="003: 14 rpm/s")
    p.add_argument("--orders", default="2")
    p.add_argument("--signals", default="secondary.speed")
    p.add_argument("--window-revs", type=int, default=8)


def _ru_run(args):
    from .order_tracking import run_up

    _, _, model = model_from_args(args)
    sigs = [s.strip() for s in args.signals.split(";") if s.strip()]
    tr = run_up(
        model,
        speed_start=args.from_rpm * RPM,
        speed_end=args.to_rpm * RPM,
        rate=args.rate_rpm_per_s * RPM,
        orders=parse_values(args.orders, "--orders"),
        signals=sigs,
        window_revs=args.window_revs,
    )
    return dict(model=model.name, **tr.as_dict())


register("run-up", "simulated slow run-up analysed in the angle domain (003)", _ru_args, _ru_run)


# ---------------------------------------------------------------- modes and Campbell
def _modes_args(p):
    add_model_args(p)
    p.add_argument("--speed-rpm", type=float, default=None)
    p.add_argument(
        "--friction",
        default="stuck",
        choices=["stuck", "sliding", "equivalent"],
        help="stuck, sliding, or equivalent: friction and clearance elements by their describing "
        "function at the twist amplitude --amplitude-deg / --element-amplitude",
    )
    p.add_argument("--stiffness", default="tangent", choices=["tangent", "secant"])
    p.add_argument(
        "--amplitude-deg",
        type=float,
        default=None,
        help="friction=equivalent: twist amplitude across every friction/clearance element [°]",
    )
    p.add_argument(
        "--element-amplitude",
        action="append",
        default=[],
        metavar="NAME=DEG",
        help="friction=equivalent: twist amplitude of one element [°] (repeatable)",
    )
    p.add_argument(
        "--amplitude",
        default="given",
        choices=["given", "steady-state"],
        help="friction=equivalent: the amplitudes given (--amplitude-deg / --element-amplitude) or each "
        "element's own twist in the periodic steady state of the operating point (--speed-rpm and "
        "the preset's excitation, e.g. --set throttle=0.2, or a rig preset's --set amplitude=… "
        "--set frequency=…)",
    )
    p.add_argument(
        "--amplitude-measure",
        default=None,
        choices=["half-range", "first-harmonic"],
        help="--amplitude steady-state: half the peak-to-peak twist (default) or its largest harmonic",
    )
    p.add_argument("--f-max-hz", type=float, default=300.0)


def _linear_kw(args, model) -> dict:
    """linearize keywords from the CLI options (amplitudes in rad, element names checked)."""
    from .linear import equivalent_elements

    kw = dict(friction=args.friction, stiffness=args.stiffness)
    per = {}
    names = equivalent_elements(model)
    for item in args.element_amplitude:
        name, sep, val = item.partition("=")
        try:
            per[name.strip()] = float(val) * DEG
        except ValueError:
            sep = ""
        if not sep or not name.strip() or not (math.isfinite(per[name.strip()]) and per[name.strip()] > 0):
            raise ParameterError("--element-amplitude", "expects NAME=DEG with a finite amplitude > 0", item)
        if name.strip() not in names:
            raise ParameterError(
                "--element-amplitude",
                f"names no friction or clearance element of the model (those are: {', '.join(names) or 'none'})",
                item,
            )
    if args.amplitude_deg is not None and not (math.isfinite(args.amplitude_deg) and args.amplitude_deg > 0):
        raise ParameterError("--amplitude-deg", "must be a finite twist amplitude > 0 [°]", args.amplitude_deg)
    if args.amplitude == "steady-state":
        if args.friction != "equivalent":
            raise ParameterError(
                "--amplitude", "steady-state amplitudes only apply to --friction equivalent", args.amplitude
            )
        if args.amplitude_deg is not None or per:
            raise ParameterError("--amplitude-deg", "give a twist amplitude or --amplitude steady-state, not both")
        return kw
    if args.amplitude_measure is not None:
        raise ParameterError("--amplitude-measure", "only applies to --amplitude steady-state", args.amplitude_measure)
    if args.friction == "equivalent":
        if args.amplitude_deg is None and not per:
            raise ParameterError("--amplitude-deg", "friction=equivalent needs a twist amplitude")
        kw.update(amplitude=None if args.amplitude_deg is None else args.amplitude_deg * DEG, amplitudes=per)
    elif args.amplitude_deg is not None or per:
        raise ParameterError("--amplitude-deg", "a twist amplitude only applies to --friction equivalent")
    return kw


def _modes_run(args):
    from .linear import linearize, modes, modes_at_steady_state

    _, _, model = model_from_args(args)
    if args.speed_rpm is not None:
        model = model.with_speed(args.speed_rpm * RPM)
    kw = _linear_kw(args, model)
    if args.amplitude == "steady-state":
        r = modes_at_steady_state(
            model, stiffness=args.stiffness, measure=args.amplitude_measure or "half-range", f_max=args.f_max_hz
        )
    else:
        r = modes(linearize(model, **kw), f_max=args.f_max_hz)
    return dict(model=model.name, speed_rpm=model.speed / RPM, **r.as_dict())


register("modes", "linearised natural frequencies, damping and mode shapes", _modes_args, _modes_run)


def _camp_args(p):
    _modes_args(p)
    p.add_argument("--speeds-rpm", required=True)
    p.add_argument("--orders", default="0.5,1,1.5,2,4")
    p.add_argument(
        "--steady-state-speeds",
        type=int,
        default=None,
        help="--amplitude steady-state: solve the steady state at this many speeds (spread evenly, ends "
        "included) and interpolate the amplitudes between them (default: every speed)",
    )


def _camp_run(args):
    from .linear import campbell

    _, _, model = model_from_args(args)
    kw = _linear_kw(args, model)
    if args.amplitude == "steady-state":
        kw.update(
            amplitude_source="steady-state",
            measure=args.amplitude_measure or "half-range",
            steady_state_speeds=args.steady_state_speeds,
        )
    elif args.steady_state_speeds is not None:
        raise ParameterError(
            "--steady-state-speeds", "only applies to --amplitude steady-state", args.steady_state_speeds
        )
    c = campbell(
        model,
        parse_values(args.speeds_rpm, "--speeds-rpm") * RPM,
        orders=tuple(parse_values(args.orders, "--orders")),
        f_max=args.f_max_hz,
        **kw,
    )
    return dict(model=model.name, **c.as_dict())


register("campbell", "Campbell diagram: modes against engine speed with engine orders", _camp_args, _camp_run)


# ---------------------------------------------------------------- rig back-calculation and observer
def _bc_args(p):
    add_model_args(p, default="heavy-duty-rig")
    p.add_argument("--speed-rpm", type=float, default=None)
    p.add_argument(
        "--csv",
        default=None,
        help="measured steady state: columns time_s, torque_meter_Nm, primary_speed_rad_s "
        "(default: simulate the heavy-duty-rig preset)",
    )
    p.add_argument("--harmonics", type=int, default=8)


def _bc_run(args):
    from ..measurements.csv import read_csv_columns
    from ..solvers.assembly import assemble
    from .rig import rig_back_calculation
    from .steady_state import periodic_steady_state

    preset, overrides, model = model_from_args(args)
    if args.speed_rpm is not None:
        model = model.with_speed(args.speed_rpm * RPM)
    p = preset.si_values(overrides)
    for name in ("j_tm", "k_fw1", "k_tm", "j_prop", "k_prop"):
        if name not in p:
            raise ParameterError("--model", f"needs a rig model with {name} (use heavy-duty-rig)")
    if args.csv:
        cols = read_csv_columns(args.csv, ["time_s", "torque_meter_Nm", "primary_speed_rad_s"])
        t, tau, w = cols["time_s"], cols["torque_meter_Nm"], cols["primary_speed_rad_s"]
    else:
        ss = periodic_steady_state(
            assemble(model), 2 * math.pi / model.speed, tol=1e-5, samples=256, observe=["k_tm.torque", "primary.speed"]
        )
        t, tau, w = ss.time[:-1], ss.signal("k_tm.torque")[:-1], ss.signal("primary.speed")[:-1]
    bc = rig_back_calculation(
        t,
        tau,
        w,
        mean_speed=float(np.mean(w)) if args.csv else model.speed,
        j_tm=p["j_tm"],
        k_fw1=p["k_fw1"],
        k_tm=p["k_tm"],
        j_prop=p["j_prop"],
        k_prop=p["k_prop"],
        n_harmonics=args.harmonics,
    )
    return dict(model=model.name, **bc.as_dict())


register(
    "back-calculation", "rig displacements from torque-meter torque and primary speed (000 eqs 2–8)", _bc_args, _bc_run
)


def _obs_args(p):
    add_model_args(p, default="arc-spring-5-mass")
    p.add_argument("--from-rpm", type=float, default=900.0)
    p.add_argument("--to-rpm", type=float, default=4500.0)
    p.add_argument("--duration-s", type=float, default=4.0)
    p.add_argument("--engine-torque-nm", type=float, default=150.0)
    p.add_argument("--decimate", type=int, default=10, help="keep every n-th sample in the output")


def _obs_run(args):
    from .observer import launch_demo

    _, _, model = model_from_args(args)
    r = launch_demo(
        model,
        start_rpm=args.from_rpm,
        end_rpm=args.to_rpm,
        duration=args.duration_s,
        engine_torque=args.engine_torque_nm,
    )
    k = max(1, args.decimate)
    return dict(
        model=model.name,
        time_s=r.time[::k],
        speed_rpm=r.speed_rpm[::k],
        true_clutch_Nm=r.true_clutch[::k],
        est_clutch_Nm=r.est_clutch[::k],
        true_engine_Nm=r.true_engine[::k],
        est_engine_Nm=r.est_engine[::k],
        rms_error_clutch_Nm=r.rms_error_clutch,
        rms_error_engine_Nm=r.rms_error_engine,
        c_Nm_per_rad=r.c,
        error_by_speed=[dict(from_rpm=a, to_rpm=b, rms_Nm=e, relative=q) for a, b, e, q in r.error_by_speed],
        stiffness_by_speed=[dict(speed_rpm=a, k_Nm_per_rad=b) for a, b in r.stiffness_by_speed],
    )


register("observer", "torque observer (001 eqs 18a–d) on a simulated engine launch", _obs_args, _obs_run)


from . import coexisting_cli  # noqa: E402,F401  (registers `dmflab coexisting`)
