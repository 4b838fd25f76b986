"""The `dmflab` command. Thin: parses engineering-unit options and calls the same functions as the API.

Every command accepts --json and then prints exactly one JSON object on stdout. Errors go to stderr
(and, with --json, as {"error": {...}} on stdout) with exit code 2; they name the parameter and rule.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable

import numpy as np

from .errors import DMFLabError, ParameterError

COMMANDS: dict[str, tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], dict], str]] = {}


def register(name: str, help_text: str, add_args: Callable, run: Callable) -> None:
    """Register a sub-command: `add_args(parser)` adds its options, `run(args)` returns a JSON-able dict."""
    COMMANDS[name] = (add_args, run, help_text)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def print_json(obj) -> None:
    sys.stdout.write(json.dumps(_jsonable(obj), allow_nan=False))
    sys.stdout.write("\n")


def add_model_args(p: argparse.ArgumentParser, default: str | None = None) -> None:
    p.add_argument("--model", required=default is None, default=default, help="preset name (see `dmflab models`)")
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a preset parameter, VALUE in the parameter's unit (repeatable)",
    )


def model_from_args(args):
    from .models.parameters import parse_assignment
    from .models.presets import get_preset

    preset = get_preset(args.model)
    overrides = dict(parse_assignment(s, preset) for s in args.sets)
    return preset, overrides, preset.build(overrides)


# ------------------------------------------------------------------------------------------ models
def _models_args(p):
    p.add_argument("--name", help="only this preset")


def _models_run(args):
    from .models.presets import PRESETS, get_preset

    presets = [get_preset(args.name)] if args.name else list(PRESETS.values())
    return {"models": [p.metadata() for p in presets]}


def _simulate_args(p):
    add_model_args(p)
    p.add_argument("--duration", type=float, required=True, help="simulated time [s]")
    p.add_argument("--output-step", type=float, default=None, help="output sampling step [s] (default: duration/1000)")
    p.add_argument(
        "--signals",
        default=None,
        help="comma-separated signals (e.g. primary.speed,S1.torque), 'all', or 'states'; "
        "default: the preset's main signals",
    )
    p.add_argument("--method", default="auto", choices=["auto", "dopri5", "rodas4"])
    p.add_argument("--rtol", type=float, default=1e-6)
    p.add_argument("--fixed-step", type=float, default=None, help="fixed step [s] (no error control)")


def _simulate_run(args):
    from .solvers.simulate import simulate

    preset, overrides, model = model_from_args(args)
    res = simulate(
        model,
        duration=args.duration,
        output_step=args.output_step,
        method=args.method,
        rtol=args.rtol,
        fixed_step=args.fixed_step,
    )
    if args.signals in (None, ""):
        names = list(preset.signals)
    elif args.signals == "all":
        names = list(res.signal_names)
    elif args.signals == "states":
        names = []
    else:
        names = [s.strip() for s in args.signals.split(",") if s.strip()]
        for n in names:
            res.signal(n)  # raises naming the unknown signal
    out = res.to_dict(names, include_states=args.signals == "states")
    out["parameters"] = preset.values(overrides)
    out["units"] = {
        "time_s": "s",
        "angle": "rad (deviation from the mean rotation)",
        "speed": "rad/s",
        "acceleration": "rad/s²",
        "torque": "N·m",
        "twist": "rad",
        "twist_rate": "rad/s",
    }
    return out


register("models", "list the presets with their parameter metadata", _models_args, _models_run)
register("simulate", "simulate a preset and print the result", _simulate_args, _simulate_run)


# The core's own command modules (analyses, calibration, diagnosis): imported on first use so that
# `import dmflab` stays light.
_CORE_COMMAND_MODULES = (
    "dmflab.analyses.cli_commands",
    "dmflab.analyses.engine_start_cli",
    "dmflab.analyses.frequency_response_cli",
    "dmflab.calibration.cli_commands",
    "dmflab.diagnosis.cli_commands",
)

# Other packages (the web service's `serve` and `token`) add commands through this entry-point group,
# so the core never names a module above it in the layering (docs/architecture.md).
ENTRY_POINT_GROUP = "dmflab.cli"


def _load_extensions() -> None:
    """Import the core's command modules, then every `dmflab.cli` entry point (each registers on import)."""
    import importlib
    from importlib.metadata import entry_points

    for mod in _CORE_COMMAND_MODULES:
        importlib.import_module(mod)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            ep.load()
        except ModuleNotFoundError as exc:
            # an extension whose optional dependencies are not installed adds no commands
            print(f"dmflab: commands of {ep.value} not available ({exc})", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    _load_extensions()
    parser = argparse.ArgumentParser(prog="dmflab", description="DMF Lab: dual mass flywheel dynamics")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (add_args, _run, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_args(p)
        if not any(a.dest == "json" for a in p._actions):
            p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _add, run, _ = COMMANDS[args.command]
    try:
        out = run(args)
    except DMFLabError as exc:
        err = {"type": type(exc).__name__, "message": str(exc)}
        if isinstance(exc, ParameterError):
            err.update(parameter=exc.parameter, rule=exc.rule)
        if getattr(args, "json", False):
            print_json({"error": err})
        print(f"dmflab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    if out is None:
        return 0
    try:
        if getattr(args, "json", False):
            print_json(out)
        else:
            _print_human(args.command, out)
        sys.stdout.flush()
    except BrokenPipeError:
        # the reader (e.g. `| head`) closed the pipe: not an error of ours
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 0


def _print_human(cmd: str, out: dict) -> None:
    if cmd == "models":
        for m in out["models"]:
            print(f"{m['name']}: {m['title']}  [{m['source']}]")
            for p in m["parameters"]:
                tag = " (assumed)" if p["assumed"] else ""
                print(
                    f"    {p['name']:16s} = {p['value']:<12g} {p['unit']:10s} [{p['low']:g} … {p['high']:g}]  {p['description']}{tag}"
                )
        return
    if cmd == "simulate":
        t = out["time_s"]
        print(
            f"{out['model']}: {len(t)} samples over {t[-1] - t[0]:.4g} s; {out['stats']['method']}, "
            f"{out['stats']['steps']} steps in {out['stats']['wall_time_s'] * 1e3:.1f} ms"
        )
        for name, vals in out["signals"].items():
            arr = np.asarray(vals)
            print(f"    {name:28s} min {arr.min():+.6g}  mean {arr.mean():+.6g}  max {arr.max():+.6g}")
        return
    print(json.dumps(_jsonable(out), indent=2))


if __name__ == "__main__":  # pragma: no cover
    # run through the package module so that extensions register into the same COMMANDS table
    from dmflab.cli import main as _main

    sys.exit(_main())
