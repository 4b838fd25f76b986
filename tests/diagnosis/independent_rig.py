"""An independent torsion-rig measurement generator for the discrepancy workflow.

It shares no code with ``dmflab`` (numpy only, its own element laws and its own time stepping) so that
``dmflab.diagnosis.diagnose`` can be checked against data it did not make itself ("oracles from
outside", /work/shared/DESIGN.md §8). It writes the rig CSV of docs/diagnosis.md format (i):

    test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm

Units inside this module are the rig's engineering units, not SI: twist [°], twist rate [°/s], torque
[N·m], speed [rpm], frequency [Hz], time [s]; stiffness [N·m/°], viscous coefficient [N·m·s/°].

The rig
-------
Each test is one steady condition. The driven side twists the DMF relative to the held side,

    θ(t) = Θ + A·sin(2πf·t + φ0)                                                    [°]

(φ0 a random phase of the record start, i.e. a random time origin), while the DMF spins at n rpm. The
torque at the held side is the sum of the element torques (all in parallel between the two sides):

    spring         k_f·s(θ),  s(θ) = θ, or with a clearance g: sign θ·max(0, |θ| − g)  (free play ±g)
    stage          + k2·sign θ·max(0, |θ| − θ_knee)                       (symmetric second stage)
    viscous        + c·θ̇
    friction       + T_f  (one element with presliding compliance, law below)
    fractional     + b·D^β θ = b·(2πf)^β·A·sin(2πf·t + φ0 + βπ/2)   (periodic steady state of the
                     Riemann–Liouville derivative of a sinusoid, 002 eqs 18–23; D^β of the constant Θ is 0)

with k_f = k·(1 + a·ln(f / 1 Hz)) when the out-of-vocabulary frequency-dependent spring rate is on (a
lossless elastic rate that grows with frequency: an elastomer/grease-like effect; no vocabulary entry
expresses a rate that depends on the test frequency but not on the motion), else k_f = k.

Friction capacity (all friction shares one contact with one presliding compliance):

    T_cap(θ, n) = T_c + T_1000·(n / 1000 rpm)² + p1·|θ|                                  [N·m]

and three laws for the friction torque T_f, stepped on a fine internal grid (``substeps`` steps per
output sample, the capacity taken at the mid-point of each step):

* ``jenkins`` — elastic–perfectly-plastic (a stick spring k_s in series with a Coulomb slider):
  T_f ← clip(T_f + k_s·Δθ, −T_cap, T_cap); exact for a constant capacity whatever the step.
* ``dahl`` — Dahl (1968), α = 1: dT_f/dθ = σ·(1 − T_f/T_cap·sgn θ̇). For a step of fixed sign s and
  frozen capacity the exact solution is T_f ← s·T_cap + (T_f − s·T_cap)·exp(−σ·|Δθ|/T_cap)
  (unconditionally stable).
* ``lugre`` — Stribeck breakaway, a LuGre bristle law (000 eq 1 with σ1 = σ2 = 0):
  ż = θ̇ − σ0·|θ̇|·z/g(θ̇), T_f = σ0·z, g(v) = T_cap + ΔT·exp(−(v/v_s)²). The bristle equation is
  stiff (σ0·|v|/g reaches 10⁴ 1/s); with v frozen at the step's chord rate it is linear in z and is
  stepped exactly: T_f ← s·g + (T_f − s·g)·exp(−σ0·|Δθ|/g). The only error is the frozen v and g;
  the chord rate is the step's mid-point rate to O(dt²), and the time-step halving test sees the error
  fall by ~4 per halving.

The presliding twist x_pre = T_c/k_s (Jenkins), T_c/σ (Dahl), T_c/σ0 (LuGre) sets the stick stiffness.

Sensors (each switchable in ``nuisance``): torque offset [N·m]; linear torque drift [N·m/s] over each
test's own time from its first sample (``drift_clock="test"``, an amplifier zeroed before every test;
``"global"`` lets it run over one clock through all 16 tests, with a 5 s set-up pause between tests);
angle-sensor offset [°]; Gaussian noise on the torque (σ = ``noise_Nm``) and on the angle; outlier
spikes on the torque (``outliers`` per test, ±10–20 σ); dropped samples (``dropped`` rows per test
removed).

Every test starts from rest (T_f = 0) at least ``warmup_cycles`` = 4 periods before the record (the
same number of samples for all tests, so the 5 Hz tests warm up for 12 periods), so that the recorded
cycles are periodic: Jenkins forgets its start at the first reversal, Dahl and LuGre by a factor
exp(−2σ·A/T_cap) per half cycle — 0.08 in the worst corner of the ranges (presliding 0.3°, T_c = 5 N·m,
4° at 3000 rpm with T_1000 = 3 N·m), so after 8 half cycles less than 1e-8 of T_cap is left. It records
whole cycles: 4 at 1 Hz, 6 at 2 Hz, 12 at 5 Hz, 640 samples per test before dropping (160, 106⅔ and
53⅓ samples per cycle; over the record every one of 64 phase bins gets samples).

Test plan: 16 tests = speeds {0, 1000, 2000, 3000} rpm × {10° at 1 Hz, 4° at 1 Hz, 10° at 5 Hz, 8° at
2 Hz around a 12° pretwist} (the last reaches 20°).

Parameter ranges (a passenger-car DMF's arc springs on a rig; drawn uniformly, not tuned to the workflow)
-----------------------------------------------------------------------------------------------
=============================  ===================  ================================================
spring rate k                  8–15 N·m/°           arc-spring sets of passenger-car DMFs: ~460–860
                                                    N·m/rad over ±20–60° of travel
Coulomb T_c                    5–15 N·m             basic hysteresis of the hysteresis disc / shoes
presliding twist x_pre         0.05–0.3°            microslip of greased steel shoes: the loop's
                                                    reversal is not vertical but sloped over ~0.1°
viscous c                      c·2π·5 Hz·10° =      grease shear in the arc-spring channel: a few
                               3–8 N·m              N·m at the fastest test, less than T_c
centrifugal T_1000             1–3 N·m at 1000 rpm  shoes pressed on the primary by m·r·Ω²: 9–27 N·m
                                                    at 3000 rpm (001 eq 10, 002 T_f2)
angle-dependent p1             0.3–1 N·m/°          normal force from the spring's own torque (002
                                                    T_f1 = p1·θ): 6–20 N·m at 20°
clearance g                    0.5–2°               free play of the flange window around zero
stage k2, knee                 0.5–1.5·k beyond     the inner arc spring of a two-stage set engaging
                               6–10°                before the 20° the data reaches
stiction ΔT, v_s               0.3–0.8·T_c, 2–10°/s breakaway of a stuck shoe, Stribeck speed of a
                                                    greased contact
fractional β, coefficient      β 0.3–0.7; loss      elastomer / grease viscoelasticity (002): the
                               b·(2π)^β·A·sin(βπ/2)  quadrature torque at 1 Hz, A = 10°, 3–8 N·m
                               = 3–8 N·m
frequency-dependent rate a     0.05–0.1 per ln Hz   +3.5–7 % at 2 Hz, +8–16 % at 5 Hz
angle offset                   ±0.05–0.15°          encoder zero after a rig re-clamp
=============================  ===================  ================================================

The values in a case's truth dict carry dmflab's parameter names (``<effect>.<parameter>``, strings
only) so that a report's ``parameters`` can be compared with them; extra keys
(``friction.presliding_deg``, ``frequency_dependent_rate.a_per_ln_Hz``) are this generator's own.

Use: ``csv_text, truth = rig_case("clearance", noise_Nm=0.25)``; ``CASES`` lists the catalogue.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field

import numpy as np

#: (pretwist °, amplitude °, frequency Hz, recorded cycles)
CONDITIONS = ((0.0, 10.0, 1.0, 4), (0.0, 4.0, 1.0, 4), (0.0, 10.0, 5.0, 12), (12.0, 8.0, 2.0, 6))
SPEEDS_RPM = (0.0, 1000.0, 2000.0, 3000.0)
SAMPLES = 640  # per test before dropping (≥ 400; the reader needs ≥ 256)
SUBSTEPS = 40  # internal friction steps per output sample (≥ 20)
WARMUP_CYCLES = 4.0
NOISE_LEVELS = (0.25, 0.5)  # torque noise σ [N·m]
ANGLE_NOISE = {0.25: 0.01, 0.5: 0.02}  # angle noise σ [°] paired with the torque noise
HEADER = "test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm"
VOCABULARY = (
    "viscous_damping",
    "coulomb_friction",
    "centrifugal_friction",
    "angle_dependent_friction",
    "clearance",
    "stiffening_stage",
    "stiction",
    "fractional_damping",
)


def test_plan():
    """[(speed rpm, pretwist °, amplitude °, frequency Hz, recorded cycles)] of the 16 tests."""
    return [(n, th, a, f, cyc) for n in SPEEDS_RPM for (th, a, f, cyc) in CONDITIONS]


test_plan.__test__ = False  # not a pytest test despite its name


# ------------------------------------------------------------------------------------------- physics
def friction_capacity(values: dict, theta, speed_rpm):
    """T_cap = T_c + T_1000·(n/1000)² + p1·|θ| [N·m] for twist θ [°] and speed n [rpm] (arrays broadcast)."""
    cap = (
        values.get("coulomb_friction.torque_Nm", 0.0)
        + values.get("centrifugal_friction.torque_at_1000rpm_Nm", 0.0) * (np.asarray(speed_rpm) / 1000.0) ** 2
        + values.get("angle_dependent_friction.p1_Nm_per_deg", 0.0) * np.abs(theta)
    )
    return cap


def has_friction(values: dict) -> bool:
    return any(
        values.get(k, 0.0) > 0
        for k in (
            "coulomb_friction.torque_Nm",
            "centrifugal_friction.torque_at_1000rpm_Nm",
            "angle_dependent_friction.p1_Nm_per_deg",
        )
    )


def stick_stiffness(values: dict) -> float:
    """k_s (Jenkins) = σ (Dahl) = σ0 (LuGre) [N·m/°]: T_c / presliding twist, or given directly."""
    if "friction.stick_stiffness_Nm_per_deg" in values:
        return float(values["friction.stick_stiffness_Nm_per_deg"])
    return values["coulomb_friction.torque_Nm"] / values["friction.presliding_deg"]


def step_friction(theta, dt, *, law: str, capacity, k_s, breakaway_Nm=0.0, stribeck_deg_s=1.0):
    """Friction torque T_f [N·m] along a twist path θ [°] on a uniform grid of step dt [s].

    theta, capacity: arrays (steps + 1, m) — m paths stepped side by side — or (steps + 1,); k_s, dt, breakaway_Nm,
    stribeck_deg_s: scalars or arrays (m,). Starts from T_f = 0. Laws (module docstring): Jenkins clip,
    Dahl exact exponential step, LuGre exact exponential step for the frozen chord rate Δθ/dt.
    """
    theta = np.asarray(theta, dtype=float)
    one = theta.ndim == 1
    theta = theta.reshape(theta.shape[0], -1)
    cap = np.asarray(capacity, dtype=float)
    cap = np.broadcast_to(cap.reshape(cap.shape[0], -1) if cap.ndim else cap, theta.shape)
    cap_mid = np.maximum(0.5 * (cap[1:] + cap[:-1]), 1e-12)
    d = np.diff(theta, axis=0)
    m = theta.shape[1]
    k_s = np.broadcast_to(np.asarray(k_s, dtype=float), (m,))
    dt = np.broadcast_to(np.asarray(dt, dtype=float), (m,))
    dT = np.broadcast_to(np.asarray(breakaway_Nm, dtype=float), (m,))
    vs = np.broadcast_to(np.asarray(stribeck_deg_s, dtype=float), (m,))
    out = np.empty_like(theta)
    T = np.zeros(m)
    out[0] = T
    if law == "jenkins":
        for i in range(d.shape[0]):
            c = cap_mid[i]
            T = np.clip(T + k_s * d[i], -c, c)
            out[i + 1] = T
    elif law in ("dahl", "lugre"):
        s_all = np.sign(d)
        if law == "lugre":
            v = d / dt
            g_all = cap_mid + dT * np.exp(-((v / vs) ** 2))
        else:
            g_all = cap_mid
        decay = np.exp(-k_s * np.abs(d) / g_all)
        target = s_all * g_all
        for i in range(d.shape[0]):
            T = target[i] + (T - target[i]) * decay[i]
            out[i + 1] = T
    else:
        raise ValueError(f"friction law {law!r}: jenkins, dahl or lugre")
    return out[:, 0] if one else out


def spring_torque(values: dict, theta, frequency_Hz):
    """Spring (with clearance, frequency-dependent rate) plus stage torque [N·m] at twist θ [°]."""
    k = values["spring.stiffness_Nm_per_deg"] * (
        1.0 + values.get("frequency_dependent_rate.a_per_ln_Hz", 0.0) * np.log(np.asarray(frequency_Hz, dtype=float))
    )
    g = values.get("clearance.clearance_deg", 0.0)
    s = np.sign(theta) * np.maximum(0.0, np.abs(theta) - g) if g > 0 else theta
    T = k * s
    k2 = values.get("stiffening_stage.stiffness_Nm_per_deg", 0.0)
    if k2:
        knee = values["stiffening_stage.knee_deg"]
        T = T + k2 * np.sign(theta) * np.maximum(0.0, np.abs(theta) - knee)
    return T


def fractional_coefficient(values: dict) -> float:
    """b [N·m/°·s^β] from the coefficient |b·(iω)^β| at 1 Hz [N·m/°]."""
    beta = values["fractional_damping.order"]
    return values["fractional_damping.coefficient_1Hz_Nm_per_deg"] / (2 * math.pi) ** beta


def held_side_torques(
    values: dict,
    *,
    law: str,
    conditions,
    phases,
    n_samples: int,
    substeps: int = SUBSTEPS,
    warmup_cycles: float = WARMUP_CYCLES,
    parts: bool = False,
):
    """Held-side torque of m tests stepped side by side.

    conditions: [(speed rpm, pretwist °, amplitude °, frequency Hz, recorded cycles)] (m rows);
    phases: φ0 per test [rad]. Each test records n_samples samples spanning its whole cycles
    (dt = cycles/(f·n_samples)); the friction is stepped ``substeps`` times per sample from at least
    ``warmup_cycles`` periods before the first sample. Returns (t, θ, T) arrays (m, n_samples)
    [s, °, N·m], t from 0 at each test's first sample; with parts=True also a dict of element torques.
    """
    cond = np.asarray(conditions, dtype=float).reshape(-1, 5)
    n_rpm, pre, amp, f, cyc = cond.T
    phases = np.asarray(phases, dtype=float)
    dt = cyc / (f * n_samples)
    warm = int(math.ceil(np.max(warmup_cycles / (f * dt))))  # samples of warm-up (common to all tests)
    w = 2 * math.pi * f
    t = np.arange(n_samples)[None, :] * dt[:, None]
    ph = w[:, None] * t + phases[:, None]
    theta = pre[:, None] + amp[:, None] * np.sin(ph)
    rate = amp[:, None] * w[:, None] * np.cos(ph)
    el = {"spring": spring_torque(values, theta, f[:, None])}
    el["viscous"] = values.get("viscous_damping.damping_Nms_per_deg", 0.0) * rate
    if "fractional_damping.order" in values:
        beta = values["fractional_damping.order"]
        el["fractional"] = (
            fractional_coefficient(values) * w[:, None] ** beta * amp[:, None] * np.sin(ph + beta * math.pi / 2)
        )
    else:
        el["fractional"] = np.zeros_like(theta)
    if has_friction(values):
        j = np.arange(-warm * substeps, n_samples * substeps) / substeps  # fine grid in sample units
        tf = j[:, None] * dt[None, :]  # (steps+1, m)
        th_f = pre[None, :] + amp[None, :] * np.sin(w[None, :] * tf + phases[None, :])
        cap = friction_capacity(values, th_f, n_rpm[None, :])
        if law == "lugre":
            Tf = step_friction(
                th_f,
                dt / substeps,
                law="lugre",
                capacity=cap,
                k_s=stick_stiffness(values),
                breakaway_Nm=values["stiction.breakaway_excess_Nm"],
                stribeck_deg_s=values["stiction.stribeck_speed_deg_s"],
            )
        else:
            Tf = step_friction(th_f, dt / substeps, law=law, capacity=cap, k_s=stick_stiffness(values))
        el["friction"] = Tf[warm * substeps :: substeps].T
    else:
        el["friction"] = np.zeros_like(theta)
    T = el["spring"] + el["viscous"] + el["fractional"] + el["friction"]
    return (t, theta, T, el) if parts else (t, theta, T)


# --------------------------------------------------------------------------------------------- cases
@dataclass(frozen=True)
class Case:
    """One catalogue entry: hidden effects, the baseline the workflow is given, the friction law, the
    sensor nuisances switched on, and the seed of its parameter draw."""

    name: str
    hidden: tuple
    baseline: tuple
    law: str  # jenkins | dahl | lugre (stiction)
    seed: int
    nuisance: dict = field(default_factory=dict)
    out_of_vocabulary: bool = False


def _u(rng, lo, hi):
    return float(rng.uniform(lo, hi))


def draw_values(effects, rng: np.random.Generator, *, out_of_vocabulary: bool = False) -> dict:
    """Parameters of a spring plus `effects` (vocabulary names) drawn within the module's ranges."""
    k = _u(rng, 8.0, 15.0)
    tc = _u(rng, 5.0, 15.0)
    full = {
        "spring.stiffness_Nm_per_deg": k,
        "coulomb_friction.torque_Nm": tc,
        "friction.presliding_deg": _u(rng, 0.05, 0.3),
        # c·ω·A at the fastest test (10° at 5 Hz) = 3–8 N·m
        "viscous_damping.damping_Nms_per_deg": _u(rng, 3.0, 8.0) / (2 * math.pi * 5.0 * 10.0),
        "centrifugal_friction.torque_at_1000rpm_Nm": _u(rng, 1.0, 3.0),
        "angle_dependent_friction.p1_Nm_per_deg": _u(rng, 0.3, 1.0),
        "clearance.clearance_deg": _u(rng, 0.5, 2.0),
        "stiffening_stage.stiffness_Nm_per_deg": _u(rng, 0.5, 1.5) * k,
        "stiffening_stage.knee_deg": _u(rng, 6.0, 10.0),
        "stiction.breakaway_excess_Nm": _u(rng, 0.3, 0.8) * tc,
        "stiction.stribeck_speed_deg_s": _u(rng, 2.0, 10.0),
    }
    beta = _u(rng, 0.3, 0.7)
    loss = _u(rng, 3.0, 8.0)  # quadrature torque at 1 Hz, 10° [N·m]
    b = loss / ((2 * math.pi) ** beta * 10.0 * math.sin(beta * math.pi / 2))
    full["fractional_damping.order"] = beta
    full["fractional_damping.coefficient_1Hz_Nm_per_deg"] = b * (2 * math.pi) ** beta
    a = _u(rng, 0.05, 0.1)
    effects = set(effects)
    keep = {"spring.stiffness_Nm_per_deg", "friction.presliding_deg"}
    keep |= {name for name in full if name.split(".")[0] in effects}
    if "stiction" in effects:
        keep.add("coulomb_friction.torque_Nm")
    out = {name: v for name, v in full.items() if name in keep}
    if out_of_vocabulary:
        out["frequency_dependent_rate.a_per_ln_Hz"] = a
    if "coulomb_friction.torque_Nm" not in out:
        # friction without a Coulomb part (not in the catalogue): keep the presliding stiffness defined
        out["friction.stick_stiffness_Nm_per_deg"] = tc / out["friction.presliding_deg"]
    return out


