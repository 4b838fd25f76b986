"""simulate(): time integration of a model, returning a SimulationResult (named arrays, SI units).

The compiled integrators run between output chunks; between chunks the progress callback is called
and a cancel request is honoured, so long runs are observable and stoppable from the API.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import Cancelled, ParameterError, SimulationDiverged, SimulationError, StepSizeTooSmall, check_cancel
from ..models.network import Model
from ..signals import SignalColumns
from . import layout as L
from .assembly import AssembledModel, assemble
from .integrators import dopri5, rodas4
from .kernel import evaluate_samples

METHODS = ("auto", "dopri5", "rodas4")
# element rates above ~10 kHz make `auto` pick the implicit method. An explicit DOPRI5 step costs 6
# right-hand sides and is stable up to h·λ ≈ 3.3; a RODAS4 step costs n + 6 of them (finite-difference
# Jacobian) plus an LU. Measured on driveline-4cyl (λ ≈ 2.4 kHz·2π, n = 18): DOPRI5 is 20× faster,
# so the switch pays only for rates well above the accuracy-driven step (fractional poles, rigid-ish
# contacts at ~100 kHz).
STIFF_RATE = 2 * math.pi * 10_000.0

ProgressFn = Callable[[float, str], object]


@dataclass(frozen=True)
class IntegrationStats:
    method: str
    steps: int
    rejected: int
    rhs_evaluations: int
    jacobians: int
    wall_time: float  # [s]
    events: int = 0  # located mode events: contact closings (impacts), friction stick/slip changes
    event_log: tuple = ()  # (time [s], element, new mode) when asked for with event_log=N
    chattering_steps: int = 0  # steps taken whole because located events chattered (integrators.CHATTER_EVENTS)
    impacts: int = 0  # rigid-contact impacts (kernel.apply_impacts)
    impact_loss: float = 0.0  # energy the impacts dissipated, Σ p·(δ̇⁻ + δ̇⁺)/2 [J]
    impulse_work: float = 0.0  # work of the impulses on prescribed nodes and the ground (rotating frame) [J]

    def as_dict(self):
        return dict(
            method=self.method,
            steps=self.steps,
            rejected=self.rejected,
            rhs_evaluations=self.rhs_evaluations,
            jacobians=self.jacobians,
            wall_time_s=self.wall_time,
            events=self.events,
            chattering_steps=self.chattering_steps,
            impacts=self.impacts,
            impact_loss_J=self.impact_loss,
            impulse_work_J=self.impulse_work,
        )


@dataclass(frozen=True)
class SimulationResult(SignalColumns):
    """Time history of a simulation. `time` [s]; `states` rows per sample (see `state_names`);
    `signals` columns (see `signal_names`): for every node `<node>.angle` (deviation from the mean
    rotation) [rad], `.speed` (absolute) [rad/s], `.acceleration` [rad/s²], `.torque` (net torque on
    the node) [N·m]; for every element `<element>.torque` [N·m], `.twist` [rad], `.twist_rate`
    [rad/s], `.capacity` (friction capacity) [N·m], `.state` (stuck = 1, stopper in contact, ...).
    """

    model_name: str
    time: np.ndarray
    states: np.ndarray
    state_names: tuple[str, ...]
    signals: np.ndarray
    signal_names: tuple[str, ...]
    stats: IntegrationStats
    final_state: np.ndarray

    def angle(self, node):
        return self.signal(f"{node}.angle")

    def speed(self, node):
        return self.signal(f"{node}.speed")

    def acceleration(self, node):
        return self.signal(f"{node}.acceleration")

    def node_torque(self, node):
        return self.signal(f"{node}.torque")

    def torque(self, element):
        return self.signal(f"{element}.torque")

    def twist(self, element):
        return self.signal(f"{element}.twist")

    def relative_angle(self, a, b):
        """θ_a − θ_b [rad] (deviations: the mean rotation cancels for equal ratios)."""
        return self.angle(a) - self.angle(b)

    def to_dict(self, signals: list[str] | None = None, *, include_states: bool = False):
        names = list(self.signal_names) if signals is None else list(signals)
        out = {
            "model": self.model_name,
            "time_s": self.time.tolist(),
            "signals": {n: self.signal(n).tolist() for n in names},
            "stats": self.stats.as_dict(),
        }
        if include_states:
            out["states"] = {n: self.states[:, i].tolist() for i, n in enumerate(self.state_names)}
        return out


def choose_method(asm: AssembledModel, method: str) -> str:
    if method not in METHODS:
        raise ParameterError("method", f"must be one of {', '.join(METHODS)}", method)
    if method != "auto":
        return method
    return "rodas4" if asm.stiffness_estimate > STIFF_RATE else "dopri5"


def integrate(
    asm: AssembledModel,
    y0: np.ndarray,
    t0: float,
    t_end: float,
    t_out: np.ndarray,
    *,
    method: str = "auto",
    rtol: float = 1e-6,
    atol: np.ndarray | float | None = None,
    max_step: float | None = None,
    fixed_step: float | None = None,
    max_steps: int = 50_000_000,
    h0: float = 0.0,
    progress: ProgressFn | None = None,
    cancel=None,
    chunks: int | None = None,
    work: np.ndarray | None = None,
    land_on_output: bool | None = None,
    event_log: int = 0,
):
    """Low-level integration of an assembled model: returns (y_out, y_final, stats, h_last).

    Raises SimulationDiverged / StepSizeTooSmall / Cancelled; never returns non-finite numbers."""
    method = choose_method(asm, method)
    _check_tolerances(rtol, atol, max_step, fixed_step, t0, t_end)
    n = asm.n_state
    y0 = np.ascontiguousarray(y0, dtype=float)
    if y0.shape != (n,):
        raise ParameterError("initial_state", f"must have {n} entries ({', '.join(asm.state_names)})")
    if not np.all(np.isfinite(y0)):
        raise ParameterError("initial_state", "must be finite")
    if atol is None:
        atol_v = rtol * asm.state_scale
    else:
        atol_v = np.broadcast_to(np.asarray(atol, dtype=float), (n,)).copy()
    t_out = np.ascontiguousarray(t_out, dtype=float)
    y_out = np.zeros((t_out.size, n))
    if n == 0:  # everything prescribed: nothing to integrate
        st = IntegrationStats(method=method, steps=0, rejected=0, rhs_evaluations=0, jacobians=0, wall_time=0.0)
        return y_out, y0, st, 0.0
    hmax = float(max_step) if max_step else float(t_end - t0)
    fixed = fixed_step is not None
    h = float(fixed_step) if fixed else float(h0)
    stats = np.zeros(L.N_STATS)
    evlog = np.zeros((max(int(event_log), 0), 3))
    work = asm.work() if work is None else work
    kernel = dopri5 if method == "dopri5" else rodas4
    land = (method == "rodas4" and not fixed) if land_on_output is None else bool(land_on_output)
    want_chunks = chunks if chunks is not None else (40 if (progress is not None or cancel is not None) else 1)
    want_chunks = max(1, int(want_chunks))
    edges = np.linspace(t0, t_end, want_chunks + 1)
    y = y0
    started = _time.perf_counter()
    lo = 0
    for c in range(want_chunks):
        ta, tb = edges[c], edges[c + 1]
        hi = np.searchsorted(t_out, tb, side="right") if c < want_chunks - 1 else t_out.size
        sub_t = t_out[lo:hi]
        sub_y = np.zeros((sub_t.size, n))
        status, y = kernel(
            asm.ip,
            asm.fp,
            work,
            ta,
            tb,
            y,
            sub_t,
            rtol,
            atol_v,
            h,
            hmax,
            max_steps,
            fixed,
            sub_y,
            stats,
            asm.state_limit,
            land,
            evlog,
        )
        if sub_t.size:
            y_out[lo:hi] = sub_y
        lo = hi
        if status != L.ST_OK:
            _raise_status(status, stats, asm, method)
        if not fixed:
            h = stats[L.S_H] if stats[L.S_H] > 0 else h
        if progress is not None:
            ret = progress((c + 1) / want_chunks, f"simulated {tb - t0:.4g} of {t_end - t0:.4g} s")
            if ret is False:
                raise Cancelled("simulation cancelled by the progress callback")
        check_cancel(cancel, "simulation")
    wall = _time.perf_counter() - started
    st = IntegrationStats(
        method=method,
        steps=int(stats[L.S_NSTEP]),
        rejected=int(stats[L.S_NREJ]),
        rhs_evaluations=int(stats[L.S_NFEV]),
        jacobians=int(stats[L.S_NJAC]),
        wall_time=wall,
        events=int(stats[L.S_NEVENT]),
        chattering_steps=int(stats[L.S_NCHATTER]),
        impacts=int(stats[L.S_NIMPACT]),
        impact_loss=float(stats[L.S_IMPACT_LOSS]),
        impulse_work=float(stats[L.S_IMPULSE_WORK]),
    )
    if event_log:
        n_log = min(int(stats[L.S_NLOG]), evlog.shape[0])
        st = dataclasses.replace(
            st,
            event_log=tuple(
                (float(evlog[k, 0]), asm.element_names[int(evlog[k, 1])], int(evlog[k, 2])) for k in range(n_log)
            ),
        )
    return y_out, y, st, float(stats[L.S_H])


def _check_tolerances(rtol, atol, max_step, fixed_step, t0, t_end):
    if not (
        isinstance(rtol, (int, float)) and not isinstance(rtol, bool) and math.isfinite(rtol) and 1e-13 <= rtol <= 0.1
    ):
        raise ParameterError("rtol", "must be a number in [1e-13, 0.1]", rtol)
    if atol is not None and not np.all(np.isfinite(np.asarray(atol, float)) & (np.asarray(atol, float) > 0)):
        raise ParameterError("atol", "must be positive and finite", atol)
    if max_step is not None and not (math.isfinite(max_step) and max_step > 0):
        raise ParameterError("max_step", "must be > 0", max_step)
    if fixed_step is not None and not (math.isfinite(fixed_step) and fixed_step > 0):
        raise ParameterError("fixed_step", "must be > 0", fixed_step)
    if not (math.isfinite(t0) and math.isfinite(t_end) and t_end > t0):
        raise ParameterError("duration", "must be > 0 and finite", t_end - t0)
    if fixed_step is not None and (t_end - t0) / fixed_step > 5e8:
        raise ParameterError("fixed_step", "gives more than 5e8 steps", fixed_step)


def _raise_status(status, stats, asm, method):
    t = float(stats[L.S_T])
    if status == L.ST_DIVERGED:
        i = int(stats[L.S_BADSTATE])
        name = asm.state_names[i] if 0 <= i < len(asm.state_names) else f"state {i}"
        raise SimulationDiverged(t, f"{name} left its finite range (non-finite or |value| > {asm.state_limit[i]:g})")
    if status == L.ST_STEPSIZE:
        raise StepSizeTooSmall(
            f"{method}: step size fell below 1e-14·t at t = {t:.6g} s "
            "(a discontinuity the error control cannot resolve, or a stiff model "
            "on the explicit method: try method='rodas4')"
        )
    if status == L.ST_MAXSTEPS:
        raise SimulationError(
            f"{method}: too many steps before t = {t:.6g} s (raise max_steps or use the "
            "implicit method for stiff models)"
        )
    raise SimulationError(f"integrator status {status}")


def output_times(t0: float, t_end: float, output_step: float | None, n_output: int | None) -> np.ndarray:
    if output_step is not None and n_output is not None:
        raise ParameterError("output_step", "give output_step or n_output, not both")
    if n_output is not None:
        if isinstance(n_output, bool) or int(n_output) != n_output or not 2 <= n_output <= 10_000_000:
            raise ParameterError("n_output", "must be an integer in [2, 1e7]", n_output)
        return np.linspace(t0, t_end, int(n_output))
    if output_step is None:
        output_step = (t_end - t0) / 1000
    if not (math.isfinite(output_step) and output_step > 0):
        raise ParameterError("output_step", "must be > 0", output_step)
    n = int(math.floor((t_end - t0) / output_step + 1e-9)) + 1
    if n > 10_000_000:
        raise ParameterError("output_step", "gives more than 1e7 output samples", output_step)
    return np.minimum(t0 + output_step * np.arange(n), t_end)  # rounding must not pass t_end


def sample_signals(asm: AssembledModel, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    cols = asm.signal_columns()
    out = np.zeros((t.size, len(cols)))
    evaluate_samples(np.ascontiguousarray(t, float), np.ascontiguousarray(y, float), asm.ip, asm.fp, asm.work(), out)
    return out


def simulate(
    model: Model | AssembledModel,
    *,
    duration: float,
    t_start: float = 0.0,
    initial_state: np.ndarray | None = None,
    output_step: float | None = None,
    n_output: int | None = None,
    method: str = "auto",
    rtol: float = 1e-6,
    atol=None,
    max_step: float | None = None,
    fixed_step: float | None = None,
    progress: ProgressFn | None = None,
    cancel=None,
) -> SimulationResult:
    """Simulate `model` for `duration` [s] from `t_start` [s].

    method: "dopri5" (explicit, adaptive), "rodas4" (implicit Rosenbrock, adaptive; for stiff contacts
    and friction), "auto" (rodas4 when an element's natural rate exceeds ~2 kHz). fixed_step [s] turns
    error control off. initial_state defaults to the rest state (angles at their rest values, the
    mean speed everywhere). Output every output_step [s] (or n_output samples; default 1001 samples).
    """
    asm = model if isinstance(model, AssembledModel) else assemble(model)
    if not (
        isinstance(duration, (int, float))
        and not isinstance(duration, bool)
        and math.isfinite(duration)
        and duration > 0
    ):
        raise ParameterError("duration", "must be a positive finite number of seconds", duration)
    t0 = float(t_start)
    t_end = t0 + float(duration)
    t_out = output_times(t0, t_end, output_step, n_output)
    y0 = asm.y0 if initial_state is None else np.asarray(initial_state, float)
    y_out, y_fin, st, _ = integrate(
        asm,
        y0,
        t0,
        t_end,
        t_out,
        method=method,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        fixed_step=fixed_step,
        progress=progress,
        cancel=cancel,
    )
    sig = sample_signals(asm, t_out, y_out)
    return SimulationResult(
        model_name=asm.model.name,
        time=t_out,
        states=y_out,
        state_names=asm.state_names,
        signals=sig,
        signal_names=tuple(asm.signal_columns()),
        stats=st,
        final_state=y_fin,
    )
