"""The driveline study of paper 003 on the `driveline-4cyl` preset.

* `driveline_tracks` — stepped steady states over 800–4000 rpm at the low and high load (003: 20 % and
  40 % throttle), the 2nd-order speed amplitude at the three pickups of 003 Table 1: the flywheel
  primary (starter ring), the gearbox input shaft (6th pinion) and the differential ring gear.
  Tracks are normalised by their own maximum over the sweep (003 compares shapes: its objective
  removes the mean deviation, eq 3, and its figures show normalised tracks without saying by what).
* `resonance_near` — does a track have its largest interior peak in a speed window, standing out
  from the track's median by a factor? (003 §5: the calibrated model, not the nominal one, has a
  2nd-order resonance near 1250 rpm at high load.)
* `calibrate_and_validate` — 003 §4–5: the objective φ (eqs 1–8) is calibrated to the nominal model
  on one pickup (φ = 1 there), the parameters are identified on that pickup, and the same objective
  is evaluated on another pickup (validation), before and after.
* `factorial_mode_study` — 003 Table 2 / Fig 5: the 2^(4−1) design over arc-spring stiffness, input
  shaft stiffness, driveshaft stiffness and rig inertia at 100 N·m static load and 1000 rpm, the
  linearised normal modes of each run and the main effects on each mode's frequency.

Speeds in this module's inputs and outputs are in rpm; parameters in the preset's units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, check_cancel
from ..models import get_preset
from ..units import RPM
from .design import fractional_factorial, main_effects
from .identification import identify
from .objectives import Track, TrackObjective

PRESET = "driveline-4cyl"
#: 003 Table 1: pickup -> signal of the preset
PICKUPS = {"primary": "primary.speed", "input_shaft": "input_gear.speed", "ring_gear": "ring_gear.speed"}
#: 003 §3: low (I) and high (II) load
LOADS = {"low": 0.2, "high": 0.4}
SWEEP_RPM = (800.0, 4000.0)


@dataclass(frozen=True)
class DrivelineTracks:
    speeds_rpm: np.ndarray
    loads: dict  # load name -> throttle
    amplitude_rpm: dict  # (load, pickup) -> 2nd-order amplitude [rpm]
    kinds: dict  # load -> steady-state kind per speed
    order: float
    overrides: dict

    def normalised(self, load: str, pickup: str) -> Track:
        a = self.amplitude_rpm[(load, pickup)]
        peak = np.nanmax(a) if np.any(np.isfinite(a)) else 1.0
        return Track.of(self.speeds_rpm, a / peak, self.kinds.get(load))

    def tracks(self, pickup: str) -> tuple[Track, ...]:
        """Normalised tracks of one pickup, low load first (the load cases I, II of 003 eq 6)."""
        return tuple(self.normalised(load, pickup) for load in self.loads)

    def as_dict(self) -> dict:
        return dict(
            speeds_rpm=self.speeds_rpm,
            order=self.order,
            loads=self.loads,
            overrides=self.overrides,
            tracks=[
                dict(load=l, pickup=p, signal=PICKUPS[p], amplitude_rpm=a, normalised=self.normalised(l, p).amplitude)
                for (l, p), a in self.amplitude_rpm.items()
            ],
            kinds={k: list(v) for k, v in self.kinds.items()},
        )


def _check_pickups(pickups):
    for p in pickups:
        if p not in PICKUPS:
            raise ParameterError("pickups", f"unknown pickup {p!r}; known: {', '.join(PICKUPS)}", p)


def driveline_tracks(
    overrides: dict | None = None,
    *,
    speeds_rpm=None,
    loads: dict | None = None,
    pickups=tuple(PICKUPS),
    order: float = 2.0,
    tol: float = 1e-4,
    executor=None,
    progress=None,
    cancel=None,
) -> DrivelineTracks:
    """2nd-order tracks of the preset (with `overrides`) at each load and pickup (module docstring).

    Each speed starts cold from the linearised harmonic response: with the DMF's friction the
    warm-started sweep can creep along a nearly neutral mode, and cold points run in parallel."""
    from ..analyses.order_tracking import order_track

    _check_pickups(pickups)
    preset = get_preset(PRESET)
    loads = dict(LOADS if loads is None else loads)
    speeds = np.linspace(*SWEEP_RPM, 65) if speeds_rpm is None else np.asarray(speeds_rpm, float).ravel()
    overrides = dict(overrides or {})
    amps, kinds = {}, {}
    for li, (load, throttle) in enumerate(loads.items()):
        model = preset.build({**overrides, "throttle": throttle})

        def prog(frac, msg, li=li, load=load):
            if progress is not None:
                progress((li + frac) / len(loads), f"{load} load: {msg}")

        tr = order_track(
            model,
            speeds=speeds * RPM,
            orders=(order,),
            signals=[PICKUPS[p] for p in pickups],
            tol=tol,
            warm_start=False,
            executor=executor,
            progress=prog,
            cancel=cancel,
            max_periods=200,
        )
        for p in pickups:
            amps[(load, p)] = tr.amplitude(PICKUPS[p], order) / RPM
        kinds[load] = [str(k) for k in tr.kinds]
    return DrivelineTracks(speeds, loads, amps, kinds, order, overrides)


def resonance_near(track: Track, *, window=(1150.0, 1350.0), prominence: float = 2.0) -> dict:
    """Whether the track's largest interior peak lies in `window` [rpm] and stands `prominence`
    times above the track's median (a resonance, not a ripple).

    Points whose steady state is not periodic (track.kinds: period-2, irregular) never count: they
    are left out of the peak test and the median and returned as `irregular_rpm` (with their
    amplitudes), so that a plot can show them apart."""
    from ..analyses.order_tracking import irregular_points, track_peak

    v, a = track.speeds, track.amplitude
    irregular = irregular_points(track.kinds) if track.kinds is not None else np.zeros(v.size, dtype=bool)
    ok = np.isfinite(a) & ~irregular
    if not np.any(ok):
        speed, value, median = math.nan, math.nan, math.nan
    else:
        speed, value = track_peak(v[ok], a[ok])
        median = float(np.median(a[ok]))
    found = bool(np.isfinite(speed) and window[0] <= speed <= window[1] and value >= prominence * median)
    return dict(
        resonance=found,
        peak_speed_rpm=None if math.isnan(speed) else speed,
        peak_over_median=None if math.isnan(value) or not median > 0 else value / median,
        window_rpm=list(window),
        irregular_rpm=[float(x) for x in v[irregular]],
        irregular_amplitude=[float(x) for x in a[irregular]],
    )


@dataclass(frozen=True)
class CalibrationReport:
    parameters: dict  # name -> (before, after)
    calibrate_on: str
    validate_on: str
    calibration_before: float
    calibration_after: float
    validation_before: float
    validation_after: float
    identification: object
    nominal: DrivelineTracks
    calibrated: DrivelineTracks
    measured: DrivelineTracks
    history: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return dict(
            calibrate_on=self.calibrate_on,
            validate_on=self.validate_on,
            parameters=[dict(name=k, before=b, after=a) for k, (b, a) in self.parameters.items()],
            objective={
                "calibration": {"before": self.calibration_before, "after": self.calibration_after},
                "validation": {"before": self.validation_before, "after": self.validation_after},
            },
            identification=self.identification.as_dict(),
            history=self.history,
            tracks={
                "measured": self.measured.as_dict(),
                "nominal": self.nominal.as_dict(),
                "calibrated": self.calibrated.as_dict(),
            },
        )


class _TrackResiduals:
    """ε(x) of 003 eq 6 on one pickup for the identification (picklable)."""

    def __init__(self, objective, base, pickup, speeds, loads, tol):
        self.objective, self.base, self.pickup = objective, base, pickup
        self.speeds, self.loads, self.tol = speeds, loads, tol

    def __call__(self, values):
        tr = driveline_tracks(
            {**self.base, **values}, speeds_rpm=self.speeds, loads=self.loads, pickups=(self.pickup,), tol=self.tol
        )
        return self.objective.error_vector(tr.tracks(self.pickup))


def calibrate_and_validate(
    measured: DrivelineTracks,
    *,
    parameters: dict,
    x0: dict | None = None,
    nominal: dict | None = None,
    calibrate_on: str = "input_shaft",
    validate_on: str = "ring_gear",
    tol: float = 1e-4,
    global_search: str | None = "scan",
    scan_points: int = 8,
    max_nfev: int = 12,
    executor=None,
    progress=None,
    cancel=None,
) -> CalibrationReport:
    """003 §4–5 (module docstring). measured: tracks at both loads for (at least) the two pickups,
    e.g. from a rig CSV or another model; parameters: name -> (low, high) in the preset's units;
    nominal: the uncalibrated overrides (default: the preset's values)."""
    _check_pickups((calibrate_on, validate_on))
    preset = get_preset(PRESET)
    for name in parameters:
        preset.parameter(name)
    nominal = dict(nominal or {})
    speeds, loads = measured.speeds_rpm, measured.loads

    def stage(lo, hi):
        def p(frac, msg):
            if progress is not None:
                progress(lo + (hi - lo) * frac, msg)

        return p

    nom = driveline_tracks(
        nominal,
        speeds_rpm=speeds,
        loads=loads,
        pickups=(calibrate_on, validate_on),
        tol=tol,
        executor=executor,
        progress=stage(0.0, 0.1),
        cancel=cancel,
    )
    obj_cal = TrackObjective.calibrated_to(measured.tracks(calibrate_on), nom.tracks(calibrate_on))
    obj_val = TrackObjective.calibrated_to(measured.tracks(validate_on), nom.tracks(validate_on))
    residuals = _TrackResiduals(obj_cal, nominal, calibrate_on, speeds, loads, tol)
    start = {k: nominal.get(k, preset.parameter(k).value) for k in parameters}
    start.update(x0 or {})
    ident = identify(
        residuals,
        bounds=parameters,
        x0=start,
        global_search=global_search,
        max_nfev=max_nfev,
        scan_points=scan_points,
        executor=executor,
        progress=stage(0.1, 0.9),
        cancel=cancel,
    )
    cal = driveline_tracks(
        {**nominal, **ident.values},
        speeds_rpm=speeds,
        loads=loads,
        pickups=(calibrate_on, validate_on),
        tol=tol,
        executor=executor,
        progress=stage(0.9, 1.0),
        cancel=cancel,
    )
    return CalibrationReport(
        parameters={k: (start[k], ident.values[k]) for k in parameters},
        calibrate_on=calibrate_on,
        validate_on=validate_on,
        calibration_before=obj_cal(nom.tracks(calibrate_on)),
        calibration_after=obj_cal(cal.tracks(calibrate_on)),
        validation_before=obj_val(nom.tracks(validate_on)),
        validation_after=obj_val(cal.tracks(validate_on)),
        identification=ident,
        nominal=nom,
        calibrated=cal,
        measured=measured,
        history=[dict(stage=a, evaluations=b, phi=c) for a, b, c in ident.history],
    )


#: 003 Table 2: factor -> (preset parameters it sets, low, high); E levels relative to the nominal
TABLE_2 = {
    "arc_spring_stiffness": (("k1_arc", "k2_arc"), 6.0, 26.0),  # N·m/°
    "input_shaft_stiffness": (("k_input",), 0.75, 1.25),  # × nominal
    "driveshaft_stiffness": (("k_ds_left", "k_ds_right"), 0.75, 1.25),
    "rig_inertia": (("J_rig",), 1.5, 10.0),  # kg·m²
}
RELATIVE = {"input_shaft_stiffness", "driveshaft_stiffness"}


@dataclass(frozen=True)
class ModeStudy:
    design: object
    frequencies: np.ndarray  # runs × modes [Hz], undamped, sorted
    effects: dict  # factor -> effect on each mode frequency [Hz]
    overrides: list  # per run
    static_load_Nm: float
    speed_rpm: float

    def as_dict(self) -> dict:
        return dict(
            design=self.design.as_dict(),
            frequencies_Hz=self.frequencies,
            main_effects_Hz={k: v for k, v in self.effects.items()},
            overrides=self.overrides,
            static_load_Nm=self.static_load_Nm,
            speed_rpm=self.speed_rpm,
        )


def throttle_for_mean_torque(torque_Nm: float, overrides: dict | None = None) -> float:
    """Throttle at which the preset's engine delivers `torque_Nm` mean torque (linear in throttle)."""
    from ..models.excitations import engine_mean_torque
    from ..models.presets.driveline import engine_of

    preset = get_preset(PRESET)
    t = [engine_mean_torque(engine_of(preset.si_values({**(overrides or {}), "throttle": x}))) for x in (0.2, 0.6)]
    x = 0.2 + (torque_Nm - t[0]) * 0.4 / (t[1] - t[0])
    if not 0 <= x <= 1:
        raise ParameterError("static_load", f"{torque_Nm} N·m needs throttle {x:.2f}, outside [0, 1]")
    return float(x)


def factorial_mode_study(
    *,
    static_load_Nm: float = 100.0,
    speed_rpm: float = 1000.0,
    f_max: float = 150.0,
    base: dict | None = None,
    executor=None,
    progress=None,
    cancel=None,
) -> ModeStudy:
    """003 Table 2 and Fig 5 (module docstring): undamped linearised modes up to f_max [Hz] of each
    of the 8 runs (DMF friction sliding: its spring acts with the tangent stiffness at the static
    twist), and the main effect of each factor on each mode's frequency. base: other preset values
    (the design sets speed, throttle, stiff_scale = 1 and the factors' parameters over them)."""
    preset = get_preset(PRESET)
    levels = {k: (lo, hi) for k, (_, lo, hi) in TABLE_2.items()}
    design = fractional_factorial(levels, {"rig_inertia": "ABC"})
    base = dict(base or {})
    throttle = throttle_for_mean_torque(static_load_Nm, base)
    runs = []
    for run in design.runs:
        ov = {**base, "speed": speed_rpm, "throttle": throttle, "stiff_scale": 1.0}
        for factor, value in run.items():
            names = TABLE_2[factor][0]
            for n in names:
                ov[n] = value * preset.parameter(n).value if factor in RELATIVE else value
        runs.append(ov)
    F = _mode_table(PRESET, runs, f_max, executor, progress, cancel)
    return ModeStudy(design, F, main_effects(design, F), runs, static_load_Nm, speed_rpm)


def mode_study(
    preset_name: str, design, *, base: dict | None = None, f_max: float = 150.0, executor=None, progress=None
) -> ModeStudy:
    """Linearised undamped modes of any preset over any design (factor = preset parameter, values in
    its unit), with main effects where the design is two-level (fractional/full factorial)."""
    preset = get_preset(preset_name)
    for f in design.factors:
        preset.parameter(f)
    runs = [{**(base or {}), **run} for run in design.runs]
    F = _mode_table(preset_name, runs, f_max, executor, progress)
    effects = main_effects(design, F) if design.kind.startswith("2^") else {}
    return ModeStudy(design, F, effects, runs, float("nan"), float("nan"))


def _mode_table(preset_name, runs, f_max, executor, progress, cancel=None) -> np.ndarray:
    tasks = [(preset_name, ov, f_max) for ov in runs]
    if executor is not None:
        freqs = list(executor.map(_run_modes, tasks))
    else:
        freqs = []
        for i, task in enumerate(tasks):
            check_cancel(cancel, "mode study")
            freqs.append(_run_modes(task))
            if progress is not None:
                progress((i + 1) / len(tasks), f"run {i + 1} of {len(tasks)}")
    n = min(len(f) for f in freqs)
    return np.array([f[:n] for f in freqs])


def _run_modes(args):
    from ..analyses.linear import linearize, modes

    preset_name, ov, f_max = args
    model = get_preset(preset_name).build(ov)
    res = modes(linearize(model, friction="sliding", stiffness="tangent"), f_max=f_max)
    return np.sort(res.undamped_frequencies)
