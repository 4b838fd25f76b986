"""Hysteresis loops (torque against relative twist) and their metrics (002 §4.2).

Metrics of a loop traversed once:
    loop area                    A = |∮ T dθ| of the measured torque against the twist [J]. It is
                                 not the dissipation: the torque measured at the held side differs
                                 from the drive torque by the inertia and the losses between them,
                                 and a loop of filtered orders misses part of the work. The drive
                                 work ∮ T_in dθ_in of the driven side and the energy balance per
                                 element group (analyses/energy.py) are reported beside it.
    complex stiffness            |k_T| = T0/θ0 = 2T0/2θ0 (002 eq 25; T0, θ0 the half ranges) [N·m/rad]
    lag angle                    sin ψ = 2·S1/(π·S2), S1 = A, S2 = ½·(2θ0)(2T0)  (002 eq 26, SAE J1085)
    dynamic stiffness            k_d = |k_T|·cos ψ  (002 eq 26) [N·m/rad]
    first harmonic               K1 = T1/θ1 (DFT of one period): storage stiffness Re K1 and phase
                                 arg K1, which also tells a lag beyond 90° (mass-like response) that
                                 the area method folds back below 90°
    secant stiffness             (T(θ_max) − T(θ_min))/(θ_max − θ_min) [N·m/rad]
    torque / width at zero twist the mean and the difference of the two branches at θ = 0 (or at the
                                 loop centre when 0 is outside the loop) [N·m]
For a linear viscoelastic element T = K′θ + K″θ̇/ω these give |k_T| = |K*|, ψ = arg K*, k_d = K′.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..errors import ParameterError
from ..models.network import Model
from ..solvers.assembly import AssembledModel, assemble
from .energy import EnergyBalance, energy_balance
from .rig import rig_sides, torsion_rig
from .steady_state import SteadyState, _nonsmooth, periodic_steady_state


@dataclass(frozen=True)
class LoopMetrics:
    loop_area: float  # |∮ T dθ| of the loop (not the dissipation, see the module docstring) [J]
    complex_stiffness: float  # |k_T| [N·m/rad]
    dynamic_stiffness: float  # k_d [N·m/rad]
    lag_angle: float  # ψ [rad]
    secant_stiffness: float  # [N·m/rad]
    torque_at_zero: float  # [N·m]
    width_at_zero: float  # [N·m]
    zero_reference: float  # twist at which the two above are taken [rad]
    twist_amplitude: float  # θ0 [rad]
    torque_amplitude: float  # T0 [N·m]
    storage_stiffness: float = math.nan  # Re(T1/θ1), first harmonics [N·m/rad]
    phase: float = math.nan  # arg(T1/θ1) ∈ (−π, π]: beyond 90° the torque leads like a mass [rad]

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _branch_value(theta, torque, at):
    """Torque of a monotonic branch at twist `at` (linear interpolation)."""
    order = np.argsort(theta)
    return float(np.interp(at, theta[order], torque[order]))


def loop_metrics(twist: np.ndarray, torque: np.ndarray) -> LoopMetrics:
    """Metrics of one closed loop given as samples over exactly one period (first == last sample)."""
    th = np.asarray(twist, dtype=float)
    tq = np.asarray(torque, dtype=float)
    if th.shape != tq.shape or th.size < 8:
        raise ParameterError("loop", "needs matching twist and torque arrays with at least 8 samples")
    # ∮ T dθ with the trapezoid rule over the closed path
    area = float(np.sum(0.5 * (tq[1:] + tq[:-1]) * np.diff(th)))
    energy = abs(area)
    i_max, i_min = int(np.argmax(th)), int(np.argmin(th))
    th_max, th_min = th[i_max], th[i_min]
    th0 = 0.5 * (th_max - th_min)
    t0 = 0.5 * (np.max(tq) - np.min(tq))
    k_t = t0 / th0 if th0 > 0 else math.nan
    s2 = 2.0 * th0 * t0
    sin_psi = min(1.0, 2.0 * energy / (math.pi * s2)) if s2 > 0 else math.nan
    psi = math.asin(sin_psi) if math.isfinite(sin_psi) else math.nan
    k_d = k_t * math.cos(psi) if math.isfinite(psi) else math.nan
    secant = (tq[i_max] - tq[i_min]) / (th_max - th_min) if th_max > th_min else math.nan
    # first-harmonic ratio (uniform samples over one period): distinguishes ψ from 180° − ψ, which
    # the area method of SAE J1085 cannot
    n = th.size - 1
    th1 = np.fft.rfft(th[:n])[1] if n >= 4 else 0.0
    k1 = np.fft.rfft(tq[:n])[1] / th1 if abs(th1) > 0 else math.nan
    storage = float(np.real(k1)) if np.isfinite(k1) else math.nan
    phase = float(np.angle(k1)) if np.isfinite(k1) else math.nan
    # the two branches between the extremes
    idx = np.arange(n)
    a, b = sorted((i_min, i_max))
    inner = idx[a : b + 1]
    outer = np.concatenate([idx[b:], idx[: a + 1]])
    ref = 0.0 if th_min < 0.0 < th_max else 0.5 * (th_max + th_min)
    v1 = _branch_value(th[inner], tq[inner], ref)
    v2 = _branch_value(th[outer], tq[outer], ref)
    # the loading branch (twist increasing) carries the larger torque in a dissipative loop
    rising_inner = i_min < i_max
    up, down = (v1, v2) if rising_inner else (v2, v1)
    return LoopMetrics(
        loop_area=energy,
        complex_stiffness=k_t,
        dynamic_stiffness=k_d,
        lag_angle=psi,
        secant_stiffness=secant,
        torque_at_zero=0.5 * (up + down),
        width_at_zero=up - down,
        zero_reference=ref,
        twist_amplitude=th0,
        torque_amplitude=t0,
        storage_stiffness=storage,
        phase=phase,
    )


@dataclass(frozen=True)
class HysteresisLoop:
    """A steady-state loop on the torsion rig: twist θ_driven − θ_held [rad] against the torque at the
    held side [N·m] over one period, with its metrics and how the steady state was reached.

    `drive_work` is ∮ T_in dθ_in of the driven side (the actuator's work per cycle, impulses
    included), `metrics.loop_area` the area of the measured loop; `energy` the balance per element
    group over the same period (None when not asked for; then drive_work is the trapezoid over the
    loop's samples)."""

    twist: np.ndarray
    torque: np.ndarray
    time: np.ndarray
    amplitude: float  # [rad]
    frequency: float  # [Hz]
    pretwist: float  # [rad]
    speed: float  # [rad/s]
    metrics: LoopMetrics
    drive_work: float  # ∮ T_in dθ_in of the driven side: the actuator's work per cycle [J]
    steady_kind: str
    converged: bool
    periods: float
    contraction: float | None
    final_state: np.ndarray
    energy: EnergyBalance | None = None

    @property
    def loop_area(self) -> float:
        return self.metrics.loop_area

    def as_dict(self):
        return dict(
            twist_rad=self.twist,
            torque_Nm=self.torque,
            time_s=self.time,
            amplitude_rad=self.amplitude,
            frequency_Hz=self.frequency,
            pretwist_rad=self.pretwist,
            speed_rad_s=self.speed,
            metrics=self.metrics.as_dict(),
            drive_work_J=self.drive_work,
            loop_area_J=self.loop_area,
            energy_balance=None if self.energy is None else self.energy.as_dict(),
            steady_kind=self.steady_kind,
            converged=self.converged,
            periods=self.periods,
            contraction=self.contraction,
        )


def rig_loop(
    asm: AssembledModel,
    *,
    driven: str,
    held: str,
    amplitude,
    frequency,
    pretwist,
    speed,
    y0=None,
    tol=1e-4,
    samples=512,
    method="auto",
    max_periods=400,
    progress=None,
    cancel=None,
    rtol=None,
    energy: bool = True,
) -> HysteresisLoop:
    """Loop of an already assembled rig model (see hysteresis_loop); `energy`: also integrate the
    period once more for the energy balance (analyses/energy.py), which then gives drive_work."""
    # the loop must repeat; internal states may creep (e.g. shoes floating between unloaded springs).
    # Integrator at tol/5: against loops at rtol 1e-8, rtol 2e-5 leaves ≤ 4e-5 in the loop area,
    # ≤ 1.5e-5 in |k_T| and ≤ 1e-4 of the torque range (arc-spring-5-mass and heavy-duty, 0 and
    # 2000 rpm, 10° and 40° at 0.5 Hz); tol/10 costs ~10 % more time for no visible difference.
    # A cold start on a model with friction or contacts pre-rolls half a period from the linearised
    # start (friction sliding, as over most of a rig stroke): the stroke through a reversal wipes most
    # of that start's error (arc-spring-5-mass, 001 Fig 5: 45 ms with sliding, 50 ms stuck). Starting from rest instead would be cheaper on arc-spring-5-mass but
    # lands a spring mass with friction on a free oscillation that never settles (tests/diagnosis).
    nonsmooth_cold = y0 is None and _nonsmooth(asm)
    ss = periodic_steady_state(
        asm,
        1.0 / frequency,
        y0=y0,
        tol=tol,
        samples=samples,
        method=method,
        max_periods=max_periods,
        observe=[f"{held}.torque"],
        progress=progress,
        cancel=cancel,
        rtol=tol / 5 if rtol is None else rtol,
        preroll=0.5 if nonsmooth_cold else 0.0,
        start_friction="sliding",
    )
    twist = ss.signal(f"{driven}.angle") - ss.signal(f"{held}.angle")
    torque = ss.signal(f"{held}.torque")
    # the driven side's actuator torque is the reaction to the element torques on it
    driven_torque = -ss.signal(f"{driven}.torque")
    th_d = ss.signal(f"{driven}.angle")
    work = float(np.sum(0.5 * (driven_torque[1:] + driven_torque[:-1]) * np.diff(th_d)))
    metrics = loop_metrics(twist[: samples + 1], torque[: samples + 1])
    balance = None
    if energy:
        balance = energy_balance(
            asm,
            ss.states[0],
            float(ss.time[0]),
            1.0 / frequency,
            driven=driven,
            method=method,
            rtol=_balance_rtol(ss, tol / 5 if rtol is None else rtol),
        )
        work = balance.drive_work
    return HysteresisLoop(
        twist=twist,
        torque=torque,
        time=ss.time,
        amplitude=amplitude,
        frequency=frequency,
        pretwist=pretwist,
        speed=speed,
        metrics=metrics,
        drive_work=work,
        steady_kind=ss.kind,
        converged=ss.converged,
        periods=ss.periods_integrated,
        contraction=ss.contraction,
        final_state=ss.final_state,
        energy=balance,
    )


def _balance_rtol(ss: SteadyState, rtol: float) -> float:
    # the balance period at the steady state's final rtol (tightened on a noise floor), at most 1e-6: at the
    # loops' own 2e-5 the fractional damper's internal states move the drive work of 002 at 47 Hz, 3.5° by
    # 0.15 % (26.100 → 26.140 J; 0.1 % at 30 Hz) while arc-spring and heavy-duty move by < 2e-5
    r = ss.rtol if ss.rtol is not None else rtol
    return min(r, 1e-6)


def hysteresis_loop(
    model: Model,
    *,
    amplitude: float,
    frequency: float,
    pretwist: float = 0.0,
    speed: float | None = None,
    driven: str | None = None,
    held: str | None = None,
    y0=None,
    tol: float = 1e-4,
    samples: int = 512,
    method: str = "auto",
    progress=None,
    cancel=None,
    energy: bool = True,
) -> HysteresisLoop:
    """Steady-state torque–twist loop of `model` on the torsion rig [rad, Hz, rad, rad/s].

    One side driven with θ = Θ + θ0·sin ωt, the other held (002 §4.1), at standstill or while the DMF
    spins at `speed` (001 §III A/B; default: the model's speed).
    """
    driven, held = rig_sides(model, driven, held)
    rig = torsion_rig(
        model, amplitude=amplitude, frequency=frequency, pretwist=pretwist, speed=speed, driven=driven, held=held
    )
    asm = assemble(rig)
    return rig_loop(
        asm,
        driven=driven,
        held=held,
        amplitude=amplitude,
        frequency=frequency,
        pretwist=pretwist,
        speed=rig.speed,
        y0=y0,
        tol=tol,
        samples=samples,
        method=method,
        progress=progress,
        cancel=cancel,
        energy=energy,
    )


def rig_unused_parameters(
    preset,
    overrides=None,
    *,
    driven: str | None = None,
    held: str | None = None,
    groups: tuple[str, ...] = ("inertias",),
) -> tuple[str, ...]:
    """Parameters of `preset` (a models.parameters.Preset) in `groups` that cannot change a torsion-rig
    loop at the values `overrides`: moved within their range, the rig model (analyses/rig.torsion_rig)
    stays equal except for the inertias of its driven and held nodes.

    Why those inertias do not count: both nodes follow prescribed motions (002 §4.1, 001 §III), so the
    equation of motion is never solved for them — their accelerations are given, the held side's
    torque is the sum of the element torques on it (its `.torque` signal), and the drive work
    ∮ T_in dθ_in is taken from the element torques on the driven side (its own J·θ̈ stores and returns
    J·θ̇²/2 within the period). Everything the rig removes (the engine, applied torques, the model's
    own prescribed motions, its speed) falls out the same way. Each parameter is moved once, 10 % of
    its range towards the farther bound; a parameter on which the rig model depends in any other
    field makes the models differ and is reported as used. One move proves nothing for a parameter
    that selects a variant (e.g. an absorber model 0/1/2), hence the default group: inertias enter
    a model linearly. The answer holds at these values of the other parameters (a locked absorber's
    inertia joins the held node; a free one has its own node).
    """
    return _rig_unused(preset, tuple(sorted(preset.values(overrides).items())), driven, held, tuple(groups))


@lru_cache(maxsize=64)
def _rig_unused(preset, items, driven, held, groups):
    values = dict(items)
    base_model = preset.build(values)
    driven, held = rig_sides(base_model, driven, held)
    rig_kw = dict(amplitude=0.1, frequency=1.0, speed=0.0, driven=driven, held=held)

    def normalised(model):
        rig = torsion_rig(model, **rig_kw)
        pinned = {driven, held}
        inertias = tuple(i if i.name not in pinned else replace(i, inertia=1.0) for i in rig.inertias)
        return rig.replace(inertias=inertias)

    base = normalised(base_model)
    unused = []
    for spec in preset.parameters:
        if spec.group not in groups:
            continue
        v = values[spec.name]
        target = spec.high if spec.high - v >= v - spec.low else spec.low
        moved = v + 0.1 * (target - v)
        if moved == v:
            continue  # a parameter with an empty range cannot move
        try:
            other = normalised(preset.build({**values, spec.name: moved}))
        except (ParameterError, ValueError):
            continue  # not buildable there (a cross-parameter rule): count it as used
        if other == base:
            unused.append(spec.name)
    return tuple(unused)


def hysteresis_loops(
    model: Model, cases: list[dict], *, threads: int | None = None, progress=None, cancel=None
) -> list[HysteresisLoop]:
    """Several rig loops of one model, `cases` the keyword arguments of `hysteresis_loop` for each
    (amplitude, frequency, speed, ... in SI), in the order given.

    The loops run on up to `threads` threads (default: the CPU count): the compiled integrators release
    the GIL, so two loops on a 2-core machine take about the time of one. Progress is reported as
    loops complete; `cancel` reaches every loop."""
    from concurrent.futures import ThreadPoolExecutor

    n = len(cases)
    if n == 0:
        return []
    workers = max(1, min(n, threads if threads is not None else (os.cpu_count() or 1)))

    def one(kw):
        return hysteresis_loop(model, cancel=cancel, **kw)

    def collected(results):
        # in order; an error of any loop is raised here
        out = []
        for loop in results:
            out.append(loop)
            if progress is not None:
                progress(len(out) / n, f"loop {len(out)} of {n} done")
        return out

    if workers == 1:
        return collected(one(kw) for kw in cases)
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(one, kw) for kw in cases]
        return collected(fut.result() for fut in futures)


