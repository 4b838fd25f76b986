"""Gallery: paper 001 (Schaper, Sawodny, Mahl, Blessing — arc-spring DMF, torque observer) with DMF Lab.

Figures reproduced with the `arc-spring-5-mass` preset (Table I; 5 masses, 6 segments, Karnopp friction):
  Fig 5   torsion loop at standstill (primary fixed, secondary turned slowly)      hysteresis_loop
  Fig 7   the same at 100, 1000, 2000, 3000 rpm: friction grows, stiction plateau   hysteresis_loop
  Fig 11  a few load changes at about 2200 rpm (engine and clutch torque steps)       simulate
  Fig 12  small displacement cycles at different torques (pretwists) and speeds       hysteresis_loop
  Fig 13  engine launch observed by the linear torque observer of eqs 18a–d           launch_demo
and one DMF Lab finding that is not in the paper:
  coexisting steady loops at ±5°, 20 Hz, standstill (the free angle)               coexisting_loops

    .venv/bin/python examples/paper_001.py [--fast] [--out artifacts/gallery]
"""

from __future__ import annotations

import numpy as np
from _gallery import DEG, RPM, Figure, Gallery, Panel, parse_args

import dmflab
from dmflab.analyses.hysteresis import coexisting_loops, hysteresis_loop
from dmflab.analyses.observer import launch_demo
from dmflab.models.excitations import OrderTorque, SpeedControl, TorqueSeries

PRESET = "arc-spring-5-mass"
SOURCE = "001: Schaper et al., Table I, §III, §V"
TWIST = "θ_secondary − θ_primary [°]"


def branch_width(loop, at):
    """Difference of the two branches of a loop at twist `at` [rad] → [N·m]."""
    th, tq = loop.twist[:-1], loop.torque[:-1]
    i1, i2 = int(np.argmin(th)), int(np.argmax(th))
    a, b = sorted((i1, i2))
    inner = np.arange(a, b + 1)
    outer = np.concatenate([np.arange(b, th.size), np.arange(0, a + 1)])

    def at_twist(idx):
        o = np.argsort(th[idx])
        return np.interp(at, th[idx][o], tq[idx][o])

    return float(abs(at_twist(inner) - at_twist(outer)))


def longest_flat(loop, frac=0.03):
    """Longest twist range [rad] over which the torque stays within ±frac·T0 of a loaded level
    (|T| > 0.25·T0): the stiction plateau of 001 Fig 7."""
    th, tq = loop.twist[:-1], loop.torque[:-1]
    t0 = loop.metrics.torque_amplitude
    best = 0.0
    n = th.size
    for i in range(n):
        if abs(tq[i]) < 0.25 * t0:
            continue
        j = i
        while j + 1 < i + n and abs(tq[(j + 1) % n] - tq[i]) < frac * t0:
            j += 1
        best = max(best, abs(th[j % n] - th[i]))
    return best


