"""Harmonic balance of a Jenkins-element (friction) oscillator against Caughey's published first-order
result and against a brute-force time integration.

The bilinear hysteretic oscillator of T. K. Caughey, "Sinusoidal excitation of a system with bilinear
hysteresis", J. Appl. Mech. 27 (1960) 640–643 (also W. D. Iwan, J. Appl. Mech. 32, 1965): an inertia J
on a spring k_p = α·k0 in parallel with a Jenkins element (spring k_j = (1 − α)·k0 in series with a
Coulomb slider of capacity T_y = k_j·x_y), here with a light viscous damper c, driven by F·cos ωt:

    J·φ̈ + c·φ̇ + k_p·φ + T_J(φ history) = F·cos ωt                                   [N·m]

Caughey's first-order (single-harmonic, Krylov–Bogoliubov) solution φ ≈ A·cos(ωt − ψ) replaces the
hysteretic torque by its first harmonic T_J ≈ a1(A)·cos θ + b1(A)·sin θ, θ = ωt − ψ. For A ≤ x_y the
slider sticks: a1 = k_j·A, b1 = 0. For A > x_y, with cos θ* = 1 − 2·x_y/A,

    a1 = (k_j·A/π)·(θ* − ½·sin 2θ*),     −b1 = q = (4·T_y/π)·(1 − x_y/A)

(q·π·A = 4·T_y·(A − x_y) is the energy the slider dissipates per cycle), and balancing the cos θ and
sin θ terms gives the frequency response

    (k_p·A + a1 − J·ω²·A)² + (c·ω·A + q)² = F²                                       (Caughey's eq.)

Its peak (c = 0) is where q = F: A_peak = x_y / (1 − π·F/(4·T_y)) — bounded only for F < 4·T_y/π.
These formulas are written out here, independently of dmflab (the Fourier coefficients re-derived by
integrating the hysteresis loop of a Jenkins element under A·cos θ).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from dmflab.analyses.frequency_response import frequency_response, frequency_response_json
from dmflab.errors import ModelError
from dmflab.models.elements import JenkinsFriction, NormalForce, Spring, ViscousDamper
from dmflab.models.excitations import HarmonicTorque
from dmflab.models.network import Inertia, Model

J, K0, ALPHA, XY, F, C = 0.01, 400.0, 0.5, 0.01, 1.0, 0.1  # kg·m², N·m/rad, -, rad, N·m, N·m·s/rad
KP, KJ = ALPHA * K0, (1 - ALPHA) * K0
TY = KJ * XY  # slider capacity 2 N·m


def caughey_model(c: float = C) -> Model:
    return Model(
        name="caughey",
        inertias=(Inertia(name="mass", inertia=J),),
        elements=(
            Spring(name="spring", a="mass", b="ground", stiffness=KP),
            JenkinsFriction(
                name="slider", a="mass", b="ground", stiffness=KJ, mu=1.0, radius=1.0, normal=NormalForce(bias=TY)
            ),
            ViscousDamper(name="damper", a="mass", b="ground", damping=c),
        ),
        torques=(HarmonicTorque(node="mass", amplitude=F, frequency=20.0),),
        speed=0.0,
    )


def caughey_first_harmonic(A):
    """(a1, q) of the Jenkins torque under φ = A·cos θ [N·m] (see the module docstring)."""
    A = np.asarray(A, float)
    ratio = np.clip(1 - 2 * XY / np.maximum(A, 1e-300), -1.0, 1.0)
    th = np.arccos(ratio)
    slip = A > XY
    a1 = np.where(slip, KJ * A / np.pi * (th - 0.5 * np.sin(2 * th)), KJ * A)
    q = np.where(slip, 4 * TY / np.pi * (1 - XY / np.maximum(A, 1e-300)), 0.0)
    return a1, q


def caughey_force_amplitude(A, omega, c=C):
    """sqrt((k_p·A + a1 − J·ω²·A)² + (c·ω·A + q)²): equals F on Caughey's first-order curve [N·m]."""
    a1, q = caughey_first_harmonic(A)
    return np.hypot(KP * A + a1 - J * omega**2 * A, c * omega * A + q)


