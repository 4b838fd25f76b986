"""The independent rig generator (tests/diagnosis/independent_rig.py) against closed forms, and the
discrepancy workflow on its data.

Fast set: the generator's element laws and time stepping against closed forms (Jenkins and viscous loop
areas, the Dahl loop's peak, LuGre step halving, periodicity of the record), that it imports nothing from
dmflab, and that dmflab's reader accepts its datasets. Slow set: dmflab.diagnosis.diagnose names what
the generator hid (behaviour of the workflow, not of the generator).
"""

import ast
import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import independent_rig as rig  # noqa: E402

GENERATOR = pathlib.Path(rig.__file__)


def sinusoid(A, f, cycles, n_per_cycle, theta0=0.0):
    """θ = Θ + A·sin(2πft) on a uniform grid over `cycles` periods [°], its rate [°/s] and dt [s]."""
    dt = 1.0 / (f * n_per_cycle)
    t = np.arange(int(round(cycles * n_per_cycle)) + 1) * dt
    w = 2 * math.pi * f
    return t, theta0 + A * np.sin(w * t), A * w * np.cos(w * t), dt


def loop_area(theta, T):
    """∮T dθ over a closed path [N·m·°] (trapezoid; exact for the piecewise-linear paths stepped here)."""
    return float(np.sum(0.5 * (T[1:] + T[:-1]) * np.diff(theta)))


# ------------------------------------------------------------------------------------- independence
def test_generator_imports_nothing_from_dmflab():
    tree = ast.parse(GENERATOR.read_text())
    mods = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, "relative import in the generator"
            mods.append(node.module or "")
        elif isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) in (
            "__import__",
            "import_module",
        ):
            raise AssertionError("dynamic import in the generator")
    assert mods and not [m for m in mods if m.split(".")[0] == "dmflab" or m.split(".")[0] == "dmflab_api"], mods
    assert set(m.split(".")[0] for m in mods) <= {"__future__", "io", "math", "dataclasses", "numpy", "scipy"}, mods


# ------------------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("A,Tc,ks", [(10.0, 8.0, 80.0), (4.0, 12.0, 40.0)])
def test_jenkins_loop_area(A, Tc, ks):
    """Elastic–perfectly-plastic element, sinusoid of amplitude A, zero spring: a parallelogram of
    height 2T_c whose horizontal sides are 2A − 2T_c/k_s long, area 4·T_c·(A − T_c/k_s). The clip
    update is exact for piecewise-linear θ, so the only error is the sampling of the sine between grid
    points: relative error ~ (2π/n)²/8 over a reversal — 1e-4 at 2000 points per cycle (tolerance 1e-3)."""
    _, th, _, dt = sinusoid(A, 1.0, 2.0, 2000)
    Tf = rig.step_friction(th, dt, law="jenkins", capacity=Tc, k_s=ks)
    last = slice(2000, None)  # the second cycle: on the periodic loop
    assert loop_area(th[last], Tf[last]) == pytest.approx(4 * Tc * (A - Tc / ks), rel=1e-3)
    assert np.max(np.abs(Tf)) == pytest.approx(Tc, rel=1e-12)


def test_jenkins_independent_of_the_step_for_a_constant_capacity():
    """The clip update is exact: stepping a coarse grid's own points reproduces a 10× finer grid at them
    (to rounding, 1e-9 N·m)."""
    _, th, _, dt = sinusoid(5.0, 2.0, 1.5, 300)
    # the coarse grid's points joined by chords, each chord cut into 10 steps
    fine = np.interp(np.arange((th.size - 1) * 10 + 1) / 10.0, np.arange(th.size), th)
    a = rig.step_friction(th, dt, law="jenkins", capacity=6.0, k_s=50.0)
    b = rig.step_friction(fine, dt / 10, law="jenkins", capacity=6.0, k_s=50.0)[::10]
    assert np.max(np.abs(a - b)) < 1e-9