def fig5_fig7(g: Gallery):
    model = dmflab.build_preset(PRESET)
    amp = 40.0
    speeds = (0.0, 100.0, 1000.0, 2000.0, 3000.0)
    samples = 360 if g.fast else 720
    loops = {
        n: hysteresis_loop(model, amplitude=amp * DEG, frequency=0.5, speed=n * RPM, samples=samples) for n in speeds
    }
    p5 = Panel("standstill, primary fixed", TWIST, "transmitted torque [N·m]")
    p5.add("0 rpm", loops[0.0].twist / DEG, loops[0.0].torque)
    g.add(
        Figure(
            id="001-fig5",
            paper="001",
            paper_figure="Fig 5",
            title="Torsion loop at standstill",
            caption="The secondary is turned ±40° at 0.5 Hz with the primary fixed; the hysteresis width grows "
            "with the twist (redirection forces, 001 eqs 11–14).",
            source=SOURCE,
            preset=PRESET,
            parameters={},
            analysis="hysteresis_loop",
            panels=[p5],
            open_view="hysteresis",
            open_options={"speeds": [0], "amplitudes": [amp], "frequency": 0.5},
        )
    )
    w15, w30 = branch_width(loops[0.0], 15 * DEG), branch_width(loops[0.0], 30 * DEG)
    g.number("001.fig5.width_grows_with_twist", bool(w30 > w15 > 0), width15_Nm=w15, width30_Nm=w30)
    g.number("001.fig5.spring_secant_Nm_per_rad", loops[0.0].metrics.secant_stiffness)

    p7 = Panel("primary spinning, secondary twisted ±40°", TWIST, "transmitted torque [N·m]")
    for n in speeds:
        p7.add(f"{n:g} rpm", loops[n].twist / DEG, loops[n].torque)
    g.add(
        Figure(
            id="001-fig7",
            paper="001",
            paper_figure="Fig 7",
            title="Torsion loops at speed",
            caption="Torsion loops while the DMF spins: centrifugal force raises the friction; at 2000–3000 rpm "
            "the torque stays nearly constant over a range of angles and jumps near 0° (stiction).",
            source=SOURCE,
            preset=PRESET,
            parameters={},
            analysis="hysteresis_loop",
            panels=[p7],
            open_view="hysteresis",
            open_options={"speeds": list(speeds), "amplitudes": [amp], "frequency": 0.5},
        )
    )
    e = {n: loops[n].metrics.loop_area for n in speeds}
    g.number("001.fig7.100rpm_like_standstill", abs(e[100.0] - e[0.0]) / e[0.0], energy_J=e)
    g.number(
        "001.fig7.friction_grows_with_speed", bool(all(e[b] > e[a] for a, b in zip(speeds[1:], speeds[2:]))), energy_J=e
    )
    flat = {n: longest_flat(loops[n]) / DEG for n in speeds}
    th, tq = loops[3000.0].twist[:-1], loops[3000.0].torque[:-1]
    # the loop jumps once on each branch, symmetric about 0 (±3.83° of equal size): the loading
    # branch's (twist rising) is reported — the largest jump overall picks either by a rounding tie
    rising = np.diff(th) > 0
    k = int(np.argmax(np.where(rising, np.abs(np.diff(tq)), -1.0)))
    jump_at = float(th[k] / DEG)
    g.number("001.fig7.plateau_deg_3000rpm", flat[3000.0], plateau_deg=flat)
    g.number("001.fig7.plateau_deg_2000rpm", flat[2000.0])
    g.number("001.fig7.jump_near_zero_deg", jump_at, jump_Nm=float(np.abs(np.diff(tq))[k]))


def _load_change_model(rpm, t_end, levels, t_2):
    """Arc-spring DMF at `rpm` with engine and clutch torque stepping together through `levels`
    [N·m] (a change every 0.4 s, ramped over 0.15 s), a 2nd-order engine fluctuation and a soft speed
    control. (Steps ramped over 30 ms make simulate() hang at 800 rpm — a known limitation.)"""
    base = dmflab.build_preset(PRESET, {"speed": rpm})
    t = [0.0]
    y = [levels[0]]
    for k, lv in enumerate(levels[1:], start=1):
        t += [0.4 * k, 0.4 * k + 0.15]
        y += [y[-1], lv]
    t.append(t_end)
    y.append(y[-1])
    torques = (
        TorqueSeries(node="primary", time=tuple(t), torque=tuple(y)),
        OrderTorque(node="primary", mean=0.0, orders=(2.0,), amplitudes=(t_2,)),
        TorqueSeries(node="secondary", time=tuple(t), torque=tuple(-v for v in y)),
        SpeedControl(node="secondary", kp=2.0, ki=20.0),
    )
    return base.replace(torques=torques), (np.array(t), np.array(y))