def test_first_harmonic_coefficients_match_the_loop():
    """The closed-form a1, q equal the Fourier coefficients of the Jenkins loop traced by a direct
    elastic–plastic update (an independent check of the formulas used below)."""
    A = 2.7 * XY
    th = np.linspace(0, 4 * np.pi, 40001)
    x = A * np.cos(th)
    e, T = 0.0, np.empty_like(x)
    for i in range(x.size):
        if i:
            e = min(max(e + x[i] - x[i - 1], -XY), XY)
        T[i] = KJ * e
    half = th >= 2 * np.pi  # the second period: the loop is periodic
    w = np.gradient(th)[half]
    a1 = np.sum(T[half] * np.cos(th[half]) * w) / np.pi
    b1 = np.sum(T[half] * np.sin(th[half]) * w) / np.pi
    a1_cf, q_cf = caughey_first_harmonic(A)
    assert a1 == pytest.approx(float(a1_cf), rel=2e-3)
    assert -b1 == pytest.approx(float(q_cf), rel=2e-3)


@pytest.fixture(scope="module")
def branch_h1():
    res = frequency_response(caughey_model(), signal="mass.angle", from_hz=20, to_hz=40, n_harmonics=1, max_points=200)
    return res


def test_single_harmonic_balance_is_caughey_curve(branch_h1):
    """HB with one harmonic (AFT with the slider's periodic return-map state) lies on Caughey's
    first-order curve: every point satisfies Caughey's equation to 2e-4 of F (the AFT's 512 samples
    place the slider's turning points within 1 − cos(π/512) ≈ 2e-5; the rest is the corrector's
    tolerance), on both sides of the resonance and through the stick → slip change at A = x_y."""
    b = branch_h1.branches[0]
    assert b.stop_reason == "lam_range"
    omega = 2 * np.pi * b.frequency_Hz
    dev = np.abs(caughey_force_amplitude(b.amplitude, omega) - F) / F
    assert np.max(dev) < 2e-4
    assert np.min(b.amplitude) < XY < np.max(b.amplitude)  # the branch crosses into slip and back
    assert b.frequency_Hz[0] == pytest.approx(20.0) and b.frequency_Hz[-1] == pytest.approx(40.0)


def test_single_harmonic_peak_is_caughey_peak(branch_h1):
    """The branch's highest point is Caughey's first-order peak: the largest A for which some ω
    satisfies his equation (found here by a scan in A with the minimum over ω² in closed form)."""
    b = branch_h1.branches[0]
    om = np.linspace(2 * np.pi * 25, 2 * np.pi * 35, 20001)

    def reach(a):  # min over ω of Caughey's left-hand side at amplitude a (the grid's quadratic minimum)
        return float(np.min(caughey_force_amplitude(np.full_like(om, a), om)))

    lo, hi = 1.2 * XY, 2.0 * XY  # reach(lo) < F < reach(hi): bisection on the edge of the curve
    assert reach(lo) < F < reach(hi)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reach(mid) <= F else (lo, mid)
    A_peak = 0.5 * (lo + hi)
    # c = 0 closed form bounds it from above: viscous damping only lowers the peak
    assert A_peak < XY / (1 - np.pi * F / (4 * TY))
    assert np.max(b.amplitude) == pytest.approx(A_peak, rel=2e-3)


@njit(cache=False)
def _verlet_run(omega, c, n_periods, spp):
    """Brute force: velocity Verlet on J·φ̈ = F·cos ωt − k_p·φ − k_j·e − c·φ̇ with the slider's
    elastic–plastic update per step, from rest; returns φ over the last period (spp samples)."""
    dt = 2 * math.pi / omega / spp
    x, v, e = 0.0, 0.0, 0.0
    a = F / J
    out = np.empty(spp)
    for p in range(n_periods):
        for j in range(spp):
            vh = v + 0.5 * dt * a
            xn = x + dt * vh
            e = min(max(e + xn - x, -XY), XY)
            x = xn
            t = (p * spp + j + 1) * dt
            a = (F * math.cos(omega * t) - KP * x - KJ * e - c * vh) / J
            v = vh + 0.5 * dt * a
            if p == n_periods - 1:
                out[j] = x
    return out


