"""The discrepancy workflow on order tracks (format (iii)) against a preset (e.g. `driveline-4cyl`).

Rows `load,signal,order,speed_rpm,amplitude`: `load` is the preset's load parameter (`throttle` for
driveline-4cyl), `signal` a signal of the model ('secondary.speed', 'arc_spring.twist'), amplitude in
the signal's SI unit (peak, as dmflab.analyses.order_tracking.order_track gives it). The baseline is
the preset as given (with --set overrides); candidates are elements added between the DMF's primary
and secondary: stiffening_stage, viscous_damping, coulomb_friction.

One model evaluation is a periodic steady state per load and speed (order_track, ~0.5 s each for
driveline-4cyl), so the fits run on a response surface: each candidate is evaluated by the core at a
few values of its parameter (0 and three more), the log-amplitudes are interpolated in between (PCHIP,
monotone and exact at the nodes), identify fits on that surface, and the named effect is finally
evaluated exactly at the fitted value (`gap_after_exact`). A stiffening stage changes the response
only through which loads work beyond its knee (the twist oscillates by well under a degree around the
load's mean twist), so its knee is scanned over the gaps between the loads' mean DMF twists and its
stiffness fitted for each.

Residuals (ln A_model − ln A_meas)/σ, σ the relative noise of the amplitudes: from the optional
column `amplitude_std` (relative), else from the scatter of ln A about a quadratic in ln(speed) per
track with the worst point left out (pooled), at least 0.2 %. Gap: RMS relative amplitude error on held-out speeds
(folds over interleaved speeds).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .effects import DEG, EFFECTS, RPM
from .fitting import fit_multistart
from .measurements import read_order_tracks

ORDER_CANDIDATES = ("stiffening_stage", "viscous_damping", "coulomb_friction")


def dmf_elements(effects, p, *, a="primary", b="secondary"):
    """Elements the candidates add between the DMF's two sides of a preset (names prefixed diag_)."""
    from ..models import CoulombFriction, StagedSpring, ViscousDamper

    els = []
    if "stiffening_stage" in effects and p.get("stiffening_stage.stiffness_Nm_per_deg", 0.0) > 0:
        els.append(StagedSpring(name="diag_stage", a=a, b=b, stiffnesses=(p["stiffening_stage.stiffness_Nm_per_deg"] / DEG,),
                                gaps=(p["stiffening_stage.knee_deg"] * DEG,), compression_only=False))
    if "viscous_damping" in effects and p.get("viscous_damping.damping_Nms_per_deg", 0.0) > 0:
        els.append(ViscousDamper(name="diag_viscous", a=a, b=b, damping=p["viscous_damping.damping_Nms_per_deg"] / DEG))
    if "coulomb_friction" in effects and p.get("coulomb_friction.torque_Nm", 0.0) > 0:
        els.append(CoulombFriction.constant_torque(name="diag_friction", a=a, b=b, torque=p["coulomb_friction.torque_Nm"],
                                                   v_min=0.05))
    return tuple(els)


@dataclass(frozen=True)
class OrderData:
    load: np.ndarray
    signal: np.ndarray
    order: np.ndarray
    speed_rpm: np.ndarray
    amplitude: np.ndarray
    sigma: float               # relative noise of one amplitude
    noise_source: str


class OrderModel:
    """The preset at each load with extra DMF elements → amplitudes at the rows (cached)."""

    def __init__(self, data: OrderData, preset: str, overrides=None, load_parameter="throttle", tol=1e-3,
                 samples_per_period=128):
        from ..models.presets import get_preset

        self.data = data
        self.preset = get_preset(preset)
        self.overrides = dict(overrides or {})
        self.load_parameter = load_parameter
        self.preset.parameter(load_parameter)          # raises naming the parameter if the preset lacks it
        self.tol = tol
        self.samples = samples_per_period
        self.cache = {}
        self.evaluations = 0
        self.seconds = 0.0

    def amplitudes(self, effects, p, *, with_means=False):
        from ..analyses.order_tracking import order_track

        key = (tuple(sorted(effects)), tuple(sorted((k, round(v, 10)) for k, v in p.items())))
        if key in self.cache and not with_means:
            return self.cache[key]
        t0 = time.perf_counter()
        d = self.data
        out = np.zeros(d.amplitude.size)
        twist = {}
        for load in np.unique(d.load):
            rows = np.nonzero(d.load == load)[0]
            model = self.preset.build({**self.overrides, self.load_parameter: float(load)})
            model = model.with_elements(*dmf_elements(effects, p))
            speeds = np.unique(d.speed_rpm[rows])
            orders = tuple(np.unique(d.order[rows]).tolist())
            signals = tuple(dict.fromkeys(d.signal[rows].tolist()))
            sig_all = signals + (("arc_spring.twist",) if with_means and "arc_spring.twist" not in signals else ())
            tr = order_track(model, speeds=speeds * RPM, orders=orders, signals=sig_all, tol=self.tol,
                             samples_per_period=self.samples)
            for i in rows:
                si = int(np.searchsorted(speeds, d.speed_rpm[i]))
                out[i] = tr.amplitudes[d.signal[i]][si, orders.index(d.order[i])]
            if with_means:
                twist[float(load)] = float(np.mean(np.abs(tr.means["arc_spring.twist"]))) / DEG
        self.evaluations += 1
        self.seconds += time.perf_counter() - t0
        self.cache[key] = out
        return (out, twist) if with_means else out