@pytest.mark.parametrize("A,Tc,sigma", [(10.0, 8.0, 80.0), (1.0, 10.0, 20.0), (0.3, 10.0, 40.0)])
def test_dahl_loop_peak(A, Tc, sigma):
    """Dahl (α = 1) on a sinusoid: the steady loop reaches T_c·tanh(A·σ/T_c) at the twist extreme (from
    T(A) = T_c − (T_c + T(A))·exp(−2σA/T_c) on the loading branch). The exponential step is exact for
    a fixed sign, so the only error is where the grid samples the extreme: dθ ≈ A·(2π/n)²/2 at the
    nearest point moves T by σ·dθ·(1 − tanh) ≲ 1e-6 relative at 4000 points per cycle (tolerance 1e-5).
    The start from T = 0 is forgotten by exp(−2σA/T_c) per half cycle (0.09 for the smallest case):
    after 11 half cycles it is below 1e-11."""
    _, th, _, dt = sinusoid(A, 1.0, 6.0, 4000)
    Tf = rig.step_friction(th, dt, law="dahl", capacity=Tc, k_s=sigma)
    i_peak = 5 * 4000 + 1000  # θ = +A in the sixth cycle
    assert th[i_peak] == pytest.approx(A, rel=1e-12)
    assert Tf[i_peak] == pytest.approx(Tc * math.tanh(A * sigma / Tc), rel=1e-5)
    assert np.max(Tf[5 * 4000 :]) == pytest.approx(Tc * math.tanh(A * sigma / Tc), rel=1e-5)


def test_lugre_without_breakaway_is_dahl():
    """With ΔT = 0 the LuGre bristle law (σ1 = σ2 = 0) is Dahl's with σ = σ0 (same stepping; rounding)."""
    _, th, _, dt = sinusoid(6.0, 2.0, 2.0, 500)
    a = rig.step_friction(th, dt, law="lugre", capacity=7.0, k_s=60.0, breakaway_Nm=0.0, stribeck_deg_s=4.0)
    b = rig.step_friction(th, dt, law="dahl", capacity=7.0, k_s=60.0)
    assert np.max(np.abs(a - b)) < 1e-12


def test_lugre_step_halving_converges():
    """Stribeck breakaway (T_c = 10 N·m, ΔT = 6 N·m, v_s = 4°/s, σ0 = 100 N·m/°, i.e. 0.1° presliding)
    on 10° at 5 Hz, the fastest test: the bristle state's error against a 64× finer step falls with
    every halving of the step — by about 4 (the frozen chord rate Δθ/dt is the step's mid-point rate to
    O(dt²); ratio < 0.35 asserted, 0.5 would be first order) — and at the generator's resolution
    (40 substeps of 53⅓ samples per cycle ≈ 2133 steps per cycle; 2240 here) it is below 1e-3 N·m,
    a 250th of the smallest torque noise."""
    Tc, dT, vs = 10.0, 6.0, 4.0

    def run(A, f, ks, sub, per_cycle=160):
        _, th, _, dt = sinusoid(A, f, 2.0, per_cycle * sub)
        return rig.step_friction(th, dt, law="lugre", capacity=Tc, k_s=ks, breakaway_Nm=dT, stribeck_deg_s=vs)[::sub]

    ref = run(10.0, 5.0, 100.0, 256)
    errs = [float(np.max(np.abs(run(10.0, 5.0, 100.0, s) - ref))) for s in (4, 8, 16)]
    assert errs[1] / errs[0] < 0.35 and errs[2] / errs[1] < 0.35, errs
    assert float(np.max(np.abs(run(10.0, 5.0, 100.0, 14) - ref))) < 1e-3


