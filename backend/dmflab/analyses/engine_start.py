"""Engine start and stop through the DMF resonance.

The classic DMF load case: a start (the starter cranks the engine through the ring gear, injection
begins after crank/cam synchronisation, the engine runs up to idle under an idle-speed governor) and
a stop (fuel cut at idle: the engine coasts down against compression and friction and rocks to rest).
On the way the order-2 excitation of a 4-cylinder engine (compression at cranking, firing above)
passes the DMF's first torsional mode, f, at n_res = 60·f/2 rpm; the twist grows there, and if the
passage is slow enough the arc springs go to block (the end stops) with torque peaks.

The model is the preset's DMF with the gearbox in neutral: for `arc-spring-5-mass` the secondary
carries the clutch disc and the gearbox input side (`downstream_inertia`); for `driveline-4cyl` the
network up to the gearbox input shaft (the 4th-gear mesh and everything behind it removed). The engine
is `excitations.StartingEngine` on the primary: the cylinder-pressure model of `EngineTorque`
(crank-slider kinematics, polytropic compression/expansion, Wiebe heat release, oscillating masses at
constant speed) plus a starter line, a proportional idle governor and smoothed Coulomb + viscous
friction. The simulation runs at zero reference speed, so node angles and speeds are absolute and
the arc springs' centrifugal friction follows the actual speed (`Model.centrifugal="absolute"`).
An end stop (`elements.EndStop`) stands for the arc springs' block; impacts are its contact entries.

Every assumed value is in `StartSettings`, with its plausible range; `ASSUMED` lists them.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..models.elements import GROUND, EndStop, PendulumAbsorber
from ..models.excitations import EngineGeometry, EngineTorque, SpeedLoad, StartingEngine
from ..models.network import Model
from ..models.presets import get_preset
from ..solvers.assembly import assemble
from ..solvers.kernel import rhs
from ..solvers.simulate import simulate
from ..units import DEG, RPM

CASES = ("start", "stop")
PRESETS = ("arc-spring-5-mass", "driveline-4cyl")
FIRING_ORDER_NUMBER = 2.0   # main order of a 4-stroke 4-cylinder engine
MIN_ORDER_SPEED = 120.0 * 2 * math.pi / 60   # [rad/s] the crossing is looked for above this speed
ABSORBER_TRAVEL = 10.0 * math.pi / 180      # [rad] equivalent travel of a linear absorber (assumed, 6–15°)

#: assumed values: name -> (default, low, high, unit, why)
ASSUMED = {
    "starter_stall_torque": (250.0, 150.0, 400.0, "N·m", "at the crank: pinion stall torque 15–30 N·m × ring/pinion ratio 10–15"),
    "starter_free_rpm": (350.0, 250.0, 450.0, "rpm", "at the crank: pinion no-load speed 3000–5500 rpm / ratio ≈ 12"),
    "starter_rise_s": (0.03, 0.01, 0.08, "s", "starter torque build-up: pinion engagement and current rise"),
    "starter_off_s": (0.8, 0.4, 2.0, "s", "starter relay opened once the engine runs (the pinion's freewheel already overruns)"),
    "fuel_on_s": (0.25, 0.1, 0.6, "s", "injection after crank/cam synchronisation, 1–2 revolutions of cranking"),
    "idle_rpm": (800.0, 700.0, 850.0, "rpm", "idle speed target of a passenger-car Diesel"),
    "governor_gain": (0.005, 0.002, 0.02, "1/(rad/s)", "fuel fraction per rad/s of speed error: closed-loop time constant ≈ 0.1–0.3 s"),
    "max_fuel": (0.35, 0.2, 0.6, "-", "start fuel limit as a fraction of full-load fuel"),
    "friction_torque": (12.0, 8.0, 20.0, "N·m", "engine friction ≈ 0.7–1.5 bar FMEP on 1.6 L at low speed (driveline-4cyl: its engine_friction)"),
    "friction_viscous": (0.02, 0.0, 0.05, "N·m·s/rad", "speed-proportional part of the engine friction"),
    "intake_pressure": (1.0e5, 0.9e5, 1.05e5, "Pa", "cylinder pressure at inlet closing, unboosted at cranking and idle"),
    "polytropic": (1.30, 1.20, 1.37, "-", "effective polytropic exponent at cranking speed (wall heat loss, blow-by)"),
    "downstream_inertia": (0.02, 0.005, 0.05, "kg·m²", "arc-spring-5-mass only: clutch disc and gearbox input side in neutral, on the secondary"),
    "gearbox_drag": (0.02, 0.005, 0.05, "N·m·s/rad", "gearbox drag in neutral (≈ 1–4 N·m at idle)"),
    "stop_angle_deg": (60.0, 40.0, 75.0, "°", "DMF travel to the arc springs' block, both directions"),
    "stop_stiffness": (3.0e4, 1.0e4, 1.0e5, "N·m/rad", "arc spring at block (coils solid) with the stopper's compliance"),
    "stop_damping_ratio": (0.1, 0.02, 0.3, "-", "damping ratio of the block contact on the two flywheels' reduced inertia"),
    "fuel_cut_s": (0.5, 0.3, 1.0, "s", "stop case: idle this long before the fuel is cut"),
}


#: assumed values that may be switched off (0); the others must be positive
MAY_BE_ZERO = frozenset({"friction_viscous", "friction_torque", "starter_stall_torque", "gearbox_drag",
                         "downstream_inertia"})


@dataclass(frozen=True, slots=True, kw_only=True)
class StartSettings:
    """Assumed values of the start/stop case (defaults and plausible ranges in `ASSUMED`).
    Units as named: [N·m, rpm, s, -, N·m·s/rad, Pa, kg·m², °, N·m/rad]."""

    starter_stall_torque: float = ASSUMED["starter_stall_torque"][0]
    starter_free_rpm: float = ASSUMED["starter_free_rpm"][0]
    starter_rise_s: float = ASSUMED["starter_rise_s"][0]
    starter_off_s: float = ASSUMED["starter_off_s"][0]
    fuel_on_s: float = ASSUMED["fuel_on_s"][0]
    idle_rpm: float = ASSUMED["idle_rpm"][0]
    governor_gain: float = ASSUMED["governor_gain"][0]
    max_fuel: float = ASSUMED["max_fuel"][0]
    friction_torque: float | None = None     # None: the preset's engine friction, else the assumed default
    friction_viscous: float = ASSUMED["friction_viscous"][0]
    intake_pressure: float = ASSUMED["intake_pressure"][0]
    polytropic: float = ASSUMED["polytropic"][0]
    downstream_inertia: float = ASSUMED["downstream_inertia"][0]
    gearbox_drag: float = ASSUMED["gearbox_drag"][0]
    stop_angle_deg: float = ASSUMED["stop_angle_deg"][0]
    stop_stiffness: float = ASSUMED["stop_stiffness"][0]
    stop_damping_ratio: float = ASSUMED["stop_damping_ratio"][0]
    fuel_cut_s: float = ASSUMED["fuel_cut_s"][0]
    cylinder_factors: tuple[float, ...] = ()
    misfire: int | None = None

    def __post_init__(self):
        for name in ASSUMED:
            val = getattr(self, name)
            if val is None:
                continue
            if isinstance(val, bool) or not (isinstance(val, (int, float)) and math.isfinite(val)):
                raise ParameterError(name, "must be a finite number", val)
            if val < 0 or (val == 0 and name not in MAY_BE_ZERO):
                raise ParameterError(name, "must be >= 0" if name in MAY_BE_ZERO else "must be > 0", val)
        if self.max_fuel > 1:
            raise ParameterError("max_fuel", "must be ≤ 1", self.max_fuel)
        object.__setattr__(self, "cylinder_factors", tuple(float(f) for f in self.cylinder_factors))


@dataclass(frozen=True, slots=True, kw_only=True)
class EngineStartResult:
    """Start or stop of a DMF: time histories, the twist envelope and the figures of the load case.

    time [s]; speeds [rad/s] (absolute); twist = θ_primary − θ_secondary [rad] (drive positive);
    engine_torque, starter_torque, stop_torque [N·m]; fuel [-]. Envelope per firing interval (180°
    of crank angle): half the peak-to-peak twist over two intervals [rad] at the mean primary speed
    [rad/s]. mode_frequency: the undamped linear DMF mode [Hz] (friction and stops left out, absorber
    at the crossing speed); predicted_crossing_speed = 2π·f/order [rad/s]; observed_crossing_speed:
    the primary speed at the largest envelope above MIN_ORDER_SPEED [rad/s]; observed_frequency the
    twist's frequency there [Hz] and observed_order = 2π·f/speed (≈ 2: the order-2 crossing).
    """

    preset: str
    case: str
    time: np.ndarray
    primary_speed: np.ndarray
    secondary_speed: np.ndarray
    twist: np.ndarray
    engine_torque: np.ndarray
    starter_torque: np.ndarray
    fuel: np.ndarray
    stop_torque: np.ndarray
    envelope_time: np.ndarray
    envelope_speed: np.ndarray
    envelope_twist: np.ndarray
    peak_twist: float
    peak_twist_time: float
    peak_envelope_twist: float
    impacts: int
    impact_times: tuple[float, ...]
    peak_stop_torque: float
    stop_angle: float
    mode_frequency: float
    order: float
    predicted_crossing_speed: float
    observed_crossing_speed: float
    observed_crossing_time: float
    observed_frequency: float
    observed_order: float
    final_speed: float
    settings: StartSettings
    wall_time: float
    stats: dict = field(default_factory=dict)

    def as_dict(self, *, histories: bool = True) -> dict:
        """JSON-able summary (and the histories) in engineering units (rpm, °, N·m): the one
        serializer the CLI and the API share."""
        out = self._summary()
        if histories:
            out.update(self._histories())
        return out

    def _histories(self) -> dict:
        return {
            "time_s": self.time.tolist(),
            "primary_speed_rpm": (self.primary_speed / RPM).tolist(),
            "secondary_speed_rpm": (self.secondary_speed / RPM).tolist(),
            "twist_deg": np.degrees(self.twist).tolist(),
            "engine_torque_Nm": self.engine_torque.tolist(),
            "starter_torque_Nm": self.starter_torque.tolist(),
            "fuel": self.fuel.tolist(),
            "stop_torque_Nm": self.stop_torque.tolist(),
            "envelope_time_s": self.envelope_time.tolist(),
            "envelope_speed_rpm": (self.envelope_speed / RPM).tolist(),
            "envelope_twist_deg": np.degrees(self.envelope_twist).tolist(),
        }

    def _summary(self) -> dict:
        return {
            "preset": self.preset, "case": self.case,
            "peak_twist_deg": math.degrees(self.peak_twist),
            "peak_twist_time_s": self.peak_twist_time,
            "peak_envelope_twist_deg": math.degrees(self.peak_envelope_twist),
            "impacts": self.impacts,
            "impact_times_s": list(self.impact_times),
            "peak_stop_torque_Nm": self.peak_stop_torque,
            "stop_angle_deg": math.degrees(self.stop_angle),
            "mode_frequency_Hz": self.mode_frequency,
            "order": self.order,
            "predicted_crossing_rpm": self.predicted_crossing_speed / RPM,
            "observed_crossing_rpm": self.observed_crossing_speed / RPM,
            "observed_crossing_time_s": self.observed_crossing_time,
            "observed_frequency_Hz": self.observed_frequency,
            "observed_order": self.observed_order,
            "predicted_crossing_rpm_by_order": {f"{q:g}": 60 * self.mode_frequency / q for q in (1.0, 2.0, 4.0)},
            "final_speed_rpm": self.final_speed / RPM,
            "settings": dataclasses.asdict(self.settings),
            "assumed": {k: {"value": (getattr(self.settings, k) if getattr(self.settings, k) is not None else v[0]),
                            "low": v[1], "high": v[2], "unit": v[3], "why": v[4]} for k, v in ASSUMED.items()},
            "wall_time_s": self.wall_time,
            "stats": self.stats,
        }


# ------------------------------------------------------------------------------------------ model

def _engine(preset: str, params: dict, s: StartSettings) -> EngineTorque:
    base = EngineGeometry()
    if preset == "driveline-4cyl":
        base = dataclasses.replace(base, full_load_imep=params["full_load_imep"])
    geom = dataclasses.replace(base, intake_pressure=s.intake_pressure, polytropic=s.polytropic)
    return EngineTorque(node="primary", cylinders=4, firing_order=(1, 3, 4, 2), throttle=0.0, geometry=geom,
                        cylinder_factors=s.cylinder_factors, misfire=s.misfire, max_order=12.0)


def start_model(preset: str = "arc-spring-5-mass", *, case: str = "start", settings: StartSettings | None = None,
                overrides: dict | None = None) -> tuple[Model, StartingEngine]:
    """The preset's DMF with the gearbox in neutral, the starting engine and the end stop."""
    if preset not in PRESETS:
        raise ParameterError("preset", f"engine start is defined for {', '.join(PRESETS)}", preset)
    if case not in CASES:
        raise ParameterError("case", "must be 'start' or 'stop'", case)
    s = settings or StartSettings()
    spec = get_preset(preset)
    params = spec.si_values(overrides)
    full = spec.builder(params)
    if preset == "driveline-4cyl":
        keep = {"primary", "secondary", "absorber", "clutch", "input_gear", GROUND}
        friction = params["engine_friction"] if s.friction_torque is None else s.friction_torque
        drag_node = "input_gear"
        inertias = tuple(i for i in full.inertias if i.name in keep)
    else:
        keep = {i.name for i in full.inertias} | {GROUND}
        friction = ASSUMED["friction_torque"][0] if s.friction_torque is None else s.friction_torque
        drag_node = "secondary"
        inertias = tuple(dataclasses.replace(i, inertia=i.inertia + s.downstream_inertia) if i.name == "secondary"
                         else i for i in full.inertias)
    elements = tuple(e for e in full.elements if set(e.nodes()) <= keep)
    # The linear (small-swing) absorber has no travel limit; near standstill its centrifugal stiffness
    # vanishes and the equivalent inertia spins freely (the stop diverged with it). A real pendulum
    # hits its stops there: ±`absorber_travel` equivalent twist (≈ ±50° of pendulum angle). The nonlinear CentrifugalPendulum has its own stops and gets none.
    for e in full.elements:
        if isinstance(e, PendulumAbsorber) and set(e.nodes()) <= keep:
            j_b = next(i.inertia for i in inertias if i.name == e.b)
            k_b = j_b * (2 * math.pi * 40.0) ** 2     # a 40 Hz contact on the absorber's inertia
            elements += (EndStop(name=f"{e.name}_travel", a=e.a, b=e.b, stop_angle=ABSORBER_TRAVEL,
                                 stiffness=k_b, damping=2 * 0.2 * math.sqrt(k_b * j_b)),)
    j_p = next(i.inertia for i in inertias if i.name == "primary")
    j_s = sum(i.inertia for i in inertias if i.name not in ("primary",) and not i.name.startswith("m"))
    j_red = j_p * j_s / (j_p + j_s)
    c_stop = 2 * s.stop_damping_ratio * math.sqrt(s.stop_stiffness * j_red)
    elements += (EndStop(name="dmf_stop", a="primary", b="secondary", stop_angle=s.stop_angle_deg * DEG,
                         stiffness=s.stop_stiffness, damping=c_stop),)
    start = case == "start"
    eng = StartingEngine(
        node="primary", engine=_engine(preset, params, s),
        starter_stall_torque=s.starter_stall_torque if start else 0.0,
        starter_free_speed=s.starter_free_rpm * RPM,
        starter_off_time=s.starter_off_s if start else 0.0, starter_rise_time=s.starter_rise_s,
        fuel_on_time=s.fuel_on_s if start else 0.0,
        fuel_off_time=1e30 if start else s.fuel_cut_s,
        idle_speed=s.idle_rpm * RPM, governor_gain=s.governor_gain, max_fuel=s.max_fuel,
        friction_torque=friction, friction_viscous=s.friction_viscous)
    torques = (eng,)
    if s.gearbox_drag > 0:
        torques += (SpeedLoad(node=drag_node, c1=s.gearbox_drag),)
    model = Model(name=f"{preset}:{case}", inertias=inertias, elements=elements, torques=torques, speed=0.0,
                  root="primary", centrifugal="absolute",
                  description=f"{preset} with the gearbox in neutral, engine {case}")
    return model, eng


