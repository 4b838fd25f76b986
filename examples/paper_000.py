"""Gallery: paper 000 (Wramner, Berbyuk, Johansson — heavy-duty sliding-shoe DMF) with DMF Lab.

Figures reproduced with the `heavy-duty-sliding-shoe` preset (Tables 1–2; the primary follows the
2nd-order motion of the rig's universal joint, the secondary is free — 000 §4.2 "only the DMF"):
  Fig 5  2nd-order relative displacement primary–secondary against speed, for several joint angles
         (order_track); plus the DMF resonance near 15 Hz (000 §3.1) from a frequency sweep with the
         primary driven harmonically
  Fig 7  relative angular displacement over one revolution at several speeds (periodic steady state)
  Fig 8  torque into the secondary against relative displacement, orders ≤ 12 (running_loop)
  Fig 9  800 rpm, 15°: (a) Coulomb coefficient 0 vs 0.08; (b) without the viscous part σ2
and one DMF Lab finding that is not in the paper (full run only, minutes of computing):
  coexisting steady states at the 2nd-order resonance, 400–500 rpm, 15° (multi-start search)

    .venv/bin/python examples/paper_000.py [--fast] [--out artifacts/gallery]
"""

from __future__ import annotations

import numpy as np
from _gallery import DEG, RPM, Figure, Gallery, Panel, parse_args

import dmflab
from dmflab.analyses.coexisting import coexisting_solutions
from dmflab.analyses.hysteresis import running_loop
from dmflab.analyses.order_tracking import order_track, track_peak
from dmflab.analyses.steady_state import periodic_steady_state
from dmflab.models.excitations import Harmonic, PrescribedMotion
from dmflab.solvers.assembly import assemble

PRESET = "heavy-duty-sliding-shoe"
REL = "primary.angle - secondary.angle"
SOURCE = "000: Wramner, Berbyuk, Johansson, Tables 1–2, §4.2, §5"


def _path_dependent_rpm(tr, rpm):
    """Speeds where the reverse-path check found another steady state; None when it did not run."""
    if tr.path_dependent is None:
        return None
    return [float(r) for r, flag in zip(rpm, tr.path_dependent) if flag]


