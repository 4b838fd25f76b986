"""Measurements with a hidden effect: simulate a richer model with the core, add noise.

The richer model is the baseline (a linear spring plus the baseline effects) plus one hidden effect,
each parameter drawn at random within a range that makes the effect matter at the test plan's
conditions (a DMF engineer's "it is there, but not dominant": 5–25 % of the torque range). The
torque comes from dmflab.simulate on dmflab.analyses.rig.torsion_rig — the compiled kernel, started
from the periodic steady state for models with states (LuGre bristles, fractional memory) — sampled
uniformly over a few cycles; white noise is added to the torque and the angle.
"""

from __future__ import annotations

import io
import math

import numpy as np

from .effects import DEG, RPM, VOCABULARY, rig_model

#: 4 speeds × 4 loop conditions (pretwist °, amplitude °, frequency Hz): speed at fixed loop, amplitude
#: and frequency at fixed speed, one pretwisted condition reaching 20° of twist.
RIG_CONDITIONS = ((0.0, 10.0, 1.0), (0.0, 4.0, 1.0), (0.0, 10.0, 5.0), (12.0, 8.0, 2.0))
RIG_SPEEDS = (0.0, 1000.0, 2000.0, 3000.0)


def rig_plan():
    """[(speed rpm, pretwist °, amplitude °, frequency Hz)] of the 16-test plan."""
    return [(s, th, a, f) for s in RIG_SPEEDS for (th, a, f) in RIG_CONDITIONS]


def random_truth(effects, rng: np.random.Generator) -> dict:
    """Parameters (engineering units) of a spring plus `effects`, randomised around a passenger-car DMF
    on the rig (≈ 8 N·m/°, ±20° of twist)."""
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    k = u(6.0, 10.0)
    tc = u(6.0, 12.0)
    p = {
        "spring.stiffness_Nm_per_deg": k,
        "coulomb_friction.torque_Nm": tc,
        "viscous_damping.damping_Nms_per_deg": u(0.025, 0.045),
        "centrifugal_friction.torque_at_1000rpm_Nm": u(1.2, 2.5),
        "angle_dependent_friction.p1_Nm_per_deg": u(0.5, 0.9),
        "clearance.clearance_deg": u(1.0, 2.0),
        "stiffening_stage.stiffness_Nm_per_deg": u(1.0, 2.0) * k,
        "stiffening_stage.knee_deg": u(13.0, 16.0),
        "stiction.breakaway_excess_Nm": u(0.6, 1.0) * tc,
        "stiction.stribeck_speed_deg_s": u(3.0, 6.0),
        "fractional_damping.coefficient_1Hz_Nm_per_deg": u(0.4, 0.7),
        "fractional_damping.order": u(0.3, 0.6),
        # spring and intermediate flange: 10–17 % above the spring's stiffness at 20 Hz (tables), under 1 %
        # at the 5 Hz of the rig plan
        "spring_mass.inertia_kgm2": u(0.010, 0.016) * k / 8.0,
    }
    keep = {"spring.stiffness_Nm_per_deg"} | {k for k in p if k.split(".")[0] in set(effects)}
    return {k: v for k, v in p.items() if k in keep}


def simulate_rig_tests(
    effects,
    values,
    plan,
    *,
    samples: int = 625,
    cycles: float = 3.0,
    torque_noise: float = 0.01,
    angle_noise_deg: float = 0.02,
    rng: np.random.Generator | None = None,
) -> str:
    """CSV text (format (i)) of the tests in `plan` simulated by the core; torque_noise is σ relative
    to the largest torque half range of the plan."""
    from ..analyses.hysteresis import rig_loop
    from ..analyses.rig import torsion_rig
    from ..solvers.assembly import assemble
    from ..solvers.simulate import simulate

    rng = rng or np.random.default_rng(0)
    f_min = min(f for *_, f in plan)
    model = rig_model(effects, values, band_low=min(0.05, f_min / 20))
    runs = []
    for i, (rpm, th0, a, f) in enumerate(plan):
        rig = torsion_rig(
            model,
            amplitude=a * DEG,
            frequency=f,
            pretwist=th0 * DEG,
            speed=rpm * RPM,
            driven="primary",
            held="secondary",
        )
        asm = assemble(rig)
        y0 = None
        if asm.y0.size:
            y0 = rig_loop(
                asm,
                driven="primary",
                held="secondary",
                amplitude=a * DEG,
                frequency=f,
                pretwist=th0 * DEG,
                speed=rpm * RPM,
                samples=256,
                tol=1e-6,
            ).final_state
        # start at a random phase: samples that fall exactly on a reversal (δ̇ = 0, no friction) would
        # be an artefact of the synthetic clock
        t0 = float(rng.uniform(0.0, 1.0 / f))
        if y0 is not None:
            y0 = simulate(asm, duration=t0, n_output=2, initial_state=y0, rtol=1e-8).final_state
        res = simulate(asm, t_start=t0, duration=cycles / f, n_output=samples, initial_state=y0, rtol=1e-8)
        tw = (res.signal("primary.angle") - res.signal("secondary.angle")) / DEG
        runs.append((f"T{i + 1:02d}", rpm, th0, a, f, res.time, tw, res.signal("secondary.torque").copy()))
    scale = max(0.5 * float(np.ptp(r[7])) for r in runs)
    out = io.StringIO()
    out.write("test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm\n")
    for tid, rpm, th0, a, f, t, tw, tq in runs:
        ang = tw + rng.normal(0.0, angle_noise_deg, t.size)
        tqn = tq + rng.normal(0.0, torque_noise * scale, t.size)
        for j in range(t.size):
            out.write(f"{tid},{rpm:g},{th0:g},{a:g},{f:g},{t[j]:.7f},{ang[j]:.5f},{tqn[j]:.4f}\n")
    return out.getvalue()


