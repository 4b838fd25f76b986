"""The validation gallery's reference table: each number the papers report, with a tolerance.

`reference.json` holds one row per reported quantity — the paper's value and wording, the unit, the
key under which a gallery script (examples/paper_NNN.py) reports DMF Lab's value, how the two are
compared and an honest note. The paper's values are typed in from the papers (../shared/seeds),
never from a run. `evaluate(numbers)` compares a script's numbers against the rows:

    range   low ≤ value ≤ high (a window around the paper's value, or the paper's own bounds)
    rel     |value − paper| ≤ tol·|paper|
    true    a behaviour the paper states (the script reports True when it holds)
    none    not reproducible (e.g. needs the paper's measured curves) or a model input: shown, not checked
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

__all__ = ["reference", "evaluate", "tolerance_text"]

_PATH = Path(__file__).with_name("reference.json")


@lru_cache(maxsize=1)
def _load() -> tuple:
    data = json.loads(_PATH.read_text(encoding="utf-8"))
    return tuple(data["rows"])


def reference(paper: str | None = None) -> list[dict]:
    """Rows of the reference table (copies), optionally of one paper ("000", "001", ...)."""
    return [dict(r) for r in _load() if paper is None or r["paper"] == paper]


def tolerance_text(row: dict) -> str:
    c = row["check"]
    k = c["kind"]
    unit = f" {row['unit']}" if row.get("unit") else ""
    if k == "range":
        return f"{c['low']:g} … {c['high']:g}{unit}"
    if k == "rel":
        return f"±{100 * c['tol']:g} % of {row['paper_value']:g}{unit}"
    if k == "true":
        return "behaviour holds"
    return "not checked"


def _status(row: dict, value) -> str:
    c = row["check"]
    if c["kind"] == "none":
        return "info"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "missing"
    if c["kind"] == "true":
        return "pass" if value is True else "fail"
    v = float(value)
    if c["kind"] == "range":
        return "pass" if c["low"] <= v <= c["high"] else "fail"
    if c["kind"] == "rel":
        return "pass" if abs(v - row["paper_value"]) <= c["tol"] * abs(row["paper_value"]) else "fail"
    raise ValueError(f"unknown check kind {c['kind']!r} in row {row['id']}")


def evaluate(numbers: dict, *, paper: str | None = None) -> list[dict]:
    """Each reference row (of `paper`) with DMF Lab's value from `numbers` (key → value) and a status:
    pass | fail | missing (the script did not report it) | info (not checked); `expected` is "fail" for
    a known, explained non-reproduction."""
    out = []
    for row in reference(paper):
        key = row.get("key")
        value = numbers.get(key) if key else None
        out.append(
            dict(
                id=row["id"],
                paper=row["paper"],
                figure=row["figure"],
                quantity=row["quantity"],
                paper_value=row.get("paper_value"),
                paper_text=row.get("paper_text", ""),
                unit=row.get("unit", ""),
                key=key,
                value=value,
                tolerance_text=tolerance_text(row),
                status=_status(row, value) if key or row["check"]["kind"] == "none" else "info",
                expected=row.get("expected", "pass"),
                note=row.get("note", ""),
            )
        )
    return out
