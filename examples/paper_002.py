"""Gallery: paper 002 (Chen et al. — DMF dynamic stiffness, fractional damping) with DMF Lab.

Figs 5–6    quasi-static friction of the discrete arc spring (eqs 1–7) and its linear fit p1 (eq 8)
            — analyses.discrete_arc_spring; 002 does not give μ, the free arc or the number of elements
Figs 12–14  dynamic stiffness k_d and lag angle ψ against frequency at Θ = 20°, θ0 = 2.5°, 3.5°, 5°
            (dynamic_stiffness_sweep on the `equivalent-fractional` preset, Tables 1, 3, 4), with
            002's closed form eq 23 for the same parameters
Figs 18–22  the same sweeps for Θ = 5° and 20° (Table 5), by amplitude and by pretwist

  .venv/bin/python examples/paper_002.py [--fast] [--out artifacts/gallery]
"""

from __future__ import annotations

import math

import numpy as np
from _gallery import DEG, Figure, Gallery, Panel, parse_args
from scipy.optimize import brentq

import dmflab
from dmflab.analyses.discrete_arc_spring import arc_spring_friction
from dmflab.analyses.dynamic_stiffness import dynamic_stiffness_sweep
from dmflab.analyses.linear import complex_stiffness_002
from dmflab.models.presets.fractional import TABLE_1_M0

PRESET = "equivalent-fractional"
SOURCE = "002: Chen et al., Tables 1–5, eqs 22–26"
NM_PER_DEG = "N·m/°"

# 002 gives the spring's stiffness and maximum angle (Table 1) but not μ, the free arc or n
ARC = dict(stiffness=3.7 / DEG, max_twist=60 * DEG)
ASSUMED = dict(elements=10, free_angle=140 * DEG, mu=0.1)


def fig5_fig6(g: Gallery):
    pts = 31 if g.fast else 121
    r = arc_spring_friction(**ARC, **ASSUMED, points=pts)
    p5 = Panel("quasi-static compression, no centrifugal force", "torsion angle θ [°]", "input torque [N·m]")
    p5.add("loading (eq 6)", r.twist / DEG, r.torque_loading)
    p5.add("unloading (eq 7)", r.twist / DEG, r.torque_unloading)
    p5.add("spring k·θ", r.twist / DEG, ARC["stiffness"] * r.twist, "dotted")
    p6 = Panel("friction torque and its linear fit (eq 8)", "torsion angle θ [°]", "friction torque T_f1 [N·m]")
    p6.add("discrete elements", r.twist / DEG, r.friction, "markers")
    p6.add(f"fit p1 = {r.p1 * DEG:.3f} N·m/°", r.twist / DEG, r.p1 * r.twist, "dashed")
    target = 0.5619 / DEG  # 002's p1 read in N·m/° (see the table's note)
    mu_match = brentq(
        lambda mu: arc_spring_friction(**ARC, **{**ASSUMED, "mu": mu}, points=13).p1 - target, 1e-4, 0.5, xtol=1e-5
    )
    g.number(
        "002.fig6.p1_Nm_per_deg",
        r.p1 * DEG,
        assumed=dict(elements=ASSUMED["elements"], free_angle_deg=ASSUMED["free_angle"] / DEG, mu=ASSUMED["mu"]),
    )
    g.number("002.fig6.mu_for_paper_p1", mu_match)
    g.number("002.fig6.quasi_linear_r2", r.r_squared)
    g.add(
        Figure(
            id="002-fig5",
            paper="002",
            paper_figure="Figs 5–6",
            title="Quasi-static friction of the discrete arc spring",
            caption="Arc spring of Table 1 (3.7 N·m/°, up to 60°) as 10 discrete elements on a 140° free arc with "
            "μ = 0.1 (both assumed: 002 does not give them), loaded and unloaded quasi-statically "
            "(eqs 6–7); the friction torque is nearly linear in θ (eq 8).",
            source="002 §3.1.1, eqs 1–8",
            preset=PRESET,
            parameters={},
            analysis="arc_spring_friction",
            panels=[p5, p6],
            open_view="hysteresis",
            open_options={"speeds": [0], "amplitudes": [2.5], "frequency": 1, "pretwist": 20},
        )
    )


def _crossing(x, y, level):
    """First x where y crosses `level` upwards (linear interpolation), or nan."""
    for i in range(len(y) - 1):
        if y[i] < level <= y[i + 1]:
            return float(x[i] + (level - y[i]) * (x[i + 1] - x[i]) / (y[i + 1] - y[i]))
    return math.nan


