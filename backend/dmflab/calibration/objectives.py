"""Objective functions that compare a simulation with a measurement.

003 §4 (order tracks, eqs 1–8). A track is the pair sequence (v_j, u_j): speed and order amplitude.
Both tracks are resampled on the same J speeds (linear interpolation over the common range), then
    u = [u_j]                                  (1)
    γ = ᴹu − ˢu                                (2)   measured minus simulated
    γ̃_j = γ_j − γ̄,  γ̄ = (1/J)·Σ γ_j            (3, 4) zero mean: the absolute level is not judged
    δ = ᴹv − ˢv                                (5)   speeds of the largest peak of each track
    ε = [ᴵγ̃·w1, ᴵδ·w2, ᴵᴵγ̃·w3, ᴵᴵδ·w4]·w5        (6)   load cases I (low) and II (high)
    w1² + w2² + w3² + w4² = 1                  (7)   each weighted component of equal magnitude
    φ = εᵀε                                    (8)   w5 such that φ = 1 for the nominal model
The weights are fixed from the nominal model's errors (`TrackObjective.calibrated_to`), so that
later values of φ are comparable: φ < 1 is an improvement. A track without an interior peak gives
δ = the speed range (the worst case), so that a model that loses the resonance is penalised.

002 §4.3 eq 27, per test point i of a dynamic-stiffness sweep:
    opt = Σ_i [(k_de − k_ds)/k_de]² + [(ψ_de − ψ_ds)/ψ_de]²
(e: experiment, s: simulation); `relative_residuals_002` returns the residual vector whose squared
sum this is. `model_error_002` is the error report of 002 §4.4: mean |relative error| in % of k_d
and ψ, over all points and over those above 20 Hz.

`weighted_residuals` is the general weighted least squares r_i = w_i·(y_sim,i − y_meas,i)/σ_i for
loops, sweeps and time series.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


def _finite_1d(name, x):
    a = np.asarray(x, dtype=float).ravel()
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ParameterError(name, "must be a non-empty array of finite numbers")
    return a


def resample_track(speeds, amplitude, grid) -> np.ndarray:
    """The track's amplitude at `grid` speeds by linear interpolation (003: 'resampling and interpolation')."""
    v = _finite_1d("speeds", speeds)
    u = np.asarray(amplitude, dtype=float).ravel()
    if u.shape != v.shape:
        raise ParameterError("amplitude", f"needs one value per speed ({v.size})")
    order = np.argsort(v)
    v, u = v[order], u[order]
    ok = np.isfinite(u)
    return np.interp(grid, v[ok], u[ok])


def common_grid(speeds_a, speeds_b, n: int | None = None) -> np.ndarray:
    """J speeds over the overlap of two tracks' ranges (J = the smaller track's length by default)."""
    a, b = _finite_1d("speeds", speeds_a), _finite_1d("speeds", speeds_b)
    lo, hi = max(a.min(), b.min()), min(a.max(), b.max())
    if not hi > lo:
        raise ParameterError("speeds", "the measured and simulated tracks do not overlap in speed")
    return np.linspace(lo, hi, n or min(a.size, b.size))


def zero_mean_deviation(u_measured, u_simulated) -> np.ndarray:
    """003 eqs 2–4: γ̃ = γ − mean(γ), γ = ᴹu − ˢu (same grid)."""
    gm = _finite_1d("u_measured", u_measured)
    gs = _finite_1d("u_simulated", u_simulated)
    if gm.shape != gs.shape:
        raise ParameterError("u_simulated", f"needs {gm.size} samples like the measured track")
    g = gm - gs
    return g - g.mean()


def peak_speed(speeds, amplitude) -> float:
    """Speed of the largest interior peak (slope sign change, 003 §4), nan without one."""
    from ..analyses.order_tracking import track_peak

    return track_peak(speeds, amplitude)[0]


