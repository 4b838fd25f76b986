"""`dmflab engine-start`: engine start or stop through the DMF resonance."""

from __future__ import annotations

from ..cli import register
from ..errors import ParameterError
from .engine_start import ASSUMED, CASES, PRESETS, StartSettings, engine_start

# CLI option -> StartSettings field (units as in ASSUMED)
_OPTIONS = {
    "starter-torque": "starter_stall_torque", "starter-free-rpm": "starter_free_rpm", "starter-off-s": "starter_off_s",
    "fuel-on-s": "fuel_on_s", "idle-rpm": "idle_rpm", "governor-gain": "governor_gain", "max-fuel": "max_fuel",
    "friction-torque": "friction_torque", "fuel-cut-s": "fuel_cut_s", "stop-angle-deg": "stop_angle_deg",
    "downstream-inertia": "downstream_inertia", "intake-pressure": "intake_pressure", "polytropic": "polytropic",
}


def _args(p):
    p.add_argument("--model", default="arc-spring-5-mass", choices=PRESETS, help="preset (default arc-spring-5-mass)")
    p.add_argument("--case", default="start", choices=CASES, help="start (cranking → idle) or stop (fuel cut → rest)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="override a preset parameter, VALUE in the parameter's unit (repeatable)")
    for opt, field in _OPTIONS.items():
        d, lo, hi, unit, why = ASSUMED[field]
        p.add_argument(f"--{opt}", type=float, default=None,
                       help=f"[{unit}] default {d:g}, plausible {lo:g}–{hi:g}: {why}")
    p.add_argument("--misfire", type=int, default=None, help="misfiring cylinder 1–4 (default none)")
    p.add_argument("--cylinder-factors", default=None, help="heat-release factor per cylinder, e.g. 1,1,1,0.9")
    p.add_argument("--duration", type=float, default=None, help="simulated time [s] (default 2 s start, cut + 2 s stop)")
    p.add_argument("--output-step", type=float, default=2.5e-4, help="output step [s]")
    p.add_argument("--histories", action="store_true", help="include the time histories and the envelope")


def _run(args):
    from ..models.parameters import parse_assignment
    from ..models.presets import get_preset

    preset = get_preset(args.model)
    overrides = dict(parse_assignment(s, preset) for s in args.sets)
    kw = {field: getattr(args, opt.replace("-", "_")) for opt, field in _OPTIONS.items()
          if getattr(args, opt.replace("-", "_")) is not None}
    if args.cylinder_factors:
        try:
            kw["cylinder_factors"] = tuple(float(x) for x in args.cylinder_factors.split(","))
        except ValueError:
            raise ParameterError("--cylinder-factors", "expects comma-separated numbers", args.cylinder_factors) from None
    if args.misfire is not None:
        kw["misfire"] = args.misfire
    r = engine_start(args.model, case=args.case, settings=StartSettings(**kw), overrides=overrides,
                     duration=args.duration, output_step=args.output_step)
    return r.as_dict(histories=args.histories)


register("engine-start", "engine start (starter cranking → idle) or stop (fuel cut → rest) through the DMF "
         "resonance: peak twist, stopper impacts, resonance crossing speed", _args, _run)
