"""Coexisting periodic solutions at one operating point: a multi-start search.

A DMF is nonsmooth: in its free angle, at stopper contact and under stick–slip it can have several
steady responses to the same forcing, and a sweep that warm-starts from its previous point returns
whichever one its history leads to. This module starts the periodic-steady-state search from several
initial states at one operating point and reports every distinct periodic solution found:

  starts   rest; the linearised harmonic response (000 §4.1) with friction stuck and with it sliding,
           scaled ×0.3, ×3 and ×10 (low and high amplitude: past a resonance bent by a hardening spring
           the upper orbit's amplitude can be several times the linear one); the free states' angles shifted over
           ±free_angle (the free play of the spring in the channel, a backlash gap); the free
           nodes given a slip speed ± slip_speed (friction sliding from the start); any states the
           caller adds (`extra_starts`: e.g. the up- and down-sweep neighbours' final states).
  converge each by Newton shooting (shooting.py) when the model is smooth; for nonsmooth models
           (Karnopp stick–slip, rigid impacts) by integration until the observed signal repeats
           (steady_state.periodic_steady_state), then a short shooting polish with central
           differences for its Floquet multipliers. When the polish does not converge, the
           orbit is reported with method "integration" and stable=None: it was reached by forward
           integration, so it attracts at least its start, but no multipliers were computed.
  cluster  two converged orbits are the same when their sampled `signal` over one period agrees
           within orbit_tol of the signal's range (the orbit distance max_t |x_a(t) − x_b(t)|/range).

Each distinct orbit carries its stability (max |μ| < 1), neutral multipliers (|μ| = 1: one member of
a continuous family of orbits, e.g. a spring that can stick anywhere in its free angle), the number of
starts that reached it (`basin_hits`, a coarse measure of its basin) and their labels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SimulationError
from ..solvers.assembly import AssembledModel
from .shooting import UNIT_TOL, harmonic_amplitude, shoot
from .steady_state import _nonsmooth, linear_harmonic_start, periodic_steady_state


@dataclass(frozen=True)
class CoexistingOrbit:
    """One distinct periodic solution. `amplitude`: first forcing harmonic of the searched signal
    [signal unit]; `time`, `values`: that signal over one period [s, signal unit]; `y0` the state at
    phase 0; `multipliers` Floquet multipliers (None when only integration converged); `stable`:
    max |μ| < 1 + UNIT_TOL (None without multipliers); `neutral`: multipliers on the unit circle;
    `method`: "shooting", "integration+shooting" or "integration"; `basin_hits`: starts that reached
    it; `starts`: their labels; `kind`: periodic or period-2 (integration's classification)."""

    amplitude: float
    peak_to_peak: float
    mean: float
    time: np.ndarray
    values: np.ndarray
    y0: np.ndarray
    multipliers: np.ndarray | None
    stable: bool | None
    neutral: int
    method: str
    basin_hits: int
    starts: tuple[str, ...]
    kind: str
    extra: dict

    def as_dict(self):
        return dict(amplitude=self.amplitude, peak_to_peak=self.peak_to_peak, mean=self.mean,
                    time_s=self.time.tolist(), values=self.values.tolist(),
                    multipliers_abs=None if self.multipliers is None else np.abs(self.multipliers).tolist(),
                    stable=self.stable, neutral=self.neutral, method=self.method, basin_hits=self.basin_hits,
                    starts=list(self.starts), kind=self.kind,
                    extra={k: np.asarray(v).tolist() for k, v in self.extra.items()})


@dataclass(frozen=True)
class CoexistingSolutions:
    """The distinct orbits found at one operating point, largest amplitude first; `failed` the
    labels of starts that converged to nothing periodic within the budget."""

    orbits: tuple[CoexistingOrbit, ...]
    signal: str
    period: float          # forcing period [s]
    n_starts: int
    failed: tuple[str, ...]

    @property
    def multiple(self) -> bool:
        return len(self.orbits) > 1

    @property
    def family(self) -> bool:
        """Some orbit has neutral multipliers: it is one member of a continuous family (e.g. spring
        masses that stick anywhere in the free angle), and the distinct orbits listed are samples of
        that family reached by the starts, not isolated solutions."""
        return any(o.neutral > 0 for o in self.orbits)

    @property
    def amplitudes(self) -> np.ndarray:
        return np.array([o.amplitude for o in self.orbits])

    def as_dict(self):
        return dict(signal=self.signal, period_s=self.period, n_starts=self.n_starts, failed=list(self.failed),
                    multiple=self.multiple, family=self.family, orbits=[o.as_dict() for o in self.orbits])


def default_starts(asm: AssembledModel, period: float, *, free_angle: float, slip_speed: float,
                   n_free_angle: int = 4) -> list[tuple[str, np.ndarray]]:
    """The labelled start states of the search (see the module docstring) [SI state units]."""
    nf = asm.n_free
    starts: list[tuple[str, np.ndarray]] = [("rest", asm.y0.copy())]
    lin = {}
    for fr in ("stuck", "sliding"):
        try:
            lin[fr] = linear_harmonic_start(asm, period, friction=fr)
        except Exception:   # a linearisation that fails is one start fewer, not an error
            continue
        starts.append((f"linear-{fr}", lin[fr]))
    base = lin.get("sliding", lin.get("stuck", asm.y0.copy()))
    for f in (0.3, 3.0, 10.0):
        starts.append((f"linear×{f:g}", asm.y0 + f * (base - asm.y0)))
    if free_angle > 0 and nf > 0:
        for d in np.linspace(-free_angle, free_angle, n_free_angle):
            if d == 0:
                continue
            y = base.copy()
            y[:nf] += d
            starts.append((f"free-angle {math.degrees(d):+.2f}°", y))
    if slip_speed > 0 and nf > 0:
        for sgn in (1.0, -1.0):
            y = base.copy()
            y[nf:2 * nf] += sgn * slip_speed
            starts.append((f"sliding {sgn * slip_speed:+g} rad/s", y))
    return starts


def coexisting_solutions(asm: AssembledModel, period: float, *, signal: str, free_angle: float = 5 * math.pi / 180,
                         slip_speed: float = 2.0, n_free_angle: int = 4, extra_starts=(), tol: float = 1e-5,
                         orbit_tol: float = 0.02, max_periods: int = 150, observe: list[str] | None = None,
                         extra_signals: tuple[str, ...] = (), polish: bool = True,
                         samples: int = 256, harmonic: int = 1) -> CoexistingSolutions:
    """Every distinct periodic solution of `asm` under forcing of period `period` [s] that the starts
    reach (module docstring). signal: the signal compared and reported (e.g. "primary.torque" on a
    rig, "secondary.speed" in an order track). free_angle [rad], slip_speed [rad/s]: the spread of
    the starts. extra_starts: (label, state) pairs added to the defaults. observe: the signals whose
    repetition settles the integration (default: `signal`). extra_signals: further signals kept per
    orbit (e.g. a rig's twist for the loop). orbit_tol: clustering tolerance (fraction of the range). harmonic: which harmonic of
    the forcing period `amplitude` reports (an order track's period is a whole revolution: order 2
    is harmonic 2)."""
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise ParameterError("period", "must be a positive finite time [s]", period)
    names = asm.signal_columns()
    for s in (signal, *extra_signals):
        if s not in names:
            raise ParameterError("signal", f"unknown signal {s!r}; e.g. {', '.join(names[:6])}, ...", s)
    if not 0 < orbit_tol < 1:
        raise ParameterError("orbit_tol", "must lie in (0, 1) (a fraction of the signal's range)", orbit_tol)
    if not (math.isfinite(free_angle) and free_angle >= 0):
        raise ParameterError("free_angle", "must be ≥ 0 [rad]", free_angle)
    starts = default_starts(asm, period, free_angle=free_angle, slip_speed=slip_speed, n_free_angle=n_free_angle)
    for label, y in extra_starts:
        y = np.asarray(y, float)
        if y.shape != (asm.n_state,):
            raise ParameterError("extra_starts", f"{label}: must have {asm.n_state} entries", label)
        starts.append((str(label), y))
    nonsmooth = _nonsmooth(asm)
    col = names.index(signal)
    found: list[dict] = []
    failed: list[str] = []
    for label, y in starts:
        res = _converge(asm, period, y, nonsmooth=nonsmooth, tol=tol, max_periods=max_periods,
                        observe=observe or [signal], polish=polish, samples=samples)
        if res is None:
            failed.append(label)
            continue
        vals = res["signals"][:, col]
        rng = max(float(np.ptp(vals)), 1e-12)
        for f in found:
            ref = f["values"]
            span = max(rng, float(np.ptp(ref)))
            if vals.size == ref.size and np.max(np.abs(vals - ref)) < orbit_tol * span:
                f["starts"].append(label)
                # keep the one with multipliers (the better-characterised representative)
                if f["multipliers"] is None and res["multipliers"] is not None:
                    f.update({k: v for k, v in res.items() if k != "starts"})
                    f["values"] = vals
                break
        else:
            res["values"] = vals
            res["starts"] = [label]
            found.append(res)
    orbits = []
    for f in found:
        vals = f["values"]
        mu = f["multipliers"]
        stable = None if mu is None else bool(np.max(np.abs(mu)) < 1.0 + UNIT_TOL)
        neutral = 0 if mu is None else int(np.sum(np.abs(np.abs(mu) - 1.0) < UNIT_TOL))
        extra = {s: f["signals"][:, names.index(s)] for s in extra_signals}
        orbits.append(CoexistingOrbit(amplitude=harmonic_amplitude(vals[:-1], harmonic), peak_to_peak=float(np.ptp(vals)),
                                      mean=float(np.mean(vals[:-1])), time=f["time"], values=vals, y0=f["y0"],
                                      multipliers=mu, stable=stable, neutral=neutral, method=f["method"],
                                      basin_hits=len(f["starts"]), starts=tuple(f["starts"]), kind=f["kind"],
                                      extra=extra))
    orbits.sort(key=lambda o: -o.amplitude)
    return CoexistingSolutions(orbits=tuple(orbits), signal=signal, period=float(period), n_starts=len(starts),
                               failed=tuple(failed))


def _converge(asm, period, y, *, nonsmooth, tol, max_periods, observe, polish, samples):
    """One start → dict(time, signals, y0, multipliers, method, kind) or None (not periodic)."""
    if not nonsmooth:
        try:
            orb = shoot(asm, period, y, tol=max(tol, 1e-10), samples=samples)
        except SimulationError:
            orb = None
        if orb is not None and orb.converged:
            return dict(time=orb.time, signals=orb.signals, y0=orb.y0, multipliers=orb.multipliers,
                        method="shooting", kind="periodic")
    try:
        ss = periodic_steady_state(asm, period, y0=y, tol=tol, max_periods=max_periods, samples=samples,
                                   method="integration", observe=observe)
    except SimulationError:
        return None
    if not ss.converged or ss.kind != "periodic":
        return None
    out = dict(time=ss.time, signals=ss.signals, y0=ss.states[0].copy(), multipliers=None, method="integration",
               kind=ss.kind)
    if polish:
        try:
            orb = shoot(asm, period, ss.states[0], tol=max(tol, 1e-8), max_iter=4, central=nonsmooth,
                        fd_step=1e-5 if nonsmooth else 1e-6, samples=samples)
        except SimulationError:
            orb = None
        if orb is not None and orb.converged:
            out.update(time=orb.time, signals=orb.signals, y0=orb.y0, multipliers=orb.multipliers,
                       method="integration+shooting")
    return out


# ------------------------------------------------------------------------------- path dependence

#: a sweep is re-solved along the reverse path at every PATH_EVERY-th point (the last one cold)
PATH_EVERY = 5
#: ... within PATH_BUDGET × the forward sweep's simulated periods: a cold start and coarse reverse
#: steps cost far more periods per point than the forward sweep's small warm steps (heavy-duty
#: order track 300–700 rpm: +126 % without a budget; benchmarks/bench_shooting.py)
PATH_BUDGET = 0.3


@dataclass(frozen=True)
class PathCheck:
    """The reverse-path check of a sweep: `checked` the point indices re-solved, `dependent` per point
    (True where the reverse path found another solution, beyond the tolerance), `other` per point the
    compared quantities of that other solution (None where unchecked or equal)."""

    checked: tuple[int, ...]
    dependent: np.ndarray
    other: tuple

    @property
    def any(self) -> bool:
        return bool(np.any(self.dependent))


def reverse_path_check(values, solve, *, every: int = PATH_EVERY, differs, budget: float | None = None) -> PathCheck:
    """Re-solve a warm-started sweep along the reverse path at every `every`-th point.

    values: per point of the forward sweep the compared quantities (a tuple or array). solve(i, y0)
    → (quantities, final_state[, periods]) solves point i from y0 (None: the cold start a single-point
    analysis would use). budget: the periods of simulation the check may spend (the solves report
    theirs as a third element); it stops after the point that exhausts it — the cold last point is
    always checked. The last point is solved cold and the check then walks backwards, each checked point
    warm-started from the previous checked one: a path through the parameter that differs from the
    forward sweep's both in direction and in history. differs(a, b) → bool decides whether two
    solutions are distinct (e.g. a relative tolerance on the dynamic stiffness). A point where the
    two paths disagree has (at least) two coexisting solutions: the flag is set and the other one
    carried; points between checked ones are not judged (their flag stays False)."""
    n = len(values)
    idx = list(range(n - 1, -1, -max(1, int(every))))
    dep = np.zeros(n, dtype=bool)
    other: list = [None] * n
    y0 = None
    spent = 0.0
    done = []
    for i in idx:
        if budget is not None and done and spent >= budget:
            break
        done.append(i)
        try:
            res = solve(i, y0)
        except SimulationError:
            y0 = None
            continue
        q, y0 = res[0], res[1]
        spent += float(res[2]) if len(res) > 2 else 0.0
        if differs(values[i], q):
            dep[i] = True
            other[i] = q
    return PathCheck(checked=tuple(done), dependent=dep, other=tuple(other))


def _order_amplitudes_differ(a: dict, b: dict, scale: dict, rel_tol: float) -> bool:
    return any(np.any(np.abs(np.asarray(a[s]) - np.asarray(b[s])) > rel_tol * scale[s]) for s in a)


def order_track_path_check(model, speeds, amplitudes: dict, *, orders, signals, tol: float, samples_per_period: int,
                           observe, max_periods: int, rel_tol: float = 0.02, every: int = PATH_EVERY,
                           budget: float | None = None) -> PathCheck:
    """reverse_path_check of a warm-started order track (order_tracking.order_track): the speeds
    re-solved downwards from the last one, cold; a speed is path-dependent where an order amplitude
    of a signal differs by more than rel_tol × that signal's largest amplitude over the track
    (2 %: ≫ the cycle tolerance, ≪ the jump between two branches). `other[i]`: {signal: amplitudes
    per order} of the other solution."""
    from ..solvers.assembly import assemble
    from .order_tracking import _fundamental_period, _parts, least_squares_orders, signal_getter

    names = assemble(model).signal_columns()
    getters = {s: signal_getter(names, s) for s in signals}
    watch = list(observe) if observe else sorted({p for s in signals for p in _parts(s)})
    scale = {s: max(float(np.nanmax(np.abs(amplitudes[s]))), 1e-300) for s in signals}
    # the check tells solutions 2 % apart: a cycle criterion of 1e-3 (not the track's) is enough and
    # halves the periods a cold start needs (heavy-duty at 700 rpm)
    check_tol = max(tol, min(1e-3, 0.05 * rel_tol))

    def solve(i, y0):
        w = float(speeds[i])
        m = model.with_speed(w)
        asm = assemble(m)
        period, _ = _fundamental_period(m, w, orders)
        ss = periodic_steady_state(asm, period, y0=y0, tol=check_tol, samples=samples_per_period, observe=watch,
                                   max_periods=max_periods)
        if ss.kind != "periodic":
            raise SimulationError("not periodic")   # an irregular point is not a second solution
        t = ss.time[:-1]
        out = {s: least_squares_orders(t, getters[s](ss)[:-1], speed=w, orders=orders)[0] for s in signals}
        return out, ss.final_state, ss.periods_integrated

    values = [{s: amplitudes[s][i] for s in signals} for i in range(len(speeds))]
    return reverse_path_check(values, solve, every=every, budget=budget,
                              differs=lambda a, b: _order_amplitudes_differ(a, b, scale, rel_tol))


def _loops_differ(a, b, rel_tol: float = 0.02, lag_tol: float = math.radians(1.0)) -> bool:
    """Two loops' (|k_T|, k_d, ψ) differ: k_d by more than rel_tol·|k_T| or ψ by more than lag_tol."""
    kt = max(abs(a[0]), abs(b[0]), 1e-300)
    return abs(a[1] - b[1]) > rel_tol * kt or abs(a[2] - b[2]) > lag_tol