def read_order_data(source) -> OrderData:
    from ..errors import MeasurementError
    from ..measurements.csv import read_table
    from .measurements import _text

    tr = read_order_tracks(source)
    text = _text(source) if not hasattr(source, "order") else None
    std = None
    if text is not None and "amplitude_std" in text.splitlines()[0]:
        cols, _ = read_table(text, numeric=["amplitude_std"])
        std = cols["amplitude_std"]
    amp = np.asarray(tr.amplitude, float)
    bad = np.nonzero(amp <= 0)[0]
    if bad.size:
        raise MeasurementError("order amplitudes must be > 0 for the (logarithmic) comparison", row=int(bad[0]) + 2,
                               column="amplitude")
    sig = np.array(tr.signal, dtype=object)
    if std is not None:
        sigma, src = float(np.sqrt(np.mean(std ** 2))), "column amplitude_std"
    else:
        # residual of a quadratic in ln(speed) of each track's ln A (a power law and a gentle bend are
        # signal, not noise), pooled with the degrees of freedom; conservative near a resonance
        ss, dof = 0.0, 0
        for key in set(zip(tr.load.tolist(), sig.tolist(), tr.order.tolist())):
            m = (tr.load == key[0]) & (sig == key[1]) & (tr.order == key[2])
            if m.sum() >= 7:
                x = np.log(tr.speed_rpm[m])
                yy = np.log(amp[m])
                V = np.column_stack([np.ones_like(x), x, x * x])
                # trimmed: the point whose removal fits best is left out (a resonance at the end of the
                # range is one point a quadratic cannot follow)
                best = math.inf
                for j in range(x.size):
                    keep = np.arange(x.size) != j
                    r = yy[keep] - V[keep] @ np.linalg.lstsq(V[keep], yy[keep], rcond=None)[0]
                    best = min(best, float(r @ r))
                ss += best
                dof += int(m.sum()) - 4
        if dof:
            sigma, src = math.sqrt(ss / dof), (f"scatter about a quadratic in ln(speed) per track, the worst point left "
                                               f"out ({dof} degrees of freedom)")
        else:
            sigma, src = 0.02, "assumed (2 %)"
    return OrderData(load=np.asarray(tr.load, float), signal=sig, order=np.asarray(tr.order, float),
                     speed_rpm=np.asarray(tr.speed_rpm, float), amplitude=amp, sigma=max(sigma, 0.002),
                     noise_source=src)


class _Surface:
    """ln A(x) of one candidate (one free parameter, others fixed) by PCHIP through core evaluations."""

    def __init__(self, xs, ys):
        from scipy.interpolate import PchipInterpolator
        self.lo, self.hi = float(xs[0]), float(xs[-1])
        self.f = PchipInterpolator(np.asarray(xs), np.log(np.asarray(ys)), axis=0)

    def __call__(self, x):
        return self.f(np.clip(x, self.lo, self.hi))


