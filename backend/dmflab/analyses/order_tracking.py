"""Order tracks: harmonic content of speeds, twists and torques against engine speed.

Extraction
    least_squares_orders — 003 eqs 9–12: y(t_n) = Σ_p x_p·e^{i·p·Ω0·t_n} + r(t_n), x = (AᴴA)⁻¹Aᴴy,
        with Ω0 the fundamental (half the crank speed for 4-stroke half orders); amplitudes |x_p|.
        Works on uneven samples and non-integer numbers of periods.
    fourier_orders — 000 eq 2: φ = Σ_{q=−n..n} A_q·e^{iqωt} over an integer number of periods
        (n = 8 in 000), by the DFT of uniform samples.
Both return single-sided amplitudes (peak) and phases of cos(q·θ + phase).

Tracks
    order_track — stepped speeds, each a periodic steady state (exact orders, no smearing); the
        fast path for simulation. Warm-started from the neighbouring speed.
    run_up — a simulated slow speed sweep (003: 14 rpm/s) analysed in the angle domain: the signal
        is resampled at constant crank-angle steps and the orders are fitted in sliding windows of
        whole revolutions (003 §3: constant angular sampling).
    pulse_speed — measured: the times of the pulses of a toothed wheel (000: 60 and 153 teeth;
        003 Table 1: 144, 37 and 82 pulses) to the angular speed between pulses.
Normalisation by the mean (brake) torque as 003 §3 does, so that a linear system gives the same
normalised track at every load.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MeasurementError, ParameterError, SimulationError, is_cancelled
from ..models.network import Model
from ..signals import SignalColumns
from ..solvers.assembly import assemble
from ..solvers.simulate import simulate
from .steady_state import default_rtol, periodic_steady_state

# ------------------------------------------------------------------ extraction


def least_squares_orders(t, y, *, speed: float, orders, angle=None) -> tuple[np.ndarray, np.ndarray, float]:
    """Amplitudes and phases of `orders` in y(t) by least squares on complex exponentials (003 eqs 9–12).

    speed: the mean rotation speed Ω [rad/s] the orders refer to (order q has frequency q·Ω), or use
    `angle` (the rotation angle at each sample [rad]) for angle-domain fitting. Returns
    (amplitudes, phases [rad], mean) with y ≈ mean + Σ a_q·cos(q·θ + phase_q). The real form of
    eq 10 is used (cos and sin columns), equivalent to the complex one for real signals."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    q = np.atleast_1d(np.asarray(orders, dtype=float))
    if t.shape != y.shape or t.size < 2 * q.size + 1:
        raise ParameterError("samples", f"need at least {2 * q.size + 1} samples and matching t, y")
    if np.any(q <= 0):
        raise ParameterError("orders", "must be positive")
    th = speed * t if angle is None else np.asarray(angle, dtype=float)
    cols = [np.ones_like(th)]
    for qq in q:
        cols += [np.cos(qq * th), np.sin(qq * th)]
    A = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    a = coef[1::2]
    b = coef[2::2]
    amp = np.hypot(a, b)
    # a·cos + b·sin = amp·cos(qθ + φ) with φ = atan2(−b, a)
    phase = np.arctan2(-b, a)
    return amp, phase, float(coef[0])


def fourier_orders(y, *, n_harmonics: int = 8, periods: int = 1) -> tuple[np.ndarray, np.ndarray, float]:
    """000 eq 2: the complex Fourier series of uniform samples covering `periods` whole periods of the
    fundamental; returns amplitudes and phases of harmonics 1..n (of the fundamental) and the mean."""
    y = np.asarray(y, dtype=float)
    n = y.size
    if n < 2 * n_harmonics * periods + 1:
        raise ParameterError("samples", f"need at least {2 * n_harmonics * periods + 1} uniform samples")
    spec = np.fft.rfft(y) / n
    k = np.arange(1, n_harmonics + 1) * periods
    X = spec[k]
    return 2 * np.abs(X), np.angle(X), float(spec[0].real)