def _case(name, hidden, baseline, law, seed, **nuisance):
    oov = nuisance.pop("out_of_vocabulary", False)
    return Case(
        name=name,
        hidden=tuple(hidden),
        baseline=tuple(baseline),
        law=law,
        seed=seed,
        nuisance=nuisance,
        out_of_vocabulary=oov,
    )


_CF = ("coulomb_friction",)
#: The catalogue: every vocabulary effect alone, four pairs, three null cases, one out-of-vocabulary case.
#: Jenkins and Dahl alternate (stiction is the LuGre law); angle offset, outliers and dropped samples
#: are switched on in some cases.
CASES = {
    c.name: c
    for c in [
        _case("coulomb_friction", ["coulomb_friction"], ["viscous_damping"], "jenkins", 101, outliers=3),
        _case("viscous_damping", ["viscous_damping"], _CF, "dahl", 102, dropped=5),
        _case("centrifugal_friction", ["centrifugal_friction"], _CF, "jenkins", 103, angle_offset_deg=True),
        _case("angle_dependent_friction", ["angle_dependent_friction"], _CF, "dahl", 104, outliers=3, dropped=5),
        _case("clearance", ["clearance"], _CF, "jenkins", 105),
        _case("stiffening_stage", ["stiffening_stage"], _CF, "dahl", 106, angle_offset_deg=True, outliers=3),
        _case("stiction", ["stiction"], _CF, "lugre", 107, dropped=5),
        _case("fractional_damping", ["fractional_damping"], _CF, "jenkins", 108, outliers=3),
        _case("clearance+centrifugal_friction", ["clearance", "centrifugal_friction"], _CF, "dahl", 201, dropped=5),
        _case(
            "stiffening_stage+angle_dependent_friction",
            ["stiffening_stage", "angle_dependent_friction"],
            _CF,
            "jenkins",
            202,
            outliers=3,
        ),
        _case(
            "viscous_damping+centrifugal_friction",
            ["viscous_damping", "centrifugal_friction"],
            _CF,
            "dahl",
            203,
            angle_offset_deg=True,
        ),
        _case(
            "clearance+stiffening_stage", ["clearance", "stiffening_stage"], _CF, "jenkins", 204, dropped=5, outliers=3
        ),
        _case("null-viscous+coulomb", [], ["viscous_damping", "coulomb_friction"], "dahl", 301, outliers=3),
        _case("null-coulomb", [], _CF, "jenkins", 302, dropped=5),
        _case("null-coulomb-offset-drift", [], _CF, "dahl", 303, torque_offset_Nm=1.0, torque_drift_Nm_per_s=0.05),
        _case("out-of-vocabulary-rate", [], _CF, "jenkins", 401, out_of_vocabulary=True, outliers=3),
    ]
}


