"""Nonlinear frequency response of smooth models: harmonic balance continued by pseudo-arclength.

The periodic response φ(t) of the free nodes is a truncated Fourier series (harmonic balance with
alternating frequency/time, analyses.harmonic_balance.AFTSystem); its coefficients u solve
R(u, λ) = 0 with λ the excitation frequency ω [rad/s], the mean speed Ω [rad/s] of an order-excited
model (response frequency q·Ω) or a model parameter at a fixed excitation frequency. The branch u(λ)
is followed through its folds by pseudo-arclength continuation (analyses.continuation.continue_branch)
and every point's stability comes from Hill's method (Floquet multipliers μ = e^{sT}; stable when all
|μ| < 1). The amplitude reported for a signal is the modulus of its first harmonic,
    A = sqrt(a1² + b1²),  a1 = (2/N)·Σ_j y_j·cos(ωt_j),  b1 = (2/N)·Σ_j y_j·sin(ωt_j)
in the signal's SI unit (rad for an angle, N·m for a torque).

Free-frequency harmonic balance (`limit_cycle`) solves for the coefficients and the unknown ω of a
self-excited (autonomous) oscillation together, with the phase condition b_1 = 0 on one node (the
first harmonic of that node is a pure cosine), as in NLvib's free-frequency mode (Krack & Gross,
*Harmonic Balance for Nonlinear Vibration Problems*, Springer 2019, §4.4).

Limitations: smooth models only (friction with stick–slip, rigid contacts and impacts need shooting);
no internal element states (fractional dampers); 1:1 response (the response period is the excitation
period — subharmonics are found only as period-doubling points, not followed).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import Cancelled, ModelError, ParameterError, SimulationError
from ..models.excitations import Harmonic, HarmonicTorque, OrderMotion, OrderTorque
from ..models.network import Model
from ..solvers import layout as L
from ..solvers.assembly import AssembledModel, assemble
from ..solvers.simulate import sample_signals
from .continuation import Branch, continue_branch, switch_branch
from .harmonic_balance import AFTSystem, is_hysteretic, kernel_accelerations

TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class ResponseFold:
    """A located fold (turning point) of a branch: the continuation value, the excitation frequency
    [Hz] and the signal's first-harmonic amplitude [SI] there."""

    value: float
    frequency_Hz: float
    amplitude: float


@dataclass(frozen=True)
class ResponseBifurcation:
    """A stability change between two points: kind ("fold", "period_doubling", "neimark_sacker"),
    the interpolated continuation value, excitation frequency [Hz] and amplitude [SI]."""

    kind: str
    value: float
    frequency_Hz: float
    amplitude: float


@dataclass(frozen=True)
class ResponseBranch:
    """One branch of periodic solutions in continuation order.

    values: the continuation variable in `parameter`'s unit (Hz for "frequency", rpm for "speed",
    the preset's unit for a model parameter); frequency_Hz: the excitation (response fundamental)
    frequency [Hz]; amplitude: first-harmonic amplitude of `signal` [SI]; stable: Hill's criterion;
    multipliers: the 2·n_f Floquet multipliers [-] per point; coefficients: [points, n_free, 2H+1]
    Fourier coefficients a0, a1, b1, ... of the free nodes' angles [rad]."""

    values: np.ndarray
    frequency_Hz: np.ndarray
    amplitude: np.ndarray
    stable: np.ndarray
    multipliers: np.ndarray
    coefficients: np.ndarray
    folds: tuple[ResponseFold, ...]
    bifurcations: tuple[ResponseBifurcation, ...]
    stop_reason: str
    #: response period in excitation periods: 1, or 2 for a branch switched onto at a period doubling
    #: (its `amplitude` is then the ω/2 component, the first harmonic of the period 2T, and
    #: `amplitude_excitation` the component at the excitation frequency ω) [-]
    period: int = 1
    amplitude_excitation: np.ndarray | None = None


@dataclass(frozen=True)
class FrequencyResponse:
    """Result of `frequency_response`: the branches (one for a continuation or a sweep), the signal,
    the continuation variable (`parameter`, `unit`), the method ("continuation" or "sweep") and the
    number of harmonics."""

    signal: str
    parameter: str
    unit: str
    method: str
    n_harmonics: int
    branches: tuple[ResponseBranch, ...]
    speed_rpm: float = 0.0
    notes: tuple[str, ...] = field(default=())

    @property
    def folds(self) -> tuple[ResponseFold, ...]:
        return tuple(f for b in self.branches for f in b.folds)


# ------------------------------------------------------------------ excitation bookkeeping


