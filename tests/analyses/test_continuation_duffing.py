"""Duffing frequency response by harmonic-balance continuation against the closed form and brute-force
time integration.

The `duffing` preset is J·φ̈ + c·φ̇ + k·φ + k3·φ³ = F·cos ωt (J 0.01 kg·m², k 400 N·m/rad, k3 4e5 N·m/rad³,
c 0.1 N·m·s/rad, F 0.5 N·m). Single-harmonic balance φ ≈ A·cos(ωt − ψ) gives (Nayfeh & Mook,
*Nonlinear Oscillations*, 1979, eq 4.1.27 in torsional form)
    G(A², ω) = [(k − J·ω² + ¾·k3·A²)² + (c·ω)²]·A² − F² = 0,
a quadratic in ω² for given A, so the branch is ω±(A); its folds are the extrema of ω+(A), the peak the
A where both roots meet. The slow-flow (averaged) equations make a solution a saddle — unstable —
exactly where ∂G/∂(A²) = (Δ + ¾k3A²)(Δ + 9/4·k3A²) + c²ω² < 0, Δ = k − Jω² (Nayfeh & Mook §4.1.5).
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from dmflab.analyses.frequency_response import frequency_response
from dmflab.analyses.harmonic_balance import AFTSystem, kernel_accelerations
from dmflab.models import build_preset
from dmflab.solvers.assembly import assemble
from dmflab.solvers.simulate import simulate

J, K, K3, C, F = 0.01, 400.0, 4e5, 0.1, 0.5


def _omega_plus(A):
    Kq = K + 0.75 * K3 * A * A
    a, b, cc = J * J, C * C - 2 * J * Kq, Kq * Kq - F * F / (A * A)
    d = b * b - 4 * a * cc
    return math.sqrt((-b + math.sqrt(max(d, 0.0))) / (2 * a))


def _disc(A):
    Kq = K + 0.75 * K3 * A * A
    b, cc = C * C - 2 * J * Kq, Kq * Kq - F * F / (A * A)
    return b * b - 4 * J * J * cc


@pytest.fixture(scope="module")
def closed_form():
    a_peak = brentq(_disc, 0.015, 0.03, xtol=1e-14)
    up = minimize_scalar(_omega_plus, bounds=(0.003, 0.015), method="bounded", options={"xatol": 1e-12})
    down = minimize_scalar(lambda A: -_omega_plus(A), bounds=(0.015, a_peak), method="bounded",
                           options={"xatol": 1e-12})
    return {"peak_A": a_peak, "peak_Hz": _omega_plus(a_peak) / (2 * math.pi),
            "jump_up_Hz": up.fun / (2 * math.pi), "jump_up_A": up.x,
            "jump_down_Hz": -down.fun / (2 * math.pi), "jump_down_A": down.x}


@pytest.fixture(scope="module")
def model():
    return build_preset("duffing")


@pytest.fixture(scope="module")
def branch_h1(model):
    return frequency_response(model, signal="rotor.angle", from_hz=25, to_hz=45, n_harmonics=1).branches[0]


@pytest.fixture(scope="module")
def branch_h5(model):
    return frequency_response(model, signal="rotor.angle", from_hz=25, to_hz=45, n_harmonics=5).branches[0]


def _folds(branch):
    f = sorted(branch.folds, key=lambda x: x.frequency_Hz)
    assert len(f) == 2, branch.folds
    return f


def test_single_harmonic_folds_and_peak_equal_the_closed_form(branch_h1, closed_form):
    """With one harmonic the HB equations are the closed form's (the AFT projection of cos³ is exact
    with 64 samples): the folds agree to the Newton tolerance; the largest point lies within one
    continuation step below the peak."""
    up, down = _folds(branch_h1)
    assert up.frequency_Hz == pytest.approx(closed_form["jump_up_Hz"], rel=1e-6)
    assert down.frequency_Hz == pytest.approx(closed_form["jump_down_Hz"], rel=1e-6)
    # the fold's amplitude: dω/dA = 0 there, so A is located less sharply than ω (√ of the error)
    assert up.amplitude == pytest.approx(closed_form["jump_up_A"], rel=1e-3)
    assert down.amplitude == pytest.approx(closed_form["jump_down_A"], rel=1e-3)
    assert np.max(branch_h1.amplitude) == pytest.approx(closed_form["peak_A"], rel=2e-3)
    assert np.max(branch_h1.amplitude) <= closed_form["peak_A"] * (1 + 1e-9)
    assert branch_h1.values[0] == pytest.approx(25.0) and branch_h1.values[-1] == pytest.approx(45.0)


def test_five_harmonics_stay_within_the_truncation_estimate(branch_h5, closed_form):
    """The third harmonic the cubic term makes, A3 ≈ (k3·A³/4)/(9·J·ω² − k) ≈ 1 % of A at the peak,
    feeds back into the first-harmonic balance at that relative order: the folds' shift from the
    linear 31.8 Hz (3–5 Hz) may move by ~1 % of itself (≤ 0.1 Hz) and the amplitudes by ~1 %."""
    up, down = _folds(branch_h5)
    a3_rel = (K3 * closed_form["peak_A"] ** 3 / 4) / (9 * J * (2 * math.pi * closed_form["peak_Hz"]) ** 2 - K) \
        / closed_form["peak_A"]
    assert 0.003 < a3_rel < 0.02
    assert up.frequency_Hz == pytest.approx(closed_form["jump_up_Hz"], abs=0.1)
    assert down.frequency_Hz == pytest.approx(closed_form["jump_down_Hz"], abs=0.1)
    assert up.amplitude == pytest.approx(closed_form["jump_up_A"], rel=0.01)
    assert down.amplitude == pytest.approx(closed_form["jump_down_A"], rel=0.01)
    assert np.max(branch_h5.amplitude) == pytest.approx(closed_form["peak_A"], rel=0.01)
    # the harmonics really are there (not a single-harmonic answer in disguise)
    c3 = np.hypot(branch_h5.coefficients[:, 0, 5], branch_h5.coefficients[:, 0, 6])
    i = int(np.argmax(branch_h5.amplitude))
    assert c3[i] / branch_h5.amplitude[i] == pytest.approx(a3_rel, rel=0.5)


def test_stability_labels_match_the_slow_flow_criterion(branch_h1):
    """Hill's method (2 exponents kept of 6) against the sign of ∂G/∂(A²): the middle branch between the
    folds is unstable, the rest stable; points within 2 % of a fold are left out (the sign flips there)."""
    w = 2 * np.pi * branch_h1.frequency_Hz
    s = branch_h1.amplitude ** 2
    delta = K - J * w ** 2
    dG = (delta + 0.75 * K3 * s) * (delta + 2.25 * K3 * s) + (C * w) ** 2
    scale = (delta + 0.75 * K3 * s) ** 2 + (C * w) ** 2
    clear = np.abs(dG) > 0.02 * scale
    assert np.sum(~(dG > 0)[clear]) >= 5          # the test sees unstable points
    assert np.array_equal(branch_h1.stable[clear], (dG > 0)[clear])
    # one contiguous unstable stretch, bounded by the two folds, classified as folds
    st = branch_h1.stable.astype(int)
    assert np.sum(np.abs(np.diff(st))) == 2
    assert [b.kind for b in branch_h1.bifurcations] == ["fold", "fold"]


def test_hill_exponents_of_the_linear_oscillator():
    """k3 = 0: the Floquet exponents are the eigenvalues −c/(2J) ± i·ω_d (mod iω), whatever ω."""
    asm = assemble(build_preset("duffing", {"k3": 0.0, "frequency": 30.0}))
    sys = AFTSystem(kernel_accelerations(asm), [J], 4)
    w = 2 * math.pi * 30.0
    u = np.zeros(9)
    z = F / (K - J * w * w + 1j * C * w)   # the exact linear response φ = Re(z·e^{iωt})
    u[1], u[2] = z.real, -z.imag
    s, mu = sys.hill(u, w, None)
    assert np.allclose(s.real, -C / (2 * J), atol=1e-6)
    wd = math.sqrt(K / J - (C / (2 * J)) ** 2)
    im = np.sort(np.abs(np.remainder(s.imag + w / 2, w) - w / 2))
    target = abs(math.remainder(wd, w))
    assert np.allclose(im, target, rtol=1e-6)
    assert np.allclose(np.abs(mu), math.exp(-C / (2 * J) * 2 * math.pi / w), rtol=1e-6)
    assert np.max(np.abs(sys.residual(u, w, None))) < 1e-12


def test_aft_jacobian_equals_finite_differences_of_the_residual(model):
    asm = assemble(model)
    sys = AFTSystem(kernel_accelerations(asm), [J], 3)
    w = 2 * math.pi * 36
    u = np.array([1e-4, 0.015, -0.006, 0.0, 2e-4, 1e-4, -5e-5])
    Ja = sys.jacobian(u, w, None)
    Jn = np.empty_like(Ja)
    for j in range(u.size):
        h = 1e-8
        up, um = u.copy(), u.copy()
        up[j] += h
        um[j] -= h
        Jn[:, j] = (sys.residual(up, w, None) - sys.residual(um, w, None)) / (2 * h)
    assert np.max(np.abs(Ja - Jn)) < 1e-7 * np.max(np.abs(Jn))


def _stepped_sweep(model, freqs, settle, y0=None):
    """Brute-force stepped sine: at each frequency integrate `settle` s from the previous state (the
    forcing's phase kept continuous) and take the first-harmonic amplitude over the last 5 periods."""
    tq = model.torques[0]
    t, phase, y = 0.0, 0.0, y0
    amps = []
    for i, f in enumerate(freqs):
        if i:
            phase += 2 * math.pi * (freqs[i - 1] - f) * t
        m = dataclasses.replace(model, torques=(dataclasses.replace(tq, frequency=f, phase=phase),))
        n_per = 5
        res = simulate(m, duration=settle, t_start=t, initial_state=y, n_output=2001, rtol=1e-7)
        y = res.states[-1]
        t += settle
        sel = res.time >= t - n_per / f
        tt, phi = res.time[sel], res.signal("rotor.angle")[sel]
        ph = 2 * math.pi * f * tt
        a = 2 * np.trapezoid(phi * np.cos(ph), tt) / (tt[-1] - tt[0])
        b = 2 * np.trapezoid(phi * np.sin(ph), tt) / (tt[-1] - tt[0])
        amps.append(math.hypot(a, b))
    return np.array(amps)


def test_time_integration_jumps_at_the_folds(model, branch_h5):
    """An up-sweep stays on the resonant branch until the upper fold and drops there; a down-sweep
    stays on the low branch until the lower fold and jumps up. Steps of 0.1 Hz near the folds, each
    settled 1.2 s (6 decay times 2J/c = 0.2 s): the jump is found within one step after the fold; the
    slowing-down near a fold (the decay rate → 0 there) may let a step just before it look unsettled,
    hence ±0.15 Hz. 0.4 Hz before each jump the settled amplitude matches the HB branch's stable point
    to 2 % (settling: e^{−6} of the start transient, less close to the fold)."""
    up_f, down_f = (f.frequency_Hz for f in _folds(branch_h5))
    up_sweep = np.concatenate([np.arange(33.0, 36.0, 0.5), np.arange(36.0, 37.6, 0.1)])
    a_up = _stepped_sweep(model, up_sweep, 1.2)
    i = int(np.argmax(a_up[1:] / a_up[:-1] < 0.6)) + 1
    assert a_up[i] < 0.6 * a_up[i - 1]
    assert up_sweep[i - 1] < down_f + 0.15 and up_sweep[i] > down_f - 0.15
    down_sweep = np.concatenate([np.arange(38.0, 35.5, -0.5), np.arange(35.5, 34.0, -0.1)])
    a_dn = _stepped_sweep(model, down_sweep, 1.2)
    j = int(np.argmax(a_dn[1:] / a_dn[:-1] > 1.6)) + 1
    assert a_dn[j] > 1.6 * a_dn[j - 1]
    assert down_sweep[j - 1] > up_f - 0.15 and down_sweep[j] < up_f + 0.15
    # amplitudes against the HB branch: the stable point of the branch at the same frequency
    # (upper branch for the up-sweep before its jump, lower branch for the down-sweep before its jump)
    stable = branch_h5.stable
    for f, a, upper in [(up_sweep[i - 4], a_up[i - 4], True), (down_sweep[j - 4], a_dn[j - 4], False)]:
        fr, am = branch_h5.frequency_Hz, branch_h5.amplitude
        cand = [np.interp(f, fr[n:n + 2][::1 if fr[n] < fr[n + 1] else -1], am[n:n + 2][::1 if fr[n] < fr[n + 1] else -1])
                for n in range(len(stable) - 1) if stable[n] and stable[n + 1] and (fr[n] - f) * (fr[n + 1] - f) <= 0]
        ref = max(cand) if upper else min(cand)
        assert a == pytest.approx(ref, rel=0.02), (f, a, cand)