def case_nuisance(case: Case, rng: np.random.Generator, noise_Nm: float) -> dict:
    """The sensor settings of a case (everything off unless switched on)."""
    n = case.nuisance
    ang = 0.0
    if n.get("angle_offset_deg"):
        ang = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.15))
    return dict(
        torque_offset_Nm=float(n.get("torque_offset_Nm", 0.0)),
        torque_drift_Nm_per_s=float(n.get("torque_drift_Nm_per_s", 0.0)),
        drift_clock=n.get("drift_clock", "test"),
        angle_offset_deg=ang,
        torque_noise_Nm=float(noise_Nm),
        angle_noise_deg=ANGLE_NOISE.get(noise_Nm, 0.02),
        outliers_per_test=int(n.get("outliers", 0)),
        dropped_per_test=int(n.get("dropped", 0)),
    )


def rig_csv(
    values: dict,
    *,
    law: str,
    nuisance: dict,
    rng: np.random.Generator,
    plan=None,
    samples: int = SAMPLES,
    substeps: int = SUBSTEPS,
    noise_free: bool = False,
):
    """CSV text (format (i)) of the tests in `plan` (default test_plan()) with the given sensors.

    With noise_free=True also the same file without the torque noise (same rows, times, measured
    angles, offsets, drift and spikes; the random draws are the same, so the first text is unchanged):
    what a perfect model of the torque would read, for the realised noise floor of a benchmark."""
    plan = test_plan() if plan is None else plan
    phases = rng.uniform(0.0, 2 * math.pi, len(plan))
    t, theta, T = held_side_torques(
        values, law=law, conditions=plan, phases=phases, n_samples=samples, substeps=substeps
    )
    sig = nuisance.get("torque_noise_Nm", 0.0)
    out = io.StringIO()
    out.write(HEADER + "\n")
    quiet = io.StringIO()
    quiet.write(HEADER + "\n")
    clock = 0.0
    for i, (n_rpm, pre, amp, f, _) in enumerate(plan):
        ti = t[i]
        tq = T[i] + nuisance.get("torque_offset_Nm", 0.0)
        drift_t = ti + clock if nuisance.get("drift_clock", "test") == "global" else ti
        tq = tq + nuisance.get("torque_drift_Nm_per_s", 0.0) * drift_t
        noise = sig * rng.standard_normal(ti.size)
        tq = tq + noise
        ang = (
            theta[i]
            + nuisance.get("angle_offset_deg", 0.0)
            + nuisance.get("angle_noise_deg", 0.0) * rng.standard_normal(ti.size)
        )
        keep = np.ones(ti.size, dtype=bool)
        n_drop = nuisance.get("dropped_per_test", 0)
        if n_drop:
            keep[rng.choice(np.arange(1, ti.size - 1), n_drop, replace=False)] = False
        n_out = nuisance.get("outliers_per_test", 0)
        if n_out and sig > 0:  # on rows that are kept: n_out spikes per test in the file
            j = rng.choice(np.flatnonzero(keep), n_out, replace=False)
            tq[j] += rng.choice([-1.0, 1.0], n_out) * rng.uniform(10.0, 20.0, n_out) * sig
        time_col = ti + clock if nuisance.get("drift_clock", "test") == "global" else ti
        tid = f"t{i + 1:02d}"
        for tt, a, q in zip(time_col[keep], ang[keep], tq[keep]):
            out.write(f"{tid},{n_rpm:g},{pre:g},{amp:g},{f:g},{tt:.6f},{a:.5f},{q:.4f}\n")
        if noise_free:
            for tt, a, q in zip(time_col[keep], ang[keep], (tq - noise)[keep]):
                quiet.write(f"{tid},{n_rpm:g},{pre:g},{amp:g},{f:g},{tt:.6f},{a:.5f},{q:.4f}\n")
        clock += ti[-1] + (ti[1] - ti[0]) + 5.0
    return (out.getvalue(), quiet.getvalue()) if noise_free else out.getvalue()