def fig5(g: Gallery):
    joints = (3.0, 14.0, 15.0) if g.fast else (3.0, 6.0, 9.0, 12.0, 14.0, 15.0)
    rpm = np.arange(200.0, 1200.01, 50.0) if g.fast else np.arange(100.0, 1200.01, 12.5)
    panel = Panel(
        "2nd-order relative displacement (DMF only, primary motion imposed)", "speed [rpm]", "2nd-order amplitude [°]"
    )
    peaks = {}
    for j in joints:
        model = dmflab.build_preset(PRESET, {"joint_angle": j})
        # the reverse-path check (a second, downward solve) in the full run only: it does not change
        # the track, and the fast run must stay within its CI budget
        tr = order_track(model, speeds=rpm * RPM, orders=(2.0,), signals=(REL,), tol=1e-4, path_check=not g.fast)
        amp = tr.amplitude(REL, 2.0) / DEG
        panel.add(f"{j:g}°", rpm, amp, "line+markers")
        peaks[j] = track_peak(rpm, amp)
        g.details[f"fig5.track_{j:g}deg"] = dict(
            kinds=sorted(set(tr.kinds.tolist())), path_dependent_rpm=_path_dependent_rpm(tr, rpm)
        )
    # 000 §4.2's third alternative: the rig of Table 3 included (universal joint, propeller shaft,
    # torque meter, support) instead of the imposed primary motion
    rig_joints = (14.0, 15.0) if g.fast else (9.0, 12.0, 14.0, 15.0)
    rig_rpm = np.arange(200.0, 1200.01, 100.0 if g.fast else 25.0)
    rig_panel = Panel("the same with the rig of Table 3 (heavy-duty-rig)", "speed [rpm]", "2nd-order amplitude [°]")
    rig_peaks = {}
    for j in rig_joints:
        model = dmflab.build_preset("heavy-duty-rig", {"joint_angle": j})
        tr = order_track(model, speeds=rig_rpm * RPM, orders=(2.0,), signals=(REL,), tol=1e-4, path_check=not g.fast)
        g.details[f"fig5.rig_track_{j:g}deg"] = dict(path_dependent_rpm=_path_dependent_rpm(tr, rig_rpm))
        amp = tr.amplitude(REL, 2.0) / DEG
        rig_panel.add(f"{j:g}°", rig_rpm, amp, "line+markers")
        rig_peaks[j] = track_peak(rig_rpm, amp)
    g.number("000.fig5.rig_peak_rpm_15deg", rig_peaks[15.0][0], peak_rpm={f"{j:g}": p[0] for j, p in rig_peaks.items()})
    for j in (14.0, 15.0):
        g.number(f"000.fig5.peak_rpm_{j:g}deg", peaks[j][0], peak_deg=peaks[j][1])
    # 000 §4.2: "considering that the stiffness of the DMF is lower for lower deflection angles,
    # resonance peaks for lower joint angles can be expected at lower speeds"
    low = min(joints)
    g.number(
        "000.fig5.lower_joint_peaks_lower",
        bool(peaks[low][0] <= peaks[15.0][0]),
        peak_rpm={f"{j:g}": p[0] for j, p in peaks.items()},
    )
    g.number("000.fig5.peak_only_high_joint_angles", None, peak_rpm={f"{j:g}": p[0] for j, p in peaks.items()})
    g.add(
        Figure(
            id="000-fig5",
            paper="000",
            paper_figure="Fig 5",
            title="2nd-order relative displacement against speed",
            caption="Amplitude of the 2nd order of the relative displacement θ_primary − θ_secondary against "
            "rig speed for several propeller-shaft joint angles (stepped periodic steady states); left with "
            "the primary motion imposed (the DMF only, as 000's simulation), right with the rig of "
            "Table 3 included (000 §4.2's third alternative, joint stiffness assumed). "
            "000 measured a resonance near 400 rpm at 14–15°.",
            source=SOURCE,
            preset=PRESET,
            parameters={"joint_angle": 15.0},
            analysis="order_track",
            panels=[panel, rig_panel],
            open_view="orders",
            open_options={"nmin": rpm[0], "nmax": rpm[-1], "points": len(rpm), "orders": [2], "signals": [REL]},
        )
    )


def dmf_resonance(g: Gallery):
    """000 §3.1: a resonance around 15 Hz involving mainly the DMF — the primary driven harmonically.

    At 0.5 mrad the shoes stay stuck (the LuGre presliding stiffness n_sets·σ0·r_f² holds them to the
    primary), so that peak is not the springs'; the row is taken at a drive where the shoes slide
    (5 mrad: the spring torque at resonance exceeds the shoes' μ·F_n·r_f at 800 rpm), with the stuck
    value beside it."""
    model = dmflab.build_preset(PRESET)
    freqs = np.arange(6.0, 24.01, 2.0 if g.fast else 0.25)
    panel = Panel(
        "relative displacement, primary driven θ0·sin ωt", "frequency [Hz]", "relative displacement amplitude / θ0 [-]"
    )
    peaks = {}
    for amp0, label in ((5e-4, "shoes stuck"), (5e-3, "shoes sliding")):
        y0, rel, slip = None, [], []
        for f in freqs:
            m = model.with_motions(
                PrescribedMotion(node="primary", components=(Harmonic(amplitude=amp0, frequency=f),))
            )
            ss = periodic_steady_state(
                assemble(m),
                1 / f,
                y0=y0,
                tol=1e-4,
                samples=128,
                observe=["primary.angle", "secondary.angle", "shoe1.angle"],
            )
            y0 = ss.final_state
            rel.append(0.5 * np.ptp(ss.signal("primary.angle") - ss.signal("secondary.angle")) / amp0)
            slip.append(0.5 * np.ptp(ss.signal("shoe1.angle") - ss.signal("primary.angle")))
        rel = np.array(rel)
        panel.add(f"θ0 = {amp0 * 1e3:g} mrad ({label})", freqs, rel, "line+markers")
        f_peak, _ = track_peak(freqs, rel)
        i = int(np.argmin(abs(freqs - f_peak)))
        peaks[label] = dict(f=f_peak, magnification=float(rel.max()), shoe_travel_mrad=1e3 * slip[i])
    g.number(
        "000.s31.dmf_resonance_Hz",
        peaks["shoes sliding"]["f"],
        drive_mrad=5.0,
        magnification=peaks["shoes sliding"]["magnification"],
        shoe_travel_at_peak_mrad=peaks["shoes sliding"]["shoe_travel_mrad"],
    )
    g.number(
        "000.s31.dmf_resonance_stuck_Hz",
        peaks["shoes stuck"]["f"],
        drive_mrad=0.5,
        magnification=peaks["shoes stuck"]["magnification"],
        shoe_travel_at_peak_mrad=peaks["shoes stuck"]["shoe_travel_mrad"],
    )
    g.add(
        Figure(
            id="000-resonance",
            paper="000",
            paper_figure="§3.1",
            title="DMF resonance with the primary driven",
            caption="Relative displacement amplitude of the DMF with the primary flywheel driven harmonically, "
            "secondary free, at 800 rpm: at 0.5 mrad the sliding shoes stay stuck to the primary (the "
            "LuGre presliding stiffness carries the torque), at 5 mrad they slide and the springs set "
            "the DMF mode 000 measured around 15 Hz.",
            source="000 §3.1",
            preset=PRESET,
            parameters={},
            analysis="periodic_steady_state",
            panels=[panel],
            open_view="time",
        )
    )