def _free_modes(model: Model, speed: float, twist: float):
    """Linear modes of the model without friction, end stops and torques, rotating at the absolute
    speed `speed` [rad/s] with the flywheels twisted by `twist` [rad] (other nodes in static
    equilibrium): the state-space Jacobian by central differences (so pendulum absorbers' own states
    take part). Returns (modal frequencies |λ|/2π [Hz], twist participation |v_p − v_s|/‖v_angles‖)."""
    from scipy.optimize import least_squares
    lin = model.replace(elements=tuple(e for e in model.elements if not e.is_friction and not isinstance(e, EndStop)),
                        torques=())
    asm = assemble(lin)
    nf = asm.n_free
    n = asm.n_state
    names = asm.free_nodes
    ip_, is_ = names.index("primary"), names.index("secondary")
    J = np.array([lin.inertia(x).inertia for x in names])
    work = asm.work()
    dy = np.zeros(n)
    y0 = asm.y0.copy()
    y0[nf:2 * nf] = speed
    y0[ip_] += twist
    others = [k for k in range(nf) if k not in (ip_, is_)]

    def f(y):
        rhs(0.0, y, asm.ip, asm.fp, work, dy)
        return dy.copy()

    if others:
        def resid(x):
            y = y0.copy()
            y[others] = x
            return (f(y)[nf:2 * nf] * J)[others]
        y0[others] = least_squares(resid, y0[others], xtol=1e-12, ftol=1e-12).x
    A = np.zeros((n, n))
    for k in range(n):
        h = 1e-6 if k < nf else 1e-6 * max(1.0, abs(y0[k]))
        e = np.zeros(n)
        e[k] = h
        A[:, k] = (f(y0 + e) - f(y0 - e)) / (2 * h)
    lam, vec = np.linalg.eig(A)
    keep = lam.imag > 1e-6
    lam, vec = lam[keep], vec[:, keep]
    part = np.abs(vec[ip_] - vec[is_]) / np.maximum(np.linalg.norm(vec[:nf], axis=0), 1e-300)
    return np.abs(lam) / (2 * np.pi), part