def pulse_speed(pulse_times, *, teeth: int, gear_ratio: float = 1.0):
    """Angular speed from the times of successive pulses of a toothed wheel [s] → (t_mid [s], ω [rad/s]).

    Each interval between pulses covers 2π/teeth of the wheel; the speed is referred to the crank by
    gear_ratio (wheel turns 1/gear_ratio per crank turn; 003 Table 1: ring gear 2.95). Also returns
    the crank angle at each midpoint, for angle-domain order analysis."""
    tp = np.asarray(pulse_times, dtype=float)
    if tp.ndim != 1 or tp.size < 3:
        raise MeasurementError("need at least three pulse times", column="pulse_times")
    bad = np.flatnonzero(~np.isfinite(tp))
    if bad.size:
        raise MeasurementError("pulse time is not finite", row=int(bad[0]), column="pulse_times")
    dt = np.diff(tp)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        raise MeasurementError("pulse times must increase", row=int(bad[0] + 1), column="pulse_times")
    if isinstance(teeth, bool) or int(teeth) != teeth or teeth < 1:
        raise ParameterError("teeth", "must be a positive integer", teeth)
    step = 2 * np.pi / teeth * gear_ratio
    w = step / dt
    t_mid = 0.5 * (tp[1:] + tp[:-1])
    angle = step * (np.arange(dt.size) + 0.5)
    return t_mid, w, angle


def pulse_times_from_angle(t, angle, *, teeth: int, gear_ratio: float = 1.0):
    """Inverse of pulse_speed for simulated signals: the times at which a wheel turning with the crank
    `angle` [rad] (monotonic) passes each tooth [s]."""
    t = np.asarray(t, float)
    th = np.asarray(angle, float) / gear_ratio
    step = 2 * np.pi / teeth
    marks = np.arange(np.ceil(th[0] / step), np.floor(th[-1] / step) + 1) * step
    return np.interp(marks, th, t)


# ------------------------------------------------------------------ tracks


def _parts(spec: str):
    return [p.strip() for p in spec.split(" - ")] if " - " in spec else [spec.strip()]


def signal_getter(names, spec: str):
    """A function result → array for a signal name or a difference "a - b" of two (a relative angle,
    e.g. "primary.angle - secondary.angle", 000 Fig 5's relative displacement)."""
    parts = _parts(spec)
    if len(parts) > 2:
        raise ParameterError("signals", "use one signal or a difference of two ('a - b')", spec)
    for p in parts:
        if p not in names:
            raise ParameterError("signals", f"unknown signal {p!r}; e.g. {', '.join(list(names)[:4])}, ...", p)
    if len(parts) == 1:
        return lambda r: r.signal(parts[0])
    return lambda r: r.signal(parts[0]) - r.signal(parts[1])




@dataclass(frozen=True)
class OrderTrack:
    """amplitudes[signal][i, k]: order k at speed i (peak, the signal's unit; normalised tracks are
    divided by the mean load torque [N·m]); phases likewise [rad]."""

    speeds: np.ndarray              # [rad/s]
    orders: tuple[float, ...]
    signals: tuple[str, ...]
    amplitudes: dict
    phases: dict
    means: dict                     # mean value per signal and speed
    normalisation: np.ndarray | None  # mean torque per speed used to normalise [N·m]
    kinds: np.ndarray               # steady-state classification per speed ("run-up" for run-ups)
    periods: np.ndarray
    method: str
    # path check (coexisting.order_track_path_check): True where the reverse path found another
    # steady state; other_amplitudes[signal][i, k] its order amplitudes there (nan elsewhere); None: not checked
    path_dependent: np.ndarray | None = None
    other_amplitudes: dict | None = None

    def amplitude(self, signal, order):
        return self.amplitudes[signal][:, list(self.orders).index(order)]

    def as_dict(self):
        out = dict(speeds_rpm=self.speeds * 30 / np.pi, orders=list(self.orders), signals=list(self.signals),
                    amplitudes={s: self.amplitudes[s] for s in self.signals},
                    phases_rad={s: self.phases[s] for s in self.signals},
                    means={s: self.means[s] for s in self.signals},
                    normalisation_Nm=self.normalisation, kinds=self.kinds.tolist(), periods=self.periods,
                    method=self.method)
        if self.path_dependent is not None:
            out.update(path_dependent=self.path_dependent.tolist(),
                       other_amplitudes={s: self.other_amplitudes[s] for s in self.signals})
        return out