def sweeps(g: Gallery):
    model = dmflab.build_preset(PRESET)
    p = dmflab.get_preset(PRESET).si_values()
    freqs = np.arange(1.0, 30.01, 2.0 if g.fast else 0.5)
    amps = (2.5, 3.5, 5.0)
    pres = (5.0, 20.0)
    # harmonic balance on the time-domain model (its fractional fit), drawn against eq 23: method "auto"
    # would take the receptance fast path, which is eq 23 itself
    sw = dynamic_stiffness_sweep(
        model, frequencies=freqs, amplitudes=np.array(amps) * DEG, pretwists=np.array(pres) * DEG,
        method="harmonic-balance",
    )
    kd = sw.dynamic_stiffness * DEG  # [p, a, f] N·m/°
    lag = np.degrees(sw.lag_angle)
    phase = np.degrees(sw.phase)
    kt = sw.complex_stiffness * DEG
    eq23 = complex_stiffness_002(
        freqs,
        b=p["b"],
        beta=p["beta"],
        c=p["C"],
        c_eq=p["c_eq"],
        k_e=p["k_e"],
        m_e=p["m_e"],
        R=p["R"],
        c_e=p["c_e"],
        c_ef2=p["c_ef2"],
        p1=p["p1"],
        side="held",
    )
    eq23_kt = np.abs(eq23) * DEG
    eq23_psi = np.degrees(np.angle(eq23))
    eq23_kd_sae = eq23_kt * np.cos(np.radians(np.where(eq23_psi > 90, 180 - eq23_psi, eq23_psi)))
    ip20 = pres.index(20.0)

    # Figs 12–14: Θ = 20°, one figure per amplitude in 002; here one panel pair with all three
    pk = Panel("dynamic stiffness k_d (SAE J1085, eq 26), Θ = 20°", "frequency [Hz]", f"k_d [{NM_PER_DEG}]")
    pl = Panel("lag angle ψ (eq 26) and first-harmonic phase, Θ = 20°", "frequency [Hz]", "angle [°]")
    for ia, a in enumerate(amps):
        pk.add(f"θ0 = {a:g}°", freqs, kd[ip20, ia], "line+markers")
        pl.add(f"ψ, θ0 = {a:g}°", freqs, lag[ip20, ia], "line+markers")
    pk.add("002 eq 23 (SAE k_d)", freqs, eq23_kd_sae, "dashed")
    pl.add("phase arg K1, θ0 = 2.5°", freqs, phase[ip20, 0], "dotted")
    pl.add("002 eq 23 arg K*", freqs, eq23_psi, "dashed")
    g.add(
        Figure(
            id="002-fig12",
            paper="002",
            paper_figure="Figs 12–14",
            title="Dynamic stiffness and lag angle, Θ = 20°",
            caption="Steady-state loops of the equivalent model (eq 22, Tables 1, 3, 4; harmonic balance) on the "
            "torsion rig, k_d and ψ by the loop-area method of SAE J1085 (eqs 25–26); dashed: 002's "
            "closed form eq 23. The lag passes 90° where k_d is smallest; beyond it the area method "
            "folds ψ back below 90° while the first-harmonic phase goes on towards 160°.",
            source=SOURCE,
            preset=PRESET,
            parameters={"pretwist": 20.0},
            analysis="dynamic_stiffness_sweep",
            panels=[pk, pl],
            open_view="stiffness",
            open_options={
                "amplitudes": list(amps),
                "pretwists": [20],
                "fmin": 1,
                "fmax": 30,
                "points": 30,
                "log": False,
            },
        )
    )

    # Figs 18–22: by amplitude at each pretwist, and by pretwist at each amplitude
    panels = []
    for ip, pt in enumerate(pres):
        pa = Panel(f"k_d, Θ = {pt:g}° (Figs 18–19)", "frequency [Hz]", f"k_d [{NM_PER_DEG}]")
        for ia, a in enumerate(amps):
            pa.add(f"θ0 = {a:g}°", freqs, kd[ip, ia])
        panels.append(pa)
    for ia, a in enumerate(amps):
        pb = Panel(f"ψ, θ0 = {a:g}° (Figs 20–22)", "frequency [Hz]", "ψ [°]")
        for ip, pt in enumerate(pres):
            pb.add(f"Θ = {pt:g}°", freqs, lag[ip, ia], "line" if ip else "dashed")
        panels.append(pb)
    g.add(
        Figure(
            id="002-fig18",
            paper="002",
            paper_figure="Figs 18–22",
            title="Amplitude and pretwist dependence",
            caption="The sweeps of Table 5 (Θ = 5°, 20°; θ0 = 2.5°, 3.5°, 5°). The equivalent model with Table 4's "
            "constants is linear: its curves coincide, while 002 measured shifts with θ0 and Θ. Last panel: "
            "with 002's eq 20 for the friction disc the lag depends on θ0, but falls with it.",
            source=SOURCE,
            preset=PRESET,
            parameters={},
            analysis="dynamic_stiffness_sweep",
            panels=panels,
            open_view="stiffness",
            open_options={
                "amplitudes": list(amps),
                "pretwists": list(pres),
                "fmin": 1,
                "fmax": 30,
                "points": 30,
                "log": False,
            },
        )
    )

    # numbers (θ0 = 2.5°, Θ = 20°)
    f_lag90 = _crossing(freqs, phase[ip20, 0], 90.0)
    i_min = int(np.argmin(kd[ip20, 0]))
    g.number("002.fig12.lag90_Hz", f_lag90, eq23_Hz=_crossing(freqs, eq23_psi, 90.0))
    g.number("002.fig12.kd_min_Hz", float(freqs[i_min]), kd_min_sae_Nm_per_deg=float(kd[ip20, 0, i_min]))
    g.number(
        "002.fig12.kd_min_Nm_per_deg",
        float(np.min(kt[ip20, 0])),
        note="min |k_T| = 2T0/2θ0 (the SAE k_d = |k_T|·cos ψ vanishes where ψ = 90°)",
        at_Hz=float(freqs[int(np.argmin(kt[ip20, 0]))]),
    )
    g.number("002.fig12.max_lag_deg", float(np.max(lag[ip20, 0])))
    hi = freqs >= 20.0
    g.number(
        "002.fig12.lag_stable_above_20Hz",
        bool(np.ptp(lag[ip20, 0, hi]) < 10.0),
        lag_range_deg=[float(lag[ip20, 0, hi].min()), float(lag[ip20, 0, hi].max())],
    )
    dev = np.abs(sw.complex_stiffness[ip20, 0] * np.exp(1j * sw.phase[ip20, 0]) - eq23) / np.abs(eq23)
    g.number("002.eq23.mean_deviation", float(np.mean(dev)), max_deviation=float(np.max(dev)))
    spread_a = float(np.max(np.ptp(kt, axis=1) / np.mean(kt, axis=1)))
    spread_p = float(np.max(np.ptp(kt, axis=0) / np.mean(kt, axis=0)))
    g.number("002.fig18.amplitude_spread", spread_a)
    g.number("002.fig20.pretwist_spread", spread_p)
    g.number("002.fig15.mean_errors", None)

    # 002's own equivalent-energy damping of the friction disc, eq 20: c_eq = 4·M0/(π·ω·θ0) at each
    # frequency and amplitude instead of Table 4's constant — the only amplitude dependence 002's model
    # offers. The model stays linear in θ at each point, so eq 23 (matched by the sweep above) is exact.
    p_eq20 = Panel("ψ with c_eq from eq 20 (4·M0/(π·ω·θ0), M0 = 10 N·m), Θ = 20°", "frequency [Hz]", "ψ [°]")
    stable = {}
    for a in amps:
        c_eq = 4 * TABLE_1_M0 / (np.pi * 2 * np.pi * freqs * a * DEG)
        K = complex_stiffness_002(
            freqs,
            b=p["b"],
            beta=p["beta"],
            c=p["C"],
            c_eq=c_eq,
            k_e=p["k_e"],
            m_e=p["m_e"],
            R=p["R"],
            c_e=p["c_e"],
            c_ef2=p["c_ef2"],
            p1=p["p1"],
            side="held",
        )
        psi = np.degrees(np.angle(K))
        psi_sae = np.where(psi > 90, 180 - psi, psi)
        p_eq20.add(f"θ0 = {a:g}°", freqs, psi_sae)
        stable[a] = float(np.mean(psi_sae[freqs >= 20.0]))
    g.figures[-1].panels.append(p_eq20)
    # 002 §5.1: "When the excitation amplitude θ0 increases ... the stability value of the lag angle ψ also
    # becomes larger"
    g.number(
        "002.fig18.eq20_stable_lag_rises_with_amplitude",
        bool(stable[amps[-1]] > stable[amps[0]]),
        mean_lag_above_20Hz_deg={f"{a:g}": v for a, v in stable.items()},
    )


def main(argv=None):
    args = parse_args(__doc__.splitlines()[0], argv)
    g = Gallery("002", "Dynamic stiffness of an arc-spring DMF with fractional damping (Chen et al.)", args)
    dmflab.warmup()
    fig5_fig6(g)
    sweeps(g)
    return g.write()


if __name__ == "__main__":
    main()
