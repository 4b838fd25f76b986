"""`dmflab frequency-response`: nonlinear frequency response by harmonic-balance continuation.

    dmflab frequency-response --model duffing --signal rotor.angle --from-hz 25 --to-hz 45 --continuation --json

prints one JSON object: `branches` (each with `points`: {value, frequency_Hz, amplitude, stable,
max_multiplier}, `folds`, `bifurcations`) and `folds` ({frequency_Hz, amplitude, value}); `amplitude`
is the first-harmonic amplitude of the signal in its SI unit (rad, rad/s, N·m). `--parameter NAME`
continues in a preset parameter (from --from-value to --to-value, in the parameter's unit) at a fixed
excitation frequency (--frequency-hz) or, for an order-excited model, a fixed --speed-rpm. Without
--continuation: a plain up-sweep of --points frequencies, each warm-started from the previous.
`--period-two` (with --continuation) switches onto the period-2 branch at every period doubling and
follows it too: each branch has `period` (1 or 2) and `label`; a period-2 point's `amplitude` is the
ω/2 component (the first harmonic of its period 2T), `amplitude_excitation` the component at ω.
"""

from __future__ import annotations

import dataclasses
import math

from ..cli import add_model_args, model_from_args, register
from ..errors import ParameterError
from ..units import RPM
from .frequency_response import frequency_response, frequency_response_json, is_order_excited


def _args(p):
    add_model_args(p)
    p.add_argument(
        "--signal", required=True, help="signal whose first-harmonic amplitude is reported, e.g. rotor.angle"
    )
    p.add_argument("--from-hz", type=float, default=None, help="start of the frequency range [Hz]")
    p.add_argument("--to-hz", type=float, default=None, help="end of the frequency range [Hz]")
    p.add_argument(
        "--continuation",
        action="store_true",
        help="pseudo-arclength continuation through folds (default: a plain up-sweep)",
    )
    p.add_argument(
        "--parameter",
        default=None,
        metavar="NAME",
        help="continue in this preset parameter instead of the frequency (see --from-value/--to-value)",
    )
    p.add_argument("--from-value", type=float, default=None, help="start of the parameter range [parameter's unit]")
    p.add_argument("--to-value", type=float, default=None, help="end of the parameter range [parameter's unit]")
    p.add_argument(
        "--frequency-hz",
        type=float,
        default=None,
        help="excitation frequency for --parameter [Hz] (default: the model's)",
    )
    p.add_argument(
        "--speed-rpm",
        type=float,
        default=None,
        help="mean speed [rpm]: the operating point of an order-excited model for --parameter",
    )
    p.add_argument(
        "--order",
        type=float,
        default=None,
        help="order of the response period 2π/(q·Ω) for an order-excited model (default: its lowest order)",
    )
    p.add_argument("--harmonics", type=int, default=5, help="harmonics retained (default 5)")
    p.add_argument("--max-points", type=int, default=200, help="most points of a continued branch (default 200)")
    p.add_argument("--points", type=int, default=101, help="points of a plain sweep (default 101)")
    p.add_argument(
        "--period-two",
        action="store_true",
        help="with --continuation: at every period doubling on the branch, also follow the period-2 "
        "branch born there (one more branch each, labelled 'period 2'; its amplitude is the "
        "ω/2 component)",
    )


def _run(args):
    preset, overrides, model = model_from_args(args)
    if args.period_two and not args.continuation:
        raise ParameterError("--period-two", "needs --continuation (a plain sweep does not locate period doublings)")
    kw = dict(
        signal=args.signal,
        continuation=args.continuation,
        n_harmonics=args.harmonics,
        max_points=args.max_points,
        n_sweep=args.points,
        order=args.order,
        period_two=args.period_two,
    )
    if args.speed_rpm is not None:
        if not (math.isfinite(args.speed_rpm) and args.speed_rpm >= 0):
            raise ParameterError("--speed-rpm", "must be a finite speed ≥ 0 rpm", args.speed_rpm)
        model = dataclasses.replace(model, speed=args.speed_rpm * RPM)
    if args.parameter is None:
        for opt in ("from_value", "to_value", "frequency_hz"):
            if getattr(args, opt) is not None:
                raise ParameterError(f"--{opt.replace('_', '-')}", "is used only with --parameter")
        if args.speed_rpm is not None and is_order_excited(model):
            raise ParameterError(
                "--speed-rpm",
                "an order-excited model's frequency response is a sweep in speed "
                "(frequency = order × speed): give --speed-rpm only with --parameter",
            )
        if args.from_hz is None or args.to_hz is None:
            raise ParameterError("--from-hz", "a frequency response needs --from-hz and --to-hz [Hz]")
        if not args.from_hz < args.to_hz:
            raise ParameterError("--from-hz", f"must be below --to-hz ({args.to_hz:g} Hz)", args.from_hz)
        res = frequency_response(model, from_hz=args.from_hz, to_hz=args.to_hz, **kw)
    else:
        name = args.parameter
        if name not in preset.names:
            raise ParameterError(
                "--parameter", f"unknown parameter of {preset.name}; choose one of {', '.join(preset.names)}", name
            )
        spec = preset.parameter(name)
        if args.from_value is None or args.to_value is None:
            raise ParameterError("--from-value", f"--parameter needs --from-value and --to-value [{spec.unit}]")
        if not args.from_value < args.to_value:
            raise ParameterError(
                "--from-value", f"must be below --to-value ({args.to_value:g} {spec.unit})", args.from_value
            )
        for v in (args.from_value, args.to_value):
            spec.check(v)  # the parameter's own rule (positive, nonnegative, ...) names it

        def model_for(value):
            m = preset.build({**overrides, name: value})
            return dataclasses.replace(m, speed=args.speed_rpm * RPM) if args.speed_rpm is not None else m

        res = frequency_response(
            model_for(args.from_value),
            parameter=name,
            value_range=(args.from_value, args.to_value),
            model_for=model_for,
            frequency_hz=args.frequency_hz,
            speed_rpm=args.speed_rpm,
            **kw,
        )
        res = dataclasses.replace(res, unit=spec.unit)
    out = frequency_response_json(res)
    out["model"] = preset.name
    out["parameters"] = preset.values(overrides)
    return out


register(
    "frequency-response",
    "nonlinear frequency response (harmonic balance, continuation through folds, Hill stability)",
    _args,
    _run,
)