def _frequency_slots(asm: AssembledModel):
    """fp indices of the excitation frequencies that follow the swept frequency: HarmonicTorque
    records store f [Hz] at offset 2, Harmonic motion components ω [rad/s] at offset 2 of the component."""
    slots = []
    m = asm.model
    t_off = int(asm.ip[L.H_TORQUE_OFF])
    for j, tq in enumerate(m.torques):
        if isinstance(tq, HarmonicTorque):
            slots.append((int(asm.ip[t_off + L.TORQUE_ISTRIDE * j + 2]) + 2, 1.0 / TWO_PI))
    m_off = int(asm.ip[L.H_MOTION_OFF])
    for j, mo in enumerate(m.motions):
        p = int(asm.ip[m_off + L.MOTION_ISTRIDE * j + 2]) + 1  # after the offset value
        for comp in mo.components:
            if isinstance(comp, Harmonic):
                slots.append((p + 2, 1.0))
            # record lengths of the motion components (assembly._pack_motion)
            p += {"Harmonic": 4, "OrderMotion": 4, "CardanMotion": 3}.get(type(comp).__name__, 0) or (
                2 + 3 * len(getattr(comp, "time", ()))
            )
    return slots


def _has_order_excitation(model: Model) -> bool:
    return (
        any(isinstance(t, OrderTorque) and t.orders for t in model.torques)
        or any(isinstance(c, OrderMotion) for mo in model.motions for c in mo.components)
        or any(type(t).__name__ == "EngineTorque" for t in model.torques)
    )


def is_order_excited(model: Model) -> bool:
    """True when the model is excited by orders of its rotation (and by no time-harmonic excitation): a
    frequency response of it is a sweep in speed."""
    return (
        not any(isinstance(t, HarmonicTorque) for t in model.torques)
        and not any(isinstance(c, Harmonic) for mo in model.motions for c in mo.components)
        and _has_order_excitation(model)
    )


def _fundamental_order(model: Model) -> float:
    """Lowest excitation order q of which every order is a multiple (the response period 2π/(qΩ))."""
    orders = [q for t in model.torques if isinstance(t, OrderTorque) for q in t.orders]
    orders += [c.order for mo in model.motions for c in mo.components if isinstance(c, OrderMotion)]
    if any(type(t).__name__ == "EngineTorque" for t in model.torques):
        orders.append(0.5)  # a 4-stroke engine's cycle is two revolutions
    if not orders:
        raise ModelError("the model has no order excitation")
    q = min(orders)
    if any(abs(o / q - round(o / q)) > 1e-9 for o in orders):
        raise ParameterError("order", "the excitation orders are not multiples of one order; give order=", orders)
    return q


def _set_speed(asm: AssembledModel, omega_mean: float):
    asm.fp[L.F_OMEGA0] = omega_mean


# ------------------------------------------------------------------ the analysis


