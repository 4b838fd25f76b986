"""Gallery: paper 003 (driveline model calibration and validation, 4-cylinder Diesel) with DMF Lab.

  Fig 4      2nd-order tracks at 20 % and 40 % throttle at the three pickups (primary, gearbox input
             shaft, ring gear), normalised. 003's rig data are not published: the stand-in
             "measurement" is the `driveline-4cyl` preset with its stiff arc-spring stage scaled by
             3.4 (003 §5's calibrated value) — calibration.driveline.driveline_tracks
  Fig 5      003 Table 2's 2^(4−1) factorial mode study at 100 N·m and 1000 rpm: modes of each run and
             the main effects (factorial_mode_study)
  Fig 7      Campbell diagram at 40 % throttle (analyses.linear.campbell), nominal and scale 3.4
  §2/§5      the nonlinear pendulum absorber (preset default) against its pendulums locked: tracks at
             both loads for stiff-stage scale 1–3.4 at the three pickups (study_003_absorber.run)
  Figs 8–10  uncalibrated and calibrated input-shaft tracks at both loads, ring-gear validation and
             the objective φ of 003 eqs 1–8 before and after (calibrate_and_validate: calibrate
             stiff_scale on the input shaft, validate on the ring gear)

    .venv/bin/python examples/paper_003.py [--fast] [--out artifacts/gallery]
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from _gallery import RPM, Figure, Gallery, Panel, parse_args
from study_003_absorber import SCALES, WINDOW as STUDY_WINDOW, run as absorber_study

import dmflab
from dmflab.analyses.linear import campbell
from dmflab.analyses.order_tracking import irregular_points
from dmflab.calibration.driveline import (LOADS, PICKUPS, TABLE_2, calibrate_and_validate, driveline_tracks,
                                          factorial_mode_study, resonance_near)
from dmflab.models import get_preset

PRESET = "driveline-4cyl"
SOURCE = "003: Driveline model calibration and validation (4-cylinder Diesel), §§3–5, Tables 1–2, eqs 1–8"
MEASURED = {"stiff_scale": 3.4}           # the stand-in measurement: 003 §5's calibrated arc spring
WINDOW = (1150.0, 1350.0)                  # "around 1250 RPM" (calibration.driveline.resonance_near)
WIDE = (1000.0, 1500.0)                    # "similar behaviours" for other scale factors > 2
PICKUP_LABEL = {"primary": "flywheel primary", "input_shaft": "gearbox input shaft", "ring_gear": "ring gear"}
LOAD_LABEL = {"low": "20 % throttle (low load, I)", "high": "40 % throttle (high load, II)"}
NORM = "normalised 2nd-order amplitude [-]"
SPEED = "engine speed [rpm]"


def settings(fast: bool) -> dict:
    if fast:
        return dict(fast=True, sweep=np.linspace(800, 2000, 13), cal=np.linspace(1000, 1500, 6),
                    campbell=np.linspace(800, 4000, 12), scan_points=6, max_nfev=4, study=np.linspace(800, 2000, 7),
                    study_scales=(3.4,), study_loads={"high": LOADS["high"]})
    return dict(fast=False, sweep=np.linspace(800, 4000, 65), cal=np.linspace(800, 2000, 25),
                campbell=np.linspace(800, 4000, 33), scan_points=8, max_nfev=4, study=np.linspace(800, 2000, 25),
                study_scales=SCALES, study_loads=dict(LOADS))


def _add_irregular(p: Panel, label, speeds, amplitude, kinds):
    """The points whose steady state is period-2 or irregular, drawn apart: they never count as a peak."""
    irr = irregular_points(kinds)
    if irr.any():
        p.add(f"{label}: irregular / period-2 (not a peak)", np.asarray(speeds)[irr], np.asarray(amplitude)[irr],
              "markers")


def _orders_options(speeds, signals):
    return {"nmin": float(speeds[0]), "nmax": float(speeds[-1]), "points": len(speeds), "orders": [2],
            "signals": [PICKUPS[p] for p in signals], "loads": [LOADS["low"], LOADS["high"]],
            "loadParam": "throttle"}


def _res(tr, load, pickup, window=WINDOW):
    return resonance_near(tr.normalised(load, pickup), window=window)


def fig4(g: Gallery, s: dict, pool):
    meas = driveline_tracks(MEASURED, speeds_rpm=s["sweep"], executor=pool)
    nom = driveline_tracks({}, speeds_rpm=s["sweep"], executor=pool)
    panels = []
    for load in LOADS:
        p = Panel(f"({'a' if load == 'low' else 'b'}) {LOAD_LABEL[load]}, scale 3.4", SPEED, NORM)
        for pk, style in (("input_shaft", "line+markers"), ("ring_gear", "dashed"), ("primary", "dotted")):
            p.add(PICKUP_LABEL[pk], meas.speeds_rpm, meas.normalised(load, pk).amplitude, style)
        for pk in ("input_shaft", "ring_gear"):
            _add_irregular(p, PICKUP_LABEL[pk], meas.speeds_rpm, meas.normalised(load, pk).amplitude, meas.kinds[load])
        panels.append(p)
    pa = Panel("2nd-order amplitude at the input shaft (not normalised)", SPEED, "2nd-order speed amplitude [rpm]")
    for load in LOADS:
        pa.add(f"scale 3.4, {LOAD_LABEL[load]}", meas.speeds_rpm, meas.amplitude_rpm[(load, "input_shaft")])
        pa.add(f"nominal, {LOAD_LABEL[load]}", nom.speeds_rpm, nom.amplitude_rpm[(load, "input_shaft")], "dashed")
    panels.append(pa)
    g.add(Figure(id="003-fig4", paper="003", paper_figure="Fig 4",
                 title="2nd-order tracks at two loads (stand-in measurement)",
                 caption="003's rig measurements are not published. The stand-in 'measurement' is DMF Lab's "
                         "driveline-4cyl preset with the stiff arc-spring stage scaled by 3.4 (003 §5's calibrated "
                         "value): stepped steady states, 2nd-order speed amplitude at the three pickups of 003 "
                         "Table 1, each track normalised by its own maximum. With the preset's nonlinear pendulum "
                         "absorber no track shows a 2nd-order resonance (003: one near 1250 rpm at 40 % at the input "
                         "shaft and ring gear); markers: period-2 / irregular steady states, which are never counted "
                         "as a peak.",
                 source="003 §3, Fig 4, Table 1", preset=PRESET, parameters=dict(MEASURED),
                 analysis="driveline_tracks (order_track, cold steady states)", panels=panels, open_view="orders",
                 open_options=_orders_options(s["sweep"], ("primary", "input_shaft", "ring_gear"))))

    hi_in, hi_rg = _res(meas, "high", "input_shaft"), _res(meas, "high", "ring_gear")
    g.number("003.fig4.resonance_rpm", hi_in["peak_speed_rpm"] if hi_in["resonance"] else None,
             input_shaft=hi_in, ring_gear=hi_rg)
    g.number("003.fig4.resonance_high_load", bool(hi_in["resonance"] and hi_rg["resonance"]))
    lo = [_res(meas, "low", p) for p in ("input_shaft", "ring_gear")]
    g.number("003.fig4.no_resonance_low_load", not any(r["resonance"] for r in lo), low_load=lo)
    pr = _res(meas, "high", "primary")
    g.number("003.s5.primary_no_resonance", not pr["resonance"], primary=pr)
    nres = {f"{l}/{p}": _res(nom, l, p) for l in LOADS for p in ("input_shaft", "ring_gear")}
    g.number("003.fig8.nominal_no_resonance", not any(r["resonance"] for r in nres.values()), nominal=nres)
    g.details["003.fig4.tracks"] = dict(measured=meas.as_dict(), nominal=nom.as_dict())
    return meas


def scale_study(g: Gallery, s: dict, pool):
    """003 §5: 'similar behaviours for scale factor values greater than approximately 2, but not for
    softer arcsprings than that' — scale 1.5 and 2.5 at high load."""
    out = {}
    p = Panel("input shaft, 40 % throttle, by stiff-stage scale factor", SPEED, NORM)
    # fast mode: the two scales the rows judge (1 and 3.4 are drawn for comparison in the full run)
    for sc in ((1.5, 2.5) if s["fast"] else (1.0, 1.5, 2.5, 3.4)):
        tr = driveline_tracks({"stiff_scale": sc}, speeds_rpm=s["sweep"], loads={"high": LOADS["high"]},
                              pickups=("input_shaft", "ring_gear"), executor=pool)
        out[sc] = {pk: _res(tr, "high", pk, WIDE) for pk in ("input_shaft", "ring_gear")}
        p.add(f"scale {sc:g}", tr.speeds_rpm, tr.normalised("high", "input_shaft").amplitude,
              "line+markers" if sc == 3.4 else "line")
    g.number("003.s5.scale_1_5_no_resonance", not any(r["resonance"] for r in out[1.5].values()), scale_1_5=out[1.5])
    g.number("003.s5.scale_2_5_resonates", all(r["resonance"] for r in out[2.5].values()), scale_2_5=out[2.5],
             window_rpm=list(WIDE))
    g.details["003.s5.scale_study"] = {f"{k:g}": v for k, v in out.items()}
    return p


