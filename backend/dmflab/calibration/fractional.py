"""Identification of the equivalent fractional model of paper 002 from a dynamic-stiffness sweep.

002 §4.3 identifies x = [b, β, c_eq, c_e] (eq 28) by minimising eq 27 over its test plan (Tables 2
and 5) with a genetic algorithm. Here: differential evolution and least squares (`identify`) on the
residuals of eq 27, the model's sweep computed from its closed-form complex stiffness K*(iω)
(002 eq 23, `complex_stiffness_002`, torque at the held side) expressed as the loop quantities of
SAE J1085 that a rig measures (002 eqs 25–26):
    sin ψ = 2·S1/(π·S2) = Im K*/|K*|,   k_d = |k_T|·cos ψ = |Re K*|
(for a linear model the loop is an ellipse; `dynamic_stiffness_sweep` gives the same from loops
within 1 %, which tests/analyses check). Eq 27 divides by the measured k_d, which passes through
zero where the DMF's mass-like response takes over (near 8 Hz with 002 Table 4 under our reading,
docs/numerics.md); the denominator is therefore floored at 5 % of the largest measured k_d.

`round_trip` generates a "measurement" from the time-domain model (harmonic balance on the torsion
rig, amplitudes 2.5/3.5/5° × pretwists 5/20°, 002 Tables 2 and 5) plus multiplicative noise,
identifies the four parameters and reports their errors and the model error of 002 §4.4.
The default band is 1–60 Hz, not 002's 1–30 Hz: c_e damps the arc-spring-mass resonance
√(2k_e/(m_e R²))/2π ≈ 47 Hz, above 002's band, and with 1–30 Hz and 2 % noise c_e came out 16–51 %
off (its 95 % interval, correctly, spanning nearly zero to twice the value) while b, β and c_eq were
within 5 %; with 1–60 Hz all four were within 0.5 % (measured 2026-12-15).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..models import get_preset
from ..units import DEG
from .identification import identify
from .objectives import model_error_002

PRESET = "equivalent-fractional"
NAMES = ("b", "beta", "c_eq", "c_e")


def sae_from_complex(K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k_d [N·m/rad], ψ [rad]) of SAE J1085 from complex stiffness K (see module docstring)."""
    mag = np.abs(K)
    psi = np.arcsin(np.clip(np.abs(K.imag) / np.where(mag > 0, mag, 1.0), 0.0, 1.0))
    return np.abs(K.real), psi