def dmf_mode(model: Model, *, speed: float = 0.0, twist: float = 0.0) -> float:
    """Modal frequency [Hz] of the linear mode with the largest primary–secondary twist participation."""
    f, part = _free_modes(model, speed, twist)
    ok = f >= 0.5    # rigid-body motion and absorbers at rest
    if not np.any(ok):
        return float("nan")
    return float(f[ok][np.argmax(part[ok])])


def _operating_twist(preset: str, model: Model) -> float:
    """Twist [rad] at which the DMF spring is engaged: beyond the arc spring's free play (arc-spring-5-mass)."""
    if preset == "arc-spring-5-mass":
        spec = get_preset(preset)
        p = spec.si_values()
        slack = max(math.pi - 2 * p["Phi_PS"] - p["Phi_nom"], 0.0)
        # past the whole free play: inside it the masses float (a manifold of equilibria, no stiffness)
        return slack + 5.0 * DEG
    return 1.0 * DEG


def predicted_crossing(preset: str, model: Model, *, order: float = FIRING_ORDER_NUMBER, iterations: int = 4):
    """(f [Hz], n_res [rad/s]) with n_res = 2π·f/order; f evaluated at n_res (centrifugal absorbers)."""
    twist = _operating_twist(preset, model)
    n = 40.0
    f = float("nan")
    for _ in range(iterations):
        f = dmf_mode(model, speed=n, twist=twist)
        n = 2 * math.pi * f / order
    return f, n


