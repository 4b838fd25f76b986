"""Torque observer of 001 §VI (eqs 18a–d): engine and clutch torque from the flywheels' speeds.

Linear model with state x = [T_eng, T_clu, φ_DMF, φ̇_DMF, φ̇_pri] (φ_DMF = θ_sec − θ_pri):
    Ṫ_eng = 0,  Ṫ_clu = 0                                                       (18a, 18b)
    φ̈_DMF = −T_eng/J_pri − T_clu/J_sec − (1/J_pri + 1/J_sec)·c·φ_DMF            (18c)
    φ̈_pri = T_eng/J_pri + c·φ_DMF/J_pri                                          (18d)
measured y = [φ_DMF, φ̇_pri, φ̇_sec = φ̇_DMF + φ̇_pri]. Discretised exactly (matrix exponential)
at the sample time; the torques are random walks with process noise q_T, the measurements carry
white noise. The steady-state Kalman filter uses the filter gain K_f = P·Cᵀ·(C·P·Cᵀ + R)⁻¹ with P the
a-priori covariance of the discrete Riccati equation — not the predictor gain A·K_f that
python-control's dlqe returns:
    x̂⁻_k = A·x̂⁺_{k−1} + B·u,   x̂⁺_k = x̂⁻_k + K_f·(y_k − C·x̂⁻_k).
c is the DMF's linearised stiffness (001: "derived by linearization of the main DMF model").
At high speed centrifugal friction locks the arc spring (001 §VI): the twist no longer follows the
torque through c and the estimate degrades — the launch demonstration shows where.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_are

from ..errors import ParameterError
from ..models.excitations import OrderTorque, TorqueSeries
from ..models.network import Model
from ..solvers.simulate import simulate


@dataclass(frozen=True)
class TorqueObserver:
    """Discrete steady-state Kalman filter of eqs 18a–d (see the module docstring)."""

    A: np.ndarray
    C: np.ndarray
    K: np.ndarray            # filter (measurement-update) gain
    K_predictor: np.ndarray  # A·K, what a predictor-form implementation (e.g. dlqe) would use
    P: np.ndarray
    dt: float
    J_pri: float
    J_sec: float
    c: float

    def estimate(self, phi_dmf, w_pri, w_sec, x0=None) -> np.ndarray:
        """Run the filter over measured sequences (uniformly sampled at dt); returns x̂⁺ [n, 5]:
        T_eng [N·m], T_clu [N·m], φ_DMF [rad], φ̇_DMF [rad/s], φ̇_pri [rad/s]."""
        y = np.column_stack([phi_dmf, w_pri, w_sec]).astype(float)
        if not np.all(np.isfinite(y)):
            raise ParameterError("measurements", "must be finite")
        x = np.zeros(5) if x0 is None else np.asarray(x0, float).copy()
        if x0 is None:
            x[2], x[4] = y[0, 0], y[0, 1]
            x[3] = y[0, 2] - y[0, 1]
        out = np.empty((y.shape[0], 5))
        for k in range(y.shape[0]):
            if k > 0:
                x = self.A @ x
            x = x + self.K @ (y[k] - self.C @ x)
            out[k] = x
        return out


def torque_observer(*, J_pri: float, J_sec: float, c: float, dt: float, torque_noise: float = 2e4,
                    angle_noise: float = 1e-4, speed_noise: float = 0.05) -> TorqueObserver:
    """Design the observer [kg·m², kg·m², N·m/rad, s].

    torque_noise: spectral density of the torques' random walk [(N·m)²/s] (how fast the torques may
    change: the tuning knob, conservative by default as in 001); angle_noise [rad], speed_noise
    [rad/s]: standard deviations of the measurements."""
    for name, v in (("J_pri", J_pri), ("J_sec", J_sec), ("c", c), ("dt", dt), ("torque_noise", torque_noise),
                    ("angle_noise", angle_noise), ("speed_noise", speed_noise)):
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(name, "must be > 0", v)
    Ac = np.zeros((5, 5))
    Ac[2, 3] = 1.0
    Ac[3, 0] = -1.0 / J_pri
    Ac[3, 1] = -1.0 / J_sec
    Ac[3, 2] = -(1.0 / J_pri + 1.0 / J_sec) * c
    Ac[4, 0] = 1.0 / J_pri
    Ac[4, 2] = c / J_pri
    A = expm(Ac * dt)
    C = np.array([[0, 0, 1, 0, 0], [0, 0, 0, 0, 1], [0, 0, 0, 1, 1]], dtype=float)
    Q = np.zeros((5, 5))
    Q[0, 0] = Q[1, 1] = torque_noise * dt
    Q[2:, 2:] = 1e-12 * np.eye(3)     # the mechanics is trusted; a tiny floor keeps the DARE regular
    R = np.diag([angle_noise ** 2, speed_noise ** 2, speed_noise ** 2])
    P = solve_discrete_are(A.T, C.T, Q, R)          # a-priori covariance
    K = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
    return TorqueObserver(A=A, C=C, K=K, K_predictor=A @ K, P=P, dt=dt, J_pri=J_pri, J_sec=J_sec, c=c)


@dataclass(frozen=True)
class ObserverRun:
    time: np.ndarray
    speed_rpm: np.ndarray
    true_engine: np.ndarray
    true_clutch: np.ndarray
    est_engine: np.ndarray
    est_clutch: np.ndarray
    error_by_speed: list            # [(speed band lo, hi [rpm], RMS clutch-torque error [N·m], relative)]
    rms_error_clutch: float
    rms_error_engine: float
    c: float
    stiffness_by_speed: list = ()    # [(speed [rpm], small-cycle stiffness [N·m/rad])], see effective_stiffness

    def as_dict(self):
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def launch_demo(model: Model, *, start_rpm: float = 900.0, end_rpm: float = 4500.0, duration: float = 4.0,
                engine_torque: float = 150.0, second_order: float = 120.0, dt: float = 1e-3,
                c: float | None = None, torque_noise: float = 2e4, primary: str = "primary",
                secondary: str = "secondary", progress=None, cancel=None) -> ObserverRun:
    """001 Fig 13 analogue: an engine launch of the non-linear arc-spring model, observed by the
    linear observer; the estimate is compared with the true clutch and engine torques.

    The engine accelerates the driveline from start_rpm to end_rpm in `duration` s: a mean engine
    torque (ramped in over 0.3 s) with a 2nd-order fluctuation acts on the primary; the clutch torque
    on the secondary takes what the acceleration leaves, T_clu = T_eng − J_total·α, plus load changes
    of ±20 % every 0.4 s. The reference speed ramps at α, so the centrifugal friction sees the rising
    speed."""
    if not end_rpm > start_rpm > 0 or duration <= 0:
        raise ParameterError("end_rpm", "needs 0 < start_rpm < end_rpm and duration > 0")
    w0, w1 = start_rpm * math.pi / 30, end_rpm * math.pi / 30
    alpha = (w1 - w0) / duration
    J_tot = sum(i.inertia for i in model.inertias)
    t_tab = np.linspace(0.0, duration, 801)
    ramp = np.clip(t_tab / 0.3, 0.0, 1.0)
    t_eng_mean = engine_torque * ramp
    # load changes (001 Fig 11): ±20 % of the engine torque every 0.4 s, each over 20 ms, so that the
    # estimate has to follow the torque through the spring, not only through the flywheels' speeds
    steps = 0.2 * engine_torque * np.sign(np.sin(2 * math.pi * t_tab / 0.8))
    kernel = np.ones(5) / 5.0
    steps = np.convolve(np.pad(steps, 2, mode="edge"), kernel, mode="valid") * ramp
    # the reference frame accelerates at α from t = 0: the net applied torque must average J_total·α
    # over the launch, or the speeds drift off the ramp (zero-mean load steps, no ramp on the J·α part;
    # before, 900 → 2500 rpm in 2 s ended at 1797 rpm)
    steps -= np.trapezoid(steps, t_tab) / duration
    t_clu = t_eng_mean - J_tot * alpha + steps
    torques = (TorqueSeries(node=primary, time=tuple(t_tab), torque=tuple(t_eng_mean)),
               OrderTorque(node=primary, mean=0.0, orders=(2.0,), amplitudes=(second_order,)),
               TorqueSeries(node=secondary, time=tuple(t_tab), torque=tuple(-t_clu)))
    m = model.replace(torques=torques, motions=(), speed=w0, speed_ramp=alpha)
    res = simulate(m, duration=duration, output_step=dt, progress=progress, cancel=cancel)
    phi_dmf = res.angle(secondary) - res.angle(primary)
    w_pri = res.speed(primary)
    w_sec = res.speed(secondary)
    if c is None:
        # the linearised stiffness of the model at standstill around its free play: the arc spring's
        # secant over the loaded range (001 derives c by linearising the main model)
        c = _secant_stiffness(model, primary, secondary)
    obs = torque_observer(J_pri=model.inertia(primary).inertia, J_sec=model.inertia(secondary).inertia, c=c, dt=dt,
                          torque_noise=torque_noise)
    est = obs.estimate(phi_dmf, w_pri, w_sec)
    # truth: the applied torques (engine with its 2nd order at the actual crank angle)
    theta = w0 * res.time + 0.5 * alpha * res.time ** 2 + res.angle(primary)
    true_eng = np.interp(res.time, t_tab, t_eng_mean) + second_order * np.cos(2 * theta)
    true_clu = np.interp(res.time, t_tab, t_clu)
    rpm = w_pri * 30 / math.pi
    # the observer models no friction: the clutch torque is what it estimates best; score per band
    bands = []
    edges = np.linspace(start_rpm, end_rpm, 7)
    settle = res.time > 0.5
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = settle & (rpm >= lo) & (rpm < hi)
        if np.count_nonzero(sel) > 10:
            err = float(np.sqrt(np.mean((est[sel, 1] - true_clu[sel]) ** 2)))
            bands.append((float(lo), float(hi), err, err / max(1e-9, float(np.mean(np.abs(true_clu[sel]))))))
    # why it degrades: the small-cycle stiffness the DMF shows at the band centres, at the launch's
    # mean twist, against the c the observer assumes
    twist0 = float(np.median(phi_dmf[settle]))
    centres = np.array([0.5 * (lo + hi) for lo, hi, _, _ in bands])
    stiff = effective_stiffness(model, centres * math.pi / 30, pretwist=twist0, primary=primary,
                                secondary=secondary) if centres.size else np.zeros(0)
    return ObserverRun(time=res.time, speed_rpm=rpm, true_engine=true_eng, true_clutch=true_clu, est_engine=est[:, 0],
                       est_clutch=est[:, 1], error_by_speed=bands,
                       rms_error_clutch=float(np.sqrt(np.mean((est[settle, 1] - true_clu[settle]) ** 2))),
                       rms_error_engine=float(np.sqrt(np.mean((est[settle, 0] - true_eng[settle]) ** 2))), c=c,
                       stiffness_by_speed=[(float(a), float(b)) for a, b in zip(centres, stiff)])


def _secant_stiffness(model: Model, primary: str, secondary: str) -> float:
    """Slope of the quasi-static torque–twist curve between 15° and 35° of twist at standstill."""
    from .hysteresis import hysteresis_loop

    loop = hysteresis_loop(model.with_speed(0.0), amplitude=math.radians(40), frequency=0.5, driven=secondary,
                           held=primary, samples=720)
    th, tq = loop.twist[:-1], loop.torque[:-1]
    sel = (np.abs(th) > math.radians(15)) & (np.abs(th) < math.radians(35))
    return float(np.polyfit(th[sel], tq[sel], 1)[0])


def effective_stiffness(model: Model, speeds, *, pretwist: float, amplitude: float = math.radians(2.0),
                        frequency: float = 10.0, primary: str = "primary", secondary: str = "secondary"):
    """Small-cycle stiffness |k_T| of the DMF at each speed [rad/s] about a pretwist [rad] (torsion
    rig, 001 Fig 12's small displacement cycles). When centrifugal friction locks the arc spring the
    stiffness rises far above the spring's own: the twist then says little about the torque and the
    observer, built on the spring stiffness c, loses the engine torque (001 §VI)."""
    from .hysteresis import hysteresis_loop

    out = []
    for w in np.atleast_1d(speeds):
        loop = hysteresis_loop(model, amplitude=amplitude, frequency=frequency, pretwist=pretwist, speed=float(w),
                               driven=secondary, held=primary, samples=256)
        out.append(loop.metrics.complex_stiffness)
    return np.array(out)