def diagnose_order_tracks(source, *, baseline=(), model=None, overrides=None, load_parameter="throttle",
                          folds=4, seed=0, progress=None, cancel=None, candidates=None):
    from .workflow import DiagnosisReport, _is_cancelled, significance, threshold
    from ..errors import Cancelled

    if not model:
        raise ParameterError("model", "order tracks are diagnosed against a preset: give --model (e.g. driveline-4cyl)")
    if baseline:
        raise ParameterError("baseline", "for order tracks the baseline is the preset itself (leave --baseline empty)",
                             ",".join(baseline))
    t_start = time.perf_counter()
    data = source if isinstance(source, OrderData) else read_order_data(source)
    om = OrderModel(data, model, overrides, load_parameter)
    say = progress or (lambda f, m: None)
    n = data.amplitude.size
    y = np.log(data.amplitude)
    sig = data.sigma

    def check():
        if _is_cancelled(cancel):
            raise Cancelled("diagnosis cancelled")

    say(0.0, "baseline order tracks")
    A0, twist = om.amplitudes((), {}, with_means=True)
    speeds = np.unique(data.speed_rpm)
    rng = np.random.default_rng(seed)
    k = max(2, min(folds, speeds.size))
    sp_perm = rng.permutation(speeds.size)
    fold_rows = [np.nonzero(np.isin(data.speed_rpm, speeds[sp_perm[i::k]]))[0] for i in range(k)]

    def gap_of(A):
        e = A / data.amplitude - 1.0
        return float(np.sqrt(np.mean(e * e))), np.abs(e)

    chi0 = float(np.sum(((np.log(A0) - y) / sig) ** 2))
    g0, g0_rows = gap_of(A0)
    # surfaces per candidate: (label, fixed values, free key, nodes)
    tw = sorted(twist.values())
    A_scale = 1.0
    designs = []
    pool = [c for c in (candidates or ORDER_CANDIDATES) if c in ORDER_CANDIDATES]
    for c in pool:
        if c == "stiffening_stage":
            edges = [0.5 * tw[0]] + [0.5 * (tw[i] + tw[i + 1]) for i in range(len(tw) - 1)]
            pv = om.preset.values(om.overrides)
            # the DMF's own stiffest stage sets the scale (driveline-4cyl: k2_arc × stiff_scale)
            k_ref = max(float(pv.get("k1_arc", 10.0)), float(pv.get("k2_arc", 0.0)) * float(pv.get("stiff_scale", 1.0)))
            for knee in edges:
                designs.append((c, {"stiffening_stage.knee_deg": knee}, "stiffening_stage.stiffness_Nm_per_deg",
                                [0.0, 0.25 * k_ref, 0.75 * k_ref, 1.5 * k_ref, 3.0 * k_ref]))
        elif c == "viscous_damping":
            designs.append((c, {}, "viscous_damping.damping_Nms_per_deg", [0.0, 0.002, 0.008, 0.03]))
        elif c == "coulomb_friction":
            designs.append((c, {}, "coulomb_friction.torque_Nm", [0.0, 2.0, 8.0, 25.0]))
    total = sum(len(d[3]) for d in designs)
    done = 0
    surfaces = []

    def fit_surface(surf, rows, x0):
        c, fixed, key, xs, S = surf

        def res(v):
            return (S(v[key])[rows] - y[rows]) / sig
        ident, cost, src = fit_multistart(res, {key: (xs[0], xs[-1])}, [{key: x0}, {key: xs[2]}], maxiter=50, seed=seed)
        return ident, cost, src

    for c, fixed, key, xs in designs:
        ys = [A0]
        for x in xs[1:]:
            check()
            ys.append(om.amplitudes((c,), {**fixed, key: x}))
            done += 1
            say(done / (total + 1), f"{c}: {key.split('.')[1]} = {x:g}")
        surf = (c, fixed, key, list(xs), _Surface(xs, ys))
        # one refinement: a core evaluation at the surface's optimum on all rows becomes a node
        ident, _, _ = fit_surface(surf, np.arange(n), xs[1])
        x_opt = float(ident.values[key])
        if min(abs(x_opt - x) for x in xs) > 0.02 * (xs[-1] - xs[0]):
            check()
            A_opt = om.amplitudes((c,), {**fixed, key: x_opt})
            j = int(np.searchsorted(xs, x_opt))
            xs = list(xs[:j]) + [x_opt] + list(xs[j:])
            ys = ys[:j] + [A_opt] + ys[j:]
            surf = (c, fixed, key, xs, _Surface(xs, ys))
        done += 1
        say(done / (total + 1), f"{c}: refined at {key.split('.')[1]} = {x_opt:.4g}")
        surfaces.append(surf)

    ranking = []
    src = ""
    for surf in surfaces:
        c, fixed, key, xs, S = surf
        pred = np.zeros(n)
        for hold in fold_rows:
            train = np.setdiff1d(np.arange(n), hold)
            ident, _, src = fit_surface(surf, train, xs[1])
            pred[hold] = S(ident.values[key])[hold]
        chi = float(np.sum(((pred - y) / sig) ** 2))
        g, g_rows = gap_of(np.exp(pred))
        p_extra = len(EFFECTS[c].params)
        ranking.append(dict(name=c, fixed=fixed, gap=g, gap_cv=g, chi2_cv=chi, reduced_chi2=chi / n,
                            added_parameters=p_extra, score=chi + math.log(n) * p_extra,
                            significance=significance(chi0, chi, n), threshold=threshold(n, p_extra),
                            _surf=surf, _pred=pred, _rows=g_rows))
    for r in ranking:
        r["significant"] = bool(r["significance"] > r["threshold"])
    ranking.sort(key=lambda r: r["score"])
    # one entry per effect (the best knee of a stiffening stage)
    seen, ranked = set(), []
    for r in ranking:
        if r["name"] not in seen:
            seen.add(r["name"])
            ranked.append(r)
    winner = next((r for r in ranked if r["significant"]), None)
    public = [{k: v for k, v in r.items() if not k.startswith("_")} for r in ranked]
    loc = _localise(data, A0, twist)
    params, evidence, gap_after, rows_after, A_after, exact = {}, [], g0, g0_rows, A0, None
    if winner is not None:
        c, fixed, key, xs, S = winner["_surf"]
        ident, _, src = fit_surface(winner["_surf"], np.arange(n), xs[1])
        vals = {**fixed, key: float(ident.values[key])}
        A_after = om.amplitudes((c,), vals)
        exact = gap_of(A_after)[0]
        gap_after, rows_after = winner["gap"], winner["_rows"]
        se = ident.stderr.get(key, math.nan)
        params[key] = dict(value=vals[key], unit=_unit(key), stderr=float(se),
                           ci95=[vals[key] - 1.96 * se, vals[key] + 1.96 * se])
        for kk, vv in fixed.items():
            lo_hi = _knee_interval(vv, tw) if kk.endswith("knee_deg") else (vv, vv)
            params[kk] = dict(value=vv, unit=_unit(kk), stderr=math.nan, ci95=list(lo_hi),
                              note="between the mean DMF twists of the loads: order tracks at these loads cannot place it closer")
        evidence = _evidence(c, vals, loc, twist)
    gn = float(sig)
    evidence.append(f"Held-out gap {g0:.2%} before, {gap_after:.2%} after (noise {gn:.2%} per amplitude); "
                    + (f"exact re-evaluation at the fitted value: {exact:.2%}." if exact is not None else
                       "no candidate beats what the noise allows."))
    tests = []
    for load in np.unique(data.load):
        m = data.load == load
        tests.append(dict(name=f"load {load:g}", load=float(load), mean_dmf_twist_deg=twist.get(float(load)),
                          gap_before=float(np.sqrt(np.mean(g0_rows[m] ** 2))),
                          gap_after=float(np.sqrt(np.mean(rows_after[m] ** 2))), unit="relative amplitude error",
                          regions=[dict(name=f"{s} order {o:g}",
                                        gap_before=float(np.sqrt(np.mean(g0_rows[m & (data.signal == s) & (data.order == o)] ** 2))),
                                        gap_after=float(np.sqrt(np.mean(rows_after[m & (data.signal == s) & (data.order == o)] ** 2))))
                                   for s in dict.fromkeys(data.signal[m].tolist()) for o in np.unique(data.order[m])]))
    comps = []
    for load in np.unique(data.load):
        for s in dict.fromkeys(data.signal[data.load == load].tolist()):
            for o in np.unique(data.order[(data.load == load) & (data.signal == s)]):
                m = np.nonzero((data.load == load) & (data.signal == s) & (data.order == o))[0]
                m = m[np.argsort(data.speed_rpm[m])]
                x = data.speed_rpm[m].tolist()
                comps.append(dict(name=f"{s} order {o:g} at load {load:g}", measured=dict(x=x, y=data.amplitude[m].tolist()),
                                  before=dict(x=x, y=A0[m].tolist()), after=dict(x=x, y=A_after[m].tolist())))
    missing = winner["name"] if winner else "none"
    return DiagnosisReport(kind="order_tracks", baseline=(), missing_effect=missing,
                           effects_added=(missing,) if winner else (), gap_before=g0, gap_after=gap_after, gap_noise=gn,
                           gap_unit="RMS relative order-amplitude error on held-out speeds", parameters=params,
                           model_parameters=params, baseline_parameters={}, ranking=public, evidence=evidence,
                           steps=[dict(step=1, model=[model], localisation=loc, ranking=public, named=missing)],
                           tests=tests, comparisons=comps,
                           noise=dict(relative_amplitude=sig, source=data.noise_source, residuals=n,
                                      criterion="named only when the held-out χ² drops by more than ln(N)·p + 4·√(2N)"),
                           data=dict(rows=n, loads=np.unique(data.load).tolist(), speeds_rpm=speeds.tolist(),
                                     preset=model, load_parameter=load_parameter),
                           identify=src or "response surface", elapsed_s=time.perf_counter() - t_start,
                           description=f"{missing} named against {model}" if winner else f"nothing missing against {model}",
                           extras=dict(gap_after_exact=exact, core_evaluations=om.evaluations,
                                       core_seconds=om.seconds))


