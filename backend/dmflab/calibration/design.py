"""Designs of parameter studies: fractional factorial, one-at-a-time and grid, and main effects.

Two-level fractional factorial 2^(k−p) (Montgomery, Design and Analysis of Experiments, ch. 8): a full
factorial in the k−p base factors in standard order (first factor alternating fastest), the other
factors from generators, products of base-factor columns. 003 Table 2 is the 2^(4−1) design over
arc-spring stiffness (A), input-shaft stiffness (B), driveshaft stiffness (C) and rig inertia
(D = ABC, resolution IV: main effects are not aliased with two-factor interactions).

Main effect of a factor on a response y: mean(y at +) − mean(y at −).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError


@dataclass(frozen=True)
class Design:
    factors: tuple[str, ...]
    levels: dict  # factor -> (low, high) or a tuple of grid values
    coded: np.ndarray  # runs × factors, −1/+1 for two-level designs (nan for grids)
    runs: tuple[dict, ...]  # factor -> value, per run
    kind: str
    generators: dict

    def as_dict(self) -> dict:
        return dict(
            kind=self.kind,
            factors=list(self.factors),
            generators=self.generators,
            levels={k: list(v) for k, v in self.levels.items()},
            runs=[dict(run=i + 1, **r) for i, r in enumerate(self.runs)],
            coded=np.nan_to_num(self.coded).astype(int).tolist() if self.kind != "grid" else None,
        )


def _check_levels(levels):
    if not levels:
        raise ParameterError("factors", "name at least one factor")
    for k, v in levels.items():
        if len(v) != 2 or not all(np.isfinite(v)) or v[0] == v[1]:
            raise ParameterError(f"levels.{k}", "needs two different finite levels (low, high)", v)


def fractional_factorial(levels: dict, generators: dict | None = None) -> Design:
    """2^(k−p) design. levels: factor -> (low, high), in order; generators: generated factor ->
    word of base-factor letters A, B, C, ... (their order in `levels` minus the generated ones),
    e.g. {"rig_inertia": "ABC"}. Without generators: the full factorial."""
    _check_levels(levels)
    generators = dict(generators or {})
    factors = tuple(levels)
    for g in generators:
        if g not in levels:
            raise ParameterError(f"generators.{g}", "is not one of the factors")
    base = [f for f in factors if f not in generators]
    if len(base) > 12:
        raise ParameterError("factors", "at most 12 base factors (4096 runs)")
    letters = {chr(ord("A") + i): f for i, f in enumerate(base)}
    n = 2 ** len(base)
    cols = {}
    for i, f in enumerate(base):
        cols[f] = np.array([1 if (r >> i) & 1 else -1 for r in range(n)])
    for g, word in generators.items():
        word = word.upper()
        if not word or any(ch not in letters for ch in word):
            raise ParameterError(
                f"generators.{g}", f"must be a word of the base-factor letters {''.join(letters)}", word
            )
        cols[g] = np.prod([cols[letters[ch]] for ch in word], axis=0)
    coded = np.column_stack([cols[f] for f in factors]).astype(float)
    runs = tuple(
        {f: float(levels[f][0] if coded[r, j] < 0 else levels[f][1]) for j, f in enumerate(factors)} for r in range(n)
    )
    kind = f"2^({len(factors)}-{len(generators)})" if generators else f"2^{len(factors)}"
    return Design(factors, {k: tuple(map(float, v)) for k, v in levels.items()}, coded, runs, kind, generators)


def one_at_a_time(nominal: dict, levels: dict) -> Design:
    """The nominal run, then each factor moved alone to each of its levels (others nominal)."""
    if not levels:
        raise ParameterError("factors", "name at least one factor")
    factors = tuple(levels)
    runs = [dict(nominal)]
    coded = [np.zeros(len(factors))]
    for j, f in enumerate(factors):
        if f not in nominal:
            raise ParameterError(f"levels.{f}", "needs a nominal value")
        for v in levels[f]:
            r = dict(nominal)
            r[f] = float(v)
            runs.append(r)
            c = np.zeros(len(factors))
            c[j] = np.sign(v - nominal[f])
            coded.append(c)
    return Design(
        factors,
        {k: tuple(map(float, v)) for k, v in levels.items()},
        np.array(coded),
        tuple({f: r[f] for f in factors} for r in runs),
        "one-at-a-time",
        {},
    )


def grid(levels: dict) -> Design:
    """The full grid over every factor's listed values (at most 10 000 runs)."""
    if not levels:
        raise ParameterError("factors", "name at least one factor")
    factors = tuple(levels)
    total = int(np.prod([len(v) for v in levels.values()]))
    if total > 10_000:
        raise ParameterError("levels", f"the grid has {total} runs; at most 10 000")
    runs = tuple({f: float(v) for f, v in zip(factors, combo)} for combo in itertools.product(*levels.values()))
    return Design(
        factors,
        {k: tuple(map(float, v)) for k, v in levels.items()},
        np.full((total, len(factors)), np.nan),
        runs,
        "grid",
        {},
    )


def main_effects(design: Design, responses) -> dict:
    """factor -> mean(y | +) − mean(y | −) for a two-level design; responses: runs × outputs (or runs)."""
    if design.kind in ("grid", "one-at-a-time"):
        raise ParameterError("design", "main effects need a two-level factorial design")
    y = np.asarray(responses, float)
    if y.shape[0] != len(design.runs):
        raise ParameterError("responses", f"needs one row per run ({len(design.runs)})")
    out = {}
    for j, f in enumerate(design.factors):
        hi = design.coded[:, j] > 0
        out[f] = np.nanmean(y[hi], axis=0) - np.nanmean(y[~hi], axis=0)
    return out