def fig11(g: Gallery):
    levels = (60.0, 140.0, 60.0, 140.0, 60.0) if not g.fast else (60.0, 140.0, 60.0)
    t_end = 0.4 * len(levels)
    pa = Panel("load changes: load (clutch) torque against twist", TWIST, "clutch torque [N·m]")
    pb = Panel("twist against time", "time [s]", TWIST)
    swing = {}
    for rpm in (800.0, 2200.0):
        model, (t_prof, y_prof) = _load_change_model(rpm, t_end, levels, 30.0)
        res = dmflab.simulate(model, duration=t_end, output_step=1e-3)
        tw = (res.angle("secondary") - res.angle("primary")) / DEG
        # the light secondary (0.01 kg·m²) passes the clutch torque on: the DMF transmits it
        tq = np.interp(res.time, t_prof, y_prof)
        sel = res.time > 0.2
        pa.add(f"{rpm:g} rpm", tw[sel], tq[sel], "line" if rpm > 1000 else "dashed")
        pb.add(f"{rpm:g} rpm", res.time, tw, "line" if rpm > 1000 else "dashed")
        # mean twist over the last 0.1 s of each level (after the transient)
        ends = [np.mean(tw[(res.time > 0.4 * (k + 1) - 0.08) & (res.time < 0.4 * (k + 1))]) for k in range(len(levels))]
        swing[rpm] = float(np.mean(np.abs(np.diff(ends))))
    g.add(
        Figure(
            id="001-fig11",
            paper="001",
            paper_figure="Fig 11",
            title="Load changes at about 2200 rpm",
            caption="Engine and clutch torque step between 60 and 140 N·m (2nd-order fluctuation ±30 N·m). At "
            "2200 rpm centrifugal friction holds the arc spring (stiction): the same load change moves "
            "the DMF less than at 800 rpm.",
            source="001 §V, Fig 11 (load profile assumed: 001 shows measured data from Lux)",
            preset=PRESET,
            parameters={"speed": 2200.0},
            analysis="simulate",
            panels=[pa, pb],
            open_view="time",
            open_options={"duration": 1.0, "signals": ["primary.speed", "secondary.speed"]},
        )
    )
    g.number(
        "001.fig11.twist_swing_ratio_2200_vs_800",
        swing[2200.0] / swing[800.0],
        twist_change_deg={f"{k:g}": v for k, v in swing.items()},
    )


def fig12(g: Gallery):
    model = dmflab.build_preset(PRESET)
    pretwists = (20.0, 30.0) if g.fast else (10.0, 20.0, 30.0)
    speeds = (0.0, 1000.0, 2000.0, 3000.0) if not g.fast else (0.0, 1500.0, 3000.0)
    panels = []
    k = {}
    for pt in pretwists:
        p = Panel(f"pretwist {pt:g}°, ±2° at 10 Hz", TWIST, "transmitted torque [N·m]")
        for n in speeds:
            loop = hysteresis_loop(
                model, amplitude=2 * DEG, frequency=10.0, pretwist=pt * DEG, speed=n * RPM, samples=256
            )
            p.add(f"{n:g} rpm", loop.twist / DEG, loop.torque)
            k[(pt, n)] = loop.metrics.complex_stiffness
        panels.append(p)
    g.add(
        Figure(
            id="001-fig12",
            paper="001",
            paper_figure="Fig 12",
            title="Small displacement cycles",
            caption="Small cycles (±2°, 10 Hz) about several pretwists (transmitted torques) at several speeds: "
            "the effective stiffness rises with speed as friction locks the spring.",
            source=SOURCE,
            preset=PRESET,
            parameters={},
            analysis="hysteresis_loop",
            panels=panels,
            open_view="hysteresis",
            open_options={"speeds": list(speeds), "amplitudes": [2], "frequency": 10, "pretwist": pretwists[-1]},
        )
    )
    # checked on the loaded spring (pretwist ≥ 20°): at 10° and 3000 rpm the spring, held compressed by
    # centrifugal friction, leaves the secondary's stopper and the small cycle runs in the gap (001 Fig 8's
    # mechanism), so its stiffness drops instead
    rises = all(k[(pt, b)] > k[(pt, a)] for pt in pretwists if pt >= 20.0 for a, b in zip(speeds, speeds[1:]))
    g.number(
        "001.fig12.stiffness_rises_with_speed",
        bool(rises),
        k_Nm_per_rad={f"{pt:g}deg_{n:g}rpm": v for (pt, n), v in k.items()},
    )