def absorber_figure(g: Gallery, s: dict, pool):
    """003 §2: the tracks with the nonlinear pendulum absorber and with its pendulums locked,
    both loads, stiff-stage scale 1–3.4, three pickups; which show a resonance in 1000–1500 rpm."""
    rows = absorber_study(s["study"], pool, scales=s["study_scales"], loads=s["study_loads"])
    panels = []
    for ab, title in (("nonlinear", "nonlinear absorber (preset)"), ("locked", "absorber's pendulums locked")):
        for load in s["study_loads"]:
            p = Panel(f"input shaft, {LOAD_LABEL[load]}, {title}", SPEED, "2nd-order speed amplitude [rpm]")
            for r in rows:
                if r["absorber"] == ab and r["load"] == load:
                    a = r["pickups"]["input_shaft"]["amplitude_rpm"]
                    p.add(f"scale {r['stiff_scale']:g}", r["speeds_rpm"], a,
                          "line+markers" if r["stiff_scale"] == 3.4 else "line")
                    _add_irregular(p, f"scale {r['stiff_scale']:g}", r["speeds_rpm"], a, r["kinds"])
            panels.append(p)
    ps = Panel("pendulum swing (2nd order of the pendulum angle)", SPEED, "swing amplitude [°]")
    for r in rows:
        if r["absorber"] == "nonlinear" and r["stiff_scale"] in (1.0, 3.4):
            ps.add(f"scale {r['stiff_scale']:g}, {LOAD_LABEL[r['load']]}", r["speeds_rpm"], r["swing_deg"])
    panels.append(ps)
    g.add(Figure(id="003-absorber", paper="003", paper_figure="§2 / §5",
                 title="Tracks with the nonlinear pendulum absorber and with it locked",
                 caption="2nd-order speed amplitude at the gearbox input shaft for stiff-stage scale factors "
                         f"{', '.join(f'{x:g}' for x in s['study_scales'])}, at {' and '.join(LOAD_LABEL[k] for k in s['study_loads'])}, with the preset's centrifugal pendulum "
                         "absorber (epicycloidal path, order 2.05, end stops at ±40° pendulum angle, all assumed) and with "
                         "its pendulums locked to the secondary. Markers: points whose steady state is period-2 or "
                         "irregular (averaged over 8 periods); they are never counted as a peak. Last panel: the "
                         "pendulum's 2nd-order swing.",
                 source="003 §2, §5", preset=PRESET, parameters={"absorber": 2},
                 analysis="order_track (cold steady states), resonance_near on the regular points", panels=panels,
                 open_view="orders", open_options=_orders_options(s["study"], ("primary", "input_shaft", "ring_gear"))))
    table = {}
    for r in rows:
        table[f"{r['absorber']}/{r['stiff_scale']:g}/{r['load']}"] = {
            p: dict(resonance=v["resonance"], peak_speed_rpm=v["peak_speed_rpm"], peak_over_median=v["peak_over_median"],
                    max_rpm=v["max_rpm"], max_amplitude_rpm=v["max_amplitude_rpm"], irregular_rpm=v["irregular_rpm"])
            for p, v in r["pickups"].items()}
    nl_any = [k for k, v in table.items() if k.startswith("nonlinear/") and
              (v["input_shaft"]["resonance"] or v["ring_gear"]["resonance"])]
    lk_any = [k for k, v in table.items() if k.startswith("locked/") and
              (v["input_shaft"]["resonance"] or v["ring_gear"]["resonance"])]
    g.number("003.absorber.resonant_cases", len(nl_any), cases=nl_any, window_rpm=list(STUDY_WINDOW))
    g.number("003.absorber.locked_resonant_cases", len(lk_any), cases=lk_any, window_rpm=list(STUDY_WINDOW))
    g.details["003.absorber.study"] = dict(window_rpm=list(STUDY_WINDOW), table=table, rows=rows)


