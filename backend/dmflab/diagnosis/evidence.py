"""Localisation of the disagreement (step b) and the evidence in words (step e).

Where: per test and per loop region (near reversal, near zero twist, at large twist, mid twist).
How: loop area (∮T dθ, 002 eq 26's S1) against speed², frequency and amplitude at otherwise fixed
conditions; the loop's local slope and width (a least-squares fit T ≈ a + s·θ + w·sign(θ̇) over a
region) near zero twist and at large twist; where in the cycle the residual peaks.
"""

from __future__ import annotations

import math

import numpy as np

from .effects import DEG

REGIONS = ("near_reversal", "near_zero_twist", "mid_twist", "large_twist")


def region_masks(prob) -> dict:
    """Boolean (n, M) masks of the loop regions on the phase bins."""
    ph = (np.arange(prob.M) + 0.5) / prob.M
    c = np.abs(np.cos(2 * math.pi * ph))[None, :]
    th = prob.theta_bins
    amp = np.array([t.amplitude_deg for t in prob.data.tests])[:, None]
    th0 = np.array([t.pretwist_deg for t in prob.data.tests])[:, None]
    crosses = np.abs(th0) < amp
    big = np.abs(th) > 0.75 * prob.ctx.th_max
    rev = np.broadcast_to(c < 0.38, th.shape)  # |θ̇| below 38 % of its peak: ±22° of phase
    zero = crosses & (np.abs(th) < 0.25 * amp) & ~rev
    mid = ~(rev | zero | big)
    return {"near_reversal": rev, "near_zero_twist": zero, "mid_twist": mid, "large_twist": big & ~rev}


def loop_areas(prob, T) -> np.ndarray:
    """∮ T dθ per test over the bins [J] (θ at the bin centres, circular central differences)."""
    th = prob.theta_bins * DEG
    dth = 0.5 * (np.roll(th, -1, axis=1) - np.roll(th, 1, axis=1))
    return np.sum(T * dth, axis=1)


def local_fit(T, th, sgn, mask):
    """(slope s [N·m/°], half width w [N·m]) of T ≈ a + s·θ + w·sign(θ̇) over the masked bins."""
    if mask.sum() < 6 or len(np.unique(sgn[mask])) < 2:
        return math.nan, math.nan
    A = np.column_stack([np.ones(mask.sum()), th[mask], sgn[mask]])
    coef, *_ = np.linalg.lstsq(A, T[mask], rcond=None)
    return float(coef[1]), float(coef[2])


def _sgn(prob):
    ph = (np.arange(prob.M) + 0.5) / prob.M
    return np.broadcast_to(np.sign(np.cos(2 * math.pi * ph))[None, :], prob.T.shape)


def localise(prob, effects, values) -> dict:
    """Where and how the calibrated model `effects` disagrees with the measurement (in-sample)."""
    pred = prob.predict_measured(effects, values)
    d = pred - prob.T
    cnt = prob.counts
    g_t = np.sqrt(np.sum(cnt * d * d, axis=1) / np.sum(cnt, axis=1)) / prob.half
    masks = region_masks(prob)
    regions = {}
    for r, m in masks.items():
        mm = m & (cnt > 0)
        if mm.any():
            rel = (d / prob.half[:, None]) ** 2
            regions[r] = float(np.sqrt(np.sum(cnt[mm] * rel[mm]) / np.sum(cnt[mm])))
    worst_region = max(regions, key=regions.get) if regions else None
    tests = prob.data.tests
    order = np.argsort(-g_t)
    E_m, E_p = loop_areas(prob, prob.T), loop_areas(prob, pred)
    trends = _trends(prob, E_m, E_p)
    # residual peak in the cycle, relative to the nearest reversal (phase ¼ and ¾ are the extremes)
    ph = (np.arange(prob.M) + 0.5) / prob.M
    prof = np.sqrt(np.mean((d / prob.half[:, None]) ** 2, axis=0))
    k = int(np.argmax(prof))
    after_rev = float((ph[k] - 0.25) % 0.5)
    sentences = []
    worst = [tests[i] for i in order[:3]]
    sentences.append(
        "Largest gaps: "
        + "; ".join(
            f"{t.test_id} ({t.speed_rpm:g} rpm, {t.amplitude_deg:.3g}° at {t.frequency_Hz:g} Hz, pretwist "
            f"{t.pretwist_deg:.3g}°) {g_t[i]:.2%}"
            for t, i in zip(worst, order[:3])
        )
        + "."
    )
    if regions:
        sentences.append(
            "By loop region: "
            + ", ".join(f"{r.replace('_', ' ')} {v:.2%}" for r, v in regions.items())
            + f" — worst {worst_region.replace('_', ' ')}."
        )
    for tr in trends.values():
        if tr.get("text"):
            sentences.append(tr["text"])
    return dict(
        tests=[dict(name=tests[i].test_id, gap=float(g_t[i])) for i in order],
        regions=regions,
        worst_region=worst_region,
        trends={k: {kk: vv for kk, vv in v.items()} for k, v in trends.items()},
        residual_peak_phase_after_reversal=after_rev,
        text=sentences,
    )