def test_lugre_breakaway_peak_at_a_slow_reversal():
    """The Stribeck hump shows where the twist rate stays below v_s while the bristles deflect: 4° at
    1 Hz with 0.05° presliding (σ0 = 200 N·m/°) overshoots the sliding level T_c by more than 0.3·ΔT
    after each reversal and settles back to T_c within 0.1 % (g(v) → T_c at the fastest point). At 10°
    and 5 Hz the rate passes v_s within a few hundredths of a degree and the hump is under 0.01·ΔT —
    the physics of the law, which the workflow meets in the stiction case."""
    Tc, dT, vs = 10.0, 6.0, 4.0
    _, th, _, dt = sinusoid(4.0, 1.0, 2.0, 160 * 64)
    T = rig.step_friction(th, dt, law="lugre", capacity=Tc, k_s=200.0, breakaway_Nm=dT, stribeck_deg_s=vs)
    last = T[160 * 64 :]
    assert np.max(last) > Tc + 0.3 * dT
    i_fast = 160 * 64 + 160 * 64 // 2  # θ̇ at its most negative: sliding at g ≈ T_c
    assert T[i_fast] == pytest.approx(-Tc, rel=1e-3)
    _, th5, _, dt5 = sinusoid(10.0, 5.0, 2.0, 160 * 64)
    T5 = rig.step_friction(th5, dt5, law="lugre", capacity=Tc, k_s=100.0, breakaway_Nm=dT, stribeck_deg_s=vs)
    assert np.max(T5) < Tc + 0.01 * dT


def test_viscous_loop_area():
    """c·θ̇ on a sinusoid: ∮T dθ = π·c·ω·A² [N·m·°] (ω in rad/s, θ in °). Trapezoid on whole periods of
    a smooth periodic integrand is exact to rounding (tolerance 1e-9)."""
    c, A, f = 0.02, 10.0, 5.0
    vals = {"spring.stiffness_Nm_per_deg": 0.0, "viscous_damping.damping_Nms_per_deg": c}
    t, th, T = rig.held_side_torques(vals, law="jenkins", conditions=[(0, 0, A, f, 1)], phases=[0.3], n_samples=400)
    w = 2 * math.pi * f
    rate = A * w * np.cos(w * t[0] + 0.3)
    area = float(np.sum(T[0] * rate) * (t[0, 1] - t[0, 0]))  # ∮T·θ̇ dt: the rectangle rule is exact for trig polynomials
    assert area == pytest.approx(math.pi * c * w * A**2, rel=1e-9)


def test_fractional_damper_loss_and_in_phase_part():
    """b·D^β of A·sin ωt in steady state: b·ω^β·A·sin(ωt + βπ/2) (002 eqs 18–23): the loop area
    π·b·ω^β·A²·sin(βπ/2) and the in-phase amplitude b·ω^β·A·cos(βπ/2) (Fourier projections; exact for
    a whole number of periods, tolerance 1e-9)."""
    beta, c1, A, f = 0.5, 0.6, 10.0, 2.0
    vals = {
        "spring.stiffness_Nm_per_deg": 0.0,
        "fractional_damping.order": beta,
        "fractional_damping.coefficient_1Hz_Nm_per_deg": c1,
    }
    t, th, T = rig.held_side_torques(vals, law="jenkins", conditions=[(0, 0, A, f, 2)], phases=[0.0], n_samples=800)
    w = 2 * math.pi * f
    b = c1 / (2 * math.pi) ** beta
    s, c = np.sin(w * t[0]), np.cos(w * t[0])
    assert 2 * np.mean(T[0] * s) == pytest.approx(b * w**beta * A * math.cos(beta * math.pi / 2), rel=1e-9)
    assert 2 * np.mean(T[0] * c) == pytest.approx(b * w**beta * A * math.sin(beta * math.pi / 2), rel=1e-9)
    assert abs(c1 * A - b * (2 * math.pi) ** beta * A) < 1e-12  # |b(iω)^β| at 1 Hz is the coefficient


def test_springs_clearance_stage_and_frequency_dependent_rate():
    """Elastic parts at given twists: free play, second stage, k(f) = k·(1 + a·ln f) (lossless: zero
    loop area to rounding)."""
    vals = {
        "spring.stiffness_Nm_per_deg": 10.0,
        "clearance.clearance_deg": 1.0,
        "stiffening_stage.stiffness_Nm_per_deg": 5.0,
        "stiffening_stage.knee_deg": 8.0,
    }
    th = np.array([-12.0, -0.5, 0.0, 0.9, 3.0, 12.0])
    assert rig.spring_torque(vals, th, 1.0) == pytest.approx([-110 - 20, 0, 0, 0, 20, 110 + 20])
    oov = {"spring.stiffness_Nm_per_deg": 10.0, "frequency_dependent_rate.a_per_ln_Hz": 0.08}
    assert rig.spring_torque(oov, 4.0, 5.0) == pytest.approx(40.0 * (1 + 0.08 * math.log(5.0)))
    t, th2, T = rig.held_side_torques(oov, law="jenkins", conditions=[(0, 0, 10, 5, 2)], phases=[0.0], n_samples=400)
    assert abs(loop_area(np.append(th2[0], th2[0, 0]), np.append(T[0], T[0, 0]))) < 1e-9