def fig5(g: Gallery):
    st = factorial_mode_study()
    F = st.frequencies
    runs = np.arange(1, F.shape[0] + 1)
    modes_n = np.arange(1, F.shape[1] + 1)
    pf = Panel("mode frequencies of the 8 runs of Table 2 (100 N·m, 1000 rpm)", "experiment # (Table 2) [-]",
               "undamped frequency [Hz]")
    for k in range(F.shape[1]):
        pf.add(f"mode {k + 1}", runs, F[:, k], "line+markers")
    pe = Panel("main effects on each mode's frequency (+ level − − level)", "mode number (sorted by frequency) [-]",
               "main effect [Hz]")
    for factor in TABLE_2:
        pe.add(factor.replace("_", " "), modes_n, st.effects[factor], "line+markers")
    levels = "; ".join(f"{k.replace('_', ' ')} {lo:g} / {hi:g}" for k, (_, lo, hi) in TABLE_2.items())
    g.add(Figure(id="003-fig5", paper="003", paper_figure="Fig 5 / Table 2",
                 title="Factorial mode study (Table 2)",
                 caption="003 Table 2's 2^(4−1) design (arc-spring stiffness 6 / 26 N·m/°, input-shaft and driveshaft "
                         "stiffness 0.75 / 1.25 × nominal, rig inertia 1.5 / 10 kg·m²) at 100 N·m static load and "
                         "1000 rpm: undamped linearised modes of each run (DMF friction sliding, tangent stiffness "
                         "at the static twist) and the main effect of each factor on each mode's frequency "
                         "(modes sorted by frequency). Fig 5's analogue; DMF Lab's torsional model has no mount, "
                         "whirling or tilting modes.",
                 source="003 §4, Table 2, Fig 5", preset=PRESET,
                 parameters={"speed": 1000.0, "throttle": round(float(st.overrides[0]["throttle"]), 4)},
                 analysis="factorial_mode_study (linearize, modes, main_effects)", panels=[pf, pe],
                 open_view="modes", open_options={"speed": 1000}, notes=levels))
    eff = {k: np.asarray(v, float) for k, v in st.effects.items()}
    mean_f = F.mean(axis=0)
    dmf = int(np.argmax(np.abs(eff["arc_spring_stiffness"])))
    top = F.shape[1] - 1
    others = [k for k in eff if k != "arc_spring_stiffness"]
    g.number("003.fig5.arc_spring_drives_dmf_mode",
             bool(all(abs(eff["arc_spring_stiffness"][dmf]) > abs(eff[k][dmf]) for k in others)),
             mode=dmf + 1, mean_frequency_Hz=float(mean_f[dmf]),
             effects_Hz={k: float(v[dmf]) for k, v in eff.items()})
    g.number("003.fig5.input_shaft_drives_top_mode",
             bool(all(abs(eff["input_shaft_stiffness"][top]) > abs(eff[k][top]) for k in eff if k != "input_shaft_stiffness")),
             mode=top + 1, mean_frequency_Hz=float(mean_f[top]), effects_Hz={k: float(v[top]) for k, v in eff.items()})
    g.number("003.fig5.driveshaft_lesser",
             bool(abs(eff["driveshaft_stiffness"][dmf]) < abs(eff["arc_spring_stiffness"][dmf])
                  and abs(eff["driveshaft_stiffness"][top]) < abs(eff["input_shaft_stiffness"][top])
                  and np.all(np.abs(eff["driveshaft_stiffness"]) > 0.01)),
             effects_Hz=eff["driveshaft_stiffness"])
    band = (mean_f >= 5.0) & (mean_f <= 150.0)
    rig = np.abs(eff["rig_inertia"])
    g.number("003.fig5.rig_inertia_max_effect_Hz", float(rig[band].max()) if band.any() else 0.0,
             effects_Hz=eff["rig_inertia"], mean_frequencies_Hz=mean_f,
             mode=int(np.flatnonzero(band)[np.argmax(rig[band])]) + 1 if band.any() else None)
    g.details["003.fig5.study"] = st.as_dict()


