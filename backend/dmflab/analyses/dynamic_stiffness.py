"""Dynamic stiffness and lag angle sweeps (002 §4.2, SAE J1085).

For each pretwist Θ and amplitude θ0 (002 Tables 2 and 5: Θ = 5°, 20°; θ0 = 2.5°, 3.5°, 5°) the
frequency is swept (1–30 Hz); every point is a steady-state loop on the torsion rig, warm-started
from its neighbour; the loop gives |k_T| = T0/θ0, k_d = |k_T|·cos ψ and sin ψ = 2S1/(πS2)
(002 eqs 25–26), plus the first-harmonic ratio K1 = T1/θ1. Smooth models are solved by harmonic
balance, the others by integration until the loop repeats (see steady_state.py). For linear models
the analytic complex stiffness K*(iω) is returned alongside (002 eq 23 generalised,
linear.complex_stiffness).

Series (one per pretwist × amplitude) are independent: with an `executor`
(concurrent.futures.Executor: a process pool, or a Dask client's get_executor()) they run in parallel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, ParameterError, check_cancel
from ..models.network import Model
from ..solvers.assembly import assemble, with_motions
from .harmonic_balance import harmonic_balance, supports_harmonic_balance
from .hysteresis import loop_metrics, rig_loop
from .linear import complex_stiffness
from .receptance import dynamic_stiffness_receptance, is_linear
from .rig import rig_sides, torsion_rig


@dataclass(frozen=True)
class DynamicStiffnessSweep:
    """Arrays indexed [pretwist, amplitude, frequency]; SI units (N·m/rad, rad, J)."""

    frequencies: np.ndarray       # [Hz]
    amplitudes: np.ndarray        # θ0 [rad]
    pretwists: np.ndarray         # Θ [rad]
    speed: float                  # [rad/s]
    complex_stiffness: np.ndarray   # |k_T|
    dynamic_stiffness: np.ndarray   # k_d (SAE)
    lag_angle: np.ndarray           # ψ (SAE, 0..90°) [rad]
    phase: np.ndarray               # arg(T1/θ1) [rad]
    storage_stiffness: np.ndarray   # Re(T1/θ1)
    loop_area: np.ndarray           # |∮ T_held dθ| of each loop (not the dissipation) [J]
    drive_work: np.ndarray          # ∮ T_in dθ_in of the driven side over the loop's samples [J]
    kinds: np.ndarray               # steady-state classification per point
    periods: np.ndarray             # periods of simulation per point (0 for harmonic balance)
    method: str
    analytic: np.ndarray | None     # K*(iω) [n_freq] complex, linear models only
    driven: str
    held: str
    # path check (coexisting.reverse_path_check): True where the reverse path found another loop,
    # whose k_d [N·m/rad] and ψ [rad] are given there (nan elsewhere); None: not checked
    path_dependent: np.ndarray | None = None
    other_dynamic_stiffness: np.ndarray | None = None
    other_lag_angle: np.ndarray | None = None

    @property
    def mean_periods_per_point(self) -> float:
        return float(np.mean(self.periods))

    def as_dict(self):
        out = dict(frequencies_Hz=self.frequencies, amplitudes_rad=self.amplitudes, pretwists_rad=self.pretwists,
                   speed_rad_s=self.speed, complex_stiffness_Nm_per_rad=self.complex_stiffness,
                   dynamic_stiffness_Nm_per_rad=self.dynamic_stiffness, lag_angle_rad=self.lag_angle,
                   phase_rad=self.phase, storage_stiffness_Nm_per_rad=self.storage_stiffness,
                   loop_area_J=self.loop_area, drive_work_J=self.drive_work,
                   kinds=self.kinds.tolist(), periods=self.periods, method=self.method, driven=self.driven,
                   held=self.held, mean_periods_per_point=self.mean_periods_per_point)
        if self.path_dependent is not None:
            out.update(path_dependent=self.path_dependent.tolist(),
                       other_dynamic_stiffness_Nm_per_rad=self.other_dynamic_stiffness,
                       other_lag_angle_rad=self.other_lag_angle)
        if self.analytic is not None:
            out["analytic_real_Nm_per_rad"] = self.analytic.real
            out["analytic_imag_Nm_per_rad"] = self.analytic.imag
        return out


def _series(model: Model, driven, held, pretwist, amplitude, frequencies, speed, method, tol, samples,
            n_harmonics, path_check=True, cancel=None):
    """One frequency sweep at fixed pretwist and amplitude, each point warm-started from the last.
    Rows (metrics, kind, periods, drive work, path-dependent, other (|k_T|, k_d, ψ) or None)."""
    rows = []
    y0 = None
    guess = None
    history = []   # (frequency, final state): secant continuation predictor for the next point
    rig0 = torsion_rig(model, amplitude=amplitude, frequency=float(frequencies[0]), pretwist=pretwist,
                       speed=speed, driven=driven, held=held)
    asm0 = assemble(rig0)
    use_hb = method == "harmonic-balance" or (method == "auto" and supports_harmonic_balance(asm0))
    for f in frequencies:
        check_cancel(cancel, "sweep")
        rig = torsion_rig(model, amplitude=amplitude, frequency=float(f), pretwist=pretwist, speed=speed,
                          driven=driven, held=held)
        asm = with_motions(asm0, rig)   # only the driven side's frequency changes along the series
        done = False
        if use_hb:
            # harmonics adapt up to n_harmonics: their truncation is held to the sweep's tol
            hb = harmonic_balance(asm, 1.0 / f, n_harmonics=n_harmonics, guess=guess, samples=samples,
                                  harmonics_tol=tol)
            if hb.converged:
                guess = hb.coefficients
                tw = hb.signal(f"{driven}.angle") - hb.signal(f"{held}.angle")
                tq = hb.signal(f"{held}.torque")
                m = loop_metrics(tw, tq)
                rows.append((m, "periodic", 0, _drive_work(hb, driven)))
                done = True
        if not done:
            if len(history) >= 2:
                (f1, y1), (f2, y2) = history[-2], history[-1]
                y0 = y2 + (f - f2) / (f2 - f1) * (y2 - y1)
            loop = rig_loop(asm, driven=driven, held=held, amplitude=amplitude, frequency=float(f),
                            pretwist=pretwist, speed=rig.speed, y0=y0, tol=tol, samples=samples, energy=False)
            y0 = loop.final_state
            history.append((float(f), loop.final_state))
            rows.append((loop.metrics, loop.steady_kind, loop.periods, loop.drive_work))
    flags, others = [False] * len(rows), [None] * len(rows)
    if path_check and not use_hb and len(rows) > 1:
        # integration warm-started upwards: re-solve downwards from a cold last point (a nonsmooth
        # rig can settle on several loops, e.g. a spring that sticks anywhere in its free angle)
        from .coexisting import PATH_BUDGET, _loops_differ, reverse_path_check

        def solve(i, y_start):
            f = float(frequencies[i])
            rig_i = torsion_rig(model, amplitude=amplitude, frequency=f, pretwist=pretwist, speed=speed,
                                driven=driven, held=held)
            lp = rig_loop(with_motions(asm0, rig_i), driven=driven, held=held, amplitude=amplitude, frequency=f,
                          pretwist=pretwist, speed=rig_i.speed, y0=y_start, tol=tol, samples=samples, energy=False)
            m = lp.metrics
            return (m.complex_stiffness, m.dynamic_stiffness, m.lag_angle), lp.final_state, lp.periods

        vals = [(r[0].complex_stiffness, r[0].dynamic_stiffness, r[0].lag_angle) for r in rows]
        chk = reverse_path_check(vals, solve, differs=_loops_differ,
                                 budget=PATH_BUDGET * sum(float(r[2]) for r in rows))
        flags, others = list(chk.dependent), list(chk.other)
    return [r + (bool(d), o) for r, d, o in zip(rows, flags, others)]


def _drive_work(ss, driven) -> float:
    """∮ T_in dθ_in of the driven side over the samples of one period (its actuator torque is the
    reaction to the element torques on it) [J]."""
    tq = -ss.signal(f"{driven}.torque")
    th = ss.signal(f"{driven}.angle")
    return float(np.sum(0.5 * (tq[1:] + tq[:-1]) * np.diff(th)))


def _series_task(args):
    return _series(*args)


def dynamic_stiffness_sweep(model: Model, *, frequencies, amplitudes, pretwists=(0.0,), speed: float | None = None,
                            driven: str | None = None, held: str | None = None, method: str = "auto",
                            tol: float = 1e-4, samples: int = 256, n_harmonics: int = 10, executor=None,
                            progress=None, cancel=None, path_check: bool = True) -> DynamicStiffnessSweep:
    """Dynamic stiffness and lag angle of `model` on the torsion rig [Hz, rad, rad, rad/s].

    method: "auto" (the receptance fast path for linear models, harmonic balance for other smooth
    models, else integration), "receptance", "harmonic-balance" or "integration". executor: optional concurrent.futures.Executor for the independent series.
    path_check: series solved by integration are re-solved backwards at every 5th frequency from a
    cold last point, within 30 % of the series' simulated periods (coexisting.reverse_path_check); `path_dependent` marks where that path found
    another loop, `other_dynamic_stiffness` / `other_lag_angle` give it."""
    freqs = np.asarray(frequencies, dtype=float).ravel()
    amps = np.asarray(amplitudes, dtype=float).ravel()
    pres = np.asarray(pretwists, dtype=float).ravel()
    for name, arr, lo in (("frequencies", freqs, 0.0), ("amplitudes", amps, 0.0)):
        if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= lo):
            raise ParameterError(name, "must be a non-empty list of positive finite values")
    if pres.size == 0 or not np.all(np.isfinite(pres)):
        raise ParameterError("pretwists", "must be a non-empty list of finite values")
    if freqs.size > 400 or amps.size * pres.size > 40:
        raise ParameterError("frequencies", "at most 400 frequencies and 40 amplitude × pretwist series")
    if method not in ("auto", "harmonic-balance", "integration", "receptance"):
        raise ParameterError("method", "must be auto, harmonic-balance, integration or receptance", method)
    driven, held = rig_sides(model, driven, held)
    speed = model.speed if speed is None else float(speed)
    order = np.argsort(freqs)
    freqs = freqs[order]
    # a linear model's loop is the ellipse of its complex stiffness: one batched solve (receptance.py)
    if method == "receptance" or (method == "auto" and is_linear(torsion_rig(
            model, amplitude=float(amps[0]), frequency=float(freqs[0]), speed=speed, driven=driven, held=held))):
        return dynamic_stiffness_receptance(model, frequencies=freqs, amplitudes=amps, pretwists=pres, speed=speed,
                                            driven=driven, held=held, progress=progress)
    jobs = [(model, driven, held, float(p), float(a), freqs, speed, method, tol, samples, n_harmonics, path_check)
            for p in pres for a in amps]
    results = []
    if executor is None:
        for k, job in enumerate(jobs):
            results.append(_series(*job, cancel=_as_callable(cancel)))
            if progress is not None:
                progress((k + 1) / len(jobs), f"series {k + 1} of {len(jobs)}")
    else:
        futures = [executor.submit(_series_task, job) for job in jobs]
        stop = _as_callable(cancel)
        for k, fut in enumerate(futures):
            while True:
                try:
                    results.append(fut.result(timeout=0.5))
                    break
                except TimeoutError:   # concurrent.futures.TimeoutError is the builtin since 3.11
                    if stop():
                        for f in futures:
                            f.cancel()
                        from ..errors import Cancelled
                        raise Cancelled("sweep cancelled") from None
            if progress is not None:
                progress((k + 1) / len(jobs), f"series {k + 1} of {len(jobs)}")
    shape = (pres.size, amps.size, freqs.size)
    get = lambda attr: np.array([[getattr(r[0], attr) for r in rows] for rows in results]).reshape(shape)  # noqa: E731
    kinds = np.array([[r[1] for r in rows] for rows in results]).reshape(shape)
    periods = np.array([[r[2] for r in rows] for rows in results], dtype=float).reshape(shape)
    drive = np.array([[r[3] for r in rows] for rows in results], dtype=float).reshape(shape)
    dep = np.array([[r[4] for r in rows] for rows in results], dtype=bool).reshape(shape)
    other_kd = np.array([[r[5][1] if r[5] is not None else np.nan for r in rows] for rows in results]).reshape(shape)
    other_lag = np.array([[r[5][2] if r[5] is not None else np.nan for r in rows] for rows in results]).reshape(shape)
    analytic = None
    try:
        analytic = complex_stiffness(model, freqs, driven=driven, held=held, side="held")
    except ModelError:
        pass
    used = "harmonic-balance" if np.all(periods == 0) else ("integration" if np.all(periods > 0) else "mixed")
    return DynamicStiffnessSweep(frequencies=freqs, amplitudes=amps, pretwists=pres, speed=speed,
                                 complex_stiffness=get("complex_stiffness"), dynamic_stiffness=get("dynamic_stiffness"),
                                 lag_angle=get("lag_angle"), phase=get("phase"),
                                 storage_stiffness=get("storage_stiffness"), loop_area=get("loop_area"),
                                 drive_work=drive,
                                 kinds=kinds, periods=periods, method=used, analytic=analytic, driven=driven, held=held,
                                 path_dependent=dep, other_dynamic_stiffness=other_kd, other_lag_angle=other_lag)


def _as_callable(cancel):
    if cancel is None:
        return lambda: False
    if callable(cancel):
        return cancel
    return cancel.is_set