def order_filter(signal: np.ndarray, max_order: float, orders_per_period: float) -> np.ndarray:
    """Keep the harmonics up to `max_order` of a signal sampled uniformly over one forcing period
    (first == last sample); `orders_per_period` = how many crank revolutions the period spans
    (1 for integer orders, 2 for a 4-stroke cycle). 000 Fig 8 keeps orders ≤ 12."""
    y = np.asarray(signal, dtype=float)[:-1]
    spec = np.fft.rfft(y)
    k_max = int(math.floor(max_order * orders_per_period + 1e-9))
    spec[k_max + 1 :] = 0.0
    out = np.fft.irfft(spec, n=y.size)
    return np.append(out, out[0])


def order_derivative(signal: np.ndarray, max_order: float, orders_per_period: float, period: float) -> np.ndarray:
    """Time derivative of the harmonics up to `max_order` of a signal sampled uniformly over one
    period (first == last sample) [unit/s]: iω_k times each kept Fourier coefficient. Unlike a
    difference quotient it takes a jump of the signal (an impact) as the impulse it stands for."""
    y = np.asarray(signal, dtype=float)[:-1]
    spec = np.fft.rfft(y)
    k_max = int(math.floor(max_order * orders_per_period + 1e-9))
    spec[k_max + 1 :] = 0.0
    spec *= 2j * math.pi * np.arange(spec.size) / period
    out = np.fft.irfft(spec, n=y.size)
    return np.append(out, out[0])