@pytest.mark.parametrize("law", ["jenkins", "dahl", "lugre"])
def test_record_is_periodic(law):
    """After the warm-up the recorded cycles repeat: first and last recorded cycle of a 1 Hz test agree
    (160 samples per cycle) to 1e-6 N·m — the angle-dependent capacity and the centrifugal part included."""
    vals = rig.draw_values(
        ["coulomb_friction", "angle_dependent_friction", "centrifugal_friction", "stiction"], np.random.default_rng(5)
    )
    t, th, T = rig.held_side_torques(
        vals, law=law, conditions=[(2000, 0, 10, 1, 4), (0, 12, 8, 2, 6)], phases=[0.7, 2.0], n_samples=640
    )
    assert np.max(np.abs(T[0, :160] - T[0, -160:])) < 1e-6
    # 2 Hz, 6 cycles in 640 samples: 3 cycles = 320 samples
    assert np.max(np.abs(T[1, :320] - T[1, 320:])) < 1e-6


def _table(text):
    rows = [r.split(",") for r in text.strip().splitlines()[1:]]
    ids = np.array([r[0] for r in rows])
    return ids, np.array([[float(x) for x in r[1:]] for r in rows])


@pytest.mark.parametrize("clock", ["test", "global"])
def test_sensor_nuisances(clock):
    """Offset, drift (per-test or global clock), angle offset, outliers and dropped rows are what they
    say: with the noise off the torque is the clean torque + offset + drift·time to the CSV's 4
    decimals (tolerance 1e-4 N·m), the angle the clean angle + offset (1e-5°), exactly `dropped` rows
    per test are missing, and with noise on exactly `outliers` samples per test lie beyond 8σ."""
    vals = rig.draw_values(["coulomb_friction"], np.random.default_rng(3))
    plan = rig.test_plan()
    base = dict(torque_offset_Nm=1.0, torque_drift_Nm_per_s=0.05, drift_clock=clock, angle_offset_deg=0.1)
    ids, tab = _table(rig.rig_csv(vals, law="dahl", nuisance=base, rng=np.random.default_rng(9), plan=plan))
    t, th, T = rig.held_side_torques(
        vals, law="dahl", conditions=plan, phases=np.random.default_rng(9).uniform(0, 2 * math.pi, 16), n_samples=640
    )
    clock0 = 0.0
    for i in range(16):
        sel = tab[ids == f"t{i + 1:02d}"]
        assert sel.shape[0] == 640
        tt = sel[:, 4]
        t_test = tt - tt[0]
        assert t_test == pytest.approx(t[i], abs=1e-6)
        if clock == "global":
            assert tt[0] == pytest.approx(clock0, abs=1e-6)
            clock0 = tt[-1] + (tt[1] - tt[0]) + 5.0
        assert np.max(np.abs(sel[:, 6] - (T[i] + 1.0 + 0.05 * tt))) < 1e-4
        assert np.max(np.abs(sel[:, 5] - (th[i] + 0.1))) < 1e-5
    noisy = dict(base, torque_noise_Nm=0.25, angle_noise_deg=0.01, outliers_per_test=3, dropped_per_test=5)
    ids, tab = _table(rig.rig_csv(vals, law="dahl", nuisance=noisy, rng=np.random.default_rng(9), plan=plan))
    for i in range(16):
        sel = tab[ids == f"t{i + 1:02d}"]
        assert sel.shape[0] == 635
        idx = np.rint((sel[:, 4] - sel[0, 4]) / (t[i, 1] - t[i, 0])).astype(int)  # the rows kept
        assert np.unique(idx).size == 635 and idx[-1] == 639
        dev = sel[:, 6] - (T[i][idx] + 1.0 + 0.05 * sel[:, 4])
        assert np.count_nonzero(np.abs(dev) > 8 * 0.25) == 3  # 8σ: ~1e-15 chance per sample
        assert np.std(dev[np.abs(dev) < 8 * 0.25]) == pytest.approx(0.25, rel=0.12)  # ~630 samples: ±3 %·4