def _first_harmonic(x):
    n = x.size
    th = 2 * np.pi * np.arange(1, n + 1) / n
    return math.hypot(2 / n * np.sum(x * np.cos(th)), 2 / n * np.sum(x * np.sin(th)))


@pytest.mark.slow
def test_harmonic_balance_against_time_integration():
    """The exact periodic response (a long Verlet integration from rest, 4000 steps a period, 200
    periods: the 2.5 % viscous damping alone decays a start transient by e^-31) against HB:
    - stuck (A < x_y, 20 Hz): the model is linear, every HB is exact; the integration's damping term
      (velocity at the half step) is first order in the step: measured 4e-5 at 4000 steps a period,
      2e-5 at 8000, asserted < 1e-4;
    - slipping near the resonance (28–33 Hz): single-harmonic HB (Caughey's approximation) is off by
      the higher harmonics the stick–slip torque makes, measured 0.3–0.5 %, asserted ≤ 1 % and > 0.1 %
      (so the check can tell one harmonic from the exact solution); 7 harmonics agree to 2e-4."""
    freqs = np.array([20.0, 28.5, 30.0, 31.5, 33.0])
    exact = np.array([_first_harmonic(_verlet_run(2 * np.pi * f, C, 200, 4000)) for f in freqs])
    got = {}
    for H in (1, 7):
        # a stepped sine at exactly those frequencies (no fold on this branch, so it does not jump)
        lo = (
            frequency_response(
                caughey_model(),
                signal="mass.angle",
                from_hz=20.0,
                to_hz=21.0,
                n_harmonics=H,
                continuation=False,
                n_sweep=2,
            )
            .branches[0]
            .amplitude[0]
        )
        hi = (
            frequency_response(
                caughey_model(),
                signal="mass.angle",
                from_hz=28.5,
                to_hz=33.0,
                n_harmonics=H,
                continuation=False,
                n_sweep=4,
            )
            .branches[0]
            .amplitude
        )
        got[H] = np.concatenate([[lo], hi])
    err1 = (got[1] - exact) / exact
    err7 = (got[7] - exact) / exact
    assert abs(err1[0]) < 1e-4 and abs(err7[0]) < 1e-4
    assert np.all(np.abs(err1[1:]) < 1e-2)
    assert np.max(np.abs(err1[1:])) > 1e-3
    assert np.all(np.abs(err7[1:]) < 2e-4)


def test_jenkins_branch_json_says_stability_not_computed(branch_h1):
    """Hill's method needs sample-wise tangents, which a history-dependent torque has not: the points
    carry stable = null and the notes say so, rather than a made-up label."""
    out = frequency_response_json(branch_h1)
    pts = out["branches"][0]["points"]
    assert all(p["stable"] is None and p["max_multiplier"] is None for p in pts)
    assert any("Jenkins" in n for n in out["notes"])


def test_other_friction_is_still_refused():
    """Karnopp (Coulomb) friction has no return map of the twist alone: refused by name."""
    from dmflab.models.elements import CoulombFriction

    m = Model(
        name="coulomb",
        inertias=(Inertia(name="mass", inertia=J),),
        elements=(
            Spring(name="spring", a="mass", b="ground", stiffness=KP),
            CoulombFriction.constant_torque(name="slip", a="mass", b="ground", torque=1.0),
        ),
        torques=(HarmonicTorque(node="mass", amplitude=F, frequency=20.0),),
        speed=0.0,
    )
    with pytest.raises(ModelError, match="slip"):
        frequency_response(m, signal="mass.angle", from_hz=20, to_hz=40)
