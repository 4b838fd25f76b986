"""`dmflab diagnose MEASURED.csv --baseline EFFECT[,EFFECT...] --json`."""

from __future__ import annotations

from ..cli import register


def _args(p):
    p.add_argument("measured", help="CSV: torsion-rig tests, a dynamic stiffness table or order tracks (see docs/diagnosis.md)")
    p.add_argument("--baseline", default="", help="effects the model already has, comma-separated (empty: the linear "
                   "spring alone); vocabulary: viscous_damping, coulomb_friction, centrifugal_friction, "
                   "angle_dependent_friction, clearance, stiffening_stage, stiction, fractional_damping, spring_mass")
    p.add_argument("--model", default=None, help="preset for order tracks (e.g. driveline-4cyl)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter of the --model preset, VALUE in its unit (repeatable)")
    p.add_argument("--kind", default=None, choices=["torsion_rig", "dynamic_stiffness", "order_tracks"],
                   help="measurement type (default: from the header)")
    p.add_argument("--candidates", default=None, help="restrict the candidates (comma-separated; default: all)")
    p.add_argument("--max-steps", type=int, default=3, help="effects named one after another at most")
    p.add_argument("--delimiter", default=",", help="the CSV's field separator (';' for a German-locale export)")
    p.add_argument("--decimal", default=".", help="the CSV's decimal mark (',' for a German-locale export)")
    p.add_argument("--folds", type=int, default=4, help="cross-validation folds (over tests / conditions)")
    p.add_argument("--bins", type=int, default=64, help="phase bins per loop (multiple of 4)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="processes for the candidates (1: in this process)")
    p.add_argument("--no-curves", action="store_true", help="leave the measured/before/after curves out")


def _run(args):
    from .effects import parse_effects
    from .workflow import diagnose

    cands = list(parse_effects(args.candidates)) if args.candidates else None
    overrides = None
    if args.sets:
        from ..errors import ParameterError
        from ..models.parameters import parse_assignment
        from ..models.presets import get_preset
        if not args.model:
            raise ParameterError("--set", "needs --model (the preset whose parameters it sets)")
        preset = get_preset(args.model)
        overrides = dict(parse_assignment(s, preset) for s in args.sets)
    kw = dict(baseline=args.baseline, kind=args.kind, model=args.model, overrides=overrides, max_steps=args.max_steps,
              folds=args.folds,
              bins=args.bins, candidates=cands, seed=args.seed, delimiter=args.delimiter, decimal=args.decimal)
    if args.workers > 1:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=args.workers) as ex:
            rep = diagnose(args.measured, executor=ex, **kw)
    else:
        rep = diagnose(args.measured, **kw)
    out = rep.as_dict()
    if args.no_curves:
        out.pop("comparisons", None)
    if not args.json:
        _print(out)
        return None
    return out


def _print(out):
    print(f"{out['kind']}: baseline spring{''.join(', ' + b for b in out['baseline'])}")
    print(f"missing effect: {out['missing_effect']}" + (f"  (then {', '.join(out['effects_added'][1:])})"
                                                        if len(out['effects_added']) > 1 else ""))
    cal = out.get("baseline_calibration")
    if cal and cal.get("parameters"):
        print(f"baseline calibration: gap of the preset {cal['gap_preset']:.2%} -> {cal['gap_calibrated']:.2%} "
              f"({cal['gap_calibrated_cv']:.2%} held-out)")
        for k, v in cal["parameters"].items():
            print(f"    {k:48s} {v['preset_value']:.4g} -> {v['value']:.4g} {v['unit']}  ± {v['stderr']:.2g}")
    print(f"gap before {out['gap_before']:.2%}  after {out['gap_after']:.2%}  noise {out['gap_noise']:.2%}  "
          f"[{out['gap_unit']}]")
    for k, v in out["parameters"].items():
        print(f"    {k:48s} {v['value']:.4g} {v['unit']}  ± {v['stderr']:.2g}")
    print("ranking (held-out gap):")
    for r in out["ranking"]:
        print(f"    {r['name']:26s} {r['gap']:.2%}  {'significant' if r['significant'] else ''}")
    for r in out.get("not_ranked", []):
        print(f"    not ranked: {r['name']:16s} {r['reason']}")
    nz = out.get("nuisance") or {}
    if nz.get("torque_offset_Nm"):
        offs = list(nz["torque_offset_Nm"].values())
        drifts = list(nz.get("torque_drift_Nm_per_s", {}).values())
        ao = nz.get("angle_offset_deg", {})
        print(f"nuisance: torque offsets {min(offs):+.3g} … {max(offs):+.3g} N·m, drifts {min(drifts):+.3g} … "
              f"{max(drifts):+.3g} N·m/s, {sum(nz.get('outliers_removed', {}).values())} spikes left out"
              + (f", angle offset {ao['value']:+.3g}° ± {ao['stderr']:.2g}" if ao.get("fitted") else ""))
    if out.get("verdict_detail"):
        print("verdict: " + out["verdict_detail"]["text"])
    print("evidence: " + out["evidence"])
    print(f"({out['elapsed_s']:.1f} s)")


register("diagnose", "find where simulation and measurement disagree, name the missing effect, add it",
         _args, _run)