def test_catalogue_covers_the_brief():
    cases = rig.CASES
    assert len(cases) == 16
    singles = [c for c in cases.values() if len(c.hidden) == 1]
    assert sorted(c.hidden[0] for c in singles) == sorted(rig.VOCABULARY)
    assert sum(len(c.hidden) == 2 for c in cases.values()) == 4
    assert sum(not c.hidden and not c.out_of_vocabulary for c in cases.values()) == 3
    laws = [c.law for c in cases.values()]
    assert abs(laws.count("jenkins") - laws.count("dahl")) <= 1 and laws.count("lugre") == 1
    for c in cases.values():
        assert not set(c.hidden) & set(c.baseline) and set(c.hidden) <= set(rig.VOCABULARY)


@pytest.mark.parametrize("name", list(rig.CASES))
def test_values_within_the_stated_ranges(name):
    _, truth = rig.rig_case(name, samples=400, substeps=2)
    v = truth["values"]
    k = v["spring.stiffness_Nm_per_deg"]
    ranges = {
        "spring.stiffness_Nm_per_deg": (8, 15),
        "coulomb_friction.torque_Nm": (5, 15),
        "friction.presliding_deg": (0.05, 0.3),
        "centrifugal_friction.torque_at_1000rpm_Nm": (1, 3),
        "angle_dependent_friction.p1_Nm_per_deg": (0.3, 1.0),
        "clearance.clearance_deg": (0.5, 2.0),
        "stiffening_stage.stiffness_Nm_per_deg": (0.5 * k, 1.5 * k),
        "stiffening_stage.knee_deg": (6, 10),
        "stiction.stribeck_speed_deg_s": (2, 10),
        "fractional_damping.order": (0.3, 0.7),
        "frequency_dependent_rate.a_per_ln_Hz": (0.05, 0.1),
    }
    for key, (lo, hi) in ranges.items():
        if key in v:
            assert lo <= v[key] <= hi, (key, v[key])
    if "viscous_damping.damping_Nms_per_deg" in v:
        assert 3 <= v["viscous_damping.damping_Nms_per_deg"] * 2 * math.pi * 5 * 10 <= 8
    if "stiction.breakaway_excess_Nm" in v:
        assert 0.3 <= v["stiction.breakaway_excess_Nm"] / v["coulomb_friction.torque_Nm"] <= 0.8
    if "fractional_damping.order" in v:
        beta = v["fractional_damping.order"]
        loss = v["fractional_damping.coefficient_1Hz_Nm_per_deg"] * 10 * math.sin(beta * math.pi / 2)
        assert 3 <= loss <= 8
    assert set(truth) >= {"hidden", "baseline", "values", "friction_law", "nuisance", "noise_Nm"}


# ------------------------------------------------------------------------------------- dmflab's reader
@pytest.mark.parametrize(
    "name,noise", [("stiffening_stage", 0.25), ("angle_dependent_friction", 0.5), ("null-coulomb-offset-drift", 0.25)]
)
def test_dmflab_reader_accepts_a_generated_dataset(name, noise):
    """16 tests with the stated conditions; the reader's fitted amplitude within 0.5 % of the stated
    one (angle noise ≤ 0.02° on ≥ 600 samples moves it by ~1e-3°); its mean twist the pretwist plus the
    angle offset within 0.01°."""
    from dmflab.diagnosis.measurements import read_rig_tests

    text, truth = rig.rig_case(name, noise_Nm=noise)
    ds = read_rig_tests(text)
    assert len(ds.tests) == 16
    plan = rig.test_plan()
    for t, (n, pre, amp, f, _) in zip(ds.tests, plan):
        assert (t.speed_rpm, t.frequency_Hz) == (n, f)
        assert t.amplitude_deg == pytest.approx(amp, rel=5e-3)
        assert t.pretwist_deg == pytest.approx(pre + truth["nuisance"]["angle_offset_deg"], abs=0.01)
        assert t.n_samples >= 400