def running_loop(
    model: Model,
    *,
    speed: float | None = None,
    primary: str = "primary",
    secondary: str = "secondary",
    max_order: float | None = 12.0,
    tol: float = 1e-4,
    samples: int = 720,
    y0=None,
    progress=None,
    cancel=None,
    energy: bool = True,
) -> HysteresisLoop:
    """Loop of the running DMF (000 Fig 8): the torque into the secondary flywheel against the relative
    displacement θ_secondary − θ_primary over one revolution of the steady state, optionally
    filtered to orders ≤ max_order (000 keeps 12 to filter out noise and high-frequency vibration).
    Filtered, the torque is J_s·dω_s/dt from the secondary's speed (order_derivative), impacts
    included; unfiltered it is the sampled net torque on the secondary, which carries no impulses.
    The model keeps its own excitation (e.g. the rig's joint motion at the primary) [rad/s].
    drive_work is the work of the primary's prescribed motion (∮ T_in dφ_in, impulses included) with
    `energy`, else the trapezoid over the samples; never the (filtered) loop's area."""
    m = model if speed is None else model.with_speed(float(speed))
    if m.speed <= 0:
        raise ParameterError("speed", "the running loop needs a positive speed", m.speed)
    asm = assemble(m)
    revs = 2.0 if any(type(t).__name__ == "EngineTorque" for t in m.torques) else 1.0
    period = revs * 2 * math.pi / m.speed
    ss = periodic_steady_state(
        asm,
        period,
        y0=y0,
        tol=tol,
        samples=samples,
        observe=[f"{secondary}.torque", f"{secondary}.angle"],
        progress=progress,
        cancel=cancel,
        rtol=tol / 10,
    )
    twist = ss.signal(f"{secondary}.angle") - ss.signal(f"{primary}.angle")
    torque = ss.signal(f"{secondary}.torque")
    if max_order is not None:
        twist = order_filter(twist, max_order, revs)
        if secondary in asm.free_nodes:
            # the torque into the secondary as 000 obtains it, J_s·dω_s/dt of the measured speed: the
            # spectral derivative of the sampled speed keeps the impulses of rigid contacts, which the
            # sampled torque (finite between impacts) misses
            torque = m.inertia(secondary).inertia * order_derivative(
                ss.signal(f"{secondary}.speed"), max_order, revs, period
            )
        else:
            torque = order_filter(torque, max_order, revs)
    metrics = loop_metrics(twist, torque)
    balance = None
    driven = m.motions[0].node if m.motions else primary
    if energy:
        balance = energy_balance(
            asm, ss.states[0], float(ss.time[0]), period, driven=driven, rtol=_balance_rtol(ss, tol / 10)
        )
        work = balance.drive_work
    else:
        tq_in = -ss.signal(f"{driven}.torque")
        work = float(np.sum(0.5 * (tq_in[1:] + tq_in[:-1]) * np.diff(ss.signal(f"{driven}.angle"))))
    return HysteresisLoop(
        twist=twist,
        torque=torque,
        time=ss.time,
        amplitude=metrics.twist_amplitude,
        frequency=1.0 / period,
        pretwist=0.5 * (twist.max() + twist.min()),
        speed=m.speed,
        metrics=metrics,
        drive_work=work,
        steady_kind=ss.kind,
        converged=ss.converged,
        periods=ss.periods_integrated,
        contraction=ss.contraction,
        final_state=ss.final_state,
        energy=balance,
    )


