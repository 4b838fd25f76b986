"""The discrepancy workflow on order tracks (format (iii)) against a preset (e.g. `driveline-4cyl`).

Rows `load,signal,order,speed_rpm,amplitude`: `load` is the preset's load parameter (`throttle` for
driveline-4cyl), `signal` a signal of the model ('secondary.speed', 'arc_spring.twist'), amplitude in
the signal's SI unit (peak, as dmflab.analyses.order_tracking.order_track gives it).

(a) Baseline calibration. The preset's DMF damping — viscous `c_dmf` [N·m·s/rad] and hysteresis
torque `T_hyst` [N·m] (`BASELINE_CALIBRATION`; both "assumed" in the preset, the first thing a DMF
engineer calibrates) — is fitted to the tracks with dmflab.calibration.identify directly on the core
(bounded trust-region least squares within the preset's ranges, uncertainty from its Jacobian).
Damping only, on purpose: it changes the amplitudes at every load alike and cannot make the DMF
stiffer at one load only, so a hidden stiffening stage stays in the residual (a stiffness scale such
as 003's `stiff_scale` would absorb it). The preset's gap before and after this calibration is
reported (`baseline_calibration`); the candidates are ranked against the calibrated baseline.

(c) Candidates are elements added between the DMF's primary and secondary (`dmf_elements`; the
friction elements are the rig's, effects.rigid_friction_elements):
stiffening_stage, centrifugal_friction, angle_dependent_friction (friction ∝ the arc spring's torque),
stiction (the DMF's Coulomb hysteresis becomes LuGre friction, 000 eq 1) and fractional_damping
(002 eq 18). viscous_damping and coulomb_friction would add a second element in parallel to the
calibrated c_dmf / T_hyst — the same parameter — and are listed in `not_ranked` with that reason, as
are clearance (no load's twist passes zero, so a free play only shifts the mean twist) and
spring_mass (the preset's arc spring is one tabulated element).

One model evaluation is a periodic steady state per load and speed (order_track, ~0.5–1 s for
driveline-4cyl at 16 rows; ~4 s with a fractional damper), so the candidate fits run on a response
surface: each candidate is evaluated by the core at a few values of its parameter (0 and two to four
more), the log-amplitudes are interpolated in between (PCHIP, monotone and exact at the nodes), and
the calibrated damping enters linearly through the Jacobian J = ∂ln A/∂(c_dmf, T_hyst) at the
calibrated point, so every cross-validation fold refits the damping together with the candidate
(and the baseline's own held-out gap refits the damping per fold). The named effect is finally
evaluated exactly at the fitted values (`gap_after_exact`). A stiffening stage changes the response
only through which loads work beyond its knee (the twist oscillates by well under a degree around the
load's mean twist), so its knee is scanned over the gaps between the loads' mean DMF twists and its
stiffness fitted for each; stiction scans its Stribeck speed, fractional damping its order.

Residuals (ln A_model − ln A_meas)/σ, σ the relative noise of the amplitudes: from the optional
column `amplitude_std` (relative), else from the scatter of ln A about a quadratic in ln(speed) per
track with the worst point left out (pooled), at least 0.2 %. Gap: RMS relative amplitude error on held-out speeds
(folds over interleaved speeds).

(d) Naming on its own evidence. A candidate is significant by the workflow's χ²
rule, and named only when its defining parameters' 95 % intervals exclude the value at which it
vanishes (workflow.own_evidence, VANISHING; a stage's knee must lie inside the loads' mean DMF twists).
The interval is Wald (the surface fit's Jacobian) where finite and off the surface's bounds, else the
profile likelihood on the surface — the damping refitted (linear, bounded) at every value, the rise
PROFILE_RISE·max(1, reduced χ²) — and the scanned shape parameters (knee, Stribeck speed, order) get
their interval from the profile χ² over the scan (fractional order 1 is the current model with its
c_dmf refitted, i.e. viscous damping; stiction at ΔT = 0 is the Coulomb hysteresis). Significant
candidates that fail are listed in the step's `rejected`. Before the decision every candidate that
could be named (held-out significance at least half its threshold) has its surface recentred: core
nodes at its optimum and ± half its interval with the damping as fitted with it, and ∂ln A/∂damping
there (a surface carries the damping through the Jacobian of the model it was built on, which a
second effect — the damping moving back from where the first step put it — leaves far behind), and
it is cross-validated and judged again on that surface, until the damping stops moving (at most 3
passes); the next step uses the winner's Jacobian. The decision itself is the common workflow's
(workflow.ranking_entry, workflow.decide, workflow.step_record).

(e) A second step (max_steps, default 2): with the named effect in the model (exact, at its fitted
values; the damping refitted), every other candidate is screened by adding its first-step surface
to the current model (no core evaluation); a candidate whose in-sample χ² drop reaches half the
naming threshold, and the best-screening one in any case, gets its surfaces rebuilt on the core on
top of the current model, then the same rules. In that step the first effect's parameters stay at their all-data fit (for the current model
and the candidates alike); the damping and the new candidate are refitted per fold.

Verdict: workflow.verdict_for on the final model's held-out reduced χ², the tracks
(load, signal, order) as tests and the low/mid/high thirds of the speed range as regions
(extras `verdict`, `verdict_detail`).

With an `executor` (concurrent.futures) the core evaluations of a batch (surface nodes, refinements,
the Jacobian columns of the calibration) run in parallel, one order track per task.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .effects import DEG, EFFECTS, RPM, VOCABULARY, rigid_friction_elements
from .fitting import fit_multistart
from .measurements import read_order_tracks

#: step (a): preset parameters calibrated to the tracks (the DMF's damping: viscous, hysteresis)
BASELINE_CALIBRATION = ("c_dmf", "T_hyst")
#: candidates that would duplicate a calibrated baseline parameter (same element type in parallel)
REDUNDANT_WITH = {"viscous_damping": "c_dmf", "coulomb_friction": "T_hyst"}
ORDER_CANDIDATES = (
    "stiffening_stage",
    "viscous_damping",
    "coulomb_friction",
    "centrifugal_friction",
    "angle_dependent_friction",
    "stiction",
    "fractional_damping",
)
#: the parameter of each friction effect at whose value 0 it vanishes (no element is added)
VANISHING_KEY = {
    "centrifugal_friction": "centrifugal_friction.torque_at_1000rpm_Nm",
    "angle_dependent_friction": "angle_dependent_friction.p1_Nm_per_deg",
}
#: the preset's DMF: its two sides, its arc spring and hysteresis elements, the parameters behind them
DMF = dict(a="primary", b="secondary", spring="arc_spring", k_soft="k1_arc", t_hyst="T_hyst")
#: Stribeck speeds [°/s] and fractional orders [-] scanned (the shape parameters of stiction and fractional damping)
STRIBECK_SCAN = (5.0, 50.0)
FRACTIONAL_SCAN = (0.3, 0.7)
#: a profile-likelihood 95 % interval: where χ² rises by this (χ²₁ quantile) times max(1, reduced χ²)
PROFILE_RISE = 3.84
#: where a scanned shape parameter's interval ends when the profile has not risen at the scan's edge
#: (order 0 is a spring, 1 viscous damping; a Stribeck speed between 0 and 10× the scan's top)
SCAN_LIMITS = {"fractional_damping.order": (0.0, 1.0), "stiction.stribeck_speed_deg_s": (0.0, 500.0)}


def dmf_elements(effects, p, *, values=None, band=(1.0, 500.0)):
    """(elements, preset overrides) that realise the candidate `effects` with parameters `p`
    ("<effect>.<param>", engineering units) between the preset's DMF primary and secondary.

    values: the preset's values in their units (the soft arc-spring rate k1 [N·m/°] normalises the
    angle-dependent friction, T_f = (p1/k1)·|T_arc| = p1·|θ| on the soft stage, 001 eqs 11–14 / 002 T_f1;
    the hysteresis torque T_hyst [N·m] is the sliding level of stiction's LuGre element, which then
    replaces the preset's Coulomb hysteresis: override T_hyst = 0). band [Hz]: where the fractional
    damper's (iω)^β is fitted (the data's forcing frequencies)."""
    from ..models import (
        FractionalDamper,
        StagedSpring,
        ViscousDamper,
    )

    a, b = DMF["a"], DMF["b"]
    values = values or {}
    els, changes = [], {}
    if "stiffening_stage" in effects and p.get("stiffening_stage.stiffness_Nm_per_deg", 0.0) > 0:
        els.append(
            StagedSpring(
                name="diag_stage",
                a=a,
                b=b,
                stiffnesses=(p["stiffening_stage.stiffness_Nm_per_deg"] / DEG,),
                gaps=(p["stiffening_stage.knee_deg"] * DEG,),
                compression_only=False,
            )
        )
    if "viscous_damping" in effects and p.get("viscous_damping.damping_Nms_per_deg", 0.0) > 0:
        els.append(ViscousDamper(name="diag_viscous", a=a, b=b, damping=p["viscous_damping.damping_Nms_per_deg"] / DEG))
    # the friction effects are the rig's elements (effects.rigid_friction_elements) on the DMF: the
    # angle-dependent friction presses with the arc spring's torque, T_f = (p1/k1)·|T_arc| = p1·|θ| on
    # the soft stage; an element whose defining value is 0 is left out (the current model itself)
    fr = {e for e in ("centrifugal_friction", "angle_dependent_friction") if e in effects}
    fr = {e for e in fr if p.get(VANISHING_KEY[e], 0.0) > 0}
    if "stiction" in effects:
        # stiction's LuGre element carries the preset's hysteresis T_hyst as its sliding level
        fr.add("stiction")
        tc = float(values[DMF["t_hyst"]])
        p = {
            **p,
            "stiction.breakaway_excess_Nm": max(0.0, p.get("stiction.breakaway_excess_Nm", 0.0)),
            "stiction.stribeck_speed_deg_s": p.get("stiction.stribeck_speed_deg_s", STRIBECK_SCAN[0]),
        }
        changes[DMF["t_hyst"]] = 0.0
    elif "coulomb_friction" in effects and p.get("coulomb_friction.torque_Nm", 0.0) > 0:
        fr.add("coulomb_friction")
        tc = p["coulomb_friction.torque_Nm"]
    else:
        tc = 0.0
    if fr:
        k1 = float(values[DMF["k_soft"]]) / DEG if "angle_dependent_friction" in fr else 1.0
        els += rigid_friction_elements(fr, p, k1, tc, spring=DMF["spring"], v_min=0.05, prefix="diag_")
    if "fractional_damping" in effects and p.get("fractional_damping.coefficient_1Hz_Nm_per_deg", 0.0) > 0:
        beta = p["fractional_damping.order"]
        els.append(
            FractionalDamper(
                name="diag_fractional",
                a=a,
                b=b,
                order=beta,
                band_low=band[0],
                band_high=band[1],
                n_terms=10,
                coefficient=p["fractional_damping.coefficient_1Hz_Nm_per_deg"] / DEG / (2 * math.pi) ** beta,
            )
        )
    return tuple(els), changes


@dataclass(frozen=True)
class OrderData:
    load: np.ndarray
    signal: np.ndarray
    order: np.ndarray
    speed_rpm: np.ndarray
    amplitude: np.ndarray
    sigma: float  # relative noise of one amplitude
    noise_source: str


class OrderModel:
    """The preset at each load, with baseline overrides `base` and extra DMF elements → amplitudes
    at the rows [the signals' SI units] and each load's mean |DMF twist| [°] (cached)."""

    def __init__(
        self, data: OrderData, preset: str, overrides=None, load_parameter="throttle", tol=1e-3, samples_per_period=128
    ):
        from ..models.presets import get_preset

        self.data = data
        self.preset_name = preset
        self.preset = get_preset(preset)
        self.overrides = dict(overrides or {})
        self.load_parameter = load_parameter
        self.preset.parameter(load_parameter)  # raises naming the parameter if the preset lacks it
        self.tol = tol
        self.samples = samples_per_period
        f = data.order * data.speed_rpm / 60.0
        self.band = (max(0.05, float(f.min()) / 3.0), 3.0 * float(f.max()))  # forcing frequencies [Hz]
        self.cache = {}
        self.evaluations = 0
        self.seconds = 0.0

    def spec(self):
        return (self.data, self.preset_name, self.overrides, self.load_parameter, self.tol, self.samples)

    @staticmethod
    def key(effects, p, base=None):
        r = lambda d: tuple(sorted((k, round(float(v), 10)) for k, v in (d or {}).items()))  # noqa: E731
        return (tuple(sorted(effects)), r(p), r(base))

    def values(self, base=None) -> dict:
        return self.preset.values({**self.overrides, **(base or {})})

    def amplitudes(self, effects, p, *, base=None, with_means=False):
        from ..analyses.order_tracking import order_track

        key = self.key(effects, p, base)
        if key not in self.cache:
            t0 = time.perf_counter()
            d = self.data
            out = np.zeros(d.amplitude.size)
            twist = {}
            els, changes = dmf_elements(effects, p, values=self.values(base), band=self.band)
            for load in np.unique(d.load):
                rows = np.nonzero(d.load == load)[0]
                model = self.preset.build(
                    {**self.overrides, **(base or {}), **changes, self.load_parameter: float(load)}
                )
                model = model.with_elements(*els)
                speeds = np.unique(d.speed_rpm[rows])
                orders = tuple(np.unique(d.order[rows]).tolist())
                signals = tuple(dict.fromkeys(d.signal[rows].tolist()))
                tw = f"{DMF['spring']}.twist"
                has_spring = any(e.name == DMF["spring"] for e in model.elements)
                sig_all = signals + ((tw,) if has_spring and tw not in signals else ())
                tr = order_track(
                    model,
                    speeds=speeds * RPM,
                    orders=orders,
                    signals=sig_all,
                    tol=self.tol,
                    samples_per_period=self.samples,
                    # an objective evaluation: the reverse-path check adds work and no residual
                    path_check=False,
                )
                for i in rows:
                    si = int(np.searchsorted(speeds, d.speed_rpm[i]))
                    out[i] = tr.amplitudes[d.signal[i]][si, orders.index(d.order[i])]
                if has_spring:
                    twist[float(load)] = float(np.mean(np.abs(tr.means[tw]))) / DEG
            self.evaluations += 1
            self.seconds += time.perf_counter() - t0
            self.cache[key] = (out, twist)
        out, twist = self.cache[key]
        return (out, twist) if with_means else out


def _evaluate(task):
    """One core evaluation in a worker: (OrderModel.spec(), effects, p, base) → (amplitudes, twists, seconds)."""
    spec, effects, p, base = task
    om = OrderModel(*spec)
    out, twist = om.amplitudes(effects, p, base=base, with_means=True)
    return out, twist, om.seconds


class _Batch:
    """Independent core evaluations [(effects, p, base)] — in parallel on an executor — into om's cache."""

    def __init__(self, om, executor, check, say):
        self.om, self.executor, self.check, self.say = om, executor, check, say

    def run(self, jobs, *, label="", frac=(0.0, 1.0)):
        om = self.om
        todo, seen = [], set()
        for j in jobs:
            k = om.key(*j)
            if k not in om.cache and k not in seen:
                seen.add(k)
                todo.append(j)
        n = max(1, len(todo))
        if self.executor is not None and len(todo) > 1:
            futs = [self.executor.submit(_evaluate, (om.spec(), *j)) for j in todo]
            for i, (j, fu) in enumerate(zip(todo, futs)):
                try:
                    self.check()
                except BaseException:
                    for g in futs:
                        g.cancel()
                    raise
                out, twist, s = fu.result()
                om.cache[om.key(*j)] = (out, twist)
                om.evaluations += 1
                om.seconds += s
                self.say(
                    frac[0] + (frac[1] - frac[0]) * (i + 1) / n, f"{label}: {i + 1} of {len(todo)} core evaluations"
                )
        else:
            for i, j in enumerate(todo):
                self.check()
                om.amplitudes(j[0], j[1], base=j[2])
                self.say(
                    frac[0] + (frac[1] - frac[0]) * (i + 1) / n, f"{label}: {i + 1} of {len(todo)} core evaluations"
                )
        return [om.amplitudes(j[0], j[1], base=j[2]) for j in jobs]


class _BaselineResiduals:
    """(ln A(c_dmf, T_hyst) − ln A_meas)/σ of the preset on the core, for identify (picklable)."""

    def __init__(self, om, y, sigma):
        self.om, self.y, self.sigma = om, y, sigma

    def __call__(self, values):
        return (np.log(self.om.amplitudes((), {}, base=values)) - self.y) / self.sigma


def read_order_data(source, *, delimiter: str = ",", decimal: str = ".") -> OrderData:
    from ..errors import MeasurementError
    from ..measurements.csv import read_table
    from .measurements import _text

    text = _text(source) if not hasattr(source, "order") else None
    tr = read_order_tracks(text if text is not None else source, delimiter=delimiter, decimal=decimal)
    std = None
    if text is not None and "amplitude_std" in text.splitlines()[0]:
        cols, _ = read_table(text, numeric=["amplitude_std"], delimiter=delimiter, decimal=decimal)
        std = cols["amplitude_std"]
    amp = np.asarray(tr.amplitude, float)
    bad = np.nonzero(amp <= 0)[0]
    if bad.size:
        raise MeasurementError(
            "order amplitudes must be > 0 for the (logarithmic) comparison", row=int(bad[0]) + 2, column="amplitude"
        )
    sig = np.array(tr.signal, dtype=object)
    if std is not None:
        sigma, src = float(np.sqrt(np.mean(std**2))), "column amplitude_std"
    else:
        # residual of a quadratic in ln(speed) of each track's ln A (a power law and a gentle bend are
        # signal, not noise), pooled with the degrees of freedom; conservative near a resonance
        ss, dof = 0.0, 0
        for key in set(zip(tr.load.tolist(), sig.tolist(), tr.order.tolist())):
            m = (tr.load == key[0]) & (sig == key[1]) & (tr.order == key[2])
            if m.sum() >= 7:
                x = np.log(tr.speed_rpm[m])
                yy = np.log(amp[m])
                V = np.column_stack([np.ones_like(x), x, x * x])
                # trimmed: the point whose removal fits best is left out (a resonance at the end of the
                # range is one point a quadratic cannot follow)
                best = math.inf
                for j in range(x.size):
                    keep = np.arange(x.size) != j
                    r = yy[keep] - V[keep] @ np.linalg.lstsq(V[keep], yy[keep], rcond=None)[0]
                    best = min(best, float(r @ r))
                ss += best
                dof += int(m.sum()) - 4
        if dof:
            sigma, src = (
                math.sqrt(ss / dof),
                (
                    f"scatter about a quadratic in ln(speed) per track, the worst point left "
                    f"out ({dof} degrees of freedom)"
                ),
            )
        else:
            sigma, src = 0.02, "assumed (2 %)"
    return OrderData(
        load=np.asarray(tr.load, float),
        signal=sig,
        order=np.asarray(tr.order, float),
        speed_rpm=np.asarray(tr.speed_rpm, float),
        amplitude=amp,
        sigma=max(sigma, 0.002),
        noise_source=src,
    )


class _Surface:
    """ln A(x) of one candidate (one free parameter, others fixed) by PCHIP through core evaluations."""

    def __init__(self, xs, ys):
        from scipy.interpolate import PchipInterpolator

        self.lo, self.hi = float(xs[0]), float(xs[-1])
        self.f = PchipInterpolator(np.asarray(xs), np.log(np.asarray(ys)), axis=0)

    def __call__(self, x):
        return self.f(np.clip(x, self.lo, self.hi))


def profile_interval(chi2_of, x_hat, lo, hi, *, rise, n_grid=121):
    """Profile-likelihood interval {x ∈ [lo, hi] : χ²(x) ≤ min χ² + rise}, the connected piece around
    the minimum (chi2_of: x → χ² minimised over the other parameters). The crossings are found on a
    grid and refined by bisection; a side without a crossing ends at its bound.
    Returns (low, high, open_low, open_high) — open: the bound was reached without the rise."""
    grid = np.unique(np.concatenate([np.linspace(lo, hi, n_grid), [float(np.clip(x_hat, lo, hi))]]))
    f = np.array([chi2_of(float(x)) for x in grid])
    i0 = int(np.argmin(f))
    level = float(f[i0]) + rise

    def cross(a, b):  # f(a) ≤ level < f(b)
        fa = chi2_of(a) - level
        for _ in range(40):
            m = 0.5 * (a + b)
            fm = chi2_of(m) - level
            if (fm <= 0) == (fa <= 0):
                a, fa = m, fm
            else:
                b = m
        return 0.5 * (a + b)

    i = i0
    while i > 0 and f[i - 1] <= level:
        i -= 1
    low, open_low = (float(grid[0]), True) if i == 0 else (cross(float(grid[i]), float(grid[i - 1])), False)
    j = i0
    while j < grid.size - 1 and f[j + 1] <= level:
        j += 1
    high, open_high = (
        (float(grid[-1]), True) if j == grid.size - 1 else (cross(float(grid[j]), float(grid[j + 1])), False)
    )
    return low, high, open_low, open_high


def _scan_interval(points, x_best, level, limits):
    """Interval of a scanned parameter from its profile χ² at the scanned values [(x, χ²)]: the
    connected accepted run around x_best (χ² ≤ level), ended by linear interpolation of χ² towards
    the first rejected neighbour, or at `limits` where the scan ends accepted."""
    pts = sorted(points)
    xs = [p[0] for p in pts]
    cs = [p[1] for p in pts]
    i0 = min(range(len(xs)), key=lambda i: abs(xs[i] - x_best))

    def between(i, j):  # i accepted, j rejected
        if cs[j] == cs[i]:
            return xs[j]
        t = (level - cs[i]) / (cs[j] - cs[i])
        return xs[i] + max(0.0, min(1.0, t)) * (xs[j] - xs[i])

    i = i0
    while i > 0 and cs[i - 1] <= level:
        i -= 1
    low = limits[0] if i == 0 else between(i, i - 1)
    j = i0
    while j < len(xs) - 1 and cs[j + 1] <= level:
        j += 1
    high = limits[1] if j == len(xs) - 1 else between(j, j + 1)
    return (float(min(low, x_best)), float(max(high, x_best)))


class _Additive:
    """A first-step surface added to another model: ln A_current + (S(x) − S(x0)) (the screen of later steps)."""

    def __init__(self, S, lnA, x0):
        self.S, self.lnA, self.y0 = S, lnA, S(x0)

    def __call__(self, x):
        return self.lnA + self.S(x) - self.y0


@dataclass(frozen=True)
class BaselineCalibration:
    """Step (a) on order tracks: the calibrated preset parameters and the local model around them."""

    keys: tuple  # calibrated preset parameters (BASELINE_CALIBRATION present in the preset)
    values: dict  # calibrated values [preset units]
    nominal: dict  # the preset's values (with overrides) [preset units]
    box: dict  # bounds of the per-fold refits [preset units]
    J: np.ndarray  # ∂ln A/∂value at the calibrated point (rows × keys) [1/preset unit]
    A: np.ndarray  # amplitudes of the calibrated baseline
    ident: object  # dmflab.calibration.Identification (None when nothing is calibrated)

    def shift(self, v: dict) -> np.ndarray:
        """ln A(v) − ln A(values), linear in the calibrated parameters."""
        if not self.keys:
            return 0.0
        return self.J @ np.array([v[k] - self.values[k] for k in self.keys])


def calibrate_baseline(
    om: OrderModel,
    y,
    sig,
    *,
    keys=BASELINE_CALIBRATION,
    executor=None,
    batch=None,
    cancel=None,
    max_nfev: int = 5,
    diff_step: float = 0.01,
) -> BaselineCalibration:
    """Fit the preset's DMF damping (`keys`, default c_dmf [N·m·s/rad] and T_hyst [N·m]) to the
    measured log-amplitudes y with dmflab.calibration.identify on the core (no global search: the
    preset's values start a trust-region least-squares fit within the preset's ranges; forward
    differences of diff_step × range). Returns the values, their uncertainty (ident) and the Jacobian
    of ln A at the optimum (forward differences, same step) for the per-fold refits."""
    from ..calibration import identify

    keys = tuple(k for k in keys if k in om.preset.names)
    nominal = om.values()
    A_nom = om.amplitudes((), {})
    if not keys:
        return BaselineCalibration(keys=(), values={}, nominal={}, box={}, J=np.zeros((y.size, 0)), A=A_nom, ident=None)
    bounds = {k: (om.preset.parameter(k).low, om.preset.parameter(k).high) for k in keys}
    x0 = {k: float(nominal[k]) for k in keys}
    res = _BaselineResiduals(om, y, sig)
    ident = identify(
        res,
        bounds=bounds,
        x0=x0,
        global_search=None,
        max_nfev=max_nfev,
        diff_step=diff_step,
        executor=executor,
        cancel=cancel,
    )
    vals = {k: float(ident.values[k]) for k in keys}
    steps = {}
    for k in keys:
        lo, hi = bounds[k]
        h = diff_step * (hi - lo)
        steps[k] = h if vals[k] + h <= hi else -h
    jobs = [((), {}, vals)] + [((), {}, {**vals, k: vals[k] + steps[k]}) for k in keys]
    outs = (
        batch.run(jobs, label="baseline Jacobian")
        if batch is not None
        else [om.amplitudes(*j[:2], base=j[2]) for j in jobs]
    )
    A = outs[0]
    J = np.column_stack([(np.log(o) - np.log(A)) / steps[k] for k, o in zip(keys, outs[1:])])
    box = {}
    for k in keys:
        lo, hi = bounds[k]
        d = max(0.5 * abs(vals[k]), 0.05 * (hi - lo))
        box[k] = (max(lo, vals[k] - d), min(hi, vals[k] + d))
    return BaselineCalibration(
        keys=keys, values=vals, nominal={k: float(nominal[k]) for k in keys}, box=box, J=J, A=A, ident=ident
    )


def _designs(om, cal, twist, pool, data, *, base=None, current=(), cur_p=None):
    """Surfaces to build on top of the model `current` (effects with values cur_p, damping `base`,
    default the calibrated one): [(candidate, fixed values, free key, nodes, zero-node job or None)]
    and the candidates left out with the reason. A node x of a design is the core evaluation
    (current + (candidate,), {**cur_p, **fixed, key: x}, base); node 0 is the current model itself
    unless a zero-node job is given (stiction at ΔT = 0 replaces the Coulomb hysteresis by LuGre)."""
    designs, not_ranked = [], []
    base = dict(cal.values if base is None else base)
    cur_p = dict(cur_p or {})
    vals = om.values(base)
    names = {e.name for e in om.preset.build({**om.overrides, **base}).elements}
    tw = sorted(twist.values())
    for c in VOCABULARY:
        if c not in pool:
            not_ranked.append(dict(name=c, reason="left out by the candidates option"))
            continue
        if c in current:
            not_ranked.append(dict(name=c, reason="already in the model (named in an earlier step)"))
            continue
        if c in REDUNDANT_WITH and REDUNDANT_WITH[c] in cal.keys:
            k = REDUNDANT_WITH[c]
            not_ranked.append(
                dict(
                    name=c,
                    reason=f"the calibrated baseline already fits the preset's own {k} "
                    f"({om.preset.parameter(k).description}); a second such element in parallel is "
                    "the same parameter",
                )
            )
            continue
        if c == "clearance":
            not_ranked.append(
                dict(
                    name=c,
                    reason="no load's DMF twist passes through zero (mean twists "
                    + ", ".join(f"{t:.1f}°" for t in tw)
                    + ", oscillating by well under a degree): a free "
                    "play at zero twist only shifts the mean twist and leaves the order amplitudes as "
                    "they are"
                    if tw and min(tw) > 1.0
                    else "a free play would replace the preset's tabulated arc spring, which is not built here",
                )
            )
            continue
        if c == "spring_mass":
            not_ranked.append(
                dict(
                    name=c,
                    reason="the preset's arc spring is one tabulated two-stage element; splitting "
                    "it around an inertia is not built for presets",
                )
            )
            continue
        if c not in ORDER_CANDIDATES:
            not_ranked.append(dict(name=c, reason="not expressible on the preset's DMF"))
            continue
        if c == "stiffening_stage":
            if not tw:
                not_ranked.append(
                    dict(name=c, reason=f"the preset has no element {DMF['spring']!r} whose twist places a knee")
                )
                continue
            edges = [0.5 * tw[0]] + [0.5 * (tw[i] + tw[i + 1]) for i in range(len(tw) - 1)]
            # the DMF's own stiffest stage sets the scale (driveline-4cyl: k2_arc × stiff_scale)
            k_ref = max(
                float(vals.get("k1_arc", 10.0)), float(vals.get("k2_arc", 0.0)) * float(vals.get("stiff_scale", 1.0))
            )
            for knee in edges:
                designs.append(
                    (
                        c,
                        {"stiffening_stage.knee_deg": knee},
                        "stiffening_stage.stiffness_Nm_per_deg",
                        [0.0, 0.25 * k_ref, 0.75 * k_ref, 1.5 * k_ref, 3.0 * k_ref],
                        None,
                    )
                )
        elif c == "viscous_damping":
            designs.append((c, {}, "viscous_damping.damping_Nms_per_deg", [0.0, 0.002, 0.008, 0.03], None))
        elif c == "coulomb_friction":
            designs.append((c, {}, "coulomb_friction.torque_Nm", [0.0, 2.0, 8.0, 25.0], None))
        elif c == "centrifugal_friction":
            if np.unique(data.speed_rpm).size < 3:
                not_ranked.append(dict(name=c, reason="needs tracks over at least three speeds"))
                continue
            designs.append((c, {}, "centrifugal_friction.torque_at_1000rpm_Nm", [0.0, 0.3, 1.0, 3.0], None))
        elif c == "angle_dependent_friction":
            if DMF["spring"] not in names or DMF["k_soft"] not in vals:
                not_ranked.append(
                    dict(
                        name=c,
                        reason=f"the preset has no arc spring {DMF['spring']!r} with a soft rate "
                        f"{DMF['k_soft']!r} to take the normal force from",
                    )
                )
                continue
            designs.append((c, {}, "angle_dependent_friction.p1_Nm_per_deg", [0.0, 0.1, 0.3, 1.0], None))
        elif c == "stiction":
            tc = float(vals.get(DMF["t_hyst"], 0.0))
            if tc <= 0.05:
                not_ranked.append(
                    dict(
                        name=c,
                        reason=f"the (calibrated) DMF has no hysteresis friction "
                        f"({DMF['t_hyst']} = {tc:.3g} N·m) for a breakaway to build on",
                    )
                )
                continue
            zero = (tuple(current) + ("stiction",), {**cur_p, "stiction.breakaway_excess_Nm": 0.0}, base)
            for vs in STRIBECK_SCAN:
                designs.append(
                    (
                        c,
                        {"stiction.stribeck_speed_deg_s": vs},
                        "stiction.breakaway_excess_Nm",
                        [0.0, 1.0 * tc, 3.0 * tc],
                        zero,
                    )
                )
        elif c == "fractional_damping":
            f = data.order * data.speed_rpm / 60.0
            fc = float(np.exp(np.mean(np.log(f))))
            for beta in FRACTIONAL_SCAN:
                # nodes by the magnitude |b(iω)^β| at the data's mean forcing frequency: 0, 3, 12 N·m/°
                designs.append(
                    (
                        c,
                        {"fractional_damping.order": beta},
                        "fractional_damping.coefficient_1Hz_Nm_per_deg",
                        [0.0, 3.0 / fc**beta, 12.0 / fc**beta],
                        None,
                    )
                )
    return designs, not_ranked


def _param_entry(value, unit, se):
    """{value, unit, stderr, ci95} with a normal 95 % interval (value ± 1.96·stderr) [unit]."""
    se = float(se) if se is not None else math.nan
    return dict(value=float(value), unit=unit, stderr=se, ci95=[float(value - 1.96 * se), float(value + 1.96 * se)])


def diagnose_order_tracks(
    source,
    *,
    baseline=(),
    model=None,
    overrides=None,
    load_parameter="throttle",
    folds=4,
    seed=0,
    progress=None,
    cancel=None,
    candidates=None,
    executor=None,
    calibrate=BASELINE_CALIBRATION,
    delimiter=",",
    decimal=".",
    max_steps=2,
):
    """Steps a–e on order tracks against a preset (module docstring). calibrate: the preset
    parameters fitted in step (a) (default: the DMF damping; () leaves the preset as given);
    max_steps: effects named at most (one per step); executor: concurrent.futures executor for the
    core evaluations (at most its workers in parallel)."""
    from ..errors import Cancelled
    from .workflow import (
        DiagnosisReport,
        decide,
        is_cancelled,
        own_evidence,
        ranking_entry,
        step_record,
        threshold,
        verdict_for,
    )

    if not model:
        raise ParameterError("model", "order tracks are diagnosed against a preset: give --model (e.g. driveline-4cyl)")
    if baseline:
        raise ParameterError(
            "baseline",
            "for order tracks the baseline is the preset itself (leave --baseline empty)",
            ",".join(baseline),
        )
    t_start = time.perf_counter()
    data = source if isinstance(source, OrderData) else read_order_data(source, delimiter=delimiter, decimal=decimal)
    om = OrderModel(data, model, overrides, load_parameter)
    for k in calibrate:
        om.preset.parameter(k)  # a clear error for a parameter the preset lacks
    say = progress or (lambda f, m: None)
    n = data.amplitude.size
    y = np.log(data.amplitude)
    sig = data.sigma

    def check():
        if is_cancelled(cancel):
            raise Cancelled("diagnosis cancelled")

    batch = _Batch(om, executor, check, say)
    say(0.0, "preset order tracks")
    A_pre = om.amplitudes((), {})
    speeds = np.unique(data.speed_rpm)
    rng = np.random.default_rng(seed)
    k = max(2, min(folds, speeds.size))
    sp_perm = rng.permutation(speeds.size)
    fold_rows = [np.nonzero(np.isin(data.speed_rpm, speeds[sp_perm[i::k]]))[0] for i in range(k)]

    def gap_of(A):
        e = A / data.amplitude - 1.0
        return float(np.sqrt(np.mean(e * e))), np.abs(e)

    def chi2(lnA):
        return float(np.sum(((lnA - y) / sig) ** 2))

    # ---------------------------------------------------------------- (a) calibrate the baseline
    say(0.02, "calibrating the baseline: " + (", ".join(calibrate) or "nothing"))
    cal = calibrate_baseline(
        om,
        y,
        sig,
        keys=tuple(calibrate),
        executor=executor,
        batch=batch,
        cancel=(lambda: is_cancelled(cancel)) if cancel is not None else None,
    )
    A0, twist = om.amplitudes((), {}, base=cal.values, with_means=True)
    check()
    g_pre, g_pre_rows = gap_of(A_pre)
    chi_pre = chi2(np.log(A_pre))
    g_cal_in, _ = gap_of(A0)
    lnA0 = np.log(A0)
    src = "dmflab.calibration.identify"

    def fit_base(rows):
        if not cal.keys:
            return {}

        def res(v):
            return (lnA0[rows] + cal.shift(v)[rows] - y[rows]) / sig

        ident, _, _ = fit_multistart(res, cal.box, [dict(cal.values)], maxiter=50, seed=seed)
        return dict(ident.values)

    pred0 = np.zeros(n)
    for hold in fold_rows:
        train = np.setdiff1d(np.arange(n), hold)
        v = fit_base(train)
        pred0[hold] = (lnA0 + cal.shift(v))[hold] if cal.keys else lnA0[hold]
    chi0 = chi2(pred0)
    g0, g0_rows = gap_of(np.exp(pred0))
    say(0.3, f"baseline calibrated: gap {g_pre:.1%} → {g_cal_in:.1%}")

    # ---------------------------------------------------------------- (c)–(e) steps on response surfaces
    pool = [c for c in (candidates or VOCABULARY)]
    all_rows = np.arange(n)

    def box_around(ref):
        """bounds of the damping refits around ref (calibrate_baseline's box, recentred on each step's damping)"""
        box = {}
        for kk in cal.keys:
            lo, hi = om.preset.parameter(kk).low, om.preset.parameter(kk).high
            d = max(0.5 * abs(ref[kk]), 0.05 * (hi - lo))
            box[kk] = (max(lo, ref[kk] - d), min(hi, ref[kk] + d))
        return box

    def shift(v, ref, J=None):
        """ln A change from the damping ref → v, linear through J (default the baseline's ∂ln A/∂damping)."""
        if not cal.keys:
            return 0.0
        return (cal.J if J is None else J) @ np.array([v[kk] - ref[kk] for kk in cal.keys])

    def damping_profile(lnA, ref, rows=all_rows, J=None):
        """min over the damping (linear in it, within the box around ref) of χ²(rows) of lnA + shift."""
        b = (y[rows] - lnA[rows]) / sig
        if not cal.keys:
            return float(b @ b)
        from scipy.optimize import lsq_linear

        box = box_around(ref)
        lo = np.array([box[kk][0] - ref[kk] for kk in cal.keys])
        hi = np.array([box[kk][1] - ref[kk] for kk in cal.keys])
        A = (cal.J if J is None else J)[rows] / sig
        r = lsq_linear(A, b, bounds=(np.minimum(lo, -1e-12), np.maximum(hi, 1e-12)), method="bvls")
        res = A @ r.x - b
        return float(res @ res)

    def fit_surface(surf, rows):
        S, key, xs, ref = surf["S"], surf["key"], surf["xs"], surf["ref"]

        def res(v):
            return (
                (S(v[key])[rows] + shift(v, ref, surf.get("J"))[rows] - y[rows]) / sig
                if cal.keys
                else (S(v[key])[rows] - y[rows]) / sig
            )

        bounds = {**box_around(ref), key: (xs[0], xs[-1])}
        # started from every node: with the damping free the surface has local minima (a weak stage
        # plus more damping against the true stage with the damping as it was); surface fits are cheap
        starts = [{**ref, key: x} for x in xs[1:]]
        return fit_multistart(res, bounds, starts, maxiter=50, seed=seed)

    def cv_of(predict_fold):
        pred = np.zeros(n)
        for hold in fold_rows:
            pred[hold] = predict_fold(np.setdiff1d(all_rows, hold))[hold]
        return pred

    def cv_current(lnA, ref, J=None):
        """held-out ln A of a model whose only free parameters are the damping (linearised around ref)."""

        def fold(train):
            if not cal.keys:
                return lnA

            def res(v):
                return (lnA[train] + shift(v, ref, J)[train] - y[train]) / sig

            ident, _, _ = fit_multistart(res, box_around(ref), [dict(ref)], maxiter=50, seed=seed)
            return lnA + shift(dict(ident.values), ref, J)

        return cv_of(fold)

    def node_job(cur, c, fixed, key, x):
        return (tuple(cur["effects"]) + (c,), {**cur["p"], **fixed, key: x}, cur["base"])

    def make_surface(cur, c, fixed, key, xs, zero):
        """ln A on top of the current model through its (already evaluated) core nodes xs."""
        ys = [om.amplitudes(*zero[:2], base=zero[2]) if zero else np.exp(cur["lnA"])]
        ys += [om.amplitudes(*node_job(cur, c, fixed, key, x)[:2], base=cur["base"]) for x in xs[1:]]
        return dict(
            c=c,
            fixed=fixed,
            key=key,
            xs=list(xs),
            S=_Surface(xs, ys),
            ref=dict(cur["base"]),
            J=cur.get("J"),
            kind="core",
            zero=zero,
        )

    def exact_surfaces(designs, cur, label, frac):
        """Surfaces of `designs` on top of the current model by core evaluations, each refined once."""
        jobs = []
        for c, fixed, key, xs, zero in designs:
            jobs += ([zero] if zero else []) + [node_job(cur, c, fixed, key, x) for x in xs[1:]]
        batch.run(jobs, label=label, frac=frac)

        def make(c, fixed, key, xs, zero):
            return make_surface(cur, c, fixed, key, xs, zero)

        # one refinement per surface that could be named: a core evaluation at the surface's optimum on
        # all rows becomes a node (only where the in-sample χ² drop reaches half the naming threshold)
        out, refine = [], []
        for d in designs:
            surf = make(*d)
            ident, cost, _ = fit_surface(surf, all_rows)
            x_opt = float(ident.values[surf["key"]])
            xs = surf["xs"]
            far = min(abs(x_opt - x) for x in xs) > 0.02 * (xs[-1] - xs[0])
            promising = cur["chi2_in"] - cost > 0.5 * threshold(n, len(EFFECTS[surf["c"]].params))
            if far and promising:
                refine.append(node_job(cur, surf["c"], surf["fixed"], surf["key"], x_opt))
            out.append((d, surf, x_opt, far and promising))
        batch.run(refine, label=f"{label}: refinements", frac=(frac[1], frac[1]))
        final = []
        for d, surf, x_opt, refined in out:
            if refined:
                c, fixed, key, xs, zero = d
                final.append(make(c, fixed, key, sorted(list(xs) + [x_opt]), zero))
            else:
                final.append(surf)
        return final

    first_domain = {}

    def cv_entry(surf, cur):
        """The held-out figures of one surface: every fold refits its parameter and the damping."""
        fold_values = []

        def fold(train):
            ident, _, _ = fit_surface(surf, train)
            v = dict(ident.values)
            fold_values.append(float(v[surf["key"]]))
            return surf["S"](v[surf["key"]]) + shift(v, surf["ref"], surf.get("J"))

        pred = cv_of(fold)
        g, g_rows = gap_of(np.exp(pred))
        entry = ranking_entry(
            surf["c"],
            chi2_cv=chi2(pred),
            current_chi2_cv=cur["chi2_cv"],
            N=n,
            added_parameters=len(EFFECTS[surf["c"]].params),
            gap=g,
        )
        entry.update(
            fixed=surf["fixed"],
            surface=surf["kind"],
            fold_values={surf["key"]: fold_values},
            _surf=surf,
            _pred=pred,
            _rows=g_rows,
        )
        return entry

    def judge(entry, family, cur, tw_range):
        fit = named_fit(entry["_surf"], family, cur)
        entry["_fit"], entry["parameters"] = fit, fit["params"]
        ok, why = own_evidence(entry["name"], fit["params"], twist_range_deg=tw_range)
        entry["own_evidence"], entry["own_evidence_reason"] = bool(ok), why
        return entry

    def recentre(win, surfaces, cur, tw_range):
        """One Gauss–Newton-like pass on the core for the winner: core nodes at x̂ and x̂ ± half its
        95 % interval, evaluated with the damping as fitted with it, and ∂ln A/∂damping there; the
        entry cross-validated and judged again on that local surface → (entry or None if it fails)."""
        surf = win["_surf"]
        c, fixed, key = surf["c"], surf["fixed"], surf["key"]
        p = win["_fit"]["params"][key]
        x_hat = float(p["value"])
        h = 0.5 * (p["ci95"][1] - p["ci95"][0])
        lo_x, hi_x = first_domain[id(win["_root"])]
        nodes = sorted({max(lo_x, x_hat - h), x_hat, min(hi_x, x_hat + h)})
        if len(nodes) < 3 or not math.isfinite(h) or h <= 0:
            return None
        base_w = dict(win["_fit"]["base"])
        cw = dict(cur, base=base_w)
        steps_ = {}
        for kk in cal.keys:
            lo, hi = om.preset.parameter(kk).low, om.preset.parameter(kk).high
            d = 0.01 * (hi - lo)
            steps_[kk] = d if base_w[kk] + d <= hi else -d
        jobs = [node_job(cw, c, fixed, key, x) for x in nodes]
        centre = node_job(cw, c, fixed, key, x_hat)
        jobs += [(centre[0], centre[1], {**base_w, kk: base_w[kk] + steps_[kk]}) for kk in cal.keys]
        outs = batch.run(jobs, label="recentring a candidate's surface")
        ys, A_c = outs[:3], outs[1]
        J = (
            np.column_stack([(np.log(o) - np.log(A_c)) / steps_[kk] for kk, o in zip(cal.keys, outs[3:])])
            if cal.keys
            else None
        )
        s2 = dict(c=c, fixed=fixed, key=key, xs=nodes, S=_Surface(nodes, ys), ref=base_w, J=J, kind="core", zero=None)
        family = [s2 if s_["c"] == c and s_["fixed"] == fixed else s_ for s_ in surfaces if s_["c"] == c]
        entry = judge(cv_entry(s2, cur), family, cur, tw_range)
        entry["_root"] = win["_root"]
        return entry

    def polish(win, surfaces, cur, tw_range, passes=3):
        """Recentre a candidate's surface on its optimum until its damping stops moving (the first
        surfaces carry the damping through the Jacobian of the model they were built on, which a large
        damping change makes inaccurate — the shipped example's stage moves c_dmf 4.6 → 3.1, a second
        effect on top of a stage moves T_hyst back by ~5 N·m — and one pass can move it far again): at
        most `passes` passes, stopping when every damping value moved by less than 2 % of its refit
        box. The last pass is kept, whatever it says: it is the most accurate surrogate."""
        if win["_surf"]["kind"] != "core":
            return win
        win["_root"] = win
        first_domain[id(win)] = (win["_surf"]["xs"][0], win["_surf"]["xs"][-1])
        best, history = win, []
        for _ in range(passes):
            entry = recentre(best, surfaces, cur, tw_range)
            if entry is None:
                break
            box = box_around(best["_fit"]["base"])
            moved = max(
                (
                    abs(entry["_fit"]["base"][kk] - best["_fit"]["base"][kk]) / max(1e-12, box[kk][1] - box[kk][0])
                    for kk in cal.keys
                ),
                default=0.0,
            )
            history.append(
                dict(
                    nodes=[float(x) for x in entry["_surf"]["xs"]],
                    damping=dict(entry["_fit"]["base"]),
                    gap_cv=entry["gap"],
                    damping_moved=float(moved),
                )
            )
            best = entry
            if moved < 0.02:
                break
        if best is not win:
            best["recentring"] = history
        return best

    def rank(surfaces, cur, tw_range):
        """Cross-validate every surface, one entry per effect (its best design), own evidence for each;
        every candidate that could be named recentred before the decision → (ranked entries, winner or
        None, rejected)."""
        entries = sorted((cv_entry(surf, cur) for surf in surfaces), key=lambda r: r["score"])
        seen, ranked = set(), []
        for r in entries:
            if r["name"] not in seen:
                seen.add(r["name"])
                ranked.append(judge(r, [s_ for s_ in surfaces if s_["c"] == r["name"]], cur, tw_range))
        # a candidate's significance is decided on its recentred surface: on the surface it was first
        # built on, its damping refit is linear about the current model's damping, which is where the
        # current model put it — without the candidate — and a second effect is exactly the case where
        # the damping must move back far (T_hyst took up the missing friction's level)
        for i, r in enumerate(ranked):
            if r["_surf"]["kind"] == "core" and r["significance"] >= 0.5 * r["threshold"]:
                ranked[i] = polish(r, surfaces, cur, tw_range)
        ranked.sort(key=lambda r: r["score"])
        # every entry was judged on its own evidence above (the report shows it for each)
        winner, rejected = decide(ranked, n, lambda r: (r["own_evidence"], r["own_evidence_reason"]), check_all=True)
        return ranked, winner, rejected

    def named_fit(surf, family, cur):
        """All-data fit of a surface with every parameter's 95 % interval (Wald where finite and off
        the bounds, else the profile on the surface) and the shape parameter's profile over the scan."""
        ident, cost, _ = fit_surface(surf, all_rows)
        key, xs, ref = surf["key"], surf["xs"], surf["ref"]
        v = dict(ident.values)
        x_hat = float(v[key])
        dof = max(1, n - len(cal.keys) - len(EFFECTS[surf["c"]].params))
        rise = PROFILE_RISE * max(1.0, cost / dof)
        params = {}
        se = float(ident.stderr.get(key, math.nan))
        at_bound = key in ident.at_bound
        if math.isfinite(se) and se > 0 and not at_bound:
            params[key] = dict(_param_entry(x_hat, _unit(key), se), interval="wald")
        else:
            lo, hi, open_lo, open_hi = profile_interval(
                lambda x: damping_profile(surf["S"](x), ref, J=surf.get("J")), x_hat, xs[0], xs[-1], rise=rise
            )
            params[key] = dict(
                value=x_hat, unit=_unit(key), stderr=(hi - lo) / (2 * 1.96), ci95=[lo, hi], interval="profile"
            )
            if open_hi:
                params[key]["note"] = "the profile does not rise enough within the surface's nodes: at least this wide"
        # shape parameters fixed per design: profile χ² over the scanned values (each fitted on all rows)
        costs = []
        for s in family:
            _, cst, _ = fit_surface(s, all_rows)
            costs.append((s["fixed"], cst))
        best = min(cst for _, cst in costs)
        for kk, vv in surf["fixed"].items():
            if kk.endswith("knee_deg"):
                tw = sorted(cur["twist"].values())
                ok = [_knee_interval(f[kk], tw) for f, cst in costs if cst <= best + rise]
                lo_hi = _knee_interval(vv, tw)
                lo_hi = (min([lo_hi[0]] + [a for a, _ in ok]), max([lo_hi[1]] + [b for _, b in ok]))
                note = (
                    "between the mean DMF twists of the loads: order tracks at these loads cannot place it closer "
                    "(profile over the scanned knees)"
                )
            else:
                pts = sorted((f[kk], cst) for f, cst in costs)
                if kk == "fractional_damping.order":
                    # order 1 is viscous damping: the current model with its c_dmf refitted
                    pts.append((1.0, damping_profile(cur["lnA"], cur["base"], J=cur.get("J"))))
                lo_hi = _scan_interval(pts, vv, best + rise, SCAN_LIMITS.get(kk, (pts[0][0], pts[-1][0])))
                note = f"the best of the scanned values {_scan_of(kk)}; interval from the profile χ² over the scan"
            params[kk] = dict(
                value=vv,
                unit=_unit(kk),
                stderr=(lo_hi[1] - lo_hi[0]) / (2 * 1.96),
                ci95=list(lo_hi),
                interval="profile",
                note=note,
            )
        return dict(
            ident=ident,
            cost=cost,
            values={**surf["fixed"], key: x_hat},
            base={kk: float(v[kk]) for kk in cal.keys},
            params=params,
        )

    # the current model of each step: effects and values, damping, exact ln A, twists, χ² in and held out
    cur = dict(
        effects=(),
        p={},
        base=dict(cal.values),
        lnA=lnA0,
        twist=twist,
        chi2_in=chi2(lnA0),
        chi2_cv=chi0,
        gap_cv=g0,
        rows=g0_rows,
        pred=pred0,
    )
    steps, added, params, evidence = [], [], {}, []
    first_ranking, first_surfaces, exact = None, {}, None
    final = dict(gap=g0, chi2=chi0, pred=pred0, rows=g0_rows)
    loc = _localise(data, A0, twist)
    step_frac = [(0.3, 0.8), (0.85, 0.95)]
    for step in range(max(1, int(max_steps))):
        check()
        t_step = time.perf_counter()
        tw_range = (min(cur["twist"].values()), max(cur["twist"].values())) if cur["twist"] else None
        designs, not_ranked_s = _designs(
            om, cal, cur["twist"], pool, data, base=cur["base"], current=cur["effects"], cur_p=cur["p"]
        )
        screened = []
        if step == 0:
            surfaces = exact_surfaces(designs, cur, "candidate surfaces", step_frac[0])
            for s_ in surfaces:
                first_surfaces.setdefault(s_["c"], []).append(s_)
        else:
            # screen with the first step's surfaces added to the current model (no core evaluation);
            # only a candidate that could be significant gets surfaces rebuilt on the current model
            # (the screen is approximate — the first surfaces were made without the named effect and at the
            # baseline's damping — so the best-screening candidate is always rebuilt)
            surfaces, rebuild, adds = [], [], {}
            for c in dict.fromkeys(d[0] for d in designs):
                adds[c] = [
                    dict(
                        s_,
                        S=_Additive(s_["S"], cur["lnA"], s_["xs"][0]),
                        ref=dict(cur["base"]),
                        J=cur.get("J"),
                        kind="additive",
                    )
                    for s_ in first_surfaces.get(c, [])
                ]
                drop = max((cur["chi2_in"] - fit_surface(a, all_rows)[1] for a in adds[c]), default=-math.inf)
                screened.append(dict(name=c, chi2_drop_in_sample=float(drop)))
            top = max(screened, key=lambda r: r["chi2_drop_in_sample"], default=None)
            for r in screened:
                c = r["name"]
                r["rebuilt"] = bool(
                    r["chi2_drop_in_sample"] > 0.5 * threshold(n, len(EFFECTS[c].params))
                    or (r is top and r["chi2_drop_in_sample"] > 0)
                )
                if r["rebuilt"]:
                    rebuild += [d for d in designs if d[0] == c]
                else:
                    surfaces += adds[c]
            surfaces += (
                exact_surfaces(rebuild, cur, f"step {step + 1} surfaces", step_frac[min(step, 1)]) if rebuild else []
            )
        check()
        ranked, winner, rejected = rank(surfaces, cur, tw_range)
        st = step_record(
            step + 1,
            model=[model] + [f"calibrated {kk}" for kk in cal.keys] + list(cur["effects"]),
            current=cur,
            N=n,
            localisation=loc if step == 0 else _localise(data, np.exp(cur["lnA"]), cur["twist"]),
            ranking=ranked,
            skipped=not_ranked_s,
            rejected=rejected,
            winner=winner,
        )
        if first_ranking is None:
            first_ranking = st["ranking"]
        if step > 0:
            st["screened"] = screened
        if step == 0:
            not_ranked = not_ranked_s
        if winner is None:
            st.update(gap_cv_after=cur["gap_cv"], elapsed_s=time.perf_counter() - t_step)
            steps.append(st)
            break
        c, fit = winner["name"], winner["_fit"]
        check()
        new_p = {**cur["p"], **fit["values"]}
        A_new, tw_new = om.amplitudes(tuple(cur["effects"]) + (c,), new_p, base=fit["base"], with_means=True)
        exact = gap_of(A_new)[0]
        params.update(fit["params"])
        evidence += _evidence(c, fit["values"], st["localisation"], cur["twist"])
        st.update(
            gap_cv_after=winner["gap"], chi2_cv_after=winner["chi2_cv"], gap_after_exact=exact, parameters=fit["params"]
        )
        steps.append(st)
        added.append(c)
        final = dict(gap=winner["gap"], chi2=winner["chi2_cv"], pred=winner["_pred"], rows=winner["_rows"])
        lnA_new = np.log(A_new)
        J_new = winner["_surf"].get("J")
        cur = dict(
            effects=tuple(cur["effects"]) + (c,),
            p=new_p,
            base=fit["base"],
            lnA=lnA_new,
            twist=tw_new,
            chi2_in=chi2(lnA_new),
            chi2_cv=winner["chi2_cv"],
            gap_cv=winner["gap"],
            rows=winner["_rows"],
            pred=winner["_pred"],
            ident=fit["ident"],
            J=J_new,
        )
        if step + 1 < max_steps:
            # the next step compares against the exact current model with its damping refitted per fold
            # (the named effects' parameters stay at their all-data fit, for the candidates too)
            pred_c = cv_current(lnA_new, fit["base"], J_new)
            cur.update(chi2_cv=chi2(pred_c), pred=pred_c)
            cur["gap_cv"], cur["rows"] = gap_of(np.exp(pred_c))
        st["elapsed_s"] = time.perf_counter() - t_step
    # ---------------------------------------------------------------- report
    units = {k: om.preset.parameter(k).unit for k in cal.keys}
    base_params = {}
    for kk in cal.keys:
        se = cal.ident.stderr.get(kk, math.nan)
        base_params[kk] = dict(
            _param_entry(cal.values[kk], units[kk], se),
            preset_value=cal.nominal[kk],
            ci95=[float(v) for v in cal.ident.ci95[kk]],
            description=om.preset.parameter(kk).description,
        )
    model_params = {**params} if added else dict(base_params)
    # the final model's held-out figures: the last named candidate's cross-validation
    gap_after, chi_after, fin_pred, rows_after = final["gap"], final["chi2"], final["pred"], final["rows"]
    A_after = np.exp(cur["lnA"]) if added else A0
    if added:
        for kk in cal.keys:
            se = float(cur["ident"].stderr.get(kk, math.nan))
            model_params[kk] = dict(_param_entry(cur["base"][kk], units[kk], se), preset_value=cal.nominal[kk])
    gn = float(sig)
    if cal.keys:
        evidence.insert(
            0,
            "Baseline calibrated to the tracks (damping only, so that it cannot stand in for a stiffness "
            "change): "
            + ", ".join(
                f"{kk} {cal.nominal[kk]:.3g} → {cal.values[kk]:.3g} ± {base_params[kk]['stderr']:.2g} {units[kk]}"
                for kk in cal.keys
            )
            + f"; gap of the preset {g_pre:.2%} → {g_cal_in:.2%} ({g0:.2%} held-out). Measured/preset as "
            "given: "
            + ", ".join(
                f"×{math.exp(float(np.mean(y[data.load == ld] - np.log(A_pre[data.load == ld])))):.2f} at load {ld:g}"
                for ld in np.unique(data.load)
            )
            + ".",
        )
    for st in steps:
        for rj in st["rejected"]:
            evidence.append(
                f"Step {st['step']}: {rj['name']} lowers the held-out χ² by more than the noise allows but is "
                f"not named: {rj['reason']}."
            )
    evidence.append(
        f"Held-out gap {g0:.2%} before, {gap_after:.2%} after (noise {gn:.2%} per amplitude); "
        + (
            f"exact re-evaluation at the fitted values: {exact:.2%}."
            if exact is not None
            else "no candidate beats what the noise allows on its own evidence."
        )
    )
    listed = [f"{r['name']} ({r['reason']})" for r in not_ranked if "candidates option" not in r["reason"]]
    if listed:
        evidence.append("Not ranked: " + "; ".join(listed) + ".")
    worst_tests, worst_regions = _track_stats(data, y, sig, fin_pred)
    verdict = verdict_for(
        reduced_chi2=chi_after / n,
        N=n,
        named=bool(added),
        gap_after=gap_after,
        gap_noise=gn,
        worst_tests=worst_tests,
        worst_regions=worst_regions,
    )
    # for comparison: the final model held out with only the damping refitted per fold (the named
    # effects' parameters at their all-data fit) — what the next step compared against
    if added and len(steps) > len(added):
        verdict["reduced_chi2_named_fixed"] = steps[-1]["chi2_cv"] / n
    evidence.append(verdict["text"])
    tests = _per_load_tests(data, twist, g_pre_rows, g0_rows, rows_after)
    comps = _comparisons(data, A_pre, A0, A_after)
    missing = added[0] if added else "none"
    calib = dict(
        parameters=base_params,
        gap_preset=g_pre,
        gap_calibrated=g_cal_in,
        gap_calibrated_cv=g0,
        chi2_preset=chi_pre,
        chi2_calibrated=chi2(lnA0),
        chi2_calibrated_cv=chi0,
        method="dmflab.calibration.identify on the core (trust-region least squares from the preset's values, "
        "within its ranges); held-out gap with the damping refitted per fold (linearised)",
        correlation=(cal.ident.as_dict()["correlation"] if cal.ident is not None else []),
        message=cal.ident.message if cal.ident is not None else "nothing calibrated",
        nfev=cal.ident.nfev if cal.ident is not None else 0,
    )
    say(1.0, "done")
    return DiagnosisReport(
        kind="order_tracks",
        baseline=(),
        missing_effect=missing,
        effects_added=tuple(added),
        gap_before=g0,
        gap_after=gap_after,
        gap_noise=gn,
        gap_unit="RMS relative order-amplitude error on held-out speeds",
        parameters=params,
        model_parameters=model_params,
        baseline_parameters=base_params,
        ranking=first_ranking,
        evidence=evidence,
        steps=steps,
        tests=tests,
        comparisons=comps,
        noise=dict(
            relative_amplitude=sig,
            source=data.noise_source,
            residuals=n,
            criterion="named only when the held-out χ² drops by more than ln(N)·p + 4·√(2N) "
            "and every defining parameter's 95 % interval excludes the value at "
            "which the effect vanishes (own evidence)",
        ),
        data=dict(
            rows=n,
            loads=np.unique(data.load).tolist(),
            speeds_rpm=speeds.tolist(),
            preset=model,
            load_parameter=load_parameter,
        ),
        identify=src + " on response surfaces",
        elapsed_s=time.perf_counter() - t_start,
        description=(
            " + ".join(added) + f" named against the calibrated {model}"
            if added
            else f"nothing missing against the calibrated {model}"
        ),
        extras=dict(
            gap_preset=g_pre,
            baseline_calibration=calib,
            not_ranked=not_ranked,
            gap_after_exact=exact,
            core_evaluations=om.evaluations,
            core_seconds=om.seconds,
            verdict=verdict["status"],
            verdict_detail=verdict,
        ),
    )


def _per_load_tests(data, twist, g_pre_rows, g0_rows, rows_after):
    """The report's `tests`: per load the RMS relative amplitude error of the preset, the calibrated
    baseline (held out) and the final model (held out), and per track (signal, order) likewise."""
    tests = []
    for load in np.unique(data.load):
        m = data.load == load

        def rms(e, mm):
            return float(np.sqrt(np.mean(e[mm] ** 2)))

        tests.append(
            dict(
                name=f"load {load:g}",
                load=float(load),
                mean_dmf_twist_deg=twist.get(float(load)),
                gap_preset=rms(g_pre_rows, m),
                gap_before=rms(g0_rows, m),
                gap_after=rms(rows_after, m),
                unit="relative amplitude error",
                regions=[
                    dict(
                        name=f"{s} order {o:g}",
                        gap_preset=rms(g_pre_rows, m & (data.signal == s) & (data.order == o)),
                        gap_before=rms(g0_rows, m & (data.signal == s) & (data.order == o)),
                        gap_after=rms(rows_after, m & (data.signal == s) & (data.order == o)),
                    )
                    for s in dict.fromkeys(data.signal[m].tolist())
                    for o in np.unique(data.order[m])
                ],
            )
        )
    return tests


def _comparisons(data, A_pre, A0, A_after):
    """The report's `comparisons`: measured, calibrated baseline, final model and preset amplitudes
    per track (signal, order, load) against speed [rpm]."""
    comps = []
    for load in np.unique(data.load):
        for s in dict.fromkeys(data.signal[data.load == load].tolist()):
            for o in np.unique(data.order[(data.load == load) & (data.signal == s)]):
                m = np.nonzero((data.load == load) & (data.signal == s) & (data.order == o))[0]
                m = m[np.argsort(data.speed_rpm[m])]
                x = data.speed_rpm[m].tolist()
                comps.append(
                    dict(
                        name=f"{s} order {o:g} at load {load:g}",
                        measured=dict(x=x, y=data.amplitude[m].tolist()),
                        before=dict(x=x, y=A0[m].tolist()),
                        after=dict(x=x, y=A_after[m].tolist()),
                        preset=dict(x=x, y=A_pre[m].tolist()),
                    )
                )
    return comps


def _track_stats(data, y, sig, pred):
    """Per track (load, signal, order): held-out reduced χ² and gap of the log-amplitudes `pred`
    against the measured y (σ: relative noise); per third of the speed range: the gap — the verdict's
    worst "tests" and "loop regions"."""
    speeds = np.unique(data.speed_rpm)
    e = np.exp(pred) / data.amplitude - 1.0
    r2 = ((pred - y) / sig) ** 2
    worst = []
    for load in np.unique(data.load):
        for s in dict.fromkeys(data.signal[data.load == load].tolist()):
            for o in np.unique(data.order[(data.load == load) & (data.signal == s)]):
                m = (data.load == load) & (data.signal == s) & (data.order == o)
                worst.append(
                    dict(
                        name=f"{s} order {o:g} at load {load:g}",
                        reduced_chi2=float(np.mean(r2[m])),
                        gap=float(np.sqrt(np.mean(e[m] ** 2))),
                    )
                )
    worst.sort(key=lambda t: -t["reduced_chi2"])
    lo_s, hi_s = float(speeds.min()), float(speeds.max())
    edges = [lo_s + (hi_s - lo_s) * i / 3.0 for i in range(4)]
    regions = []
    for i, nm in enumerate(("low", "mid", "high")):
        m = (data.speed_rpm >= edges[i]) & ((data.speed_rpm < edges[i + 1]) if i < 2 else (data.speed_rpm <= edges[3]))
        if m.any():
            regions.append(
                dict(
                    name=f"{nm} speeds {edges[i]:.0f}–{edges[i + 1]:.0f} rpm",
                    gap=float(np.sqrt(np.mean(e[m] ** 2))),
                    reduced_chi2=float(np.mean(r2[m])),
                )
            )
    regions.sort(key=lambda r: -r["gap"])
    return worst, regions


def _scan_of(key):
    return {
        "stiction.stribeck_speed_deg_s": f"{', '.join(f'{v:g}' for v in STRIBECK_SCAN)} °/s",
        "fractional_damping.order": ", ".join(f"{v:g}" for v in FRACTIONAL_SCAN),
    }.get(key, "")


def _unit(key):
    from .workflow import UNITS

    return UNITS.get(key, "")


def _knee_interval(knee, tw):
    lo = max([t for t in tw if t < knee], default=0.0)
    hi = min([t for t in tw if t > knee], default=knee)
    return (lo, hi)


def _localise(data, A0, twist):
    e = A0 / data.amplitude - 1.0
    out = dict(loads=[], text=[])
    for load in np.unique(data.load):
        m = data.load == load
        g = float(np.sqrt(np.mean(e[m] ** 2)))
        bias = float(np.mean(np.log(data.amplitude[m] / A0[m])))
        out["loads"].append(
            dict(load=float(load), gap=g, mean_log_ratio=bias, mean_dmf_twist_deg=twist.get(float(load)))
        )
    worst = max(out["loads"], key=lambda r: r["gap"])
    out["worst_load"] = worst["load"]
    out["text"].append(
        "By load: "
        + ", ".join(
            f"{r['load']:g} ({r['mean_dmf_twist_deg']:.1f}° mean DMF twist) {r['gap']:.1%}, measured/model ×{math.exp(r['mean_log_ratio']):.2f}"
            for r in out["loads"]
        )
        + "."
    )
    return out


#: what each named effect's fitted values mean, in words: template and the values it takes (in order)
_EVIDENCE = {
    "stiffening_stage": (
        "A stiffer DMF at the larger twist only — a further spring stage: +{:.3g} N·m/° beyond a "
        "knee between the loads' mean twists (placed at {:.3g}°).",
        ("stiffness_Nm_per_deg", "knee_deg"),
    ),
    "viscous_damping": ("More damping in the DMF: c = {:.3g} N·m·s/°.", ("damping_Nms_per_deg",)),
    "coulomb_friction": ("More DMF hysteresis: T = {:.3g} N·m.", ("torque_Nm",)),
    "centrifugal_friction": (
        "DMF friction growing with speed squared (arc springs pressed outward): {:.3g} N·m at 1000 rpm.",
        ("torque_at_1000rpm_Nm",),
    ),
    "angle_dependent_friction": (
        "DMF friction growing with the spring torque (redirection forces): p1 = {:.3g} N·m/° of soft-stage twist.",
        ("p1_Nm_per_deg",),
    ),
    "stiction": (
        "Breakaway above the sliding hysteresis: ΔT = {:.3g} N·m, Stribeck speed {:.3g} °/s (scanned).",
        ("breakaway_excess_Nm", "stribeck_speed_deg_s"),
    ),
    "fractional_damping": (
        "Viscoelastic DMF damping: |b(iω)^β| = {:.3g} N·m/° at 1 Hz, β = {:.3g} (scanned).",
        ("coefficient_1Hz_Nm_per_deg", "order"),
    ),
}


def _evidence(name, vals, loc, twist):
    rows = {r["load"]: r for r in loc["loads"]}
    worst = rows[loc["worst_load"]]
    best = min(rows.values(), key=lambda r: r["gap"])
    out = [
        f"The order amplitudes disagree most at load {worst['load']:g} (mean DMF twist {worst['mean_dmf_twist_deg']:.1f}°: "
        f"measured ×{math.exp(worst['mean_log_ratio']):.2f} the model) and least at load {best['load']:g} "
        f"({best['mean_dmf_twist_deg']:.1f}°: ×{math.exp(best['mean_log_ratio']):.2f})."
    ]
    if name in _EVIDENCE:
        template, keys = _EVIDENCE[name]
        out.append(template.format(*(vals[f"{name}.{k}"] for k in keys)))
    return out


def simulate_order_tracks(
    *,
    preset="driveline-4cyl",
    hidden: dict | None = None,
    loads=(0.2, 0.4),
    speeds_rpm=tuple(np.linspace(1000.0, 3000.0, 8)),  # noqa: B008 (an immutable tuple)
    signals=("secondary.speed",),
    orders=(2.0,),
    noise=0.02,
    seed=0,
    load_parameter="throttle",
    overrides=None,
) -> str:
    """CSV text (format iii) of order tracks from the preset plus hidden DMF elements (`hidden`:
    {effect: {param: value}}), with relative noise on the amplitudes."""
    import io

    rng = np.random.default_rng(seed)
    effects = tuple(hidden or {})
    p = {k: v for d in (hidden or {}).values() for k, v in d.items()}
    rows = np.array([(l, s, o, v) for l in loads for s in signals for o in orders for v in speeds_rpm], dtype=object)
    data = OrderData(
        load=rows[:, 0].astype(float),
        signal=rows[:, 1],
        order=rows[:, 2].astype(float),
        speed_rpm=rows[:, 3].astype(float),
        amplitude=np.ones(len(rows)),
        sigma=noise,
        noise_source="",
    )
    A = OrderModel(data, preset, overrides, load_parameter=load_parameter).amplitudes(effects, p)
    out = io.StringIO()
    out.write("load,signal,order,speed_rpm,amplitude\n")
    for (l, s, o, v), a in zip(rows, A):
        out.write(f"{l:g},{s},{o:g},{v:.6g},{a * math.exp(rng.normal(0.0, noise)):.6g}\n")
    return out.getvalue()
