"""diagnose(): calibrate, localise, rank, name, add — and report (docs/diagnosis.md).

Decision rule (step d). N = number of phase bins (residuals) in the data, χ²_cv the held-out χ² of a
model (each test predicted by a fit to the other folds), p the number of parameters a candidate adds:
    score(c)     = χ²_cv(current + c) + ln(N)·p                      (ranking, BIC-like penalty)
    significant  ⇔  [χ²_cv(current) − χ²_cv(current + c)] / max(1, χ²_cv(current + c)/N)
                     > ln(N)·p + 4·√(2N)
The first term of the threshold pays for the parameters, the second is four standard deviations of
a χ² with N degrees of freedom: what noise alone can move. Dividing by the candidate's reduced χ²
(when above 1) makes the rule scale-free when the noise estimate is too small. The best-scoring
significant candidate is named; none significant ⇒ "none".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import Cancelled, is_cancelled
from .effects import EFFECTS, FRICTION, NUISANCE, SPRING, VOCABULARY, effect, parse_effects
from .measurements import RigDataset, detect_kind, read_rig_tests
from .rig import RigProblem, _candidate_task, with_effect


@dataclass(frozen=True)
class DiagnosisReport:
    """Result of the discrepancy workflow (results are frozen data). as_dict() is the CLI/API shape."""

    kind: str  # "torsion_rig" | "dynamic_stiffness" | "order_tracks"
    baseline: tuple[str, ...]
    missing_effect: str  # vocabulary name or "none"
    effects_added: tuple[str, ...]  # every effect named, in order (iterations)
    gap_before: float  # held-out gap of the calibrated baseline
    gap_after: float  # held-out gap of the final model
    gap_noise: float  # the gap a perfect model would show (measurement noise)
    gap_unit: str
    parameters: dict  # the added effect's fitted values (units, stderr, ci95)
    model_parameters: dict  # every fitted value of the final model
    baseline_parameters: dict
    ranking: list  # first step's candidates, best first
    evidence: list  # sentences
    steps: list  # every iteration
    tests: list  # per test: gaps before/after and per loop region
    comparisons: list  # measured / before / after curves
    noise: dict
    data: dict
    identify: str
    elapsed_s: float
    description: str = ""
    extras: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        eff = None
        if self.missing_effect != "none":
            e = EFFECTS[self.missing_effect]
            eff = dict(
                name=e.name,
                title=e.title,
                description=e.description,
                source=e.source,
                evidence=list(self.evidence),
                parameters=self.parameters,
            )
        else:
            eff = dict(
                name="none",
                title="nothing missing",
                description="no candidate beats what the measurement noise allows",
                source="",
                evidence=list(self.evidence),
                parameters={},
            )
        return dict(
            kind=self.kind,
            baseline=list(self.baseline),
            missing_effect=self.missing_effect,
            effects_added=list(self.effects_added),
            gap_before=self.gap_before,
            gap_after=self.gap_after,
            gap_noise=self.gap_noise,
            gap_unit=self.gap_unit,
            parameters=self.parameters,
            model_parameters=self.model_parameters,
            baseline_parameters=self.baseline_parameters,
            ranking=self.ranking,
            evidence=" ".join(self.evidence),
            effect=eff,
            steps=self.steps,
            tests=self.tests,
            comparisons=self.comparisons,
            noise=self.noise,
            data=self.data,
            identify=self.identify,
            elapsed_s=self.elapsed_s,
            description=self.description,
            **self.extras,
        )


UNITS = {}
for _e in (SPRING, *EFFECTS.values(), FRICTION, NUISANCE):
    for _p in _e.params:
        UNITS[f"{_e.name}.{_p.name}"] = _p.unit


def threshold(N: int, p: int) -> float:
    return math.log(N) * p + 4.0 * math.sqrt(2.0 * N)


def significance(cur_chi2: float, cand_chi2: float, N: int) -> float:
    return (cur_chi2 - cand_chi2) / max(1.0, cand_chi2 / N)


def ranking_entry(
    name: str, *, chi2_cv: float, current_chi2_cv: float, N: int, added_parameters: int, gap: float
) -> dict:
    """One candidate's line in a step's ranking (step c–d): its held-out χ², the BIC-like score
    χ²_cv + ln(N)·p and the significance of its χ² drop against threshold(N, p) (module docstring).
    own_evidence / own_evidence_reason are filled in by decide()."""
    sig = significance(current_chi2_cv, chi2_cv, N)
    thr = threshold(N, added_parameters)
    return dict(
        name=name,
        gap=gap,
        gap_cv=gap,
        chi2_cv=chi2_cv,
        reduced_chi2=chi2_cv / N,
        added_parameters=added_parameters,
        score=chi2_cv + math.log(N) * added_parameters,
        significance=sig,
        threshold=thr,
        significant=bool(sig > thr),
        own_evidence=False,
        own_evidence_reason="",
    )


def decide(ranking: list, N: int, own, *, check_all: bool = False, n_params=None):
    """Step (d) on a ranking sorted by score (entries of ranking_entry): the best-scoring candidate
    that is significant — over the simpler candidate it contains as well (NESTS) — and passes
    own(entry) → (ok, reason) is the winner. check_all: judge every candidate's own evidence (the
    order-track report shows it for each); else only until the winner is found. n_params(entry): its
    parameter count, for the nested comparison (default: added_parameters).
    Fills in own_evidence / own_evidence_reason; returns (winner or None, rejected [{name, reason}]):
    the significant candidates that failed their own evidence."""
    count = n_params or (lambda r: r["added_parameters"])
    by_name = {r["name"]: r for r in ranking}
    nested = set()
    for r in ranking:
        simple = by_name.get(NESTS.get(r["name"], ""))
        if r["significant"] and simple is not None and simple["significant"]:
            dp = max(1, count(r) - count(simple))
            over = significance(simple["chi2_cv"], r["chi2_cv"], N)
            if not over > threshold(N, dp):
                r["significant"] = False
                nested.add(r["name"])
                r["own_evidence_reason"] = (
                    f"contains {simple['name']} and does not improve on it significantly "
                    f"(χ² drop {over:.0f} against a threshold of {threshold(N, dp):.0f})"
                )
    winner, rejected = None, []
    for r in ranking:
        if r["name"] in nested:
            continue
        if not check_all and not r["significant"]:
            r["own_evidence_reason"] = (
                f"not significant: held-out χ² drop {r['significance']:.0f} against a threshold of {r['threshold']:.0f}"
            )
            continue
        if not check_all and winner is not None:
            r["own_evidence_reason"] = "not checked: a better-scoring candidate was named"
            continue
        ok, why = own(r)
        r["own_evidence"], r["own_evidence_reason"] = bool(ok), why
        if not r["significant"]:
            continue
        if not ok:
            rejected.append(dict(name=r["name"], reason=why))
        elif winner is None:
            winner = r
    return winner, rejected


def step_record(
    step: int, *, model: list, current: dict, N: int, localisation, ranking: list, skipped: list, rejected, winner
) -> dict:
    """A step of the report: the current model, its held-out figures (current: {gap_cv, chi2_cv}),
    where it misfits, the ranking (private keys starting with '_' left out), what was skipped and
    rejected, and the effect named ("none")."""
    return dict(
        step=step,
        model=list(model),
        gap_cv=current["gap_cv"],
        chi2_cv=current["chi2_cv"],
        reduced_chi2=current["chi2_cv"] / N,
        localisation=localisation,
        ranking=[{k: v for k, v in r.items() if not k.startswith("_")} for r in ranking],
        skipped=skipped,
        rejected=rejected,
        named=winner["name"] if winner else "none",
    )


#: the value at which each effect vanishes, per defining parameter: an effect is
#: named only when the 95 % interval of every one of these excludes its vanishing value(s)
VANISHING = {
    "viscous_damping.damping_Nms_per_deg": (0.0,),
    "coulomb_friction.torque_Nm": (0.0,),
    "centrifugal_friction.torque_at_1000rpm_Nm": (0.0,),
    "angle_dependent_friction.p1_Nm_per_deg": (0.0,),
    "clearance.clearance_deg": (0.0,),
    "stiffening_stage.stiffness_Nm_per_deg": (0.0,),
    "stiction.breakaway_excess_Nm": (0.0,),
    # order 1 is viscous damping, order 0 a spring: neither is fractional damping
    "fractional_damping.coefficient_1Hz_Nm_per_deg": (0.0,),
    "fractional_damping.order": (0.0, 1.0),
    "spring_mass.inertia_kgm2": (0.0,),
}


def own_evidence(name: str, params: dict, *, twist_range_deg: tuple[float, float] | None = None) -> tuple[bool, str]:
    """Is effect `name` backed by its own parameters? params: {key: {value, ci95, unit}} of the fitted
    model (intervals.interval_table). Every defining parameter's 95 % interval must exclude the value(s) at which
    the effect vanishes (VANISHING); a stiffening stage's knee must lie inside the measured twist
    range [°] (beyond it the stage is never engaged, below it it is a stiffer spring)."""
    for key, zeros in VANISHING.items():
        if not key.startswith(name + "."):
            continue
        p = params.get(key)
        if p is None:
            return False, f"{key} was not fitted"
        lo, hi = p["ci95"]
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return False, f"{key} has no finite 95 % interval"
        for z in zeros:
            if lo <= z <= hi:
                what = {0.0: "0 (the effect vanishes)", 1.0: "1 (viscous damping)"}.get(z, f"{z:g}")
                if key.endswith(".order") and z == 0.0:
                    what = "0 (a spring)"
                return False, (
                    f"the 95 % interval of {key} [{lo:.3g}, {hi:.3g}] {p.get('unit', '')} includes {what}"
                ).replace("  ", " ")
    if name == "stiffening_stage" and twist_range_deg is not None:
        knee = params.get("stiffening_stage.knee_deg")
        t_lo, t_hi = twist_range_deg
        if knee is not None and not (t_lo < knee["value"] < t_hi):
            return False, (
                f"the knee {knee['value']:.3g}° lies outside the measured twist range {t_lo:.3g}°–{t_hi:.3g}°"
            )
    return True, ""


def chi2_limit(N: int) -> float:
    """The reduced χ² a model that explains the data stays under: 1 plus the larger of four standard
    deviations of a reduced χ² with N degrees of freedom and 0.5 — σ is estimated from the data
    itself (a few % off) and no real contact follows any law exactly, so only a misfit of half the
    noise variance or more counts as unexplained."""
    return 1.0 + max(0.5, 4.0 * math.sqrt(2.0 / max(N, 1)))


def verdict_for(
    *, reduced_chi2: float, N: int, named: bool, gap_after: float, gap_noise: float, worst_tests=(), worst_regions=()
) -> dict:
    """The report's verdict: 'explained' when the final model's held-out reduced χ²
    is within chi2_limit(N); otherwise 'partly explained' (something was named, misfit remains) or
    'not explained' (nothing named, misfit remains), with where the misfit is."""
    limit = chi2_limit(N)
    if reduced_chi2 <= limit:
        status = "explained"
        text = (
            f"Explained: the final model reaches the measurement noise (held-out reduced χ² {reduced_chi2:.2f} "
            f"≤ {limit:.2f}; gap {gap_after:.2%} against {gap_noise:.2%} from the noise alone)."
        )
    else:
        status = "partly explained" if named else "not explained"
        where = ", ".join(f"{t['name']} (reduced χ² {t['reduced_chi2']:.1f})" for t in list(worst_tests)[:3])
        regions = ", ".join(f"{r['name']} ({r['gap']:.2%})" for r in list(worst_regions)[:2])
        text = (
            f"{status[0].upper()}{status[1:]}: the final model stays above the measurement noise (held-out "
            f"reduced χ² {reduced_chi2:.2f} > {limit:.2f}; gap {gap_after:.2%} against {gap_noise:.2%} from the "
            "noise alone), so something the vocabulary does not express is still missing"
            + (f"; the misfit is largest in {where}" if where else "")
            + (f" and in the loop regions {regions}" if regions else "")
            + "."
        )
    return dict(
        status=status,
        reduced_chi2=float(reduced_chi2),
        chi2_limit=float(limit),
        gap_after=float(gap_after),
        gap_noise=float(gap_noise),
        text=text,
        worst_tests=list(worst_tests)[:5],
        worst_regions=list(worst_regions)[:4],
    )


def diagnose(
    source,
    *,
    baseline=(),
    kind: str | None = None,
    model: str | None = None,
    overrides=None,
    max_steps: int = 3,
    folds: int = 4,
    bins: int = 64,
    candidates=None,
    seed: int = 0,
    maxiter: int = 100,
    executor=None,
    progress=None,
    cancel=None,
    delimiter: str = ",",
    decimal: str = ".",
) -> DiagnosisReport:
    """Run the discrepancy workflow on a measurement (path, CSV text or an already read dataset).

    baseline: effects the model already has ("a linear spring plus …"); kind: the measurement type
    (default: from the header); model: the preset for order tracks, overrides its parameter values
    (in their units). Candidates default to the whole
    vocabulary. delimiter and decimal: the CSV's field separator and decimal mark (a German-locale
    export is delimiter=";", decimal=","). executor (concurrent.futures) spreads the candidates' cross-validations;
    progress(fraction, message); cancel: callable or event → Cancelled."""
    from .dynamic import DynProblem
    from .measurements import read_dynamic_stiffness

    if isinstance(source, RigDataset):
        kind = "torsion_rig"
    elif kind is None and not hasattr(source, "k_dyn"):
        kind = detect_kind(source, delimiter=delimiter)
    elif hasattr(source, "k_dyn"):
        kind = "dynamic_stiffness"
    base = parse_effects(baseline)
    if kind == "torsion_rig":
        data = (
            source
            if isinstance(source, RigDataset)
            else read_rig_tests(source, bins=bins, delimiter=delimiter, decimal=decimal)
        )
        return diagnose_rig(
            data,
            baseline=base,
            max_steps=max_steps,
            folds=folds,
            candidates=candidates,
            seed=seed,
            maxiter=maxiter,
            executor=executor,
            progress=progress,
            cancel=cancel,
        )
    if kind == "dynamic_stiffness":
        table = (
            source if hasattr(source, "k_dyn") else read_dynamic_stiffness(source, delimiter=delimiter, decimal=decimal)
        )
        return run_workflow(
            DynProblem(table),
            baseline=base,
            max_steps=max_steps,
            folds=folds,
            candidates=candidates,
            seed=seed,
            maxiter=maxiter,
            executor=executor,
            progress=progress,
            cancel=cancel,
        )
    if kind == "order_tracks":
        from .orders import diagnose_order_tracks

        return diagnose_order_tracks(
            source,
            baseline=base,
            model=model,
            overrides=overrides,
            folds=folds,
            seed=seed,
            candidates=candidates,
            executor=executor,
            delimiter=delimiter,
            decimal=decimal,
            progress=progress,
            cancel=cancel,
        )
    from ..errors import ParameterError

    raise ParameterError("kind", "must be torsion_rig, dynamic_stiffness or order_tracks", kind)


def diagnose_rig(data: RigDataset, *, baseline=(), **kw) -> DiagnosisReport:
    """The workflow on torsion-rig tests (format (i))."""
    return run_workflow(RigProblem(data), baseline=baseline, **kw)


#: nested candidates: the first contains the second as a special case (fractional
#: damping of order 1 is viscous damping; stiction with ΔT = 0 is Coulomb friction) and is named over
#: it only when its extra parameters are significant on top of it
NESTS = {"fractional_damping": "viscous_damping", "stiction": "coulomb_friction"}


def _intervals(prob, effects, values, keys, *, profile=True):
    """95 % intervals of `keys` in the model `effects` fitted to all data (intervals.interval_table)."""
    from .intervals import interval_table

    idx = np.arange(prob.n_items)
    return interval_table(
        prob.residual_fn(effects, idx),
        values,
        prob.bounds(effects),
        keys,
        units=UNITS,
        dof_lost=prob.nuisance_dof,
        profile=profile,
    )


def _check_own_evidence(prob, name, effects, values, keys):
    """(passes, reason, parameter table) for candidate `name` fitted as `effects` with `values`: the
    defining parameters' intervals must exclude their vanishing values (own_evidence). A value
    sitting at its vanishing bound fails without a profile (its interval reaches the bound)."""
    bounds = prob.bounds(effects)
    for k in keys:
        for z in VANISHING.get(k, ()):
            lo, hi = bounds[k]
            if abs(values[k] - z) <= 1e-6 * (hi - lo):
                return False, f"{k} is fitted at {z:g}, where the effect vanishes", None
    table = _intervals(prob, effects, values, keys)
    ok, why = own_evidence(name, table, twist_range_deg=prob.twist_range_deg())
    return ok, why, table


def _worst(prob, cv, per_test, dof_nuis):
    """The tests and loop regions with the largest held-out misfit of the final model."""
    tests = []
    for i, t in enumerate(per_test):
        dof_i = max(1.0, prob.bins_of(i) - (1 if dof_nuis else 0))
        tests.append(dict(name=t["name"], reduced_chi2=float(cv.chi2_tests[i] / dof_i), gap=float(t["gap_after"])))
    tests.sort(key=lambda d: -d["reduced_chi2"])
    regions = {}
    for t in per_test:
        for r in t.get("regions", []):
            regions.setdefault(r["name"], []).append(r["gap_after"])
    reg = [dict(name=k, gap=float(np.sqrt(np.mean(np.square(v))))) for k, v in regions.items()]
    reg.sort(key=lambda d: -d["gap"])
    return tests, reg


def run_workflow(
    prob,
    *,
    baseline=(),
    max_steps=3,
    folds=4,
    candidates=None,
    seed=0,
    maxiter=100,
    executor=None,
    progress=None,
    cancel=None,
) -> DiagnosisReport:
    """Steps a–e on a problem (RigProblem, dynamic.DynProblem): calibrate the baseline, localise,
    rank the candidates by held-out χ² with a parameter penalty, name the best significant one that
    stands on its own evidence (or "none"), add it and look again, up to max_steps times; then the
    verdict: does the final model reach the noise floor?"""
    t_start = time.perf_counter()
    baseline = tuple(baseline)
    N = prob.N - prob.nuisance_dof  # residuals less the per-test offsets projected out
    fold_idx = prob.folds(folds, seed)
    pool = [c for c in (candidates or VOCABULARY)]
    for c in pool:
        effect(c)
    report_progress = progress or (lambda f, m: None)
    keys = prob.keys

    def check():
        if is_cancelled(cancel):
            raise Cancelled("diagnosis cancelled")

    current = baseline
    report_progress(0.0, "calibrating the baseline")
    cv_cur = prob.cross_validate(current, fold_idx, maxiter=maxiter, seed=seed)
    base_values = dict(cv_cur.values)
    source = "dmflab.calibration.identify"
    cv_base = cv_cur
    cur_values = base_values
    steps, added, first_ranking = [], [], None
    for step in range(max_steps):
        check()
        loc = prob.localise(current, cur_values)
        todo, skipped = [], []
        for c in pool:
            if c in current:
                continue
            ok, why = prob.applicable(c, current)
            if not ok:
                skipped.append(dict(name=c, reason=why))
                continue
            todo.append(c)
        tasks = [(prob, with_effect(current, c), cur_values, c, fold_idx, maxiter, seed) for c in todo]
        results = []
        if executor is not None and len(tasks) > 1:
            futs = [executor.submit(_candidate_task, t) for t in tasks]
            for i, fu in enumerate(futs):
                results.append(fu.result())
                check()
                report_progress((step + (i + 1) / len(futs)) / max_steps, f"step {step + 1}: {todo[i]} cross-validated")
        else:
            for i, t in enumerate(tasks):
                check()
                results.append(_candidate_task(t))
                report_progress(
                    (step + (i + 1) / len(tasks)) / max_steps, f"step {step + 1}: {todo[i]} cross-validated"
                )
        ranking = []
        for c, cv in zip(todo, results):
            r = ranking_entry(
                c,
                chi2_cv=cv.chi2,
                current_chi2_cv=cv_cur.chi2,
                N=N,
                added_parameters=cv.n_params - cv_cur.n_params,
                gap=cv.gap,
            )
            r["_cv"] = cv
            ranking.append(r)
        ranking.sort(key=lambda r: r["score"])
        fitted = {}

        def own(r, current=current, fitted=fitted):
            check()
            new_effects = with_effect(current, r["name"])
            vals = dict(r["_cv"].values)  # its fit to all data (cross_validate)
            own_keys = [k for k in keys(new_effects) if k.startswith(r["name"] + ".")]
            ok, why, _ = _check_own_evidence(prob, r["name"], new_effects, vals, own_keys)
            fitted[r["name"]] = (new_effects, vals)
            return ok, why

        winner, rejected = decide(ranking, N, own, n_params=lambda r: r["_cv"].n_params)
        public_rank = [{k: v for k, v in r.items() if k != "_cv"} for r in ranking]
        if first_ranking is None:
            first_ranking = public_rank
        st = step_record(
            step + 1,
            model=["spring", *current],
            current=dict(gap_cv=cv_cur.gap, chi2_cv=cv_cur.chi2),
            N=N,
            localisation=loc,
            ranking=ranking,
            skipped=skipped,
            rejected=rejected,
            winner=winner,
        )
        if winner is None:
            steps.append(st)
            break
        name = winner["name"]
        new_effects, new_values = fitted[name]
        new_keys = [k for k in keys(new_effects) if k not in keys(current)]
        st["evidence"] = prob.evidence(name, current, cur_values, new_effects, new_values, loc)
        st["parameters"] = _intervals(prob, new_effects, new_values, new_keys)
        st["gap_cv_after"] = winner["_cv"].gap
        st["reduced_chi2_after"] = winner["_cv"].chi2 / N
        steps.append(st)
        added.append(name)
        current, cur_values, cv_cur = new_effects, new_values, winner["_cv"]
    report_progress(1.0, "done")
    missing = added[0] if added else "none"
    gn, _ = prob.noise_gap()
    added_keys = [k for k in keys(current) if k not in keys(baseline)]
    params = _intervals(prob, current, cur_values, added_keys) if added else {}
    if added:
        evidence = [s for st in steps if "evidence" in st for s in st["evidence"]]
        evidence.append(
            f"Held-out gap {cv_base.gap:.2%} before, {cv_cur.gap:.2%} after ({gn:.2%} expected from the "
            "measurement noise)."
        )
    else:
        evidence = [
            f"The calibrated baseline (spring{''.join(', ' + e for e in baseline)}) leaves a held-out gap of "
            f"{cv_base.gap:.2%} against {gn:.2%} expected from the measurement noise "
            f"(reduced χ² {cv_base.chi2 / N:.2f}); no candidate lowers it by more than noise and its extra "
            "parameters allow on its own evidence."
        ]
        if first_ranking:
            b = first_ranking[0]
            evidence.append(
                f"Best candidate {b['name']}: held-out gap {b['gap']:.2%}, χ² drop {b['significance']:.0f} "
                f"against a threshold of {b['threshold']:.0f}"
                + (f" ({b['own_evidence_reason']})" if b.get("own_evidence_reason") else "")
                + "."
            )
    tests = prob.per_test(baseline, base_values, current, cur_values, cv_base, cv_cur)
    comps = prob.comparisons(baseline, base_values, current, cur_values)
    worst_tests, worst_regions = _worst(prob, cv_cur, tests, prob.nuisance_dof)
    verdict = verdict_for(
        reduced_chi2=cv_cur.chi2 / N,
        N=N,
        named=bool(added),
        gap_after=cv_cur.gap,
        gap_noise=gn,
        worst_tests=worst_tests,
        worst_regions=worst_regions,
    )
    evidence.append(verdict["text"])
    noise = dict(
        prob.noise_info(),
        residuals=prob.N,
        degrees_of_freedom=N,
        criterion="named only when the held-out χ² drops by more than ln(N)·p + 4·√(2N) and the effect's own "
        "parameters are identified away from the values that make it vanish",
    )
    desc = (
        f"{' + '.join(added)} named: held-out gap {cv_base.gap:.2%} → {cv_cur.gap:.2%} (noise {gn:.2%}); "
        f"{verdict['status']}"
        if added
        else f"nothing named: held-out gap {cv_base.gap:.2%} (noise {gn:.2%}); {verdict['status']}"
    )
    all_keys = keys(current)
    model_params = _intervals(prob, current, cur_values, all_keys, profile=False)
    model_params.update(params)
    extras = dict(verdict=verdict["status"], verdict_detail=verdict, nuisance=prob.nuisance_report(current, cur_values))
    return DiagnosisReport(
        kind=prob.kind,
        baseline=baseline,
        missing_effect=missing,
        effects_added=tuple(added),
        gap_before=cv_base.gap,
        gap_after=cv_cur.gap,
        gap_noise=gn,
        gap_unit=prob.gap_unit,
        parameters=params,
        model_parameters=_finite(model_params),
        baseline_parameters=_finite(_intervals(prob, baseline, base_values, keys(baseline), profile=False)),
        ranking=first_ranking or [],
        evidence=evidence,
        steps=steps,
        tests=tests,
        comparisons=comps,
        noise=noise,
        data=prob.summary(),
        identify=source,
        elapsed_s=time.perf_counter() - t_start,
        description=desc,
        extras=extras,
    )


def _finite(table: dict) -> dict:
    """Parameters the data cannot pin down (a nuisance at a bound, a shape the data do not see) keep
    their value; their missing interval is left out rather than written as null or infinity."""
    out = {}
    for k, d in table.items():
        if math.isfinite(d.get("stderr", math.inf)):
            out[k] = d
        else:
            out[k] = dict(value=d["value"], unit=d["unit"], interval="not identified")
    return out
