"""Periodic steady state: the basis of loops, sweeps and order tracks (issue 3 item 1).

Two ways to the periodic response y(t + T) = y(t) of a periodically forced model:

* integration — integrate period by period until an explicit cycle-to-cycle criterion holds:
      max_i |y_i(kT) − y_i((k−1)T)| / s_i < tol,   s_i = max(amplitude of state i over a period, its scale)
  Settling costs about ln(tol)/ln|μ| periods, μ the largest Floquet multiplier (estimated from the
  ratio of successive cycle-to-cycle changes).
* shooting — Newton on the period map Φ_T(y0) − y0 = 0 with the monodromy matrix M = ∂Φ_T/∂y0 by
  finite differences; it converges in a few iterations where damping is light (|μ| near 1) and
  gives the Floquet multipliers (eigenvalues of M), i.e. the stability of the cycle.
"auto" integrates and switches to shooting when the estimated |μ| exceeds 0.6.

Period-2 responses (y(t + 2T) = y(t) but not y(t + T)) and irregular ones (neither within the
budget) are detected and reported through `kind`, never returned as if periodic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, SimulationError
from ..solvers.assembly import AssembledModel
from ..solvers.simulate import integrate, sample_signals

KINDS = ("periodic", "period-2", "irregular")


@dataclass(frozen=True)
class SteadyState:
    """One (or, for period-2, two) periods of the steady response, with how it was found."""

    period: float                 # forcing period T [s]
    time: np.ndarray              # [s], from t_start over `n_periods` periods
    states: np.ndarray
    state_names: tuple[str, ...]
    signals: np.ndarray
    signal_names: tuple[str, ...]
    kind: str                     # periodic | period-2 | irregular
    converged: bool
    residual: float               # final cycle-to-cycle change (relative)
    periods_integrated: int       # periods of simulation spent (incl. shooting's perturbed runs)
    contraction: float | None     # estimated |μ| from cycle-to-cycle changes
    multipliers: np.ndarray | None  # Floquet multipliers (shooting only)
    method: str
    final_state: np.ndarray       # state at the end of the returned periods (warm start of a sweep)
    n_periods: int = 1
    _index: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        self._index.update({n: i for i, n in enumerate(self.signal_names)})

    def signal(self, name: str) -> np.ndarray:
        try:
            return self.signals[:, self._index[name]]
        except KeyError:
            raise ParameterError("signal", f"unknown signal {name!r}", name) from None

    @property
    def stable(self) -> bool | None:
        if self.multipliers is None:
            return None if self.kind != "periodic" else self.converged
        return bool(np.max(np.abs(self.multipliers)) < 1.0 + 1e-6)


def _scales(asm: AssembledModel, samples: np.ndarray) -> np.ndarray:
    amp = np.ptp(samples, axis=0) if samples.shape[0] > 1 else np.zeros(samples.shape[1])
    return np.maximum(amp, asm.state_scale)


def _nonsmooth(asm: AssembledModel) -> bool:
    """Models with impacts or Karnopp stick–slip: finite-difference monodromy matrices are unreliable."""
    from ..solvers import layout as L
    ip = asm.ip
    off = ip[L.H_ELEM_OFF]
    return any(ip[off + L.ELEM_ISTRIDE * e] in (L.ET_RIGID, L.ET_COULOMB) for e in range(ip[L.H_NELEM]))


def periodic_steady_state(asm: AssembledModel, period: float, *, y0: np.ndarray | None = None, tol: float = 1e-6,
                          max_periods: int = 400, samples: int = 256, method: str = "auto", rtol: float | None = None,
                          integrator: str = "auto", progress=None, cancel=None, min_periods: int = 2,
                          observe: list[str] | None = None) -> SteadyState:
    """Periodic steady state of `asm` under forcing of period `period` [s]. See the module docstring.

    y0 warm-starts from a neighbouring solution (phase 0 = t multiple of the period). tol is the
    cycle-to-cycle criterion (relative). By default it applies to every state; `observe` names the
    signals that must repeat instead (e.g. a twist and a torque): a model whose internal state creeps
    (zero-preload springs between friction shoes) still has a periodic response in what is measured.
    rtol of the integrator defaults to tol/100 so that integration error does not masquerade as
    non-periodicity.
    """
    if not (math.isfinite(period) and period > 0):
        raise ParameterError("period", "must be > 0", period)
    if method not in ("auto", "integration", "shooting"):
        raise ParameterError("method", "must be auto, integration or shooting", method)
    if not 1e-12 < tol < 1:
        raise ParameterError("tol", "must lie in (1e-12, 1)", tol)
    rtol = min(1e-6, tol / 100) if rtol is None else rtol
    n = asm.n_state
    y = asm.y0.copy() if y0 is None else np.array(y0, dtype=float)
    work = asm.work()
    coarse = np.linspace(0.0, period, 17)
    used = 0
    history: list[float] = []
    prev_states = [y.copy()]
    kind = "irregular"
    converged = False
    contraction = None
    h_last = 0.0

    def one_period(y_start, t_out=coarse):
        nonlocal used, h_last
        out, y_end, st, h_last = integrate(asm, y_start, 0.0, period, t_out, method=integrator, rtol=rtol,
                                           h0=h_last, work=work)
        used += 1
        return out, y_end

    if n == 0:
        kind, converged = "periodic", True
    else:
        if method == "shooting":
            return _shooting(asm, period, y, tol=tol, samples=samples, rtol=rtol, integrator=integrator,
                             used=0, max_iter=12, work=work)
        cols = None
        if observe:
            names = asm.signal_columns()
            try:
                cols = [names.index(o) for o in observe]
            except ValueError:
                raise ParameterError("observe", f"unknown signal in {observe}") from None

        def observed(samp_states):
            return sample_signals(asm, coarse, samp_states)[:, cols]

        # y: state at the start of the current period; samp: its coarse samples; y_next: its end
        samp, y_next = one_period(y)
        scale = _scales(asm, samp)
        obs_prev = observed(samp) if cols is not None else None
        obs_scale = np.maximum(np.ptp(obs_prev, axis=0), 1e-12) if cols is not None else None
        for k in range(max_periods):
            if cols is not None:
                samp, y_after = one_period(y_next)
                obs = observed(samp)
                obs_scale = np.maximum(obs_scale, np.ptp(obs, axis=0))
                r1 = float(np.max(np.abs(obs - obs_prev) / obs_scale))
                obs_prev = obs
                y, y_next = y_next, y_after
            else:
                r1 = float(np.max(np.abs(y_next - y) / scale))
            history.append(r1)
            prev_states.append(y_next.copy())
            if len(prev_states) > 3:
                prev_states.pop(0)
            if len(history) >= 4 and history[-2] > 0 and history[-3] > 0:
                ratios = [history[-i] / history[-i - 1] for i in (1, 2, 3) if history[-i - 1] > 0]
                contraction = float(np.exp(np.mean(np.log(np.maximum(ratios, 1e-300)))))
            if r1 < tol and k + 1 >= min_periods:
                kind, converged = "periodic", True
                y = y_next
                break
            if len(prev_states) == 3 and cols is None:
                r2 = float(np.max(np.abs(prev_states[2] - prev_states[0]) / scale))
                if r2 < tol and r1 > 100 * tol and k >= 4:
                    kind, converged = "period-2", True
                    y = y_next
                    break
            if (method == "auto" and cols is None and contraction is not None and contraction > 0.6 and k >= 5
                    and r1 > tol and not _nonsmooth(asm)):
                res = _shooting(asm, period, y_next, tol=tol, samples=samples, rtol=rtol, integrator=integrator,
                                used=used, max_iter=12, work=work)
                if res.converged:
                    return res
                y = y_next
                break
            if progress is not None:
                progress(min(0.95, (k + 1) / max_periods), f"period {k + 1}: cycle-to-cycle change {r1:.2e}")
            if cancel is not None and (cancel() if callable(cancel) else cancel.is_set()):
                from ..errors import Cancelled
                raise Cancelled("steady state cancelled")
            if cols is None:
                y = y_next
                samp, y_next = one_period(y)
                scale = np.maximum(scale, _scales(asm, samp))
        else:
            y = y_next
    residual = history[-1] if history else 0.0
    n_per = 2 if kind == "period-2" else 1
    t_out = np.linspace(0.0, n_per * period, n_per * samples + 1)
    out, y_end, _, _ = integrate(asm, y, 0.0, n_per * period, t_out, method=integrator, rtol=rtol, h0=h_last, work=work)
    used += n_per
    sig = sample_signals(asm, t_out, out)
    return SteadyState(period=period, time=t_out, states=out, state_names=asm.state_names, signals=sig,
                       signal_names=tuple(asm.signal_columns()), kind=kind, converged=converged, residual=residual,
                       periods_integrated=used, contraction=contraction, multipliers=None, method="integration",
                       final_state=y_end, n_periods=n_per)


def _period_map(asm, period, y0, rtol, integrator, work):
    _, y_end, _, _ = integrate(asm, y0, 0.0, period, np.array([period]), method=integrator, rtol=rtol, work=work)
    return y_end


def _shooting(asm, period, y, *, tol, samples, rtol, integrator, used, max_iter, work):
    """Newton shooting with a finite-difference monodromy matrix (see module docstring)."""
    n = asm.n_state
    rtol_s = min(rtol, 1e-9)
    multipliers = None
    residual = math.inf
    converged = False
    for _ in range(max_iter):
        f0 = _period_map(asm, period, y, rtol_s, integrator, work)
        used += 1
        scale = np.maximum(np.abs(f0 - y), asm.state_scale)
        samp, _, _, _ = integrate(asm, y, 0.0, period, np.linspace(0, period, 17), method=integrator, rtol=rtol_s, work=work)
        amp_scale = np.maximum(np.ptp(samp, axis=0), asm.state_scale)
        residual = float(np.max(np.abs(f0 - y) / amp_scale))
        if residual < tol:
            converged = True
            break
        mono = np.empty((n, n))
        for j in range(n):
            eps = 1e-6 * amp_scale[j]
            yp = y.copy()
            yp[j] += eps
            mono[:, j] = (_period_map(asm, period, yp, rtol_s, integrator, work) - f0) / eps
            used += 1
        multipliers = np.linalg.eigvals(mono)
        step = np.linalg.lstsq(mono - np.eye(n), -(f0 - y), rcond=None)[0]
        # damped Newton: accept the first step length that reduces the residual
        lam = 1.0
        for _ in range(6):
            y_try = y + lam * step
            try:
                f_try = _period_map(asm, period, y_try, rtol_s, integrator, work)
                used += 1
                if np.max(np.abs(f_try - y_try) / amp_scale) < residual:
                    break
            except SimulationError:
                pass
            lam *= 0.5
        y = y + lam * step
        del scale
    kind = "periodic" if converged else "irregular"
    t_out = np.linspace(0.0, period, samples + 1)
    out, y_end, _, _ = integrate(asm, y, 0.0, period, t_out, method=integrator, rtol=rtol_s, work=work)
    used += 1
    sig = sample_signals(asm, t_out, out)
    contraction = float(np.max(np.abs(multipliers))) if multipliers is not None else None
    return SteadyState(period=period, time=t_out, states=out, state_names=asm.state_names, signals=sig,
                       signal_names=tuple(asm.signal_columns()), kind=kind, converged=converged, residual=residual,
                       periods_integrated=used, contraction=contraction, multipliers=multipliers, method="shooting",
                       final_state=y_end, n_periods=1)