def analytic_sweep(frequencies, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """k_d and ψ of the 002 model with preset-unit `values` (preset defaults for the rest)."""
    from ..analyses.linear import complex_stiffness_002

    v = get_preset(PRESET).si_values(values)
    K = complex_stiffness_002(
        frequencies,
        b=v["b"],
        beta=v["beta"],
        c=v["C"],
        c_eq=v["c_eq"],
        k_e=v["k_e"],
        m_e=v["m_e"],
        R=v["R"],
        c_e=v["c_e"],
        c_ef2=v["c_ef2"],
        p1=v["p1"],
        side="held",
    )
    return sae_from_complex(K)


class SweepResiduals:
    """Residuals of 002 eq 27 (floored denominators) of the analytic model against a measured sweep."""

    def __init__(self, frequencies, k_measured, psi_measured, fixed: dict | None = None, floor: float = 0.05):
        self.f = np.asarray(frequencies, float)
        self.k = np.asarray(k_measured, float)
        self.psi = np.asarray(psi_measured, float)
        if not (self.f.shape == self.k.shape == self.psi.shape) or self.f.size == 0:
            raise ParameterError("measured", "needs one k_d and one ψ per frequency")
        self.fixed = dict(fixed or {})
        self.k_den = np.maximum(np.abs(self.k), floor * np.max(np.abs(self.k)))
        self.psi_den = np.maximum(np.abs(self.psi), floor * np.max(np.abs(self.psi)))

    def __call__(self, values: dict) -> np.ndarray:
        k, psi = analytic_sweep(self.f, {**self.fixed, **values})
        return np.concatenate([(self.k - k) / self.k_den, (self.psi - psi) / self.psi_den])


@dataclass(frozen=True)
class RoundTrip:
    truth: dict
    identified: object  # Identification
    relative_errors: dict  # name -> |identified − truth| / truth
    model_error: dict  # 002 §4.4 figures of the identified model against the measurement
    noise: float
    points: int
    measurement_method: str

    def as_dict(self) -> dict:
        return dict(
            truth=self.truth,
            identified=self.identified.as_dict(),
            relative_errors=self.relative_errors,
            model_error=self.model_error,
            noise=self.noise,
            points=self.points,
            measurement_method=self.measurement_method,
        )


def measured_sweep(
    *,
    frequencies=None,
    amplitudes_deg=(2.5, 3.5, 5.0),
    pretwists_deg=(5.0, 20.0),
    noise: float = 0.02,
    seed: int = 0,
    executor=None,
    progress=None,
    cancel=None,
):
    """A synthetic 002 test plan from the time-domain model (harmonic balance on the rig) with
    multiplicative Gaussian noise of relative size `noise`: flattened (f, k_d, ψ) arrays."""
    from ..analyses.dynamic_stiffness import dynamic_stiffness_sweep

    f = np.arange(1.0, 61.0) if frequencies is None else np.asarray(frequencies, float)
    model = get_preset(PRESET).build()
    sw = dynamic_stiffness_sweep(
        model,
        frequencies=f,
        amplitudes=np.asarray(amplitudes_deg) * DEG,
        pretwists=np.asarray(pretwists_deg) * DEG,
        # the time-domain model (the diffusive fractional fit), not the exact receptance auto would take
        method="harmonic-balance",
        executor=executor,
        progress=progress,
        cancel=cancel,
    )
    rng = np.random.default_rng(seed)
    k = sw.dynamic_stiffness.reshape(-1, f.size)
    psi = sw.lag_angle.reshape(-1, f.size)
    ff = np.broadcast_to(sw.frequencies, k.shape).ravel()
    k = k.ravel() * (1 + noise * rng.standard_normal(k.size))
    psi = psi.ravel() * (1 + noise * rng.standard_normal(psi.size))
    return ff, k, psi, sw.method


def round_trip(
    *,
    noise: float = 0.02,
    seed: int = 0,
    frequencies=None,
    executor=None,
    progress=None,
    cancel=None,
    maxiter: int = 40,
) -> RoundTrip:
    """Identify 002's [b, β, c_eq, c_e] from a noisy sweep of the model itself (module docstring)."""
    preset = get_preset(PRESET)
    truth = {n: preset.parameter(n).value for n in NAMES}
    f, k, psi, how = measured_sweep(
        frequencies=frequencies,
        noise=noise,
        seed=seed,
        executor=executor,
        progress=None if progress is None else (lambda x, m: progress(0.3 * x, m)),
        cancel=cancel,
    )
    bounds = {n: (preset.parameter(n).low, preset.parameter(n).high) for n in NAMES}
    bounds["b"] = (1e-3, bounds["b"][1])
    bounds["beta"] = (0.05, 1.95)
    ident = identify(
        SweepResiduals(f, k, psi),
        bounds=bounds,
        global_search="de",
        maxiter=maxiter,
        seed=seed,
        progress=None if progress is None else (lambda x, m: progress(0.3 + 0.7 * x, m)),
        cancel=cancel,
    )
    rel = {n: abs(ident.values[n] - truth[n]) / abs(truth[n]) for n in NAMES}
    k_s, psi_s = analytic_sweep(f, ident.values)
    err = model_error_002(f, k, psi, k_s, psi_s)
    return RoundTrip(truth, ident, rel, err, noise, int(f.size), how)