def _fundamental_period(model: Model, speed: float, orders) -> tuple[float, float]:
    """Period of the forcing [s] and the order of its fundamental: whole crank revolutions for integer
    orders, two for half orders (4-stroke)."""
    q = np.asarray(orders, float)
    half = np.any(np.abs(q * 2 - np.round(q * 2)) < 1e-9) and np.any(np.abs(q - np.round(q)) > 1e-9)
    has_engine = any(type(t).__name__ == "EngineTorque" for t in model.torques)
    revs = 2.0 if (half or has_engine) else 1.0
    return revs * 2 * np.pi / speed, 1.0 / revs


#: speeds the warm-start predictor extrapolates from (3: quadratic; measured on the heavy-duty track)
EXTRAPOLATION_POINTS = 3


def _track_points(model: Model, speeds, orders, signals, normalise, tol, samples_per_period, observe, warm_start,
                  max_periods, irregular_periods=8, progress=None, cancel=None, offset=0, total=None):
    """Steady states and order fits at `speeds`, one after the other (see order_track)."""
    names = assemble(model).signal_columns()
    getters = {s: signal_getter(names, s) for s in signals}
    norm_get = signal_getter(names, normalise) if normalise else None
    n = len(speeds)
    amps = {s: np.zeros((n, len(orders))) for s in signals}
    phs = {s: np.zeros((n, len(orders))) for s in signals}
    means = {s: np.zeros(n) for s in signals}
    norm = np.zeros(n)
    kinds, periods = [], []
    y0 = None
    rtol = None    # the integrator's rtol; None = steady_state's default
    history = []   # (speed, steady state at phase 0) of the last periodic points: secant predictor
    watch = list(observe) if observe else sorted({p for s in signals for p in _parts(s)})
    for i, w in enumerate(speeds):
        m = model.with_speed(float(w))
        asm = assemble(m)
        period, _ = _fundamental_period(m, float(w), orders)
        if warm_start and len(history) >= 2:
            # the cycle's phase-0 state moves smoothly with speed away from resonances and jumps: a
            # polynomial extrapolation (Lagrange) through the previous speeds starts closer than the last state
            y0 = np.zeros_like(history[-1][1])
            for a, (wa, ya) in enumerate(history):
                weight = 1.0
                for b, (wb, _) in enumerate(history):
                    if b != a:
                        weight *= (float(w) - wb) / (wa - wb)
                y0 = y0 + weight * ya
        try:
            # a neighbour that had to tighten the integrator (its noise floor, see steady_state) passes
            # its rtol on: the next speed would otherwise spend the same stalled periods finding it
            ss = periodic_steady_state(asm, period, y0=y0 if warm_start else None, tol=tol,
                                       samples=samples_per_period, observe=watch, cancel=cancel,
                                       max_periods=max_periods, rtol=rtol if warm_start else None)
        except SimulationError as exc:
            # one speed whose response leaves the model's range does not void the whole track:
            # it is reported as "diverged" (amplitudes nan) and the next speed starts cold
            for s in signals:
                amps[s][i], phs[s][i], means[s][i] = np.nan, np.nan, np.nan
            norm[i] = np.nan
            kinds.append("diverged")
            periods.append(0)
            y0 = None
            history.clear()
            if progress is not None:
                progress((offset + i + 1) / (total or n), f"{w * 30 / np.pi:.0f} rpm: diverged ({exc})")
            continue
        y0 = ss.final_state
        if ss.rtol is not None and ss.rtol < default_rtol(tol):
            rtol = ss.rtol
        if ss.kind == "periodic":
            history = (history + [(float(w), ss.final_state)])[-EXTRAPOLATION_POINTS:]
        else:
            history.clear()
        record = ss if ss.kind == "periodic" else _average_record(asm, ss, irregular_periods, ss.rtol or default_rtol(tol))
        t = record.time[:-1]
        for s in signals:
            a, p, mu = least_squares_orders(t, getters[s](record)[:-1], speed=float(w), orders=orders)
            amps[s][i], phs[s][i], means[s][i] = a, p, mu
        if normalise:
            norm[i] = abs(float(np.mean(norm_get(record)[:-1])))
        kinds.append(ss.kind)
        periods.append(ss.periods_integrated)
        if progress is not None:
            progress((offset + i + 1) / (total or n), f"{w * 30 / np.pi:.0f} rpm: {ss.kind}")
    return amps, phs, means, norm, kinds, periods