def frequency_response(
    model: Model | AssembledModel,
    *,
    signal: str,
    from_hz: float | None = None,
    to_hz: float | None = None,
    continuation: bool = True,
    n_harmonics: int = 5,
    max_points: int = 200,
    n_sweep: int = 101,
    step: float | None = None,
    step_max: float = 0.05,
    parameter: str | None = None,
    value_range: tuple[float, float] | None = None,
    model_for: Callable[[float], Model] | None = None,
    frequency_hz: float | None = None,
    speed_rpm: float | None = None,
    order: float | None = None,
    direction: int = 1,
    period_two: bool = False,
    progress=None,
    cancel=None,
) -> FrequencyResponse:
    """Nonlinear frequency response of a smooth `model` (see the module docstring).

    Frequency (default): λ = 2π·f from `from_hz` to `to_hz` [Hz]; the model's harmonic excitations
    (HarmonicTorque, Harmonic motions) follow f. An order-excited model (OrderTorque, OrderMotion,
    EngineTorque) is swept in speed instead: Ω = 2π·f/q for its fundamental order q (or `order`).
    Parameter: `parameter` names a model parameter continued over `value_range` [its unit] with
    `model_for(value) -> Model` building the model, at excitation frequency `frequency_hz` [Hz] (default:
    the model's own) or, order-excited, at `speed_rpm` [rpm]. continuation=False: a plain up-sweep of
    `n_sweep` points, each warm-started from the previous (it jumps where the branch folds).
    period_two=True (continuation only): at every period doubling located on the branch the period-2
    branch is switched onto and followed too (`period_two_branch`), one more branch each.
    """
    asm = model if isinstance(model, AssembledModel) else assemble(model)
    cols = asm.signal_columns()
    if signal not in cols:
        raise ParameterError("signal", f"unknown signal; choose one of {', '.join(cols)}", signal)
    if asm.n_free == 0:
        raise ModelError("nothing to solve: every node is prescribed")
    H = int(n_harmonics)
    if not 1 <= H <= 32:
        raise ParameterError("n_harmonics", "must be an integer in [1, 32]", n_harmonics)
    if int(max_points) < 2 or int(max_points) > 5000:
        raise ParameterError("max_points", "must be an integer in [2, 5000]", max_points)
    if not continuation and not 2 <= int(n_sweep) <= 5000:
        raise ParameterError("n_sweep", "must be an integer in [2, 5000]", n_sweep)
    # Jenkins elements (spring + Coulomb slider) are taken by AFT with their periodic return-map state;
    # other non-smooth elements are refused, by name
    hyst = is_hysteretic(asm)
    accel0 = kernel_accelerations(asm, hysteretic=hyst)
    del accel0
    slots = _frequency_slots(asm)
    order_excited = not slots and _has_order_excitation(asm.model)
    q = None
    if order_excited:
        q = float(order) if order is not None else _fundamental_order(asm.model)
        if not q > 0:
            raise ParameterError("order", "must be > 0", order)

    J = np.array([asm.model.inertia(n).inertia for n in asm.free_nodes])
    notes = []

    if parameter is None:
        if from_hz is None or to_hz is None:
            raise ParameterError("from_hz", "a frequency response needs from_hz and to_hz [Hz]")
        for nm, f in (("from_hz", from_hz), ("to_hz", to_hz)):
            if not (isinstance(f, (int, float)) and math.isfinite(f) and f > 0):
                raise ParameterError(nm, "must be a finite frequency > 0 Hz", f)
        if not from_hz < to_hz:
            raise ParameterError("from_hz", f"must be below to_hz ({to_hz:g} Hz)", from_hz)
        if not slots and not order_excited:
            raise ModelError(
                "the model has no harmonic excitation whose frequency could be swept "
                "(HarmonicTorque, Harmonic motion) and no order excitation"
            )
        if order_excited:
            # λ = mean speed Ω [rad/s]; the response (and excitation) frequency is q·Ω
            def setup(lam):
                _set_speed(asm, lam)
                return asm, q * lam

            lam_a, lam_b = TWO_PI * from_hz / q, TWO_PI * to_hz / q
            pname, unit = "speed", "rpm"
            to_value = lambda lam: lam * 60 / TWO_PI  # noqa: E731
            freq_of = lambda lam: q * lam / TWO_PI  # noqa: E731
            notes.append(f"order-excited model: swept in speed, excitation frequency = {q:g} × speed")
        else:

            def setup(lam):
                for idx, fac in slots:
                    asm.fp[idx] = lam * fac
                return asm, lam

            lam_a, lam_b = TWO_PI * from_hz, TWO_PI * to_hz
            pname, unit = "frequency", "Hz"
            to_value = lambda lam: lam / TWO_PI  # noqa: E731
            freq_of = to_value
    else:
        if model_for is None:
            raise ParameterError("parameter", "continuing a model parameter needs model_for(value) -> Model")
        if value_range is None or len(value_range) != 2 or not value_range[0] < value_range[1]:
            raise ParameterError("value_range", "must be (low, high) with low < high", value_range)
        lam_a, lam_b = float(value_range[0]), float(value_range[1])
        if order_excited:
            if speed_rpm is None or not speed_rpm > 0:
                raise ParameterError("speed_rpm", "an order-excited model needs the speed [rpm] > 0", speed_rpm)
            omega_fixed = q * speed_rpm * TWO_PI / 60
        else:
            if not slots:
                raise ModelError("the model has no harmonic excitation (HarmonicTorque, Harmonic motion)")
            f_fix = frequency_hz if frequency_hz is not None else _model_frequency(asm)
            if not (math.isfinite(f_fix) and f_fix > 0):
                raise ParameterError("frequency_hz", "must be > 0 Hz", f_fix)
            omega_fixed = TWO_PI * f_fix
        cache: dict[float, AssembledModel] = {}

        def setup(lam):
            a = cache.get(lam)
            if a is None:
                a = assemble(model_for(lam))
                if a.ip.shape != asm.ip.shape or not np.array_equal(a.ip, asm.ip):
                    raise ModelError(
                        f"parameter {parameter}: the model's structure changes with its value "
                        f"({lam:g}); continuation needs one layout"
                    )
                if order_excited:
                    _set_speed(a, omega_fixed / q)
                else:
                    for idx, fac in _frequency_slots(a):
                        a.fp[idx] = omega_fixed * fac
                if len(cache) > 16:
                    cache.clear()
                cache[lam] = a
            return a, omega_fixed

        pname, unit = parameter, ""
        to_value = lambda lam: lam  # noqa: E731
        freq_of = lambda lam: omega_fixed / TWO_PI  # noqa: E731

    def accel(t, X, V, lam):
        a, _ = setup(lam)
        hit = raw_accel.get(id(a))
        # the entry keeps its model alive and is checked by identity: an id is reused once freed
        f = hit[1] if hit is not None and hit[0] is a else _new_accel(a)
        return f(t, X, V, lam)

    raw_accel: dict[int, tuple] = {}

    def _new_accel(a):
        f = kernel_accelerations(a, hysteretic=hyst)
        if len(raw_accel) > 32:
            raw_accel.clear()
        raw_accel[id(a)] = (a, f)
        return f

    if hyst:
        # the slider's turning points fall between samples: 512 samples put the sampled extremes
        # within 1 − cos(π/512) ≈ 2e-5 of the true ones
        system = AFTSystem(accel, J, H, n_samples=max(8 * H + 8, 512), local=False)
        notes.append(
            "Jenkins (hysteretic) elements: AFT with the periodic slider state; stability not "
            "computed (Hill's method needs sample-wise tangents — use shooting)"
        )
    else:
        system = AFTSystem(accel, J, H)
    n = system.nf * system.m

    def omega_of(lam):
        return setup(lam)[1]

    def residual(u, lam):
        return system.residual(u, omega_of(lam), lam)

    last = {}

    def jacobian(u, lam):
        om = omega_of(lam)
        if hyst:
            Ju = system.jacobian(u, om, lam)
            hl = 1e-7 * max(abs(lam), 1e-3)
            Jl = (system.residual(u, omega_of(lam + hl), lam + hl) - system.residual(u, om, lam)) / hl
            omega_of(lam)
            return Ju, Jl
        tg = system.tangents(u, om, lam)
        Ju = system.jacobian(u, om, lam, tg)
        hl = 1e-7 * max(abs(lam), 1e-3)
        Jl = (system.residual(u, omega_of(lam + hl), lam + hl) - system.residual(u, om, lam)) / hl
        omega_of(lam)  # restore the excitation of λ (setup writes in place)
        last["key"] = (u.tobytes(), lam)
        last["val"] = (tg, Ju)
        return Ju, Jl

    def stability(u, lam, Ju):
        om = omega_of(lam)
        if last.get("key") == (u.tobytes(), lam):
            tg, Ju_ = last["val"]
        else:
            tg = system.tangents(u, om, lam)
            Ju_ = system.jacobian(u, om, lam, tg)
        _, mu = system.hill(u, om, lam, tangents=tg, jac=Ju_)
        return bool(np.max(np.abs(mu)) < 1 + 1e-7), mu

    # the first point: Newton at λ_a from rest (the mean angles of the rest state)
    lam0 = lam_a if direction > 0 else lam_b
    u0 = np.zeros((system.nf, system.m))
    u0[:, 0] = asm.y0[: asm.n_free]
    u0 = u0.reshape(-1)
    f_scale = max(1e-12, float(np.max(np.abs(residual(np.zeros(n), lam0)))))
    tol = 1e-9 * max(f_scale, 1e-3)
    u_first, ok = _newton(residual, jacobian, u0, lam0, tol)
    if not ok:
        raise SimulationError(f"harmonic balance did not converge at the start ({to_value(lam0):g} {unit})")

    # the arclength weighs the coefficients by one amplitude scale: the larger of the two ends' responses
    # (the start alone may be a weak response far from the resonance and overweigh the state)
    # (and, should the branch climb higher in between, continue_branch rescales by osc_max as it goes)
    def osc_max(u):
        return float(np.max(np.abs(u.reshape(system.nf, system.m)[:, 1:])))

    u_scale = max(osc_max(u_first), 1e-9)
    if period_two and (not continuation or hyst):
        raise ParameterError(
            "period_two", "period-2 branches need continuation (not a sweep) of a smooth model (Hill's stability)"
        )
    u_end, ok_end = _newton(residual, jacobian, u_first.copy(), lam_b if direction > 0 else lam_a, tol, max_iter=15)
    if ok_end:
        u_scale = max(u_scale, osc_max(u_end))

    if continuation:
        br = continue_branch(
            residual,
            u_first,
            lam0,
            jacobian=jacobian,
            step=min(0.02, step_max) if step is None else step,
            step_min=1e-6,
            step_max=step_max,
            lam_range=(lam_a, lam_b),
            max_points=max_points,
            direction=int(direction),
            u_scale=u_scale,
            lam_scale=lam_b - lam_a,
            tol=tol,
            stability=None if hyst else stability,
            progress=progress,
            cancel=cancel,
            u_norm=osc_max,
        )
        method = "continuation"
    else:
        br = _sweep(
            residual, jacobian, None if hyst else stability, u_first, lam_a, lam_b, int(n_sweep), tol, progress, cancel
        )
        method = "sweep"

    branches = [_response_branch(br, asm, setup, system, signal, to_value, freq_of)]
    if period_two:
        pds = [b for b in br.bifurcations if b.kind == "period_doubling"]
        system2 = AFTSystem(accel, J, 2 * H)

        def residual2(u, lam):
            return system2.residual(u, omega_of(lam) / 2, lam)

        def jacobian2(u, lam):
            om = omega_of(lam)
            Ju = system2.jacobian(u, om / 2, lam)
            hl = 1e-7 * max(abs(lam), 1e-3)
            Jl = (system2.residual(u, omega_of(lam + hl) / 2, lam + hl) - system2.residual(u, om / 2, lam)) / hl
            omega_of(lam)
            return Ju, Jl

        def stability2(u, lam, Ju):
            _, mu = system2.hill(u, omega_of(lam) / 2, lam)
            return bool(np.max(np.abs(mu)) < 1 + 1e-7), mu

        def osc_max2(u):
            return float(np.max(np.abs(u.reshape(system2.nf, system2.m)[:, 1:])))

        for k, pd in enumerate(pds):
            if cancel is not None and cancel():
                raise Cancelled("frequency response cancelled")
            try:
                br2 = switch_branch(
                    residual2,
                    doubled_period_coefficients(pd.u, system.nf, H),
                    pd.lam,
                    jacobian=jacobian2,
                    offset=0.05,
                    u_scale=u_scale,
                    tol=tol,
                    lam_range=(lam_a, lam_b),
                    step=min(0.02, step_max) if step is None else step,
                    step_min=1e-6,
                    step_max=step_max,
                    max_points=max_points,
                    lam_scale=lam_b - lam_a,
                    stability=stability2,
                    u_norm=osc_max2,
                    cancel=cancel,
                    progress=None
                    if progress is None
                    else (lambda f, msg, k=k: progress(f, f"period-2 branch {k + 1} of {len(pds)}: {msg}")),
                )
            except (ParameterError, SimulationError) as exc:
                notes.append(f"period-2 branch at {to_value(pd.lam):.6g} {unit} not followed: {exc}")
                continue
            branches.append(_response_branch(br2, asm, setup, system2, signal, to_value, freq_of, period=2))
        if not pds:
            notes.append("no period doubling on the branch: no period-2 branch")
    return FrequencyResponse(
        signal=signal,
        parameter=pname,
        unit=unit,
        method=method,
        n_harmonics=H,
        branches=tuple(branches),
        speed_rpm=float(asm.fp[L.F_OMEGA0]) * 60 / TWO_PI if not order_excited else float("nan"),
        notes=tuple(notes),
    )