def _unit(key):
    from .workflow import UNITS
    return UNITS.get(key, "")


def _knee_interval(knee, tw):
    lo = max([t for t in tw if t < knee], default=0.0)
    hi = min([t for t in tw if t > knee], default=knee)
    return (lo, hi)


def _localise(data, A0, twist):
    e = A0 / data.amplitude - 1.0
    out = dict(loads=[], text=[])
    for load in np.unique(data.load):
        m = data.load == load
        g = float(np.sqrt(np.mean(e[m] ** 2)))
        bias = float(np.mean(np.log(data.amplitude[m] / A0[m])))
        out["loads"].append(dict(load=float(load), gap=g, mean_log_ratio=bias, mean_dmf_twist_deg=twist.get(float(load))))
    worst = max(out["loads"], key=lambda r: r["gap"])
    out["worst_load"] = worst["load"]
    out["text"].append("By load: " + ", ".join(
        f"{r['load']:g} ({r['mean_dmf_twist_deg']:.1f}° mean DMF twist) {r['gap']:.1%}, measured/model ×{math.exp(r['mean_log_ratio']):.2f}"
        for r in out["loads"]) + ".")
    return out


def _evidence(name, vals, loc, twist):
    rows = {r["load"]: r for r in loc["loads"]}
    worst = rows[loc["worst_load"]]
    best = min(rows.values(), key=lambda r: r["gap"])
    out = [f"The order amplitudes disagree at load {worst['load']:g} (mean DMF twist {worst['mean_dmf_twist_deg']:.1f}°: "
           f"measured ×{math.exp(worst['mean_log_ratio']):.2f} the model) and agree at load {best['load']:g} "
           f"({best['mean_dmf_twist_deg']:.1f}°: ×{math.exp(best['mean_log_ratio']):.2f})."]
    if name == "stiffening_stage":
        out.append(f"A stiffer DMF at the larger twist only — a further spring stage: "
                   f"+{vals['stiffening_stage.stiffness_Nm_per_deg']:.3g} N·m/° beyond a knee between the loads' mean "
                   f"twists (placed at {vals['stiffening_stage.knee_deg']:.3g}°).")
    elif name == "viscous_damping":
        out.append(f"More damping in the DMF: c = {vals['viscous_damping.damping_Nms_per_deg']:.3g} N·m·s/°.")
    elif name == "coulomb_friction":
        out.append(f"More DMF hysteresis: T = {vals['coulomb_friction.torque_Nm']:.3g} N·m.")
    return out