def fig7_fig8(g: Gallery):
    speeds = (600.0, 1200.0) if g.fast else (600.0, 800.0, 1000.0, 1200.0)
    joints = (15.0,) if g.fast else (9.0, 12.0, 14.0, 15.0)  # the rows read 15°
    disp_panels, loop_panels = [], []
    energy, stiff = {}, {}
    for n in speeds:
        dp = Panel(f"{n:g} rpm", "rotation angle [°]", "θ_secondary − θ_primary [°]")
        lp = Panel(f"{n:g} rpm, orders ≤ 12", "θ_secondary − θ_primary [°]", "torque into secondary [N·m]")
        for j in joints:
            model = dmflab.build_preset(PRESET, {"joint_angle": j, "speed": n})
            raw = running_loop(model, max_order=None)
            ang = (raw.time - raw.time[0]) * n * RPM / DEG
            dp.add(f"{j:g}°", ang, raw.twist / DEG)
            filt = running_loop(model, max_order=12.0, y0=raw.final_state)
            lp.add(f"{j:g}°", filt.twist / DEG, filt.torque)
            energy[(n, j)] = filt.metrics.loop_area
            stiff[(n, j)] = abs(filt.metrics.secant_stiffness)
        disp_panels.append(dp)
        loop_panels.append(lp)
    g.add(
        Figure(
            id="000-fig7",
            paper="000",
            paper_figure="Fig 7",
            title="Relative angular displacement over one revolution",
            caption="Relative angular displacement between secondary and primary flywheel over one revolution "
            "of the steady state at several speeds; colours are joint angles as in Fig 5.",
            source=SOURCE,
            preset=PRESET,
            parameters={"joint_angle": 15.0, "speed": speeds[-1]},
            analysis="running_loop (unfiltered)",
            panels=disp_panels,
            open_view="time",
            open_options={"duration": 1.0, "signals": ["primary.speed", "secondary.speed"]},
        )
    )
    g.add(
        Figure(
            id="000-fig8",
            paper="000",
            paper_figure="Fig 8",
            title="Order-filtered torque–displacement loops",
            caption="Torque into the secondary flywheel (j_s·θ̈_s) against the relative displacement, both "
            "filtered to orders ≤ 12 as in 000 Fig 8, at several speeds and joint angles.",
            source=SOURCE,
            preset=PRESET,
            parameters={"joint_angle": 15.0, "speed": speeds[-1]},
            analysis="running_loop(max_order=12)",
            panels=loop_panels,
            open_view="time",
        )
    )
    j = 15.0
    e = [energy[(n, j)] for n in speeds]
    k = [stiff[(n, j)] for n in speeds]
    # 000 §5: "clear trends of higher energy dissipation per cycle at higher speeds and also higher
    # effective stiffness" — at the 15° joint angle of Figs 8–9, lowest against highest speed
    g.number("000.fig8.energy_rises_with_speed", bool(e[-1] > e[0]), energy_J={f"{n:g}": v for n, v in zip(speeds, e)})
    g.number(
        "000.fig8.stiffness_rises_with_speed",
        bool(k[-1] > k[0]),
        secant_Nm_per_deg={f"{n:g}": v * DEG for n, v in zip(speeds, k)},
    )