def peak_speed_error(speeds_measured, u_measured, speeds_simulated, u_simulated) -> float:
    """003 eq 5: δ = ᴹv − ˢv; without a simulated (or measured) peak, the speed range (worst case)."""
    vm = peak_speed(speeds_measured, u_measured)
    vs = peak_speed(speeds_simulated, u_simulated)
    if math.isnan(vm) or math.isnan(vs):
        span = float(np.ptp(np.concatenate([np.ravel(speeds_measured), np.ravel(speeds_simulated)])))
        return 0.0 if (math.isnan(vm) and math.isnan(vs)) else span
    return float(vm - vs)


@dataclass(frozen=True)
class Track:
    """One order track: speeds [any consistent unit, e.g. rpm] and amplitudes (normalised or not)."""

    speeds: np.ndarray
    amplitude: np.ndarray
    kinds: tuple | None = None  # steady-state kind per point (OrderTrack.kinds), None if unknown

    @staticmethod
    def of(speeds, amplitude, kinds=None) -> Track:
        return Track(
            np.asarray(speeds, float).ravel(),
            np.asarray(amplitude, float).ravel(),
            None if kinds is None else tuple(str(k) for k in kinds),
        )


def track_components(measured: Track, simulated: Track) -> tuple[np.ndarray, float]:
    """(γ̃ on the common grid, δ) for one load case (003 eqs 1–5)."""
    grid = common_grid(measured.speeds, simulated.speeds)
    um = resample_track(measured.speeds, measured.amplitude, grid)
    us = resample_track(simulated.speeds, simulated.amplitude, grid)
    return zero_mean_deviation(um, us), peak_speed_error(
        measured.speeds, measured.amplitude, simulated.speeds, simulated.amplitude
    )


@dataclass(frozen=True)
class TrackObjective:
    """φ of 003 eq 8 over load cases (the paper: I = low, II = high load), with fixed weights.

    weights: w_{2c−1} (for γ̃) and w_{2c} (for δ) per load case c, Σ w² = 1 (eq 7); scale: w5."""

    measured: tuple[Track, ...]
    weights: np.ndarray
    scale: float

    @staticmethod
    def calibrated_to(measured, nominal) -> TrackObjective:
        """Weights that give every weighted component of the nominal model's error vector equal
        magnitude (eq 7), and w5 so that φ(nominal) = 1 (003 §4)."""
        measured, nominal = tuple(measured), tuple(nominal)
        if len(measured) != len(nominal) or not measured:
            raise ParameterError("nominal", "needs one simulated track per measured load case")
        mags = []
        for m, s in zip(measured, nominal):
            g, d = track_components(m, s)
            mags += [float(np.linalg.norm(g)), abs(d)]
        mags = np.array(mags)
        # equal magnitude: w_i ∝ 1/|c_i|; a component that is zero for the nominal model keeps the
        # mean weight of the others (it can only grow)
        pos = mags > 0
        if not np.any(pos):
            raise ParameterError("nominal", "the nominal model matches the measurement exactly: nothing to weigh")
        inv = np.where(pos, 1.0 / np.where(pos, mags, 1.0), np.mean(1.0 / mags[pos]))
        w = inv / np.linalg.norm(inv)
        eps = TrackObjective(measured, w, 1.0).error_vector(nominal)
        phi = float(eps @ eps)
        return TrackObjective(measured, w, 1.0 / math.sqrt(phi))

    def error_vector(self, simulated) -> np.ndarray:
        """ε of eq 6."""
        simulated = tuple(simulated)
        if len(simulated) != len(self.measured):
            raise ParameterError("simulated", f"needs {len(self.measured)} tracks (one per load case)")
        parts = []
        for c, (m, s) in enumerate(zip(self.measured, simulated)):
            g, d = track_components(m, s)
            parts.append(g * self.weights[2 * c])
            parts.append(np.array([d * self.weights[2 * c + 1]]))
        return np.concatenate(parts) * self.scale

    def __call__(self, simulated) -> float:
        """φ = εᵀε (eq 8)."""
        e = self.error_vector(simulated)
        return float(e @ e)