# --------------------------------------------------------------------------------------- analysis

def _envelope(time, theta, speed, twist, interval=math.pi):
    """Half the peak-to-peak twist over two firing intervals, one value per interval of crank angle."""
    th = theta - theta[0]
    idx = np.floor(th / interval).astype(int)
    n = int(idx.max()) + 1 if idx.size else 0
    et, es, ea = [], [], []
    for k in range(n - 1):
        sel = (idx == k) | (idx == k + 1)
        if np.count_nonzero(sel) < 4:
            continue
        w = twist[sel]
        et.append(float(np.mean(time[sel])))
        es.append(float(np.mean(speed[sel])))
        ea.append(0.5 * float(w.max() - w.min()))
    return np.array(et), np.array(es), np.array(ea)


def _twist_frequency(time, twist, t_centre, half_width=0.12):
    """Frequency [Hz] of the twist oscillation around t_centre: mean period between the upward zero
    crossings of the twist minus its moving mean, within ±half_width [s]."""
    sel = np.abs(time - t_centre) <= half_width
    t = time[sel]
    x = twist[sel]
    if t.size < 8:
        return float("nan")
    dt = t[1] - t[0]
    nwin = max(int(round(0.02 / dt)), 1)          # 20 ms moving mean removes the slow drift
    kern = np.ones(nwin) / nwin
    x = x - np.convolve(x, kern, mode="same")
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if up.size < 3:
        return float("nan")
    tc = t[up] - x[up] * dt / (x[up + 1] - x[up])   # linear interpolation of the crossing
    return float((tc.size - 1) / (tc[-1] - tc[0]))