def rig_case(
    case, *, noise_Nm: float = 0.25, samples: int = SAMPLES, substeps: int = SUBSTEPS, noise_free: bool = False
):
    """(csv_text, truth) of a catalogue case (name or Case) at torque noise σ = noise_Nm [N·m].

    The parameters depend on the case's seed only (the same at both noise levels); the noise, the
    start phases, the outliers and the dropped rows on (seed, noise). truth = {"case", "hidden",
    "baseline", "values", "friction_law", "nuisance", "noise_Nm", "out_of_vocabulary"}; with
    noise_free=True truth["noise_free_csv"] is the same file without the torque noise (rig_csv).
    """
    case = CASES[case] if isinstance(case, str) else case
    values = draw_values(
        set(case.hidden) | set(case.baseline),
        np.random.default_rng(case.seed),
        out_of_vocabulary=case.out_of_vocabulary,
    )
    rng = np.random.default_rng([case.seed, int(round(noise_Nm * 1000))])
    nuisance = case_nuisance(case, rng, noise_Nm)
    text = rig_csv(
        values, law=case.law, nuisance=nuisance, rng=rng, samples=samples, substeps=substeps, noise_free=noise_free
    )
    text, quiet = text if noise_free else (text, None)
    truth = dict(
        case=case.name,
        hidden=list(case.hidden),
        baseline=list(case.baseline),
        values=values,
        friction_law=case.law,
        nuisance=nuisance,
        noise_Nm=float(noise_Nm),
        out_of_vocabulary=case.out_of_vocabulary,
    )
    if noise_free:
        truth["noise_free_csv"] = quiet
    return text, truth


def named_right(report: dict, truth: dict) -> bool:
    """The benchmark's criterion on a report's as_dict(): set(effects_added) == set(hidden), and
    missing_effect == "none" for null cases; for the out-of-vocabulary case the verdict is not
    "explained" (a verdict missing from the report counts as not right)."""
    if truth.get("out_of_vocabulary"):
        v = report.get("verdict")
        status = v.get("status") if isinstance(v, dict) else v
        return status is not None and status != "explained"
    if not truth["hidden"]:
        return report["missing_effect"] == "none"
    return set(report["effects_added"]) == set(truth["hidden"])