def relative_residuals_002(k_measured, psi_measured, k_simulated, psi_simulated) -> np.ndarray:
    """Residuals whose squared sum is 002 eq 27 over all test points:
    [(k_de − k_ds)/k_de, …, (ψ_de − ψ_ds)/ψ_de, …]."""
    km, pm = _finite_1d("k_measured", k_measured), _finite_1d("psi_measured", psi_measured)
    ks, ps = _finite_1d("k_simulated", k_simulated), _finite_1d("psi_simulated", psi_simulated)
    if not (km.shape == pm.shape == ks.shape == ps.shape):
        raise ParameterError("k_simulated", "measured and simulated sweeps need the same points")
    if np.any(km == 0) or np.any(pm == 0):
        raise ParameterError("k_measured", "eq 27 divides by the measured values: none may be zero")
    return np.concatenate([(km - ks) / km, (pm - ps) / pm])


def objective_002(k_measured, psi_measured, k_simulated, psi_simulated) -> float:
    """002 eq 27 summed over the test points."""
    r = relative_residuals_002(k_measured, psi_measured, k_simulated, psi_simulated)
    return float(r @ r)


def model_error_002(frequencies, k_measured, psi_measured, k_simulated, psi_simulated, *, above: float = 20.0) -> dict:
    """002 §4.4: mean |relative error| [%] of dynamic stiffness and lag angle, over all points and
    over the points above `above` Hz (the DMF's normal working range)."""
    f = _finite_1d("frequencies", frequencies)
    km, pm = _finite_1d("k_measured", k_measured), _finite_1d("psi_measured", psi_measured)
    ks, ps = _finite_1d("k_simulated", k_simulated), _finite_1d("psi_simulated", psi_simulated)
    ek = np.abs((km - ks) / km) * 100
    ep = np.abs((pm - ps) / pm) * 100
    hi = f > above
    return dict(
        stiffness_error_pct=float(ek.mean()),
        lag_error_pct=float(ep.mean()),
        stiffness_error_above_pct=float(ek[hi].mean()) if hi.any() else None,
        lag_error_above_pct=float(ep[hi].mean()) if hi.any() else None,
        above_Hz=above,
        points=int(f.size),
        points_above=int(hi.sum()),
    )


def weighted_residuals(simulated, measured, *, sigma=None, weights=None) -> np.ndarray:
    """Weighted least-squares residuals r_i = w_i·(y_sim,i − y_meas,i)/σ_i (σ: the measurement's
    standard deviation, scalar or per point; w: relative weights, default 1)."""
    ys, ym = _finite_1d("simulated", simulated), _finite_1d("measured", measured)
    if ys.shape != ym.shape:
        raise ParameterError("simulated", f"needs {ym.size} values like the measurement")
    s = np.ones_like(ym) if sigma is None else np.broadcast_to(np.asarray(sigma, float), ym.shape)
    if np.any(~(s > 0)):
        raise ParameterError("sigma", "must be > 0")
    w = np.ones_like(ym) if weights is None else np.broadcast_to(np.asarray(weights, float), ym.shape)
    return w * (ys - ym) / s


def loop_residuals(sim_torque, meas_torque, *, sigma=None, n: int = 128) -> np.ndarray:
    """Residuals between two hysteresis loops driven by the same twist θ(φ) over one period (same
    phase origin): both torques resampled at n equally spaced phases, the difference weighted by σ."""

    def at_phases(x):
        x = _finite_1d("loop", x)
        ph = np.linspace(0, 1, x.size, endpoint=False)
        return np.interp(np.linspace(0, 1, n, endpoint=False), ph, x)

    return weighted_residuals(at_phases(sim_torque), at_phases(meas_torque), sigma=sigma)