def _groups(tests, keys):
    out = {}
    for i, t in enumerate(tests):
        # the stated conditions group the tests (the fitted amplitude differs by the noise)
        key = tuple(round(t.nominal.get(k, getattr(t, k)), 3) for k in keys)
        out.setdefault(key, []).append(i)
    return [np.array(v) for v in out.values() if len(v) >= 2]


def _trends(prob, E_m, E_p) -> dict:
    tests = prob.data.tests
    sp = np.array([t.speed_rpm for t in tests])
    f = np.array([t.frequency_Hz for t in tests])
    a = np.array([t.amplitude_deg for t in tests])
    out = {}
    # loop area against speed² at fixed amplitude, frequency and pretwist
    rows = []
    for g in _groups(tests, ("amplitude_deg", "frequency_Hz", "pretwist_deg")):
        if np.ptp(sp[g]) > 0:
            x = (sp[g] / 1000.0) ** 2
            A = np.column_stack([np.ones_like(x), x])
            cm, *_ = np.linalg.lstsq(A, E_m[g], rcond=None)
            cp, *_ = np.linalg.lstsq(A, E_p[g], rcond=None)
            fit = A @ cm
            ss = float(np.sum((E_m[g] - E_m[g].mean()) ** 2))
            r2 = 1 - float(np.sum((E_m[g] - fit) ** 2)) / ss if ss > 0 else math.nan
            lo, hi = int(np.argmin(sp[g])), int(np.argmax(sp[g]))
            rows.append(
                dict(
                    amplitude_deg=float(a[g][0]),
                    frequency_Hz=float(f[g][0]),
                    r2_speed2=r2,
                    measured_growth=float(E_m[g][hi] / E_m[g][lo] - 1) if E_m[g][lo] > 0 else math.nan,
                    model_growth=float(E_p[g][hi] / E_p[g][lo] - 1) if E_p[g][lo] > 0 else math.nan,
                    speed_lo=float(sp[g][lo]),
                    speed_hi=float(sp[g][hi]),
                    E_lo=float(E_m[g][lo]),
                    E_hi=float(E_m[g][hi]),
                )
            )
    if rows:
        r = max(rows, key=lambda r: abs(r["measured_growth"] - r["model_growth"]))
        r["text"] = (
            f"At {r['amplitude_deg']:.3g}° and {r['frequency_Hz']:g} Hz the measured loop area changes by "
            f"{r['measured_growth']:+.0%} from {r['speed_lo']:g} to {r['speed_hi']:g} rpm "
            f"(R² {r['r2_speed2']:.2f} against speed²); the model's by {r['model_growth']:+.0%}."
        )
        out["area_vs_speed"] = r
    # excess loop area against frequency at fixed speed, amplitude, pretwist: exponent of E_meas − E_model
    rows = []
    for g in _groups(tests, ("speed_rpm", "amplitude_deg", "pretwist_deg")):
        if np.ptp(f[g]) > 0:
            lo, hi = int(np.argmin(f[g])), int(np.argmax(f[g]))
            ex = E_m[g] - E_p[g]
            rows.append(
                dict(
                    speed_rpm=float(sp[g][0]),
                    amplitude_deg=float(a[g][0]),
                    f_lo=float(f[g][lo]),
                    f_hi=float(f[g][hi]),
                    area_ratio=float(E_m[g][hi] / E_m[g][lo]),
                    model_area_ratio=float(E_p[g][hi] / E_p[g][lo]) if E_p[g][lo] > 0 else math.nan,
                    area_exponent=float(math.log(E_m[g][hi] / E_m[g][lo]) / math.log(f[g][hi] / f[g][lo]))
                    if E_m[g][lo] > 0 and E_m[g][hi] > 0
                    else math.nan,
                    excess_lo=float(ex[lo]),
                    excess_hi=float(ex[hi]),
                )
            )
    if rows:
        r = rows[0]
        r["text"] = (
            f"At {r['speed_rpm']:g} rpm and {r['amplitude_deg']:.3g}° the measured loop area is "
            f"{r['area_ratio']:.2f}× larger at {r['f_hi']:g} Hz than at {r['f_lo']:g} Hz (model "
            f"{r['model_area_ratio']:.2f}×)."
        )
        out["area_vs_frequency"] = r
    # loop area against amplitude at fixed speed, frequency, pretwist
    rows = []
    for g in _groups(tests, ("speed_rpm", "frequency_Hz", "pretwist_deg")):
        if np.ptp(a[g]) > 0:
            lo, hi = int(np.argmin(a[g])), int(np.argmax(a[g]))
            if E_m[g][lo] > 0 and E_m[g][hi] > 0:
                ex = math.log(E_m[g][hi] / E_m[g][lo]) / math.log(a[g][hi] / a[g][lo])
                exp_p = (
                    math.log(E_p[g][hi] / E_p[g][lo]) / math.log(a[g][hi] / a[g][lo])
                    if E_p[g][lo] > 0 and E_p[g][hi] > 0
                    else math.nan
                )
                rows.append(
                    dict(speed_rpm=float(sp[g][0]), frequency_Hz=float(f[g][0]), exponent=ex, model_exponent=exp_p)
                )
    if rows:
        r = rows[0]
        r["text"] = (
            f"At {r['speed_rpm']:g} rpm and {r['frequency_Hz']:g} Hz the loop area grows as amplitude^"
            f"{r['exponent']:.2f} (model amplitude^{r['model_exponent']:.2f})."
        )
        out["area_vs_amplitude"] = r
    # slope and width near zero twist, at mid twist, at large twist (all tests pooled)
    masks = region_masks(prob)
    sgn = _sgn(prob)
    th = prob.theta_bins
    loc = {}
    for r in ("near_zero_twist", "mid_twist", "large_twist"):
        m = masks[r] & (prob.counts > 0)
        s, w = local_fit(prob.T, th, sgn, m)
        loc[r] = dict(slope_Nm_per_deg=s, half_width_Nm=w)
    out["local"] = dict(regions=loc, text="")
    return out


