"""CLI commands of the calibration: `calibrate` and `parameter-study`, --json."""

from __future__ import annotations

import math
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ..cli import register
from ..errors import ParameterError


def _progress(args):
    if getattr(args, "quiet", False):
        return None

    def show(frac, msg):
        print(f"\r[{frac * 100:5.1f} %] {msg[:90]:90s}", end="", file=sys.stderr, flush=True)
    return show


def _executor(args):
    n = getattr(args, "workers", 1)
    if n < 1 or n > 64:
        raise ParameterError("--workers", "must be between 1 and 64", n)
    return ProcessPoolExecutor(n) if n > 1 else None


def _bounds(items, preset):
    out = {}
    for text in items or ():
        try:
            name, rng = text.split("=", 1)
            lo, hi = (float(x) for x in rng.split(":"))
        except ValueError:
            raise ParameterError("--free", "expects NAME=LOW:HIGH (in the parameter's unit)", text) from None
        spec = preset.parameter(name.strip())
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise ParameterError(f"--free {name}", "needs finite LOW < HIGH", text)
        out[spec.name] = (lo, hi)
    return out


# ---------------------------------------------------------------- calibrate
def _cal_args(p):
    p.add_argument("case", choices=("fractional-002", "driveline-003"),
                   help="fractional-002: identify 002's [b, β, c_eq, c_e] from a noisy sweep of the model "
                        "(round trip); driveline-003: calibrate on the input shaft, validate on the ring gear "
                        "against tracks of a reference model (--measured-set)")
    p.add_argument("--noise", type=float, default=0.02, help="fractional-002: relative noise of the sweep")
    p.add_argument("--max-frequency-hz", type=float, default=60.0,
                   help="fractional-002: top of the 1 Hz sweep (002 used 30; c_e needs ~60, see calibration/fractional.py)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--measured-set", action="append", default=None, metavar="NAME=VALUE",
                   help="driveline-003: the reference model's overrides (default stiff_scale=3.4)")
    p.add_argument("--free", action="append", default=None, metavar="NAME=LOW:HIGH",
                   help="driveline-003: a parameter to calibrate (default stiff_scale=0.5:6)")
    p.add_argument("--speeds", type=int, default=33, help="driveline-003: speeds over 800-4000 rpm")
    p.add_argument("--workers", type=int, default=2, help="worker processes")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _cal_run(args):
    if args.case == "fractional-002":
        from .fractional import round_trip

        if not 0 <= args.noise < 0.5:
            raise ParameterError("--noise", "must lie in [0, 0.5)", args.noise)
        if not 5 <= args.max_frequency_hz <= 100:
            raise ParameterError("--max-frequency-hz", "must lie in [5, 100]", args.max_frequency_hz)
        res = round_trip(noise=args.noise, seed=args.seed, frequencies=np.arange(1.0, args.max_frequency_hz + 0.5),
                         progress=_progress(args))
        print(file=sys.stderr)
        return res.as_dict()
    from ..models import get_preset
    from ..models.parameters import parse_assignment
    from .driveline import SWEEP_RPM, calibrate_and_validate, driveline_tracks

    preset = get_preset("driveline-4cyl")
    if not 5 <= args.speeds <= 130:
        raise ParameterError("--speeds", "must lie in [5, 130]", args.speeds)
    ref = dict(parse_assignment(t, preset) for t in (args.measured_set or ["stiff_scale=3.4"]))
    free = _bounds(args.free or ["stiff_scale=0.5:6"], preset)
    speeds = np.linspace(*SWEEP_RPM, args.speeds)
    ex = _executor(args)
    try:
        measured = driveline_tracks(ref, speeds_rpm=speeds, executor=ex)
        rep = calibrate_and_validate(measured, parameters=free, executor=ex, progress=_progress(args))
    finally:
        if ex is not None:
            ex.shutdown()
    print(file=sys.stderr)
    out = rep.as_dict()
    out["measured_overrides"] = ref
    return out


register("calibrate", "identify parameters with uncertainty: 002 round trip or 003 calibration/validation",
         _cal_args, _cal_run)


# ---------------------------------------------------------------- parameter study
def _study_args(p):
    p.add_argument("--design", choices=("table2", "factorial", "oat", "grid"), default="table2",
                   help="table2: 003 Table 2 on driveline-4cyl (default); factorial: 2^k or 2^(k-p) with "
                        "--generator; oat: one-at-a-time; grid: full grid over --factor values")
    p.add_argument("--model", default="driveline-4cyl", help="preset (factorial, oat, grid)")
    p.add_argument("--factor", action="append", default=None, metavar="NAME=V1:V2[:V3...]",
                   help="a preset parameter and its levels in its unit (two for factorial designs)")
    p.add_argument("--generator", action="append", default=None, metavar="NAME=WORD",
                   help="factorial: a generated factor, e.g. J_rig=ABC")
    p.add_argument("--set", action="append", default=None, metavar="NAME=VALUE", help="fixed preset values")
    p.add_argument("--static-load-nm", type=float, default=100.0, help="table2: static load [N·m]")
    p.add_argument("--speed-rpm", type=float, default=1000.0, help="table2: steady speed [rpm]")
    p.add_argument("--f-max-hz", type=float, default=150.0, help="modes up to this frequency [Hz]")


def _levels(items):
    out = {}
    for text in items or ():
        try:
            name, vals = text.split("=", 1)
            levels = tuple(float(v) for v in vals.split(":"))
        except ValueError:
            raise ParameterError("--factor", "expects NAME=V1:V2[:V3...] (numbers in the parameter's unit)", text) from None
        if len(levels) < 1 or not all(math.isfinite(v) for v in levels):
            raise ParameterError(f"--factor {name}", "needs finite levels", text)
        out[name.strip()] = levels
    if not out:
        raise ParameterError("--factor", "name at least one factor for this design")
    return out


def _study_run(args):
    from .design import fractional_factorial, grid, one_at_a_time
    from .driveline import factorial_mode_study, mode_study

    if not 0 < args.f_max_hz <= 2000:
        raise ParameterError("--f-max-hz", "must lie in (0, 2000]", args.f_max_hz)
    if args.design == "table2":
        if not 600 <= args.speed_rpm <= 4500:
            raise ParameterError("--speed-rpm", "must lie in [600, 4500]", args.speed_rpm)
        return factorial_mode_study(static_load_Nm=args.static_load_nm, speed_rpm=args.speed_rpm,
                                    f_max=args.f_max_hz).as_dict()
    from ..models import get_preset
    from ..models.parameters import parse_assignment

    preset = get_preset(args.model)
    base = dict(parse_assignment(t, preset) for t in (args.set or ()))
    levels = _levels(args.factor)
    for name, vals in levels.items():
        spec = preset.parameter(name)
        for v in vals:
            spec.check(v)
    if args.design == "factorial":
        gens = {}
        for text in args.generator or ():
            name, _, word = text.partition("=")
            gens[name.strip()] = word.strip()
        design = fractional_factorial(levels, gens)
    elif args.design == "oat":
        design = one_at_a_time({k: preset.values(base)[k] for k in levels}, levels)
    else:
        design = grid(levels)
    return mode_study(args.model, design, base=base, f_max=args.f_max_hz).as_dict()


register("parameter-study", "linearised modes over a design: 003 Table 2 (default), factorial, one-at-a-time or "
         "grid, with main effects", _study_args, _study_run)