def _model_frequency(asm: AssembledModel) -> float:
    for tq in asm.model.torques:
        if isinstance(tq, HarmonicTorque):
            return tq.frequency
    for mo in asm.model.motions:
        for c in mo.components:
            if isinstance(c, Harmonic):
                return c.frequency
    raise ModelError("the model has no harmonic excitation")


def _newton(residual, jacobian, u, lam, tol, max_iter: int = 40):
    """Newton at fixed λ with a backtracking line search on ‖R‖₂; when no step shorter than the Newton
    step lowers ‖R‖ (a local minimum of ‖R‖ near a fold) the full step is taken once in a while so the
    iteration can leave that valley."""
    r = residual(u, lam)
    stalled = 0
    for _ in range(max_iter):
        Ju, _ = jacobian(u, lam)
        du = np.linalg.lstsq(Ju, -r, rcond=None)[0]
        step = 1.0
        nr = np.linalg.norm(r)
        for _ in range(10):
            ut = u + step * du
            rt = residual(ut, lam)
            if np.linalg.norm(rt) < nr:
                break
            step *= 0.5
        else:
            stalled += 1
            step = 1.0 if stalled % 2 else 0.1
            ut = u + step * du
            rt = residual(ut, lam)
        if not np.all(np.isfinite(rt)):
            return u, False
        u, r = ut, rt
        if np.max(np.abs(r)) < tol and np.max(np.abs(step * du)) < 1e-7 * max(1e-6, np.max(np.abs(u))):
            return u, True
        if np.max(np.abs(r)) < 1e-3 * tol:
            return u, True
    return u, bool(np.max(np.abs(r)) < tol)