def _small_twist_torque(loop):
    """Mean |torque| over the samples where |θ − centre| < 0.2·θ0 (000 Fig 9b 'small relative
    displacements')."""
    m = loop.metrics
    centre = 0.5 * (loop.twist.max() + loop.twist.min())
    sel = np.abs(loop.twist - centre) < 0.2 * m.twist_amplitude
    return float(np.mean(np.abs(loop.torque[sel] - np.mean(loop.torque))))


def fig9(g: Gallery):
    base = {"joint_angle": 15.0, "speed": 800.0}
    cases_a = (("μ = 0.08 (Table 2)", {}), ("μ = 0", {"mu_c": 0.0, "mu_s": 0.0}))
    cases_b = (("with σ2 (Table 2)", {}), ("σ2 = 0, μ = 0.08", {"sigma2": 0.0}))
    if not g.fast:  # a detail beside the row (fast mode keeps what the rows judge)
        cases_b += (("σ2 = 0, μ = 0.16", {"sigma2": 0.0, "mu_c": 0.16, "mu_s": 0.16}),)
    loops, by_case = {}, {}
    panels = []
    for title, cases in (("(a) Coulomb coefficient", cases_a), ("(b) without the viscous part", cases_b)):
        p = Panel(f"800 rpm, 15°: {title}", "θ_secondary − θ_primary [°]", "torque into secondary [N·m]")
        for label, over in cases:
            key = tuple(sorted(over.items()))
            if key not in by_case:  # Table 2's own loop is drawn in both panels: computed once
                by_case[key] = running_loop(dmflab.build_preset(PRESET, {**base, **over}), max_order=12.0)
            loop = loops[label] = by_case[key]
            p.add(label, loop.twist / DEG, loop.torque, "line" if not over else "dashed")
        panels.append(p)
    ref, mu0 = loops["μ = 0.08 (Table 2)"], loops["μ = 0"]
    de = abs(mu0.metrics.loop_area - ref.metrics.loop_area) / ref.metrics.loop_area
    g.number("000.fig9a.mu_effect_energy", de, energy_mu008_J=ref.metrics.loop_area, energy_mu0_J=mu0.metrics.loop_area)
    t_ref = _small_twist_torque(ref)
    t_nov = _small_twist_torque(loops["σ2 = 0, μ = 0.08"])
    more = {} if g.fast else dict(without_mu016_Nm=_small_twist_torque(loops["σ2 = 0, μ = 0.16"]))
    g.number("000.fig9b.no_viscous_small_twist_ratio", t_nov / t_ref, with_sigma2_Nm=t_ref, without_Nm=t_nov, **more)
    g.add(
        Figure(
            id="000-fig9",
            paper="000",
            paper_figure="Fig 9",
            title="Friction parameter study at 800 rpm and 15°",
            caption="(a) Coulomb coefficient μ_c = μ_s = 0 against Table 2's 0.08; (b) LuGre without the viscous "
            "part σ2 for two coefficients of friction (0.16 is our choice; 000 does not give its values).",
            source="000 §5, Fig 9",
            preset=PRESET,
            parameters=base,
            analysis="running_loop(max_order=12)",
            panels=panels,
            open_view="time",
        )
    )


def _sweep_state(n_from, n_to, step, joint):
    """Final state of a warm-started stepped-speed sweep n_from → n_to [rpm] (the state a slow up- or
    down-sweep arrives with), at the phase t = multiple of the revolution."""
    y = None
    for n in np.arange(n_from, n_to + 0.5 * np.sign(n_to - n_from) * step, np.sign(n_to - n_from) * step):
        asm = assemble(dmflab.build_preset(PRESET, {"joint_angle": joint, "speed": float(n)}))
        y = periodic_steady_state(asm, 2 * np.pi / (float(n) * RPM), y0=y, tol=1e-4).final_state
    return y