def fig7(g: Gallery, s: dict):
    speeds = s["campbell"]
    panels, cross = [], {}
    for label, ov in (("nominal", {}), ("scale 3.4", MEASURED)):
        model = get_preset(PRESET).build({**ov, "throttle": LOADS["high"]})
        c = campbell(model, speeds * RPM, orders=(0.5, 1.0, 1.5, 2.0, 4.0), friction="sliding", stiffness="tangent",
                     f_max=150.0)
        p = Panel(f"{label}, 40 % throttle", SPEED, "modal frequency |λ|/2π [Hz]")
        for k in range(c.modal_frequencies.shape[1]):
            p.add(f"mode {k + 1} ({c.mode_labels[k]})", speeds, c.modal_frequencies[:, k], "line")
        for q in c.orders:      # order lines up to the modes' range (f_max)
            keep = q * speeds / 60.0 <= 160.0
            if keep.sum() > 1:
                p.add(f"order {q:g}", speeds[keep], q * speeds[keep] / 60.0, "dotted")
        panels.append(p)
        cross[label] = c.as_dict()
    g.add(Figure(id="003-fig7", paper="003", paper_figure="Fig 7", title="Campbell diagram at 40 % throttle",
                 caption="Linearised modes up to 150 Hz against engine speed (static equilibrium under the mean "
                         "loads of 40 % throttle, DMF friction sliding, tangent stiffness), followed across speed "
                         "by MAC; dotted: engine orders 0.5–4. The order-2 pendulum absorber's mode rises with "
                         "the 2nd-order line. DMF Lab's torsional model has no flywheel tilting modes, so 003's "
                         "gyroscopic splitting cannot appear.",
                 source="003 §4, Fig 7", preset=PRESET, parameters={"throttle": LOADS["high"], **MEASURED},
                 analysis="campbell", panels=panels, open_view="orders",
                 open_options={"nmin": float(speeds[0]), "nmax": float(speeds[-1]), "points": len(speeds),
                               "orders": [0.5, 1, 1.5, 2, 4], "signals": ["input_gear.speed"]}))
    g.details["003.fig7.campbell"] = cross