def _sweep(residual, jacobian, stability, u, lam_a, lam_b, n, tol, progress, cancel) -> Branch:
    """Natural-parameter sweep λ_a → λ_b, each point warm-started from the previous one."""
    from .continuation import BranchPoint

    pts = []
    for i, lam in enumerate(np.linspace(lam_a, lam_b, n)):
        if cancel is not None and cancel():
            raise Cancelled("frequency sweep cancelled")
        # a sweep past a fold has no solution nearby: like the physical sweep it jumps, here to the
        # solution Newton finds from a smaller response (the previous one scaled down, then rest)
        for guess in (u, 0.5 * u, 0.2 * u, np.zeros_like(u)):
            u_new, ok = _newton(residual, jacobian, guess, float(lam), tol)
            if ok:
                break
        if not ok:
            raise SimulationError(f"harmonic balance did not converge in the sweep at λ = {lam:g}")
        u = u_new
        if stability is None:
            st, mu = None, None
        else:
            Ju, _ = jacobian(u, float(lam))
            st, mu = stability(u, float(lam), Ju)
        pts.append(
            BranchPoint(
                u=u.copy(),
                lam=float(lam),
                tangent_lam=1.0,
                iterations=0,
                stable=st,
                multipliers=None if mu is None else np.asarray(mu),
            )
        )
        if progress is not None:
            progress((i + 1) / n, f"point {i + 1} of {n}")
    return Branch(points=tuple(pts), folds=(), bifurcations=(), stop_reason="lam_range")


