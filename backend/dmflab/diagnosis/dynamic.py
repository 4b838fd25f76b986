"""The discrepancy workflow on dynamic stiffness tables (format (ii), 002 eqs 25–26).

Each row is one loop on the rig at standstill: the model's loop comes from effects.rig_torque on one
period, its metrics from the area method of 002 eq 26 (SAE J1085), vectorised over the rows:
    E = ∮T dθ,  T0, θ0 half ranges,  sin ψ = 2E/(π·2θ0·T0),  k_d = (T0/θ0)·cos ψ
(the same formulas as dmflab.analyses.hysteresis.loop_metrics; tests check the two agree).
Residuals (k_model − k)/σ_k and (ψ_model − ψ)/σ_ψ; the gap is the RMS relative error of the complex
stiffness, √mean((Δk/k)² + Δψ²) (Δψ in rad), which is |ΔK*|/|K*| for small lag changes.
Folds group replicate rows (same frequency, pretwist, amplitude) so no condition is both fitted and
held out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .effects import DEG, RigGrid, rig_torque
from .fitting import fit_multistart
from .measurements import DynStiffnessTable
from .rig import Context, RigProblem


@dataclass(frozen=True)
class DynCV:
    effects: tuple[str, ...]
    chi2: float
    chi2_tests: np.ndarray
    gap: float
    gap_tests: np.ndarray
    prediction: tuple[np.ndarray, np.ndarray]
    n_params: int
    values: dict = None


class DynProblem(RigProblem):
    kind = "dynamic_stiffness"
    # a table row is already a loop's k_dyn and lag: no sensor offsets to fit, and the presliding
    # compliance would be identified from two numbers per loop (the rig's loops show it directly)
    presliding = False
    angle_offset = False
    torque_offsets = False
    gap_unit = "RMS relative error of the complex stiffness on held-out conditions, √mean((Δk/k)² + Δψ²)"

    def __init__(self, table: DynStiffnessTable, *, samples: int = 256):
        self.table = table
        self.m = samples
        n = len(table)
        self.grid = RigGrid.build(
            pretwist=table.pretwist_deg * DEG,
            amplitude=table.amplitude_deg * DEG,
            frequency=table.frequency_Hz,
            speed=np.zeros(n),
            m=samples,
        )
        th_max = float(np.max(np.abs(table.pretwist_deg) + table.amplitude_deg))
        k_est = float(np.median(table.k_dyn))
        self.ctx = Context(
            k_est=k_est,
            t_half=float(np.max(table.k_dyn * (np.abs(table.pretwist_deg) + table.amplitude_deg))),
            th_max=th_max,
            rate_max=float(np.max(2 * math.pi * table.frequency_Hz * table.amplitude_deg)),
            speed_max=0.0,
            n_speeds=1,
            n_freqs=len(np.unique(np.round(table.frequency_Hz, 9))),
            crosses_zero=bool(np.any(np.abs(table.pretwist_deg) < table.amplitude_deg)),
            freq_max=float(np.max(table.frequency_Hz)),
            amp_min=float(np.min(table.amplitude_deg)),
            th_min=float(np.min(np.abs(table.pretwist_deg) - table.amplitude_deg)),
        )
        self.n_groups = int(table.groups.max()) + 1

    @property
    def n_items(self) -> int:
        return len(self.table)

    @property
    def nuisance_dof(self) -> int:
        return 0

    def bins_of(self, i: int) -> int:
        return 2  # k_dyn and lag of one row

    def nuisance_report(self, effects, values) -> dict:
        return {}

    # ------------------------------------------------------------------ model
    def predict(self, effects, values, idx=None):
        """(k_dyn [N·m/°], lag [°]) of the model's loops for the rows idx."""
        grid = self.grid if idx is None else self.grid.subset(idx)
        T = rig_torque(effects, values, grid)
        ph = grid.phase[None, :]
        dth = 2 * math.pi * grid.amplitude * np.cos(2 * math.pi * ph)  # dθ/dφ
        E = np.abs(np.sum(T * dth, axis=1)) / self.m
        th0 = grid.amplitude[:, 0]
        t0 = 0.5 * (T.max(axis=1) - T.min(axis=1))
        sin_psi = np.minimum(1.0, 2.0 * E / (math.pi * 2.0 * th0 * t0))
        psi = np.arcsin(sin_psi)
        kd = t0 / th0 * np.cos(psi)
        return kd * DEG, psi / DEG

    def rows(self, units):
        return np.nonzero(np.isin(self.table.groups, np.asarray(units)))[0]

    def residual_fn(self, effects, idx):
        tb = self.table

        def fn(values):
            k, lag = self.predict(effects, values, idx)
            return np.concatenate([(k - tb.k_dyn[idx]) / tb.k_std[idx], (lag - tb.lag_deg[idx]) / tb.lag_std[idx]])

        return fn

    # ------------------------------------------------------------------ interface
    @property
    def N(self) -> int:
        return 2 * len(self.table)

    def applicable(self, name, current=()):
        if name == "centrifugal_friction":
            return False, "the table is measured at standstill (no speed)"
        if name == "fractional_damping" and self.ctx.n_freqs < 3:
            return False, "fewer than three frequencies: the order β cannot be identified"
        return super().applicable(name, current)

    def folds(self, k, seed):
        rng = np.random.default_rng(seed)
        perm = rng.permutation(self.n_groups)
        k = max(2, min(k, self.n_groups))
        return [np.sort(perm[i::k]) for i in range(k)]

    def fit(self, effects, idx=None, *, base=None, new=None, maxiter=100, seed=0, cancel=None):
        rows = np.arange(len(self.table)) if idx is None else self.rows(idx)
        return fit_multistart(
            self.residual_fn(effects, rows),
            self.bounds(effects),
            self.starts(effects, base, new),
            maxiter=maxiter,
            seed=seed,
            cancel=cancel,
        )

    def _gaps(self, k, lag):
        tb = self.table
        e2 = (k / tb.k_dyn - 1.0) ** 2 + ((lag - tb.lag_deg) * DEG) ** 2
        return float(np.sqrt(np.mean(e2))), np.sqrt(e2)

    def cross_validate(self, effects, folds, *, base=None, new=None, maxiter=100, seed=0, cancel=None):
        n = len(self.table)
        k = np.zeros(n)
        lag = np.zeros(n)
        # multi-start on all rows, then each fold from that optimum (rig.cross_validate)
        full, _, _ = self.fit(effects, None, base=base, new=new, maxiter=maxiter, seed=seed, cancel=cancel)
        values = dict(full.values)
        for hold in folds:
            train = np.setdiff1d(np.arange(self.n_groups), hold)
            ident, _, _ = fit_multistart(
                self.residual_fn(effects, self.rows(train)),
                self.bounds(effects),
                [values],
                maxiter=maxiter,
                seed=seed,
                cancel=cancel,
            )
            rows = self.rows(hold)
            k[rows], lag[rows] = self.predict(effects, dict(ident.values), rows)
        tb = self.table
        chi = ((k - tb.k_dyn) / tb.k_std) ** 2 + ((lag - tb.lag_deg) / tb.lag_std) ** 2
        g, gt = self._gaps(k, lag)
        return DynCV(
            effects=tuple(effects),
            chi2=float(chi.sum()),
            chi2_tests=chi,
            gap=g,
            gap_tests=gt,
            prediction=(k, lag),
            n_params=len(self.keys(effects)),
            values=values,
        )

    def noise_gap(self):
        tb = self.table
        e2 = (tb.k_std / tb.k_dyn) ** 2 + (tb.lag_std * DEG) ** 2
        return float(np.sqrt(np.mean(e2))), np.sqrt(e2)

    def localise(self, effects, values):
        tb = self.table
        k, lag = self.predict(effects, values)
        dk = k / tb.k_dyn - 1.0
        dl = lag - tb.lag_deg
        out = dict(rows=[], trends={}, text=[])
        worst = np.argsort(-(dk**2 + (dl * DEG) ** 2))[:3]
        out["rows"] = [
            dict(
                row=int(tb.rows[i]),
                frequency_Hz=float(tb.frequency_Hz[i]),
                pretwist_deg=float(tb.pretwist_deg[i]),
                amplitude_deg=float(tb.amplitude_deg[i]),
                k_error=float(dk[i]),
                lag_error_deg=float(dl[i]),
            )
            for i in worst
        ]
        out["text"].append(
            "Largest gaps: "
            + "; ".join(
                f"{r['frequency_Hz']:g} Hz, {r['amplitude_deg']:g}° at {r['pretwist_deg']:g}° pretwist (k_dyn {r['k_error']:+.1%}, "
                f"lag {r['lag_error_deg']:+.2f}°)"
                for r in out["rows"]
            )
            + "."
        )
        # against frequency at fixed pretwist and amplitude: log-log slope of k_dyn and the lag change
        f = tb.frequency_Hz
        for key in ("frequency", "amplitude"):
            x = f if key == "frequency" else tb.amplitude_deg
            other = (tb.pretwist_deg, tb.amplitude_deg) if key == "frequency" else (tb.pretwist_deg, f)
            groups = {}
            for i in range(len(tb)):
                groups.setdefault((round(other[0][i], 6), round(other[1][i], 6)), []).append(i)
            best = None
            for g in groups.values():
                g = np.array(g)
                if np.ptp(x[g]) > 0 and (best is None or np.ptp(np.log(x[g])) > np.ptp(np.log(x[best]))):
                    best = g
            if best is None:
                continue
            lo, hi = best[np.argmin(x[best])], best[np.argmax(x[best])]
            lk = math.log(tb.k_dyn[hi] / tb.k_dyn[lo]) / math.log(x[hi] / x[lo])
            lkm = math.log(k[hi] / k[lo]) / math.log(x[hi] / x[lo])
            tr = dict(
                x_lo=float(x[lo]),
                x_hi=float(x[hi]),
                k_lo=float(tb.k_dyn[lo]),
                k_hi=float(tb.k_dyn[hi]),
                lag_lo=float(tb.lag_deg[lo]),
                lag_hi=float(tb.lag_deg[hi]),
                k_exponent=lk,
                model_k_exponent=lkm,
                model_lag_lo=float(lag[lo]),
                model_lag_hi=float(lag[hi]),
            )
            unit = "Hz" if key == "frequency" else "°"
            tr["text"] = (
                f"Against {key}: measured k_dyn {tr['k_lo']:.3g} → {tr['k_hi']:.3g} N·m/° and lag {tr['lag_lo']:.2f}° → "
                f"{tr['lag_hi']:.2f}° from {tr['x_lo']:g} to {tr['x_hi']:g} {unit}; model lag "
                f"{tr['model_lag_lo']:.2f}° → {tr['model_lag_hi']:.2f}°."
            )
            out["trends"][key] = tr
            out["text"].append(tr["text"])
        return out

    def evidence(self, name, eb, vb, ea, va, loc):
        tf = loc["trends"].get("frequency")
        ta = loc["trends"].get("amplitude")
        out = []
        if name == "fractional_damping" and tf:
            out.append(
                f"The dynamic stiffness rises with frequency ({tf['k_lo']:.3g} → {tf['k_hi']:.3g} N·m/° from "
                f"{tf['x_lo']:g} to {tf['x_hi']:g} Hz) and the lag goes from {tf['lag_lo']:.2f}° to "
                f"{tf['lag_hi']:.2f}°: loss and storage both grow as frequency^β with β = "
                f"{va['fractional_damping.order']:.2f} — slower than the frequency¹ of viscous damping, which "
                "adds no stiffness: a fractional-derivative (viscoelastic) element."
            )
        elif name == "viscous_damping" and tf:
            out.append(
                f"The lag grows with frequency ({tf['lag_lo']:.2f}° → {tf['lag_hi']:.2f}° from {tf['x_lo']:g} to "
                f"{tf['x_hi']:g} Hz) at constant stiffness: viscous damping, c = "
                f"{va['viscous_damping.damping_Nms_per_deg']:.3g} N·m·s/°."
            )
        elif name == "spring_mass" and tf:
            out.append(
                f"The dynamic stiffness rises with frequency ({tf['k_lo']:.3g} → {tf['k_hi']:.3g} N·m/° from "
                f"{tf['x_lo']:g} to {tf['x_hi']:g} Hz) without more loss: an inertia between the two sides, "
                f"J = {va['spring_mass.inertia_kgm2']:.3g} kg·m² (resonance of the springs on it near "
                f"{math.sqrt(4 * va['spring.stiffness_Nm_per_deg'] / DEG / max(va['spring_mass.inertia_kgm2'], 1e-12)) / (2 * math.pi):.0f} Hz)."
            )
        elif name in ("stiffening_stage", "clearance") and ta:
            out.append(
                f"The dynamic stiffness changes with amplitude ({ta['k_lo']:.3g} → {ta['k_hi']:.3g} N·m/° from "
                f"{ta['x_lo']:g}° to {ta['x_hi']:g}°) where the model's is nearly constant."
            )
        elif name in ("coulomb_friction", "angle_dependent_friction", "stiction") and ta:
            out.append(
                f"The lag depends on amplitude ({ta['lag_lo']:.2f}° → {ta['lag_hi']:.2f}° from {ta['x_lo']:g}° to "
                f"{ta['x_hi']:g}°), a friction signature."
            )
        from .effects import EFFECTS

        out.append(
            f"{EFFECTS[name].title.capitalize()}: "
            + ", ".join(f"{k.split('.', 1)[1]} = {va[k]:.3g}" for k in self.keys(ea) if k.startswith(name + "."))
            + "."
        )
        return out

    def summary(self):
        tb = self.table
        return dict(
            rows=len(tb),
            conditions=self.n_groups,
            frequencies_Hz=sorted(set(np.round(tb.frequency_Hz, 6).tolist())),
            amplitudes_deg=sorted(set(np.round(tb.amplitude_deg, 4).tolist())),
            pretwists_deg=sorted(set(np.round(tb.pretwist_deg, 4).tolist())),
            noise_source=tb.noise_source,
        )

    def noise_info(self):
        tb = self.table
        return dict(
            k_dyn_std_Nm_per_deg=tb.k_std.tolist(),
            lag_std_deg=tb.lag_std.tolist(),
            source=tb.noise_source,
            gap_noise_rows=self.noise_gap()[1].tolist(),
        )

    def per_test(self, base, bv, cur, cv, cv_base, cv_cur):
        tb = self.table
        out = []
        kb, lb = cv_base.prediction
        ka, la = cv_cur.prediction
        for i in range(len(tb)):
            name = (
                f"row {int(tb.rows[i])}: {tb.frequency_Hz[i]:g} Hz, {tb.amplitude_deg[i]:g}° at {tb.pretwist_deg[i]:g}°"
            )
            out.append(
                dict(
                    name=name,
                    frequency_Hz=float(tb.frequency_Hz[i]),
                    pretwist_deg=float(tb.pretwist_deg[i]),
                    amplitude_deg=float(tb.amplitude_deg[i]),
                    gap_before=float(cv_base.gap_tests[i]),
                    gap_after=float(cv_cur.gap_tests[i]),
                    unit="relative complex-stiffness error",
                    regions=[
                        dict(
                            name="k_dyn",
                            gap_before=float(kb[i] / tb.k_dyn[i] - 1),
                            gap_after=float(ka[i] / tb.k_dyn[i] - 1),
                        ),
                        dict(
                            name="lag_deg",
                            gap_before=float(lb[i] - tb.lag_deg[i]),
                            gap_after=float(la[i] - tb.lag_deg[i]),
                        ),
                    ],
                )
            )
        return out

    def comparisons(self, base, bv, cur, cv):
        tb = self.table
        kb, lb = self.predict(base, bv)
        ka, la = self.predict(cur, cv)
        out = []
        series = {}
        for i in range(len(tb)):
            series.setdefault((float(tb.pretwist_deg[i]), float(tb.amplitude_deg[i])), []).append(i)
        for (th0, a), idx in series.items():
            idx = np.array(sorted(idx, key=lambda j: tb.frequency_Hz[j]))
            f = tb.frequency_Hz[idx].tolist()
            out.append(
                dict(
                    name=f"{a:g}° at {th0:g}° pretwist",
                    measured=dict(
                        frequency_Hz=f, k_dyn_Nm_per_deg=tb.k_dyn[idx].tolist(), lag_deg=tb.lag_deg[idx].tolist()
                    ),
                    before=dict(frequency_Hz=f, k_dyn_Nm_per_deg=kb[idx].tolist(), lag_deg=lb[idx].tolist()),
                    after=dict(frequency_Hz=f, k_dyn_Nm_per_deg=ka[idx].tolist(), lag_deg=la[idx].tolist()),
                )
            )
        return out