@dataclass(frozen=True)
class _Record(SignalColumns):
    time: np.ndarray
    signals: np.ndarray
    signal_names: tuple


def _average_record(asm, ss, periods: int, rtol: float):
    """A period-2 or irregular response has no single period to fit: its orders are fitted by least
    squares over `periods` further forcing periods (an average, as a measurement's longer window would
    give), instead of over one arbitrary period."""
    from ..solvers.simulate import integrate, sample_signals

    n = (ss.time.size - 1) // max(ss.n_periods, 1)
    t_out = np.linspace(0.0, periods * ss.period, periods * n + 1)
    out, _, _, _ = integrate(asm, ss.final_state, 0.0, t_out[-1], t_out, rtol=rtol)
    return _Record(t_out, sample_signals(asm, t_out, out), tuple(ss.signal_names))


def _track_chunk(args):
    return _track_points(*args)


def order_track(model: Model, *, speeds, orders=(2.0,), signals=("secondary.speed",), normalise: str | None = None,
                tol: float = 1e-5, samples_per_period: int = 256, observe=None, progress=None, cancel=None,
                executor=None, warm_start: bool = True, max_periods: int = 400, chunks: int | None = None,
                irregular_periods: int = 8, method: str = "auto", path_check: bool = True) -> OrderTrack:
    """Stepped-speed order track [rad/s]: the periodic steady state at each speed, its orders by least
    squares over exactly one forcing period. normalise: name of a torque signal whose mean normalises
    the tracks (003 §3: the brake torque), or None.

    warm_start: start each speed from the previous one's steady state (cheap where the response
    changes little between speeds) or cold, from the linearised harmonic response (000 §4.1), which is
    more robust where friction leaves a nearly neutral mode to creep along. With an `executor`
    (concurrent.futures-like: submit → future), the speeds are split into `chunks` contiguous runs
    (default: one per point when cold, else 2 × the executor's workers or 4) integrated in parallel;
    cancel then applies between chunks. Where a speed's response is period-2 or irregular (its `kinds`
    entry says so), the orders are averaged over `irregular_periods` further forcing periods.

    method: "auto" (the receptance fast path, receptance.py, for linear models; else the steady
    states above), "receptance" (an error for a non-linear model) or "integration".
    path_check: a warm-started track is re-solved downwards at every 5th speed from a cold last
    speed, within 30 % of the track's simulated periods (coexisting.order_track_path_check); `path_dependent` marks the speeds where that path found
    another steady state and `other_amplitudes` gives its (normalised likewise) order amplitudes."""
    if method not in ("auto", "receptance", "integration"):
        raise ParameterError("method", "must be auto, receptance or integration", method)
    speeds = np.asarray(speeds, dtype=float).ravel()
    if speeds.size == 0 or np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ParameterError("speeds", "must be positive finite speeds")
    if speeds.size > 400:
        raise ParameterError("speeds", "at most 400 speeds")
    orders = tuple(float(q) for q in np.atleast_1d(orders))
    names = assemble(model).signal_columns()
    for s in signals:
        signal_getter(names, s)
    if normalise:
        signal_getter(names, normalise)
    if method != "integration":
        from .receptance import order_track_receptance
        fast = order_track_receptance(model, speeds=speeds, orders=orders, signals=tuple(signals), normalise=normalise,
                                      strict=method == "receptance", progress=progress)
        if fast is not None:
            return fast
    common = (orders, tuple(signals), normalise, tol, samples_per_period, observe, warm_start, max_periods,
              int(irregular_periods))
    if executor is None:
        parts = [_track_points(model, speeds, *common, progress=progress, cancel=cancel)]
    else:
        n_chunks = chunks or (speeds.size if not warm_start else 2 * int(getattr(executor, "_max_workers", 2) or 2))
        bounds = np.linspace(0, speeds.size, min(n_chunks, speeds.size) + 1).round().astype(int)
        futures = [executor.submit(_track_chunk, (model, speeds[a:b], *common)) for a, b in zip(bounds[:-1], bounds[1:])]
        parts = []
        for k, f in enumerate(futures):
            if is_cancelled(cancel):
                for g in futures:
                    g.cancel()
                from ..errors import Cancelled
                raise Cancelled("order track cancelled")
            parts.append(f.result())
            if progress is not None:
                progress(bounds[k + 1] / speeds.size, f"{bounds[k + 1]} of {speeds.size} speeds")
    amps = {s: np.vstack([p[0][s] for p in parts]) for s in signals}
    phs = {s: np.vstack([p[1][s] for p in parts]) for s in signals}
    means = {s: np.concatenate([p[2][s] for p in parts]) for s in signals}
    norm = np.concatenate([p[3] for p in parts]) if normalise else None
    kinds = [k for p in parts for k in p[4]]
    periods = [q for p in parts for q in p[5]]
    dep = other = None
    if path_check and warm_start and speeds.size > 1:
        from .coexisting import PATH_BUDGET, order_track_path_check
        chk = order_track_path_check(model, speeds, amps, orders=orders, signals=tuple(signals), tol=tol,
                                     samples_per_period=samples_per_period, observe=observe, max_periods=max_periods,
                                     budget=PATH_BUDGET * float(np.sum(periods)))
        dep = chk.dependent
        other = {s: np.array([o[s] if o is not None else np.full(len(orders), np.nan) for o in chk.other])
                 for s in signals}
    if normalise:
        for s in signals:
            amps[s] = amps[s] / np.where(norm > 0, norm, np.nan)[:, None]
            if other is not None:
                other[s] = other[s] / np.where(norm > 0, norm, np.nan)[:, None]
    return OrderTrack(speeds=speeds, orders=orders, signals=tuple(signals), amplitudes=amps, phases=phs, means=means,
                      normalisation=norm, kinds=np.array(kinds), periods=np.array(periods, float),
                      method="stepped steady state" + ("" if warm_start else ", cold start at each speed"),
                      path_dependent=dep, other_amplitudes=other)