def doubled_period_coefficients(u: np.ndarray, nf: int, H: int) -> np.ndarray:
    """Coefficients of a T-periodic solution (H harmonics of ω) written in 2H harmonics of ω/2: harmonic k
    of ω is harmonic 2k of ω/2, the odd ones are zero (the start of a period-2 branch) [rad]."""
    C = np.asarray(u, float).reshape(nf, 2 * H + 1)
    C2 = np.zeros((nf, 4 * H + 1))
    C2[:, 0] = C[:, 0]
    for k in range(1, H + 1):
        C2[:, 2 * (2 * k) - 1] = C[:, 2 * k - 1]
        C2[:, 2 * (2 * k)] = C[:, 2 * k]
    return C2.reshape(-1)


def first_harmonic_amplitudes(
    asm: AssembledModel, system: AFTSystem, u: np.ndarray, omega: float, column: int, harmonic: int = 1
) -> float:
    """Amplitude of harmonic `harmonic` (of the system's base frequency ω) of signal column `column` for
    coefficients u at ω [SI unit of the signal]."""
    C = u.reshape(system.nf, system.m)
    t = system.times(omega)
    X, V = system._xv(C, omega)
    y = np.zeros((t.size, asm.n_state))
    nf = asm.n_free
    y[:, :nf] = X
    y[:, nf : 2 * nf] = V
    sig = sample_signals(asm, t, y)[:, column]
    c = system.P[2 * harmonic - 1] @ sig
    s = system.P[2 * harmonic] @ sig
    return float(math.hypot(c, s))


def _response_branch(br: Branch, asm, setup, system, signal, to_value, freq_of, period: int = 1) -> ResponseBranch:
    col = asm.signal_columns().index(signal)

    def amp(u, lam, harmonic=1):
        a, om = setup(lam)
        return first_harmonic_amplitudes(a, system, u, om / period, col, harmonic)

    amps = np.array([amp(p.u, p.lam) for p in br.points])
    folds = tuple(
        ResponseFold(value=float(to_value(f.lam)), frequency_Hz=float(freq_of(f.lam)), amplitude=amp(f.u, f.lam))
        for f in br.folds
    )
    bifs = tuple(
        ResponseBifurcation(
            kind=b.kind, value=float(to_value(b.lam)), frequency_Hz=float(freq_of(b.lam)), amplitude=amp(b.u, b.lam)
        )
        for b in br.bifurcations
    )
    return ResponseBranch(
        values=np.array([to_value(p.lam) for p in br.points]),
        frequency_Hz=np.array([freq_of(p.lam) for p in br.points]),
        amplitude=amps,
        stable=np.array([None if p.stable is None else bool(p.stable) for p in br.points]),
        multipliers=np.array(
            [p.multipliers if p.multipliers is not None else np.full(2 * system.nf, np.nan) for p in br.points]
        ),
        coefficients=np.array([p.u.reshape(system.nf, system.m) for p in br.points]),
        folds=folds,
        bifurcations=bifs,
        stop_reason=br.stop_reason,
        period=period,
        amplitude_excitation=None if period == 1 else np.array([amp(p.u, p.lam, period) for p in br.points]),
    )


