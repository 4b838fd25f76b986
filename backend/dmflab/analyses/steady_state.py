"""Periodic steady state: the basis of loops, sweeps and order tracks.

Two ways to the periodic response y(t + T) = y(t) of a periodically forced model:

* integration — integrate period by period until an explicit cycle-to-cycle criterion holds:
      max_i |y_i(kT) − y_i((k−1)T)| / s_i < tol,   s_i = range of state i over the period (≥ 1e-6 of its scale)
  or, for states that creep while what is measured repeats, the sampled signals of two successive
  periods agree to tol (relative to their range)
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
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SimulationError, check_cancel
from ..signals import SignalColumns
from ..solvers.assembly import AssembledModel
from ..solvers.simulate import integrate, sample_signals

KINDS = ("periodic", "period-2", "irregular")
#: a state's range below this fraction of its scale (rad, rad/s) is judged against the fraction
STATE_FLOOR = 1e-6
# The integrator's absolute tolerance follows the response (see _response_atol), down to this fraction
# of rtol × the state's nominal scale.
ATOL_FLOOR = 1e-2
# Noise floor: when the cycle-to-cycle change has stopped falling over STALL_WINDOW periods while
# within FLOOR_BAND × tol, the integrator's own error is what is left; rtol is tightened ×10 (at most
# MAX_TIGHTENINGS times, never below RTOL_MIN) instead of waiting for a chance period below tol.
STALL_WINDOW = 6
FLOOR_BAND = 100.0
MAX_TIGHTENINGS = 2
RTOL_MIN = 1e-10


@dataclass(frozen=True)
class SteadyState(SignalColumns):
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
    periods_integrated: float     # periods of simulation spent (incl. a pre-roll and shooting's perturbed runs)
    contraction: float | None     # estimated |μ| from cycle-to-cycle changes
    multipliers: np.ndarray | None  # Floquet multipliers (shooting only)
    method: str
    final_state: np.ndarray       # state at the end of the returned periods (warm start of a sweep)
    n_periods: int = 1
    rtol: float | None = None     # the integrator's rtol at the end (tightened on a noise floor)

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


def linear_harmonic_start(asm: AssembledModel, period: float, *, n_harmonics: int = 8, at: float = 0.0,
                          friction: str = "stuck") -> np.ndarray:
    """Cold start from the linearised model's steady harmonic response (000 §4.1).

    About the static operating point y_op the model is ė = A·e + f(t, y_op) (A by finite differences
    with the constraint modes frozen); its periodic solution is E_k = (ikω·I − A)⁺·F_k for the
    harmonics F_k of f(t, y_op) over one period. Returns y(at) = y_op + e(at), `at` a time [s].
    friction: Karnopp contacts linearised "stuck" or "sliding" (linear.linearize's choice)."""
    from ..solvers.assembly import assemble as _assemble
    from ..solvers.kernel import rhs
    from .linear import _constraint_statuses, _jacobian, _map_state, operating_point

    try:
        y_op = _map_state(_assemble(asm.model), operating_point(asm.model), asm)
    except Exception:   # no static equilibrium (e.g. free rigid-body mode): start from rest
        y_op = asm.y0.copy()
    A = _jacobian(asm, y_op, _constraint_statuses(asm, y_op, friction))
    nt = 4 * n_harmonics + 4
    t = np.arange(nt) * period / nt
    work = asm.work()
    F = np.zeros((nt, asm.n_state))
    d = np.zeros(asm.n_state)
    for j in range(nt):
        rhs(t[j], y_op, asm.ip, asm.fp, work, d)
        F[j] = d
    Fk = np.fft.rfft(F, axis=0) / nt
    omega = 2 * np.pi / period
    e0 = np.zeros(asm.n_state, dtype=complex)
    eye = np.eye(asm.n_state)
    for k in range(min(n_harmonics + 1, Fk.shape[0])):
        # rcond cuts the near-zero eigenvalues of held constraints (a stuck contact's drift mode):
        # the linear model says nothing about where such a body sits on average
        Ek = np.linalg.lstsq(1j * k * omega * eye - A, Fk[k], rcond=1e-9)[0]
        e0 += Ek if k == 0 else 2 * Ek * np.exp(1j * k * omega * at)
    y = y_op + e0.real
    # a linearisation far from the motion (friction, contacts) can predict nonsense: then start at y_op
    if not np.all(np.isfinite(y)) or np.max(np.abs(e0.real) / asm.state_scale) > 1e4:
        return y_op
    return y


def periodic_steady_state(asm: AssembledModel, period: float, *, y0: np.ndarray | None = None, tol: float = 1e-6,
                          max_periods: int = 400, samples: int = 256, method: str = "auto", rtol: float | None = None,
                          integrator: str = "auto", progress=None, cancel=None, min_periods: int = 1,
                          observe: list[str] | None = None, cold_start: str = "linear",
                          preroll: float = 0.0, start_friction: str = "stuck") -> SteadyState:
    """Periodic steady state of `asm` under forcing of period `period` [s]. See the module docstring.

    y0 warm-starts from a neighbouring solution (phase 0 = t multiple of the period). tol is the
    cycle-to-cycle criterion (relative). By default it applies to every state; `observe` names the
    signals that must repeat instead (e.g. a twist and a torque): a model whose internal state creeps
    (zero-preload springs between friction shoes) still has a periodic response in what is measured.
    Every period is sampled at `samples` points; the period that meets the criterion is the result.
    A period is accepted when its end state returns to its start state (the criterion above, so a
    perfect warm start costs one period) or, failing that (a creeping state), when its sampled
    observed signals repeat those of the period before. rtol of the integrator defaults to tol/100 so that
    integration error does not masquerade as non-periodicity. Without y0, a cold run starts from the
    linearised harmonic response (cold_start="linear", 000 §4.1) or from rest ("rest").
    preroll (a fraction of the period, cold starts only) integrates from phase 1 − preroll up to
    phase 0 before the first sampled period: with friction the linearised start is far off (stuck
    shoes where the cycle has them sliding), and half a stroke through a reversal wipes that memory,
    so the first sampled period is already near the cycle (arc-spring-5-mass on the rig: 1.5
    periods instead of 3, measured in benchmarks/bench_analyses.py).
    start_friction: how the linearised cold start treats Karnopp friction ("stuck" or "sliding").
    """
    if not (math.isfinite(period) and period > 0):
        raise ParameterError("period", "must be > 0", period)
    if method not in ("auto", "integration", "shooting"):
        raise ParameterError("method", "must be auto, integration or shooting", method)
    if not 1e-12 < tol < 1:
        raise ParameterError("tol", "must lie in (1e-12, 1)", tol)
    rtol = default_rtol(tol) if rtol is None else rtol
    if not (isinstance(preroll, (int, float)) and 0.0 <= preroll < 1.0):
        raise ParameterError("preroll", "must lie in [0, 1) (a fraction of the period)", preroll)
    if start_friction not in ("stuck", "sliding"):
        raise ParameterError("start_friction", "must be stuck or sliding", start_friction)
    pre_used = 0.0
    if y0 is None:
        # (a model without states, e.g. a rig with both sides prescribed, has nothing to start)
        t_pre = period * (1.0 - preroll) if preroll > 0 and asm.n_state > 0 else None
        y = (linear_harmonic_start(asm, period, at=t_pre or 0.0, friction=start_friction)
             if cold_start == "linear" and asm.n_state > 0
             else asm.y0.copy())
        if t_pre is not None:
            # forcing is T-periodic: integrating from (1 − preroll)·T to T ends at phase 0
            _, y, _, _ = integrate(asm, y, t_pre, period, np.array([period]), method=integrator, rtol=rtol,
                                   work=asm.work())
            pre_used = preroll
    else:
        y = np.array(y0, dtype=float)
    if method == "shooting":
        return _shooting(asm, period, y, tol=tol, samples=samples, rtol=rtol, integrator=integrator,
                         used=0, max_iter=12, work=asm.work())
    work = asm.work()
    t_out = np.linspace(0.0, period, samples + 1)
    names = asm.signal_columns()
    if observe:
        try:
            cols = [names.index(o) for o in observe]
        except ValueError:
            raise ParameterError("observe", f"unknown signal in {observe}") from None
    else:
        cols = None
    used = pre_used   # periods integrated, the pre-roll included
    h_last = 0.0
    atol = None   # nominal (rtol × state scale) for the first period, then fixed from its response

    def one_period(y_start):
        nonlocal used, h_last
        out, y_end, _, h_last = integrate(asm, y_start, 0.0, period, t_out, method=integrator, rtol=rtol,
                                          atol=atol, h0=h_last, work=work)
        used += 1
        return out, y_end

    def measure(states, sig):
        return sig[:, cols] if cols is not None else states

    if asm.n_state == 0:
        out, y_end = one_period(y)
        sig = sample_signals(asm, t_out, out)
        return SteadyState(period=period, time=t_out, states=out, state_names=asm.state_names, signals=sig,
                           signal_names=tuple(names), kind="periodic", converged=True, residual=0.0,
                           periods_integrated=used, contraction=None, multipliers=None, method="integration",
                           final_state=y_end)
    def state_return(states, y_start, y_stop):
        # the state at the period's end against its start, each state scaled by its own range over the
        # period (floor STATE_FLOOR·scale); a returning state means every signal repeats, so one period
        # can settle it — a creeping internal state fails here and the sampled signals decide instead.
        # (Scaled by max(range, scale) it accepted 2nd-order driveline responses of 1e-4 rad at 1 %:
        # 003's identified stiff-stage scale moved from 3.4 to 4.0.)
        scale = np.maximum(np.ptp(states, axis=0), STATE_FLOOR * asm.state_scale)
        return float(np.max(np.abs(y_stop - y_start) / scale))

    history: list[float] = []
    out, y_end = one_period(y)
    atol = _response_atol(asm, out, rtol)
    tightened, since_tightened = 0, 0
    sig = sample_signals(asm, t_out, out)
    meas_hist = [measure(out, sig)]
    scale = np.maximum(np.ptp(meas_hist[0], axis=0), asm.state_scale if cols is None else 1e-12)
    kind, converged, contraction = "irregular", False, None
    tried_shooting = False
    r_state = state_return(out, y, y_end)
    settled_first = r_state < tol and min_periods <= 1
    for k in range(0 if settled_first else max_periods):
        y_start = y_end
        out, y_next = one_period(y_end)
        sig = sample_signals(asm, t_out, out)
        meas = measure(out, sig)
        scale = np.maximum(scale, np.ptp(meas, axis=0))
        r1 = float(np.max(np.abs(meas - meas_hist[-1]) / scale))
        history.append(r1)
        meas_hist.append(meas)
        if len(meas_hist) > 3:
            meas_hist.pop(0)
        y_end = y_next
        r_state = state_return(out, y_start, y_end)
        if r_state < tol and k + 2 >= min_periods:
            kind, converged = "periodic", True
            history[-1] = r_state   # the residual that decided
            break
        since_tightened += 1
        if (tightened < MAX_TIGHTENINGS and rtol > RTOL_MIN and since_tightened >= STALL_WINDOW
                and r1 < FLOOR_BAND * tol and _stalled(history[-STALL_WINDOW:])):
            rtol = max(rtol / 10, RTOL_MIN)
            atol = _response_atol(asm, out, rtol)
            tightened, since_tightened = tightened + 1, 0
        if len(history) >= 4 and all(h > 0 for h in history[-4:-1]):
            ratios = [history[-i] / history[-i - 1] for i in (1, 2, 3)]
            contraction = float(np.exp(np.mean(np.log(np.maximum(ratios, 1e-300)))))
        if r1 < tol and k + 1 >= min_periods:
            kind, converged = "periodic", True
            break
        if len(meas_hist) == 3:
            r2 = float(np.max(np.abs(meas_hist[2] - meas_hist[0]) / scale))
            if r2 < tol and r1 > 100 * tol and k >= 3:
                # period-2: return both periods (the previous and this one)
                kind, converged = "period-2", True
                break
        if (method == "auto" and not tried_shooting and cols is None and contraction is not None
                and 0.6 < contraction < 1.0 and k >= 5 and r1 > tol and not _nonsmooth(asm)):
            tried_shooting = True
            res = _shooting(asm, period, y_end, tol=tol, samples=samples, rtol=rtol, integrator=integrator,
                            used=used, max_iter=12, work=work)
            if res.converged:
                return res
            used = res.periods_integrated   # shooting failed: keep integrating from where we were
        if progress is not None:
            progress(min(0.95, (k + 1) / max_periods), f"period {k + 1}: cycle-to-cycle change {r1:.2e}")
        check_cancel(cancel, "steady state")
    if settled_first:
        kind, converged = "periodic", True
    residual = history[-1] if history else r_state
    n_per = 1
    if kind == "period-2":
        # one more period after this one completes the doubled cycle in a single record
        out2, y_end2 = one_period(y_end)
        t2 = np.concatenate([t_out, period + t_out[1:]])
        out = np.vstack([out, out2[1:]])
        sig = sample_signals(asm, t2, out)
        t_res, y_end, n_per = t2, y_end2, 2
    else:
        t_res = t_out
    return SteadyState(period=period, time=t_res, states=out, state_names=asm.state_names, signals=sig,
                       signal_names=tuple(names), kind=kind, converged=converged, residual=residual,
                       periods_integrated=used, contraction=contraction, multipliers=None, method="integration",
                       final_state=y_end, n_periods=n_per, rtol=rtol)


def default_rtol(tol: float) -> float:
    """The integrator's rtol for a cycle criterion tol: tol/100 (at most 1e-6), so that integration
    error does not masquerade as non-periodicity."""
    return min(1e-6, tol / 100)


def _stalled(changes: list[float]) -> bool:
    """True when successive cycle-to-cycle changes no longer fall: the last is above half the first of
    the window and they rose at least twice — noise, not a slowly decaying mode (a real multiplier
    decays monotonically; a complex pair at |μ| < 0.89 halves the change within STALL_WINDOW periods)."""
    rises = sum(b > a for a, b in zip(changes, changes[1:]))
    return changes[-1] > 0.5 * changes[0] and rises >= 2


def _response_atol(asm: AssembledModel, states: np.ndarray, rtol: float) -> np.ndarray:
    """Absolute tolerance per state for the periods after the first: rtol × the state's range over a
    period, clipped to [ATOL_FLOOR, 1] × its nominal scale. The cycle criterion compares
    changes with the response's range; with the nominal atol (rtol × 1e-2 rad for angles) a small
    response — heavy-duty rig at 3° joint angle and 1100 rpm, twist range 2.6e-4 rad — carries an
    integration error of 1e-3 of its range that changes from period to period, and the warm-started
    track sat on that floor for 120-240 periods (mean over the 3° track 21.4 periods per point; 8.6
    with this atol; 4.9 with the rtol tightening of the noise floor as well, passed on along the
    track; benchmarks/bench_analyses.py).
    Fixed once per steady state (and on each tightening), so the period map does not change between periods."""
    nominal = asm.state_scale
    return rtol * np.clip(np.ptp(states, axis=0), ATOL_FLOOR * nominal, nominal)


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