def simulate_order_tracks(*, preset="driveline-4cyl", hidden: dict | None = None, loads=(0.2, 0.4),
                          speeds_rpm=tuple(np.linspace(1000.0, 3000.0, 8)), signals=("secondary.speed",),
                          orders=(2.0,), noise=0.02, seed=0, load_parameter="throttle", overrides=None) -> str:
    """CSV text (format iii) of order tracks from the preset plus hidden DMF elements (`hidden`:
    {effect: {param: value}}), with relative noise on the amplitudes."""
    import io

    rng = np.random.default_rng(seed)
    effects = tuple(hidden or {})
    p = {k: v for d in (hidden or {}).values() for k, v in d.items()}
    rows = np.array([(l, s, o, v) for l in loads for s in signals for o in orders for v in speeds_rpm], dtype=object)
    data = OrderData(load=rows[:, 0].astype(float), signal=rows[:, 1], order=rows[:, 2].astype(float),
                     speed_rpm=rows[:, 3].astype(float), amplitude=np.ones(len(rows)), sigma=noise, noise_source="")
    A = OrderModel(data, preset, overrides, load_parameter=load_parameter).amplitudes(effects, p)
    out = io.StringIO()
    out.write("load,signal,order,speed_rpm,amplitude\n")
    for (l, s, o, v), a in zip(rows, A):
        out.write(f"{l:g},{s},{o:g},{v:.6g},{a * math.exp(rng.normal(0.0, noise)):.6g}\n")
    return out.getvalue()
