"""Duffing harmonic balance against the independent `harmonicbalance` package (PyPI, M. Rother; its own
Fourier arithmetic, AFT by FFT and scipy's root solver — no code shared with dmflab).

Both sweep the `duffing` preset J·φ̈ + c·φ̇ + k·φ + k3·φ³ = F·cos ωt upward with 5 harmonics, each
frequency warm-started from the previous solution, so both stay on the resonant branch up to the
upper fold; the first- and third-harmonic amplitudes must agree to the solvers' tolerances (the
two truncations are the same equations: their difference is only rounding and convergence; measured
2.4e-13 relative on 2026-12-17, harmonicbalance 0.2.0)."""

import math

import numpy as np
import pytest

hb_fourier = pytest.importorskip("harmonicbalance.fourier")
hb_solvers = pytest.importorskip("harmonicbalance.solvers")

from dmflab.analyses.frequency_response import frequency_response  # noqa: E402
from dmflab.models import build_preset  # noqa: E402

J, K, K3, C, F = 0.01, 400.0, 4e5, 0.1, 0.5
H = 5


def _their_sweep(freqs):
    Fourier = hb_fourier.Fourier
    out = []
    X = None
    for f in freqs:
        w = 2 * math.pi * f
        U = Fourier(omega=w, n=H)
        U[1] = 1.0

        def residual(X, U=U):
            return J * X.dt().dt() + C * X.dt() + K * X + K3 * X ** 3 - F * U

        X0 = (U * 1e-3) if X is None else Fourier.from_coeffs(X.coeffs(), w)
        X, sol = hb_solvers.fouriersolve(residual, X0, method="hybr", options={"xtol": 1e-13})
        assert sol.success, (f, sol.message)
        out.append((math.hypot(X[1], X[H + 1]), math.hypot(X[3], X[H + 3])))
    return np.array(out)


def test_up_sweep_amplitudes_agree_with_harmonicbalance():
    freqs = np.linspace(25.0, 36.9, 40)
    ours = frequency_response(build_preset("duffing"), signal="rotor.angle", from_hz=25.0, to_hz=36.9,
                              continuation=False, n_sweep=freqs.size, n_harmonics=H).branches[0]
    assert np.allclose(ours.values, freqs)
    theirs = _their_sweep(freqs)
    a1 = ours.amplitude
    a3 = np.hypot(ours.coefficients[:, 0, 5], ours.coefficients[:, 0, 6])
    assert np.max(a1) > 0.02                          # the sweep climbed the resonance (upper branch)
    assert np.max(np.abs(a1 - theirs[:, 0]) / theirs[:, 0]) < 1e-9     # measured 2.4e-13
    assert np.max(np.abs(a3 - theirs[:, 1])) < 1e-9 * np.max(theirs[:, 0])
