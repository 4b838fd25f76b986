"""The discrepancy workflow on torsion-rig tests (format (i)); see docs/diagnosis.md.

Residuals are phase-bin means: r_ik = (T_model,ik − T_meas,ik)·√n_ik/σ_i (n_ik samples in bin k of test
i, σ_i the test's torque noise), so that Σ r² is a χ² with about one degree of freedom per bin when the
model is right. The model side averages the fast steady-state evaluation (effects.rig_torque) over
the same bins (`oversample` phases per bin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .effects import DEG, EFFECTS, RPM, VOCABULARY, rig_torque
from .effects import model_keys as _model_keys
from .fitting import fit_multistart
from .measurements import RigDataset


@dataclass(frozen=True)
class Context:
    """Data-derived scales for bounds and starts (engineering units)."""

    k_est: float  # N·m/°, least-squares slope of torque on twist
    t_half: float  # N·m, largest torque half range
    th_max: float  # °, largest |twist|
    rate_max: float  # °/s, largest twist rate
    speed_max: float  # rpm
    n_speeds: int
    n_freqs: int
    crosses_zero: bool
    freq_max: float = 1.0  # Hz
    amp_min: float = 1.0  # °, smallest amplitude
    th_min: float = 0.0  # °, smallest |twist| reached (≤ 0 when a test passes zero)


class RigProblem:
    """Measured bins, the prediction of a model on them and its weighted residuals."""

    def __init__(self, data: RigDataset, *, oversample: int = 8):
        self.data = data
        self.r = oversample
        self.grid = data.grid(oversample)
        self.T, self.counts, self.sigma, self.half = data.arrays()
        self.M = data.bins
        self.w = np.sqrt(self.counts) / self.sigma[:, None]
        self._bin_map = _bin_map(data, self.M * self.r)
        self._selections = {}  # tests → their sparse bin-averaging matrix (folds reuse theirs)
        self._subgrids = {}  # tests → their grid (its presliding substeps are computed once)
        ts = data.tests
        th = self.grid.theta[:, self.r // 2 :: self.r] / DEG
        self.theta_bins = th
        k_est = float(np.sum(self.T * th * self.counts) / np.sum(th * th * self.counts))
        self.ctx = Context(
            k_est=max(abs(k_est), 1e-6),
            t_half=float(np.max(self.half)),
            th_max=float(max(abs(t.pretwist_deg) + t.amplitude_deg for t in ts)),
            rate_max=float(max(2 * math.pi * t.frequency_Hz * t.amplitude_deg for t in ts)),
            speed_max=float(max(t.speed_rpm for t in ts)),
            n_speeds=len({round(t.speed_rpm, 6) for t in ts}),
            n_freqs=len({round(t.frequency_Hz, 6) for t in ts}),
            crosses_zero=any(abs(t.pretwist_deg) < t.amplitude_deg for t in ts),
            freq_max=float(max(t.frequency_Hz for t in ts)),
            amp_min=float(min(t.amplitude_deg for t in ts)),
            th_min=float(min(abs(t.pretwist_deg) - t.amplitude_deg for t in ts)),
        )

    #: nuisance terms of a real rig: the friction's presliding compliance is part of
    #: every friction effect, the angle-sensor offset comes with the twist-dependent effects, and a
    #: torque-sensor offset per test is projected out of every residual (variable projection: for a
    #: given model the best offset of test i is the count-weighted mean of measured − model)
    presliding = True
    angle_offset = True
    torque_offsets = True

    def keys(self, effects) -> list[str]:
        return _model_keys(effects, presliding=self.presliding, angle_offset=self.angle_offset)

    @property
    def n_items(self) -> int:
        """Tests (the unit residual_fn's idx counts)."""
        return len(self.data)

    def bins_of(self, i: int) -> int:
        return int(np.count_nonzero(self.counts[i]))

    def twist_range_deg(self) -> tuple[float, float]:
        """|twist| the tests cover [°]: from 0 when a test passes zero."""
        return max(0.0, self.ctx.th_min), self.ctx.th_max

    def nuisance_report(self, effects, values) -> dict:
        """The rig's nuisance terms of the final model, per test by test_id."""
        from .intervals import interval_table

        ids = [t.test_id for t in self.data.tests]
        off = self.offsets(self.predict(effects, values))
        out = dict(
            torque_offset_Nm=dict(zip(ids, map(float, off))),
            torque_drift_Nm_per_s={t.test_id: float(t.drift) for t in self.data.tests},
            outliers_removed={t.test_id: int(t.outliers) for t in self.data.tests},
            samples_used={t.test_id: int(np.sum(t.counts)) for t in self.data.tests},
        )
        key = "nuisance.angle_offset_deg"
        if key in values:
            tab = interval_table(
                self.residual_fn(effects, np.arange(len(ids))),
                values,
                self.bounds(effects),
                [key],
                units={key: "°"},
                dof_lost=self.nuisance_dof,
            )[key]
            out["angle_offset_deg"] = dict(value=tab["value"], stderr=tab["stderr"], ci95=tab["ci95"], fitted=True)
        else:
            out["angle_offset_deg"] = dict(
                value=0.0,
                fitted=False,
                reason="no effect of the model depends on the twist itself: an angle "
                "offset is a constant torque per test, carried by the torque offsets",
            )
        return out

    @property
    def nuisance_dof(self) -> int:
        """Degrees of freedom the per-test torque offsets take out of the χ²."""
        return len(self.data) if self.torque_offsets else 0

    def offsets(self, pred, idx=None) -> np.ndarray:
        """Torque-sensor offset per test [N·m] that best aligns the model `pred` (rows idx) with the
        measured bins: Σ_k n_ik·(T_ik − T_model,ik) / Σ_k n_ik (zeros without torque offsets)."""
        T = self.T if idx is None else self.T[np.asarray(idx)]
        c = self.counts if idx is None else self.counts[np.asarray(idx)]
        if not self.torque_offsets:
            return np.zeros(T.shape[0])
        return np.sum(c * (T - pred), axis=1) / np.sum(c, axis=1)

    def predict_measured(self, effects, values, idx=None) -> np.ndarray:
        """The model as the sensor would read it: predict() plus each test's fitted torque offset."""
        pred = self.predict(effects, values, idx)
        return pred + self.offsets(pred, idx)[:, None]

    # -------------------------------------------------------------- model on the bins
    def predict(self, effects, values, idx=None) -> np.ndarray:
        tests = np.arange(len(self.data)) if idx is None else np.asarray(idx)
        key = tests.tobytes()
        if idx is None:
            grid = self.grid
        else:
            grid = self._subgrids.get(key)
            if grid is None:
                grid = self._subgrids[key] = self.grid.subset(tests)
        T = rig_torque(effects, values, grid)
        # the model's bin mean is the mean of the model at the bin's own samples (linear interpolation
        # on the fine grid, never across a reversal): a bin mean of a steep presliding transition is
        # not the model at the bin's mean phase (measured: 0.26 N·m off on a Dahl reversal)
        W = self._selections.get(key)
        if W is None:
            W = self._selections[key] = _selection(self._bin_map, tests, self.M, T.shape[1])
        return _bin_means(W, T, self.M)

    def residual_fn(self, effects, idx):
        idx = np.asarray(idx)
        Tm, w = self.T[idx], self.w[idx]

        def fn(values):
            return ((self.predict_measured(effects, values, idx) - Tm) * w).ravel()

        return fn

    # -------------------------------------------------------------- bounds and starts
    def applicable(self, name: str, current=()) -> tuple[bool, str]:
        from .effects import compatible

        c = self.ctx
        ok, why = compatible(set(current) | {name})
        if not ok:
            return False, why
        if name == "spring_mass" and c.n_freqs < 2:
            return False, "one frequency only: a spring mass cannot be told from a stiffer spring"
        if name == "centrifugal_friction" and (c.n_speeds < 2 or c.speed_max <= 0):
            return False, "every test runs at the same speed: friction ∝ speed² cannot be told from constant friction"
        if name in ("viscous_damping", "fractional_damping") and c.n_freqs < 2 and name == "fractional_damping":
            return False, "one frequency only: the order β cannot be identified"
        if name == "clearance" and not c.crosses_zero:
            return False, "no test passes through zero twist"
        return True, ""

    def bounds(self, effects) -> dict:
        c = self.ctx
        b = {"spring.stiffness_Nm_per_deg": (0.02 * c.k_est, 50.0 * c.k_est)}
        sp = max(c.speed_max, 1.0) / 1000.0
        table = {
            "viscous_damping.damping_Nms_per_deg": (0.0, 2.0 * c.t_half / c.rate_max),
            "coulomb_friction.torque_Nm": (0.0, c.t_half),
            "centrifugal_friction.torque_at_1000rpm_Nm": (0.0, c.t_half / sp**2),
            "angle_dependent_friction.p1_Nm_per_deg": (0.0, 2.0 * c.t_half / c.th_max),
            "clearance.clearance_deg": (0.0, 0.5 * c.th_max),
            "stiffening_stage.stiffness_Nm_per_deg": (0.0, 20.0 * c.k_est),
            "stiffening_stage.knee_deg": (0.02 * c.th_max, c.th_max),
            "stiction.breakaway_excess_Nm": (0.0, c.t_half),
            "stiction.stribeck_speed_deg_s": (1e-3 * c.rate_max, 0.5 * c.rate_max),
            "fractional_damping.coefficient_1Hz_Nm_per_deg": (0.0, 5.0 * c.k_est),
            "fractional_damping.order": (0.05, 1.95),
            # up to half the spring's own resonance ω_m² = 4k/J at the highest test frequency
            "spring_mass.inertia_kgm2": (0.0, 2.0 * (50.0 * c.k_est / DEG) / (2 * math.pi * c.freq_max) ** 2),
        }
        # presliding: up to a twist of the smallest amplitude at a tenth of the torque half range
        table["friction.compliance_deg_per_Nm"] = (0.0, c.amp_min / (0.1 * c.t_half))
        # Jenkins (0) to exponential (1): the two laws presliding friction is described with; α > 1
        # approaches the capacity algebraically, a tail no rig loop resolves
        table["friction.dahl_exponent"] = (0.0, 1.0)
        # an angle sensor a few tenths of a degree off is common; ±1° (or a tenth of the twist) covers it
        table["nuisance.angle_offset_deg"] = (-max(1.0, 0.1 * c.th_max), max(1.0, 0.1 * c.th_max))
        for k in self.keys(effects)[1:]:
            b[k] = table[k]
        return b

    def default_start(self, effects) -> dict:
        c = self.ctx
        sp = max(c.speed_max, 1.0) / 1000.0
        x = {
            "spring.stiffness_Nm_per_deg": c.k_est,
            "viscous_damping.damping_Nms_per_deg": 0.05 * c.t_half / c.rate_max,
            "coulomb_friction.torque_Nm": 0.05 * c.t_half,
            "centrifugal_friction.torque_at_1000rpm_Nm": 0.05 * c.t_half / sp**2,
            "angle_dependent_friction.p1_Nm_per_deg": 0.05 * c.t_half / c.th_max,
            "clearance.clearance_deg": 0.05 * c.th_max,
            "stiffening_stage.stiffness_Nm_per_deg": 0.5 * c.k_est,
            "stiffening_stage.knee_deg": 0.6 * c.th_max,
            "stiction.breakaway_excess_Nm": 0.05 * c.t_half,
            "stiction.stribeck_speed_deg_s": 0.03 * c.rate_max,
            "fractional_damping.coefficient_1Hz_Nm_per_deg": 0.05 * c.k_est,
            "fractional_damping.order": 0.5,
            "spring_mass.inertia_kgm2": 0.05 * (c.k_est / DEG) / (2 * math.pi * c.freq_max) ** 2,
            # a presliding twist of ~0.05° at a tenth of the torque half range, halfway between the shapes
            "friction.compliance_deg_per_Nm": 0.05 / (0.1 * c.t_half),
            "friction.dahl_exponent": 0.5,
            "nuisance.angle_offset_deg": 0.0,
        }
        return {k: x[k] for k in self.keys(effects)}

    def starts(self, effects, base: dict | None = None, new: str | None = None) -> list[dict]:
        """Starts: the current fit (or the defaults) with the new effect's shape parameters on a grid."""
        x = self.default_start(effects)
        if base:
            x.update({k: v for k, v in base.items() if k in x})
        c = self.ctx
        grids = {
            "clearance": [{"clearance.clearance_deg": f * c.th_max} for f in (0.01, 0.04, 0.1, 0.25)],
            "stiffening_stage": [{"stiffening_stage.knee_deg": f * c.th_max} for f in (0.3, 0.5, 0.7, 0.85)],
            "stiction": [{"stiction.stribeck_speed_deg_s": f * c.rate_max} for f in (0.01, 0.04, 0.15)],
            "fractional_damping": [{"fractional_damping.order": b} for b in (0.3, 0.7, 1.4)],
        }
        out = [dict(x)]
        for name in [new] if new else effects:
            for g in grids.get(name, []):
                out.append({**x, **g})
        # the first friction effect brings the presliding compliance: start it rigid and soft too
        if "friction.compliance_deg_per_Nm" in x and not (base and "friction.compliance_deg_per_Nm" in base):
            cmax = self.bounds(effects)["friction.compliance_deg_per_Nm"][1]
            out += [{**x, "friction.compliance_deg_per_Nm": f * cmax} for f in (0.0, 0.05)]
        return out

    # -------------------------------------------------------------- the workflow's interface
    kind = "torsion_rig"
    gap_unit = "normalised RMS torque error on held-out tests (fraction of the torque half range)"

    @property
    def N(self) -> int:
        return self.data.n_bins_total

    def folds(self, k: int, seed: int):
        return folds_for(len(self.data), k, seed)

    def fit(self, effects, idx=None, **kw):
        return fit(self, effects, idx, **kw)

    def cross_validate(self, effects, folds, **kw):
        return cross_validate(self, effects, folds, **kw)

    def noise_gap(self):
        return noise_gap(self)

    def localise(self, effects, values):
        from .evidence import localise

        return localise(self, effects, values)

    def evidence(self, name, eb, vb, ea, va, loc):
        from .evidence import evidence_for

        return evidence_for(name, self, eb, vb, ea, va, loc)

    def summary(self):
        return self.data.summary()

    def noise_info(self):
        return dict(
            torque_Nm=[t.torque_noise for t in self.data.tests],
            angle_deg=[t.angle_noise for t in self.data.tests],
            gap_noise_tests=noise_gap(self)[1].tolist(),
        )

    def per_test(self, base, bv, cur, cv, cv_base, cv_cur):
        from .evidence import REGIONS, region_masks

        out = []
        masks = region_masks(self)
        pb, pa = cv_base.prediction, cv_cur.prediction
        for i, t in enumerate(self.data.tests):
            regions = []
            for r in REGIONS:
                m = masks[r][i] & (self.counts[i] > 0)
                if not m.any():
                    continue
                c = self.counts[i][m]

                def g(pred):  # called at once, inside this iteration
                    d = pred[i][m] - self.T[i][m]  # noqa: B023
                    return float(np.sqrt(np.sum(c * d * d) / np.sum(c)) / self.half[i])  # noqa: B023

                regions.append(dict(name=r, gap_before=g(pb), gap_after=g(pa)))
            out.append(
                dict(
                    name=t.test_id,
                    **{k: v for k, v in t.conditions().items() if k != "test_id"},
                    gap_before=float(cv_base.gap_tests[i]),
                    gap_after=float(cv_cur.gap_tests[i]),
                    unit="fraction of the torque half range",
                    regions=regions,
                )
            )
        return out

    def comparisons(self, base, bv, cur, cv):
        before = self.predict_measured(base, bv)
        after = self.predict_measured(cur, cv)
        out = []
        close = lambda y: np.append(y, y[0]).tolist()  # noqa: E731
        for i, t in enumerate(self.data.tests):
            th = self.theta_bins[i]
            out.append(
                dict(
                    name=t.test_id,
                    measured=dict(twist_deg=close(t.angle_bins), torque_Nm=close(t.torque_bins)),
                    before=dict(twist_deg=close(th), torque_Nm=close(before[i])),
                    after=dict(twist_deg=close(th), torque_Nm=close(after[i])),
                )
            )
        return out


# -------------------------------------------------------------------------------- cross-validation
@dataclass(frozen=True)
class CVResult:
    effects: tuple[str, ...]
    chi2: float  # Σ r² on held-out tests
    chi2_tests: np.ndarray  # per test
    gap: float  # normalised RMS torque error on held-out tests
    gap_tests: np.ndarray
    prediction: np.ndarray  # held-out bin means (n, M) [N·m]
    n_params: int
    values: dict = None  # the fit to all tests


def folds_for(n: int, k: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n)
    k = max(2, min(k, n))
    return [np.sort(perm[i::k]) for i in range(k)]


def gaps(problem: RigProblem, pred: np.ndarray) -> tuple[float, np.ndarray]:
    """Count-weighted RMS of (model − measured) per test over its torque half range; overall RMS of those."""
    d = pred - problem.T
    g = np.sqrt(np.sum(problem.counts * d * d, axis=1) / np.sum(problem.counts, axis=1)) / problem.half
    return float(np.sqrt(np.mean(g * g))), g


def noise_gap(problem: RigProblem) -> tuple[float, np.ndarray]:
    """The gap a perfect model would show: bin means carry σ²/n_k of noise each."""
    c = problem.counts
    g = problem.sigma * np.sqrt(np.count_nonzero(c, axis=1) / np.sum(c, axis=1)) / problem.half
    return float(np.sqrt(np.mean(g * g))), g


def fit(problem: RigProblem, effects, idx=None, *, base=None, new=None, maxiter=100, seed=0, cancel=None):
    idx = np.arange(len(problem.data)) if idx is None else idx
    fn = problem.residual_fn(effects, idx)
    ident, cost, source = fit_multistart(
        fn, problem.bounds(effects), problem.starts(effects, base, new), maxiter=maxiter, seed=seed, cancel=cancel
    )
    return ident, cost, source


def cross_validate(
    problem: RigProblem, effects, folds, *, base=None, new=None, maxiter=100, seed=0, cancel=None
) -> CVResult:
    """Held-out χ² of `effects`: the model is first fitted to all tests from every start (the
    multi-start finds the basin; the fit is kept as CVResult.values), then each fold's training tests
    are fitted from that optimum — one start per fold — and predict the held-out tests."""
    n = len(problem.data)
    full, _, _ = fit(problem, effects, None, base=base, new=new, maxiter=maxiter, seed=seed, cancel=cancel)
    values = dict(full.values)
    pred = np.zeros_like(problem.T)
    for hold in folds:
        train = np.setdiff1d(np.arange(n), hold)
        fn = problem.residual_fn(effects, train)
        ident, _, _ = fit_multistart(fn, problem.bounds(effects), [values], maxiter=maxiter, seed=seed, cancel=cancel)
        # the held-out tests' torque offsets are sensor nuisances fitted on their own data
        pred[hold] = problem.predict_measured(effects, dict(ident.values), hold)
    r = (pred - problem.T) * problem.w
    chi_t = np.sum(r * r, axis=1)
    g, g_t = gaps(problem, pred)
    return CVResult(
        effects=tuple(effects),
        chi2=float(chi_t.sum()),
        chi2_tests=chi_t,
        gap=g,
        gap_tests=g_t,
        prediction=pred,
        n_params=len(problem.keys(effects)),
        values=values,
    )


@dataclass(frozen=True)
class BinMap:
    """Where every binned sample of every test sits on the fine model grid (m phases (j + ½)/m)."""

    test: np.ndarray  # (S,) test index of each sample
    flat: np.ndarray  # (S,) bin index test·M + k
    j0: np.ndarray  # (S,) lower grid node
    j1: np.ndarray  # (S,) upper grid node
    w1: np.ndarray  # (S,) weight of j1 (1 − w1 on j0)
    inv_count: np.ndarray  # (n, M) 1 / samples per bin (0 where empty)
    starts: np.ndarray  # (n + 1,) first sample of each test in the arrays above


def _bin_map(data: RigDataset, m: int) -> BinMap:
    """Interpolation of the model on its grid to each sample's phase. The extremes (phases ¼, ¾) lie
    midway between two grid nodes; a sample there takes its own side's node only, so friction that
    reverses there (a jump without presliding) is never averaged across the reversal."""
    M = data.bins
    parts, starts = [], [0]
    for i, t in enumerate(data.tests):
        ph = np.asarray(t.sample_phases, float)
        x = ph * m - 0.5
        j0 = np.floor(x).astype(int)
        w1 = x - j0
        for edge in (m // 4, 3 * m // 4):  # nodes edge − 1 and edge straddle the extreme
            at = j0 == edge - 1
            before = ph < edge / m
            w1 = np.where(at & before, 0.0, np.where(at & ~before, 1.0, w1))
        k = np.minimum((ph * M).astype(int), M - 1)
        parts.append((np.full(ph.size, i), i * M + k, np.mod(j0, m), np.mod(j0 + 1, m), w1))
        starts.append(starts[-1] + ph.size)
    cat = [np.concatenate([p[c] for p in parts]) for c in range(5)]
    counts = np.array([t.counts for t in data.tests], float)
    inv = np.where(counts > 0, 1.0 / np.maximum(counts, 1), 0.0)
    return BinMap(test=cat[0], flat=cat[1], j0=cat[2], j1=cat[3], w1=cat[4], inv_count=inv, starts=np.array(starts))


def _selection(bm: BinMap, tests: np.ndarray, M: int, m: int):
    """The averaging matrix of _bin_means over `tests`: sparse (len·M, len·m), each row the mean of its
    bin's samples, each sample two interpolation weights on the fine grid."""
    from scipy.sparse import csr_matrix

    sel = np.concatenate([np.arange(bm.starts[i], bm.starts[i + 1]) for i in tests])
    row = np.repeat(np.arange(tests.size), [bm.starts[i + 1] - bm.starts[i] for i in tests])
    out_bin = row * M + (bm.flat[sel] - bm.test[sel] * M)
    inv = bm.inv_count[tests].ravel()[out_bin]
    w1 = bm.w1[sel]
    W = csr_matrix(
        (
            np.concatenate([(1.0 - w1) * inv, w1 * inv]),
            (np.concatenate([out_bin, out_bin]), np.concatenate([row * m + bm.j0[sel], row * m + bm.j1[sel]])),
        ),
        shape=(tests.size * M, tests.size * m),
    )
    W.sum_duplicates()
    return W


def _bin_means(W, T: np.ndarray, M: int) -> np.ndarray:
    """Bin means (n, M) of the model T (n, m) at the samples (W from _selection)."""
    return (W @ T.ravel()).reshape(T.shape[0], M)


def with_effect(effects, name) -> tuple[str, ...]:
    s = set(effects) | {name} | set(EFFECTS[name].requires)
    return tuple(n for n in VOCABULARY if n in s)


def _candidate_task(args):
    problem, effects, base, new, folds, maxiter, seed = args
    return problem.cross_validate(effects, folds, base=base, new=new, maxiter=maxiter, seed=seed)


__all__ = ["RigProblem", "CVResult", "cross_validate", "fit", "folds_for", "gaps", "noise_gap", "with_effect", "RPM"]