def frequency_response_json(res: FrequencyResponse) -> dict:
    """The one JSON form of a FrequencyResponse (CLI and API): branches {period, label, points, folds,
    bifurcations, stop_reason} with points {value, frequency_Hz, amplitude, stable, max_multiplier} (a
    period-2 branch's points also carry amplitude_excitation), folds {frequency_Hz, amplitude, value}."""

    def finite(x):
        return float(x) if math.isfinite(float(x)) else None

    out_b = []
    for b in res.branches:
        pts = [
            {
                "value": finite(v),
                "frequency_Hz": finite(f),
                "amplitude": finite(a),
                "stable": None if s is None else bool(s),
                "max_multiplier": None if not np.all(np.isfinite(np.abs(m))) else finite(np.max(np.abs(m))),
            }
            for v, f, a, s, m in zip(b.values, b.frequency_Hz, b.amplitude, b.stable, b.multipliers)
        ]
        if b.period != 1 and b.amplitude_excitation is not None:
            for p, ae in zip(pts, b.amplitude_excitation):
                p["amplitude_excitation"] = finite(ae)
        out_b.append(
            {
                "period": int(b.period),
                "label": "period 1" if b.period == 1 else f"period {b.period}",
                "points": pts,
                "stop_reason": b.stop_reason,
                "folds": [
                    {"value": finite(f.value), "frequency_Hz": finite(f.frequency_Hz), "amplitude": finite(f.amplitude)}
                    for f in b.folds
                ],
                "bifurcations": [
                    {
                        "kind": x.kind,
                        "value": finite(x.value),
                        "frequency_Hz": finite(x.frequency_Hz),
                        "amplitude": finite(x.amplitude),
                    }
                    for x in b.bifurcations
                ],
            }
        )
    return {
        "signal": res.signal,
        "parameter": res.parameter,
        "unit": res.unit,
        "method": res.method,
        "n_harmonics": res.n_harmonics,
        "branches": out_b,
        "folds": [
            {"value": finite(f.value), "frequency_Hz": finite(f.frequency_Hz), "amplitude": finite(f.amplitude)}
            for f in res.folds
        ],
        "notes": list(res.notes),
    }


# ------------------------------------------------------------------ free-frequency harmonic balance


@dataclass(frozen=True)
class LimitCycle:
    """A self-excited periodic solution: its angular frequency ω [rad/s], Fourier coefficients
    [n_free, 2H+1] (a0, a1, b1, ...) [rad] with b1 = 0 on `phase_node`, the Floquet exponents s [1/s]
    and multipliers μ [-] from Hill's method (one of them the trivial μ = 1 of the phase shift), and
    `stable`: every other multiplier inside the unit circle."""

    omega: float
    coefficients: np.ndarray
    exponents: np.ndarray
    multipliers: np.ndarray
    stable: bool
    residual: float

    @property
    def frequency_Hz(self) -> float:
        return self.omega / TWO_PI

    def amplitude(self, node: int = 0) -> float:
        """First-harmonic amplitude of the angle of free node `node` [rad]."""
        return float(math.hypot(self.coefficients[node, 1], self.coefficients[node, 2]))


def _autonomous(system: AFTSystem, phase_node: int):
    n = system.nf * system.m
    i_phase = phase_node * system.m + 2  # b1 of the phase node

    def residual(u, lam):
        return np.concatenate([system.residual(u[:n], u[n], lam), [u[i_phase]]])

    def jacobian(u, lam):
        C, om = u[:n], u[n]
        Ju = np.zeros((n + 1, n + 1))
        Ju[:n, :n] = system.jacobian(C, om, lam)
        r0 = system.residual(C, om, lam)
        h = 1e-7 * max(abs(om), 1e-6)
        Ju[:n, n] = (system.residual(C, om + h, lam) - r0) / h
        Ju[n, i_phase] = 1.0
        if lam is None:
            Jl = np.zeros(n + 1)
        else:
            hl = 1e-7 * max(abs(lam), 1e-3)
            Jl = np.concatenate([(system.residual(C, om, lam + hl) - r0) / hl, [0.0]])
        return Ju, Jl

    return residual, jacobian, n