def _fmt(x, unit=""):
    return f"{x:.3g}{unit}" if x is not None and math.isfinite(x) else "n/a"


def evidence_for(name, prob, effects_before, values_before, effects_after, values_after, loc) -> list[str]:
    """Sentences a DMF engineer would use for naming `name`, with the numbers behind them."""
    tr = loc.get("trends", {})
    lr = tr.get("local", {}).get("regions", {})
    regions = loc.get("regions", {})
    wr = (loc.get("worst_region") or "").replace("_", " ")
    v = values_after
    out = []
    if name == "centrifugal_friction":
        r = tr.get("area_vs_speed")
        if r:
            out.append(
                f"The loop area grows with speed squared at fixed amplitude and frequency: {r['E_lo']:.3g} J at "
                f"{r['speed_lo']:g} rpm to {r['E_hi']:.3g} J at {r['speed_hi']:g} rpm ({r['measured_growth']:+.0%}, "
                f"R² {r['r2_speed2']:.2f} against speed²) while the baseline keeps it at {r['model_growth']:+.0%}."
            )
        out.append(
            f"Centrifugal friction: the arc springs pressed outward add "
            f"{v['centrifugal_friction.torque_at_1000rpm_Nm']:.3g} N·m of friction at 1000 rpm, growing with speed²."
        )
    elif name == "viscous_damping":
        r = tr.get("area_vs_frequency")
        if r:
            out.append(
                f"The loop area grows with frequency at fixed amplitude and speed ({r['area_ratio']:.2f}× from "
                f"{r['f_lo']:g} to {r['f_hi']:g} Hz) where the baseline keeps it at {r['model_area_ratio']:.2f}×: "
                "a loss that grows with the twist rate."
            )
        c = v["viscous_damping.damping_Nms_per_deg"]
        out.append(
            f"Viscous damping: c = {c:.3g} N·m·s/° ({c * 2 * math.pi * 1.0:.3g} N·m/° of loss stiffness per Hz)."
        )
    elif name == "fractional_damping":
        r = tr.get("area_vs_frequency")
        beta = v["fractional_damping.order"]
        if r:
            out.append(
                f"The loop area grows with frequency at fixed amplitude and speed ({r['area_ratio']:.2f}× from "
                f"{r['f_lo']:g} to {r['f_hi']:g} Hz, the baseline {r['model_area_ratio']:.2f}×); the fitted loss "
                f"grows as frequency^{beta:.2f} — slower than the frequency¹ of viscous damping — and adds "
                "stiffness rising with frequency, which viscous damping cannot."
            )
        out.append(
            f"Fractional-derivative damping (002 eq 18): order β = {beta:.2f}, |b·(iω)^β| = "
            f"{v['fractional_damping.coefficient_1Hz_Nm_per_deg']:.3g} N·m/° at 1 Hz."
        )
    elif name == "coulomb_friction":
        w = lr.get("mid_twist", {}).get("half_width_Nm", math.nan)
        out.append(
            f"The loop has a width the spring cannot give (half width ≈ {_fmt(w, ' N·m')} at mid twist), "
            "the same at every frequency and speed: the loop area grows in proportion to amplitude."
        )
        out.append(f"Coulomb friction: T_c = {v['coulomb_friction.torque_Nm']:.3g} N·m.")
    elif name == "angle_dependent_friction":
        wz = lr.get("near_zero_twist", {}).get("half_width_Nm", math.nan)
        wl = lr.get("large_twist", {}).get("half_width_Nm", math.nan)
        out.append(
            f"The loop widens with twist: half width {_fmt(wz, ' N·m')} near zero twist and {_fmt(wl, ' N·m')} "
            "at large twist — friction growing with the spring torque (redirection forces)."
        )
        out.append(
            f"Angle-dependent friction (002 T_f1 = p1·θ): p1 = {v['angle_dependent_friction.p1_Nm_per_deg']:.3g} N·m/°."
        )
    elif name == "clearance":
        sz = lr.get("near_zero_twist", {}).get("slope_Nm_per_deg", math.nan)
        sm = lr.get("mid_twist", {}).get("slope_Nm_per_deg", math.nan)
        out.append(
            f"The loop is flatter near zero twist ({_fmt(sz, ' N·m/°')}) than at mid twist ({_fmt(sm, ' N·m/°')}): "
            "the springs carry nothing in a band around zero."
        )
        out.append(f"Clearance: free play of ±{v['clearance.clearance_deg']:.3g}°.")
    elif name == "stiffening_stage":
        sl = lr.get("large_twist", {}).get("slope_Nm_per_deg", math.nan)
        sm = lr.get("mid_twist", {}).get("slope_Nm_per_deg", math.nan)
        out.append(
            f"The loop steepens at large twist ({_fmt(sl, ' N·m/°')} against {_fmt(sm, ' N·m/°')} at mid twist)."
        )
        out.append(
            f"Stiffening stage: +{v['stiffening_stage.stiffness_Nm_per_deg']:.3g} N·m/° beyond "
            f"{v['stiffening_stage.knee_deg']:.3g}°."
        )
    elif name == "stiction":
        ph = loc.get("residual_peak_phase_after_reversal", math.nan)
        out.append(
            f"The disagreement is largest just after the reversals ({ph * 360:.0f}° of cycle phase after a "
            "twist extreme): the torque overshoots the sliding friction before it settles."
        )
        out.append(
            f"Stiction: breakaway {v['stiction.breakaway_excess_Nm']:.3g} N·m above the sliding friction, "
            f"Stribeck speed {v['stiction.stribeck_speed_deg_s']:.3g} °/s."
        )
    elif name == "spring_mass":
        out.append(
            f"The loop stiffens with frequency at fixed amplitude without widening: an inertia between the two "
            f"sides, J = {v['spring_mass.inertia_kgm2']:.3g} kg·m²."
        )
    if regions and wr:
        out.append(
            f"Before: worst in the loop region '{wr}' ({regions.get(loc['worst_region'], math.nan):.2%} of the "
            "torque range)."
        )
    return out