def figs8_10(g: Gallery, s: dict, pool, scale_panel):
    meas = driveline_tracks(MEASURED, speeds_rpm=s["cal"], pickups=("input_shaft", "ring_gear"), executor=pool)
    rep = calibrate_and_validate(meas, parameters={"stiff_scale": (1.0, 5.0)}, executor=pool,
                                 scan_points=s["scan_points"], max_nfev=s["max_nfev"])
    scale = rep.parameters["stiff_scale"][1]
    params = dict(stiff_scale=round(float(scale), 4))

    def pair(pickup, which, title):
        out = []
        for load in LOADS:
            p = Panel(f"({'a' if load == 'low' else 'b'}) {PICKUP_LABEL[pickup]}, {LOAD_LABEL[load]}", SPEED, NORM)
            p.add("stand-in measurement (scale 3.4)", rep.measured.speeds_rpm,
                  rep.measured.normalised(load, pickup).amplitude, "markers")
            if "nominal" in which:
                p.add("uncalibrated (scale 1)", rep.nominal.speeds_rpm, rep.nominal.normalised(load, pickup).amplitude,
                      "dashed")
            if "calibrated" in which:
                p.add(f"calibrated (scale {scale:.2f})", rep.calibrated.speeds_rpm,
                      rep.calibrated.normalised(load, pickup).amplitude, "line")
            out.append(p)
        return out

    opts = _orders_options(s["cal"], ("input_shaft", "ring_gear"))
    g.add(Figure(id="003-fig8", paper="003", paper_figure="Fig 8", title="Uncalibrated input-shaft tracks",
                 caption="The nominal model (stiff stage × 1) against the stand-in measurement at the gearbox input "
                         "shaft, both loads, normalised (with the nonlinear absorber neither shows the resonance 003 reports). "
                         "φ (003 eq 8) is 1 here by construction (w5).",
                 source="003 §4, Fig 8, eqs 1–8", preset=PRESET, parameters={"stiff_scale": 1.0},
                 analysis="calibrate_and_validate", panels=pair("input_shaft", ("nominal",), "uncalibrated"),
                 open_view="orders", open_options=opts))
    p9 = pair("input_shaft", ("nominal", "calibrated"), "calibrated")
    p9.append(scale_panel)
    g.add(Figure(id="003-fig9", paper="003", paper_figure="Fig 9", title="Calibrated input-shaft tracks",
                 caption=f"stiff_scale identified on the input shaft (bounds 1–5, start 1; Sobol scan of "
                         f"{s['scan_points']} points, then at most {s['max_nfev']} least-squares evaluations) against "
                         f"the stand-in measurement: {scale:.2f} (003: ≈ 3.4). Last panel: the high-load input-shaft "
                         "track for scale factors 1, 1.5, 2.5 and 3.4 (003 §5: similar behaviour above ≈ 2).",
                 source="003 §§4–5, Fig 9, eqs 1–8", preset=PRESET, parameters=params,
                 analysis="calibrate_and_validate", panels=p9, open_view="orders", open_options=opts))
    p10 = pair("ring_gear", ("nominal", "calibrated"), "validation")
    po = Panel("objective φ (003 eq 8)", "model (0: uncalibrated, 1: calibrated) [-]", "φ [-]")
    po.add("calibration, input shaft", [0, 1], [rep.calibration_before, rep.calibration_after], "line+markers")
    po.add("validation, ring gear", [0, 1], [rep.validation_before, rep.validation_after], "line+markers")
    po.add("003 calibration (rig data)", [0, 1], [1.0, 0.827], "dashed")
    po.add("003 validation (rig data)", [0, 1], [1.0, 0.759], "dotted")
    p10.append(po)
    g.add(Figure(id="003-fig10", paper="003", paper_figure="Fig 10", title="Ring-gear validation and objective values",
                 caption=f"The same objective on the ring gear (validation): measured, uncalibrated and calibrated "
                         f"tracks, and φ before/after: calibration 1 → {rep.calibration_after:.3g}, validation 1 → "
                         f"{rep.validation_after:.3g} (003: 0.827 and 0.759 against its rig data). Our φ compares the "
                         "model with a measurement made by the same model (scale 3.4), so it falls much further "
                         "than 003's and is not comparable with it.",
                 source="003 §4, Fig 10, eqs 1–8", preset=PRESET, parameters=params,
                 analysis="calibrate_and_validate", panels=p10, open_view="orders", open_options=opts))
    g.number("003.fig9.identified_scale", scale, bounds=[1.0, 5.0], nfev=rep.identification.nfev,
             message=rep.identification.message)
    g.number("003.fig9.phi_calibration", rep.calibration_after, before=rep.calibration_before)
    g.number("003.fig10.phi_validation", rep.validation_after, before=rep.validation_before)
    g.number("003.fig9.calibration_improves", bool(rep.calibration_after < 1.0 and
                                                   math.isclose(rep.calibration_before, 1.0, rel_tol=1e-9)))
    g.number("003.fig10.validation_improves", bool(rep.validation_after < 1.0 and
                                                   math.isclose(rep.validation_before, 1.0, rel_tol=1e-9)))
    # the identified model on the sweep of Fig 4 (the calibration grid is too narrow for the median test)
    cal_tr = driveline_tracks({"stiff_scale": scale}, speeds_rpm=s["sweep"], loads={"high": LOADS["high"]},
                              pickups=("input_shaft",), executor=pool)
    cal_hi = _res(cal_tr, "high", "input_shaft")
    g.number("003.fig9.calibrated_resonance_rpm", cal_hi["peak_speed_rpm"] if cal_hi["resonance"] else None,
             input_shaft=cal_hi)
    g.details["003.fig9.calibration"] = rep.as_dict()


def main(argv=None):
    args = parse_args(__doc__.splitlines()[0], argv)
    g = Gallery("003", "Driveline model calibration and validation, 4-cylinder Diesel (003)", args)
    dmflab.warmup()
    s = settings(g.fast)
    with ProcessPoolExecutor(2, initializer=dmflab.warmup) as pool:
        fig4(g, s, pool)
        scale_panel = scale_study(g, s, pool)
        absorber_figure(g, s, pool)
        fig5(g)
        fig7(g, s)
        figs8_10(g, s, pool, scale_panel)
    # figures in the paper's order
    g.figures.sort(key=lambda f: ["003-fig4", "003-absorber", "003-fig5", "003-fig7", "003-fig8", "003-fig9",
                                  "003-fig10"].index(f.id))
    return g.write()


if __name__ == "__main__":
    main()