def _limit_cycle_stability(system, C, omega, lam):
    s, mu = system.hill(C, omega, lam)
    # the phase-shift mode: the exponent nearest 0 (μ = 1) belongs to the orbit itself
    trivial = int(np.argmin(np.abs(s)))
    others = np.delete(mu, trivial)
    return s, mu, bool(others.size == 0 or np.max(np.abs(others)) < 1 + 1e-7)


def limit_cycle(
    accel,
    inertia,
    *,
    omega_guess: float,
    amplitude_guess: float,
    n_harmonics: int = 7,
    phase_node: int = 0,
    lam=None,
    tol: float = 1e-10,
    max_iter: int = 40,
) -> LimitCycle:
    """Self-excited periodic solution of J·φ̈ = J·a(t, φ, φ̇; λ) (autonomous: a independent of t) by
    free-frequency harmonic balance: unknowns the coefficients and ω, closed by the phase condition
    b1 = 0 on `phase_node` (see the module docstring). accel(t, X, V, lam) -> A as for AFTSystem;
    omega_guess [rad/s] and amplitude_guess [rad] start Newton from φ = A·cos ωt on every node."""
    if not (math.isfinite(omega_guess) and omega_guess > 0):
        raise ParameterError("omega_guess", "must be a finite angular frequency > 0 rad/s", omega_guess)
    if not (math.isfinite(amplitude_guess) and amplitude_guess > 0):
        raise ParameterError(
            "amplitude_guess", "must be > 0 (a zero amplitude is the trivial rest solution)", amplitude_guess
        )
    system = AFTSystem(accel, inertia, n_harmonics)
    if not 0 <= phase_node < system.nf:
        raise ParameterError("phase_node", f"must be a free-node index in [0, {system.nf - 1}]", phase_node)
    residual, jacobian, n = _autonomous(system, phase_node)
    u = np.zeros(n + 1)
    C0 = np.zeros((system.nf, system.m))
    C0[:, 1] = amplitude_guess
    u[:n] = C0.reshape(-1)
    u[n] = omega_guess
    scale = max(1e-12, float(np.max(np.abs(system.J))) * amplitude_guess * omega_guess**2)
    u, ok = _newton(residual, jacobian, u, lam, tol * scale, max_iter=max_iter)
    C, om = u[:n].reshape(system.nf, system.m), float(u[n])
    res = float(np.max(np.abs(residual(u, lam)))) / scale
    if not ok or not om > 0:
        raise SimulationError(
            f"free-frequency harmonic balance did not converge (residual {res:.3g}, ω = {om:.6g} rad/s)"
        )
    if np.max(np.abs(C[:, 1:])) < 1e-9 * amplitude_guess:
        raise SimulationError(
            "free-frequency harmonic balance converged to the rest solution: start from a larger amplitude_guess"
        )
    s, mu, stable = _limit_cycle_stability(system, C.reshape(-1), om, lam)
    return LimitCycle(omega=om, coefficients=C, exponents=s, multipliers=mu, stable=stable, residual=res)


def continue_limit_cycle(
    accel,
    inertia,
    start: LimitCycle,
    lam0: float,
    lam_range: tuple[float, float],
    *,
    phase_node: int = 0,
    max_points: int = 100,
    step: float = 0.02,
    step_max: float = 0.1,
    progress=None,
    cancel=None,
) -> Branch:
    """Follow a limit cycle in the parameter λ of accel(t, X, V, λ) by pseudo-arclength continuation.
    The branch's points carry u = (coefficients flattened, ω) and the Hill multipliers (trivial one
    included; `stable` ignores it)."""
    H = (start.coefficients.shape[1] - 1) // 2
    system = AFTSystem(accel, inertia, H)
    residual, jacobian, n = _autonomous(system, phase_node)
    u0 = np.concatenate([start.coefficients.reshape(-1), [start.omega]])
    u_scale = np.full(n + 1, max(float(np.max(np.abs(start.coefficients[:, 1:]))), 1e-9))
    u_scale[n] = start.omega

    def stability(u, lam, Ju):
        _, mu, st = _limit_cycle_stability(system, u[:n], u[n], lam)
        return st, mu

    # Newton tolerance on the residual torques, relative to the inertia torque J·A·ω² of the cycle
    tol = 1e-9 * max(1e-12, float(np.max(system.J)) * float(u_scale[0]) * start.omega**2)
    return continue_branch(
        residual,
        u0,
        lam0,
        jacobian=jacobian,
        step=step,
        step_max=step_max,
        lam_range=lam_range,
        max_points=max_points,
        u_scale=u_scale,
        lam_scale=lam_range[1] - lam_range[0],
        tol=tol,
        stability=stability,
        progress=progress,
        cancel=cancel,
    )