@dataclass(frozen=True)
class CoexistingLoop:
    """One of several steady loops the rig can settle on at the same amplitude and frequency
    (analyses/coexisting.py): twist [rad], held-side torque [N·m], metrics, and the orbit's
    stability (None: reached by integration only, no multipliers), neutral multipliers (> 0: one
    member of a continuous family, e.g. a spring that sticks anywhere in its free angle), and the
    starts that reached it."""

    twist: np.ndarray
    torque: np.ndarray
    metrics: LoopMetrics
    stable: bool | None
    neutral: int
    basin_hits: int
    starts: tuple[str, ...]
    method: str

    def as_dict(self):
        return dict(
            twist_rad=self.twist,
            torque_Nm=self.torque,
            metrics=self.metrics.as_dict(),
            stable=self.stable,
            neutral=self.neutral,
            basin_hits=self.basin_hits,
            starts=list(self.starts),
            method=self.method,
        )


def coexisting_loops(
    model: Model,
    *,
    amplitude: float,
    frequency: float,
    pretwist: float = 0.0,
    speed: float | None = None,
    driven: str | None = None,
    held: str | None = None,
    free_angle: float = 5 * math.pi / 180,
    tol: float = 1e-5,
) -> tuple[CoexistingLoop, ...]:
    """Every distinct steady loop the multi-start search (coexisting.coexisting_solutions) finds for
    `model` on the torsion rig [rad, Hz, rad, rad/s, rad]; the loop hysteresis_loop returns is the
    one its cold start reaches, these are all that the starts reach. Largest torque amplitude first."""
    from .coexisting import coexisting_solutions

    driven, held = rig_sides(model, driven, held)
    rig = torsion_rig(
        model, amplitude=amplitude, frequency=frequency, pretwist=pretwist, speed=speed, driven=driven, held=held
    )
    res = coexisting_solutions(
        assemble(rig),
        1.0 / frequency,
        signal=f"{held}.torque",
        free_angle=free_angle,
        tol=tol,
        extra_signals=(f"{driven}.angle", f"{held}.angle"),
    )
    out = []
    for o in res.orbits:
        tw = o.extra[f"{driven}.angle"] - o.extra[f"{held}.angle"]
        out.append(
            CoexistingLoop(
                twist=tw,
                torque=o.values,
                metrics=loop_metrics(tw, o.values),
                stable=o.stable,
                neutral=o.neutral,
                basin_hits=o.basin_hits,
                starts=o.starts,
                method=o.method,
            )
        )
    return tuple(out)