def run_up(model: Model, *, speed_start: float, speed_end: float, rate: float, orders=(2.0,),
           signals=("secondary.speed",), window_revs: int = 8, normalise: str | None = None,
           samples_per_rev: int = 128, progress=None, cancel=None, rtol: float = 1e-6) -> OrderTrack:
    """A simulated speed sweep at constant `rate` [rad/s²] (003: 14 rpm/s) analysed in the angle domain.

    The reference speed ramps from speed_start to speed_end [rad/s]; signals are resampled at constant
    crank-angle steps (samples_per_rev per revolution) and the orders fitted by least squares in
    windows of `window_revs` revolutions (half a window apart), each reported at its mean speed."""
    if not (speed_start > 0 and speed_end > speed_start and rate > 0):
        raise ParameterError("rate", "needs 0 < speed_start < speed_end and rate > 0")
    duration = (speed_end - speed_start) / rate
    if duration > 600:
        raise ParameterError("rate", f"the run-up would last {duration:.0f} s of simulated time (limit 600 s)")
    m = model.with_speed(speed_start, ramp=rate)
    # output dense enough for the highest order at the top speed
    n_out = int(min(2_000_000, max(2000, duration * speed_end / (2 * np.pi) * samples_per_rev * 1.2)))
    res = simulate(m, duration=duration, n_output=n_out, rtol=rtol, progress=progress, cancel=cancel)
    t = res.time
    theta = speed_start * t + 0.5 * rate * t * t   # reference crank angle
    revs = theta[-1] / (2 * np.pi)
    n_ang = int(revs * samples_per_rev)
    th_u = np.linspace(0, theta[-1], n_ang)
    t_u = np.interp(th_u, theta, t)
    orders = tuple(float(q) for q in np.atleast_1d(orders))
    win = window_revs * samples_per_rev
    hop = win // 2
    starts = np.arange(0, n_ang - win, hop)
    sp = np.zeros(starts.size)
    amps = {s: np.zeros((starts.size, len(orders))) for s in signals}
    phs = {s: np.zeros((starts.size, len(orders))) for s in signals}
    means = {s: np.zeros(starts.size) for s in signals}
    names = list(res.signal_names)
    resampled = {s: np.interp(th_u, theta, signal_getter(names, s)(res)) for s in signals}
    norm = None
    if normalise:
        load = np.interp(th_u, theta, signal_getter(names, normalise)(res))
        norm = np.zeros(starts.size)
    for j, k0 in enumerate(starts):
        sl = slice(k0, k0 + win)
        sp[j] = (th_u[k0 + win - 1] - th_u[k0]) / (t_u[k0 + win - 1] - t_u[k0])
        for s in signals:
            a, p, mu = least_squares_orders(t_u[sl], resampled[s][sl], speed=0.0, orders=orders, angle=th_u[sl])
            amps[s][j], phs[s][j], means[s][j] = a, p, mu
        if normalise:
            norm[j] = abs(float(np.mean(load[sl])))
    if normalise:
        for s in signals:
            amps[s] = amps[s] / np.where(norm > 0, norm, np.nan)[:, None]
    return OrderTrack(speeds=sp, orders=orders, signals=tuple(signals), amplitudes=amps, phases=phs, means=means,
                      normalisation=norm, kinds=np.array(["run-up"] * sp.size), periods=np.zeros(sp.size),
                      method=f"run-up {rate * 30 / np.pi:.1f} rpm/s, angle domain, {window_revs}-rev windows")