def _impacts(time, twist, stop_angle):
    out = np.abs(twist) > stop_angle
    rising = np.flatnonzero(out[1:] & ~out[:-1]) + 1
    if out.size and out[0]:
        rising = np.concatenate([[0], rising])
    return tuple(float(time[i]) for i in rising)


def engine_start(preset: str = "arc-spring-5-mass", *, case: str = "start", settings: StartSettings | None = None,
                 overrides: dict | None = None, duration: float | None = None, output_step: float = 2.5e-4,
                 method: str = "auto", rtol: float = 1e-5, progress=None, cancel=None) -> EngineStartResult:
    """Simulate an engine start (cranking → idle) or stop (fuel cut at idle → rest) of `preset`'s DMF.

    duration [s] defaults to 2.0 s for a start and fuel_cut_s + 2.0 s for a stop; output_step [s]."""
    s = settings or StartSettings()
    model, eng = start_model(preset, case=case, settings=s, overrides=overrides)
    if duration is None:
        duration = 2.0 if case == "start" else s.fuel_cut_s + 2.0
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and 0 < duration <= 30):
        raise ParameterError("duration", "must be in (0, 30] s", duration)
    started = _time.perf_counter()
    asm = assemble(model)
    y0 = asm.y0.copy()
    if case == "stop":
        y0[asm.n_free:2 * asm.n_free] = s.idle_rpm * RPM
    f_mode, n_pred = predicted_crossing(preset, model)
    if progress is not None:
        progress(0.02, f"linear DMF mode {f_mode:.2f} Hz: crossing predicted at {n_pred / RPM:.0f} rpm")
    res = simulate(asm, duration=duration, initial_state=y0, output_step=output_step, method=method, rtol=rtol,
                   progress=(lambda fr, msg: progress(0.02 + 0.95 * fr, msg)) if progress is not None else None,
                   cancel=cancel)
    t = res.time
    th_p = res.angle("primary")
    w_p = res.speed("primary")
    w_s = res.speed("secondary")
    twist = th_p - res.angle("secondary")
    fuel = eng.fuel(t, w_p)
    starter = eng.starter(t, w_p)
    t_eng = eng.torque(t, th_p, w_p)
    stop_t = res.torque("dmf_stop")
    et, es, ea = _envelope(t, th_p, w_p, twist)
    # below ~cranking speed the engine no longer turns through the orders (the starter's first kick,
    # the last rocking against compression): the crossing is looked for above MIN_ORDER_SPEED
    sel = es >= MIN_ORDER_SPEED
    if np.any(sel):
        k = int(np.flatnonzero(sel)[np.argmax(ea[sel])])
        n_obs, t_obs = float(es[k]), float(et[k])
    else:
        n_obs, t_obs = float("nan"), float("nan")
    f_obs = _twist_frequency(t, twist, t_obs) if math.isfinite(t_obs) else float("nan")
    i_pk = int(np.argmax(np.abs(twist)))
    stop_angle = s.stop_angle_deg * DEG
    imp = _impacts(t, twist, stop_angle)
    wall = _time.perf_counter() - started
    if progress is not None:
        progress(1.0, "done")
    return EngineStartResult(
        preset=preset, case=case, time=t, primary_speed=w_p, secondary_speed=w_s, twist=twist,
        engine_torque=t_eng, starter_torque=starter, fuel=fuel, stop_torque=stop_t,
        envelope_time=et, envelope_speed=es, envelope_twist=ea,
        peak_twist=float(abs(twist[i_pk])), peak_twist_time=float(t[i_pk]),
        peak_envelope_twist=float(ea.max()) if ea.size else 0.0,
        impacts=len(imp), impact_times=imp, peak_stop_torque=float(np.max(np.abs(stop_t))) if stop_t.size else 0.0,
        stop_angle=stop_angle, mode_frequency=f_mode, order=FIRING_ORDER_NUMBER,
        predicted_crossing_speed=n_pred, observed_crossing_speed=n_obs, observed_crossing_time=t_obs,
        observed_frequency=f_obs, observed_order=2 * math.pi * f_obs / n_obs if n_obs > 0 else float("nan"),
        final_speed=float(w_p[-1]), settings=s, wall_time=wall, stats=res.stats.as_dict())