def test_dmflab_reader_noise_estimate():
    """The reader's robust torque-noise estimate on every test within 25 % of the σ put in (a MAD of
    second differences over ~600 samples scatters by ~5 %; the friction reversals and the outliers are
    what the robust estimate is there to ignore). Taken in time order it read 0.31–0.35 N·m on the
    10°/5 Hz tests (53⅓ samples per cycle: the loop's corners left by 25 harmonics); in phase order
    it is within the band on every test."""
    from dmflab.diagnosis.measurements import read_rig_tests

    text, truth = rig.rig_case("stiffening_stage", noise_Nm=0.25)
    bad = [
        (t.test_id, round(t.torque_noise, 3))
        for t in read_rig_tests(text).tests
        if not 0.75 * 0.25 <= t.torque_noise <= 1.25 * 0.25
    ]
    assert not bad, bad


# ------------------------------------------------------------------------------------- the workflow (slow)
def _diagnose(name, noise=0.25):
    from dmflab.diagnosis import diagnose

    text, truth = rig.rig_case(name, noise_Nm=noise)
    rep = diagnose(text, baseline=truth["baseline"])
    return rep.as_dict(), truth


def _why(d):
    return (
        d["missing_effect"],
        d["effects_added"],
        d.get("verdict"),
        [(r["name"], round(r["significance"], 1), round(r["threshold"], 1)) for r in d["ranking"]],
    )


@pytest.mark.slow
def test_workflow_null_case_with_offset_and_drift_names_none():
    """Spring + Coulomb friction (Dahl, presliding) with a 1 N·m torque offset and 0.05 N·m/s drift: no
    vocabulary effect is missing."""
    d, truth = _diagnose("null-coulomb-offset-drift")
    assert d["missing_effect"] == "none", _why(d)


@pytest.mark.slow
def test_workflow_names_hidden_coulomb_not_stiction():
    """Hidden Coulomb friction (Jenkins, presliding 0.05–0.3°) against a viscous baseline: named
    coulomb_friction, and the presliding slope at the reversal does not make it stiction."""
    d, truth = _diagnose("coulomb_friction")
    assert "stiction" not in d["effects_added"], _why(d)
    assert set(d["effects_added"]) == {"coulomb_friction"}, _why(d)
    assert d["gap_after"] <= 0.5 * d["gap_before"]


@pytest.mark.slow
def test_workflow_names_hidden_viscous_not_fractional():
    """Hidden viscous damping (3–8 N·m at 10°, 5 Hz; Dahl friction) against a Coulomb baseline: named
    viscous_damping, not fractional_damping."""
    d, truth = _diagnose("viscous_damping")
    assert "fractional_damping" not in d["effects_added"], _why(d)
    assert set(d["effects_added"]) == {"viscous_damping"}, _why(d)
    assert d["gap_after"] <= 0.5 * d["gap_before"]


@pytest.mark.slow
def test_workflow_names_both_of_a_pair():
    """Clearance and centrifugal friction hidden together (Dahl): both named (two steps)."""
    d, truth = _diagnose("clearance+centrifugal_friction")
    assert set(d["effects_added"]) == {"clearance", "centrifugal_friction"}, _why(d)
    assert d["gap_after"] <= 0.5 * d["gap_before"]


@pytest.mark.slow
def test_workflow_out_of_vocabulary_rate_is_not_explained():
    """A frequency-dependent spring rate k·(1 + a·ln f), a = 0.05–0.1, which no vocabulary entry
    expresses: whatever is named, the verdict must not be "explained"."""
    d, truth = _diagnose("out-of-vocabulary-rate")
    assert "verdict" in d, "the report has no verdict yet"
    v = d["verdict"]
    status = v.get("status") if isinstance(v, dict) else v
    assert status in ("partly explained", "not explained"), _why(d)