REGULAR_KINDS = ("periodic", "run-up")


def irregular_points(kinds) -> np.ndarray:
    """Mask of the track points whose response is not one periodic steady state (period-2, irregular,
    diverged, …: `OrderTrack.kinds`); their amplitudes are averages over several forcing periods."""
    return np.array([str(k) not in REGULAR_KINDS for k in kinds], dtype=bool)


def track_peak(speeds, amplitude, kinds=None):
    """Speed and value of the largest peak of a track (slope sign changes, 003 §4): (speed, value) or
    (nan, nan) when the track has no interior peak.

    With `kinds` (one steady-state kind per point, OrderTrack.kinds) the irregular points
    (`irregular_points`) are left out before the slope test: a peak is a maximum of the regular points
    and is never made of, or bounded by, an averaged irregular response."""
    a = np.asarray(amplitude, float)
    s = np.asarray(speeds, float)
    if kinds is not None:
        keep = ~irregular_points(kinds)
        if keep.size != a.size:
            raise ValueError("kinds must have one entry per track point")
        a, s = a[keep], s[keep]
    d = np.diff(a)
    idx = [i for i in range(1, a.size - 1) if d[i - 1] > 0 and d[i] <= 0]
    if not idx:
        return math.nan, math.nan
    k = max(idx, key=lambda i: a[i])
    return float(s[k]), float(a[k])