#: the baseline each hidden effect is tested against (what the engineer already models)
HIDDEN_BASELINE = {
    "viscous_damping": ("coulomb_friction",),
    "coulomb_friction": (),
    "centrifugal_friction": ("coulomb_friction",),
    "angle_dependent_friction": ("coulomb_friction",),
    "clearance": ("coulomb_friction",),
    "stiffening_stage": ("coulomb_friction",),
    "stiction": ("coulomb_friction",),
    "fractional_damping": ("coulomb_friction",),
}
#: null cases: the data have exactly the baseline's effects
NULL_CASES = {"null-coulomb": ("coulomb_friction",), "null-coulomb-viscous": ("coulomb_friction", "viscous_damping")}


def hidden_rig_dataset(
    hidden: str | None,
    *,
    seed: int = 0,
    baseline=None,
    samples: int = 625,
    cycles: float = 3.0,
    torque_noise: float = 0.01,
):
    """(CSV text, baseline effects, truth) of the 16-test plan with `hidden` (a vocabulary name, or
    None / a NULL_CASES key for data with nothing missing)."""
    rng = np.random.default_rng(seed)
    if hidden is None or hidden in NULL_CASES:
        base = tuple(baseline) if baseline is not None else NULL_CASES.get(hidden or "null-coulomb")
        effects = base
    else:
        if hidden not in VOCABULARY:
            raise ValueError(f"unknown effect {hidden!r}")
        base = tuple(baseline) if baseline is not None else HIDDEN_BASELINE[hidden]
        effects = tuple(sorted(set(base) | {hidden}))
    truth = random_truth(effects, rng)
    text = simulate_rig_tests(
        effects, truth, rig_plan(), samples=samples, cycles=cycles, torque_noise=torque_noise, rng=rng
    )
    return text, base, dict(hidden=hidden if hidden in VOCABULARY else "none", effects=list(effects), values=truth)


# ------------------------------------------------------------------------------ dynamic stiffness (ii)
DYN_FREQUENCIES = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
DYN_LOOPS = ((0.0, 5.0), (0.0, 10.0), (10.0, 5.0))  # (pretwist °, amplitude °)


def simulate_dynamic_stiffness(
    effects,
    values,
    *,
    frequencies=DYN_FREQUENCIES,
    loops=DYN_LOOPS,
    replicates: int = 2,
    k_noise: float = 0.01,
    lag_noise_deg: float = 0.3,
    rng: np.random.Generator | None = None,
) -> str:
    """CSV text (format (ii)): each loop's steady state from the core at standstill, its k_dyn and lag
    by dmflab.analyses.hysteresis.loop_metrics (002 eq 26), `replicates` noisy copies per condition."""
    from ..analyses.hysteresis import loop_metrics
    from .effects import core_rig_torque

    rng = rng or np.random.default_rng(0)
    model = rig_model(effects, values, band_low=min(0.05, min(frequencies) / 20))
    out = io.StringIO()
    out.write("frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg\n")
    for th0, a in loops:
        for f in frequencies:
            ph, tq = core_rig_torque(model, pretwist=th0 * DEG, amplitude=a * DEG, frequency=f, speed=0.0, samples=1024)
            tw = th0 * DEG + a * DEG * np.sin(2 * math.pi * ph)
            m = loop_metrics(tw, tq)
            for _ in range(replicates):
                k = m.dynamic_stiffness * DEG * (1 + rng.normal(0.0, k_noise))
                lag = m.lag_angle / DEG + rng.normal(0.0, lag_noise_deg)
                out.write(f"{f:g},{th0:g},{a:g},{k:.5f},{max(lag, 0.0):.4f}\n")
    return out.getvalue()


DYN_HIDDEN_BASELINE = {
    "fractional_damping": ("coulomb_friction",),
    "stiffening_stage": ("coulomb_friction",),
    "spring_mass": ("coulomb_friction",),
    "viscous_damping": ("coulomb_friction",),
}


def hidden_dynamic_dataset(hidden: str | None, *, seed: int = 0, baseline=None):
    """(CSV text, baseline, truth) of a dynamic stiffness table with `hidden` (or None: nothing missing,
    the data are spring + Coulomb + viscous against that baseline)."""
    rng = np.random.default_rng(seed)
    if hidden is None or hidden == "none":
        base = tuple(baseline) if baseline is not None else ("coulomb_friction", "viscous_damping")
        effects = base
    else:
        base = tuple(baseline) if baseline is not None else DYN_HIDDEN_BASELINE.get(hidden, ("coulomb_friction",))
        effects = tuple(sorted(set(base) | {hidden}))
    truth = random_truth(effects, rng)
    if "stiffening_stage" in effects:
        truth["stiffening_stage.knee_deg"] = float(rng.uniform(8.0, 11.0))  # the table reaches 15° of twist
    text = simulate_dynamic_stiffness(effects, truth, rng=rng)
    return text, base, dict(hidden=hidden or "none", effects=list(effects), values=truth)