def fig13(g: Gallery):
    model = dmflab.build_preset(PRESET)
    r = launch_demo(model, start_rpm=900.0, end_rpm=4500.0, duration=4.0)  # 0.7 s: same in both modes
    step = 5 if g.fast else 2
    pa = Panel("clutch torque", "time [s]", "T_clu [N·m]")
    pa.add("simulated (non-linear model)", r.time[::step], r.true_clutch[::step])
    pa.add("estimated (linear observer, eqs 18)", r.time[::step], r.est_clutch[::step], "dashed")
    pb = Panel("primary flywheel speed", "time [s]", "speed [rpm]")
    pb.add("primary", r.time[::step], r.speed_rpm[::step])
    pc = Panel("observer error by speed band", "speed [rpm]", "relative RMS error of T_clu [-]")
    pc.add(
        "error", [0.5 * (a + b) for a, b, _, _ in r.error_by_speed], [q for *_, q in r.error_by_speed], "line+markers"
    )
    g.add(
        Figure(
            id="001-fig13",
            paper="001",
            paper_figure="Fig 13",
            title="Torque observer on an engine launch",
            caption="Engine launch 900 → 4500 rpm of the non-linear arc-spring model with load changes, observed "
            "by the linear Kalman observer of eqs 18a–d (c from the standstill loop).",
            source="001 §VI, eqs 18a–d",
            preset=PRESET,
            parameters={},
            analysis="launch_demo",
            panels=[pa, pb, pc],
            open_view="observer",
            open_options={"from": 900, "to": 4500, "duration": 4.0, "torque": 150},
        )
    )
    errs = [q for *_, q in r.error_by_speed]
    g.number("001.fig13.low_speed_relative_error", errs[0], bands=r.error_by_speed, c_Nm_per_rad=r.c)
    g.number("001.fig13.degrades_at_high_speed", bool(errs[-1] > errs[0]), relative_errors=errs)


def coexisting_free_angle(g: Gallery):
    """DMF Lab's own finding (not 001's): the steady rig loops at ±5°, 20 Hz, standstill that the
    multi-start search (analyses/coexisting.py) reaches from its 12 starts (docs/coexisting-solutions.md)."""
    model = dmflab.build_preset(PRESET)
    amp, freq = 5.0, 20.0
    loops = coexisting_loops(model, amplitude=amp * DEG, frequency=freq, speed=0.0)
    p = Panel("steady loops of 12 starts, same drive (standstill)", TWIST, "transmitted torque [N·m]")
    kd = []
    for i, lp in enumerate(loops):
        k = lp.metrics.dynamic_stiffness * DEG
        kd.append(k)
        st = "stable" if lp.stable else ("unstable" if lp.stable is False else "stability not computed")
        fam = f", {lp.neutral}×μ=1" if lp.neutral else ""
        p.add(
            f"{i + 1}: k_dyn {k:.2f} N·m/°, ψ {lp.metrics.lag_angle / DEG:.1f}°, {st}{fam}",
            np.append(lp.twist, lp.twist[0]) / DEG,
            np.append(lp.torque, lp.torque[0]),
        )
    g.add(
        Figure(
            id="001-coexisting-free-angle",
            paper="001",
            paper_figure="DMF Lab finding",
            title="Coexisting loops, ±5°, 20 Hz",
            caption="Not a figure of the paper: DMF Lab's own finding with the 001 preset. The same ±5°, 20 Hz "
            "drive ends on different steady loops depending on the start: the spring masses stick in the channel "
            "for the whole cycle (Floquet multipliers 0) and a stuck mass can sit anywhere in the free play "
            "(multipliers exactly 1), so the steady states form a family. Where the spring sits decides whether "
            "a spring end reaches a stopper during the stroke — whether the spring carries torque (k_dyn up to "
            "~1.3 N·m/°) or only the sealing friction does (k_dyn 0, lag 90°). A single sweep returns one member "
            "of the family, chosen by its history; the honest answer is the range (docs/coexisting-solutions.md).",
            source="DMF Lab (multi-start search over the free angle and friction states); preset from 001 Table I",
            preset=PRESET,
            parameters={},
            analysis="coexisting_loops",
            panels=[p],
            open_view="frequency-response",
            open_options={"la": amp, "lf": freq, "ls": 0},
            notes="DMF Lab's own finding, not a number of the paper.",
        )
    )
    g.number(
        "001.coexisting.loops_5deg_20Hz",
        len(loops),
        k_dyn_Nm_per_deg=kd,
        stable=[lp.stable for lp in loops],
        neutral=[lp.neutral for lp in loops],
    )
    g.number("001.coexisting.k_dyn_range_Nm_per_deg", [min(kd), max(kd)])


def main(argv=None):
    args = parse_args(__doc__.splitlines()[0], argv)
    g = Gallery("001", "Arc-spring DMF and torque observer (Schaper et al.)", args)
    dmflab.warmup()
    fig5_fig7(g)
    fig11(g)
    fig12(g)
    fig13(g)
    coexisting_free_angle(g)
    return g.write()


if __name__ == "__main__":
    main()