def coexisting_resonance(g: Gallery):
    """DMF Lab's own finding (not 000's): every distinct steady state the multi-start search reaches
    at the 2nd-order resonance, 400/450/500 rpm, 15° joint angle. Starts: the defaults of
    coexisting_solutions with the free angle widened to ±6° (7 shifts) and slip ±5 rad/s, each shoe
    and cap shifted alone by ±3°, and the states a slow up-sweep (from 300 rpm) and down-sweep (from
    700 rpm) arrive with, in 25 rpm steps. Full run only (minutes)."""
    joint = 15.0
    speeds = (400.0, 450.0, 500.0)
    panel = Panel(
        "relative displacement over one revolution, every steady state found",
        "rotation angle [°]",
        "θ_primary − θ_secondary [°]",
    )
    found = {}
    for n in speeds:
        asm = assemble(dmflab.build_preset(PRESET, {"joint_angle": joint, "speed": n}))
        period = 2 * np.pi / (n * RPM)
        nf = asm.n_free
        extra = [
            ("up-sweep from 300 rpm", _sweep_state(300.0, n, 25.0, joint)),
            ("down-sweep from 700 rpm", _sweep_state(700.0, n, 25.0, joint)),
        ]
        for i, node in enumerate(asm.free_nodes[:nf]):
            if node == "secondary":
                continue
            for d in (-3.0, 3.0):
                y = asm.y0.copy()
                y[i] += d * DEG
                extra.append((f"{node} {d:+g}°", y))
        # the search compares the secondary's angle (the relative displacement is not a kernel signal);
        # the primary's is kept to draw θ_primary − θ_secondary
        res = coexisting_solutions(
            asm,
            period,
            signal="secondary.angle",
            free_angle=6 * DEG,
            n_free_angle=7,
            slip_speed=5.0,
            extra_starts=extra,
            harmonic=2,
            tol=1e-4,
            extra_signals=("primary.angle",),
        )
        found[n] = res
        for k, o in enumerate(res.orbits):
            ang = (o.time - o.time[0]) * n * RPM / DEG
            st = "stable" if o.stable else ("unstable" if o.stable is False else "stability not computed")
            rel = (o.extra["primary.angle"] - o.values) / DEG
            panel.add(f"{n:g} rpm, state {k + 1} ({st}, {len(o.starts)} of {res.n_starts} starts)", ang, rel)
    counts = {f"{n:g}": len(found[n].orbits) for n in speeds}
    g.add(
        Figure(
            id="000-coexisting-resonance",
            paper="000",
            paper_figure="DMF Lab finding",
            title="Steady states at the 2nd-order resonance (400–500 rpm, 15°)",
            caption="Not a figure of the paper: DMF Lab's own search with the 000 preset. At each speed the "
            "multi-start search integrates every start to its steady state (free angle shifts to ±6°, "
            "each shoe and cap shifted alone, slip ±5 rad/s, the states of a slow up- and down-sweep) "
            "and keeps every distinct one with its Floquet stability. Found: "
            + ", ".join(f"{c} at {n} rpm" for n, c in counts.items())
            + ". Where every start reaches one state, these starts find no coexisting solution at the "
            "preset's values — unlike the arc-spring DMF's free angle (001 gallery), where stuck "
            "spring masses leave a family of loops.",
            source="DMF Lab (coexisting.coexisting_solutions); preset from 000 Tables 1–2",
            preset=PRESET,
            parameters={"joint_angle": joint, "speed": speeds[1]},
            analysis="coexisting_solutions",
            panels=[panel],
            open_view="orders",
            open_options={"nmin": 300, "nmax": 700, "points": 17, "orders": [2], "signals": [REL]},
            notes="DMF Lab's own finding, not a number of the paper.",
        )
    )
    g.number(
        "000.coexisting.states_400_450_500rpm",
        [len(found[n].orbits) for n in speeds],
        starts=[found[n].n_starts for n in speeds],
        failed=[list(found[n].failed) for n in speeds],
        max_multiplier=[
            [None if o.multipliers is None else float(np.max(np.abs(o.multipliers))) for o in found[n].orbits]
            for n in speeds
        ],
    )


def main(argv=None):
    args = parse_args(__doc__.splitlines()[0], argv)
    g = Gallery("000", "Heavy-duty sliding-shoe DMF (Wramner et al.)", args)
    dmflab.warmup()
    fig5(g)
    dmf_resonance(g)
    fig7_fig8(g)
    fig9(g)
    if not g.fast:
        coexisting_resonance(g)
    return g.write()


if __name__ == "__main__":
    main()
