"""Small checks shared by the model dataclasses; each raises ParameterError naming the parameter."""

from __future__ import annotations

import math
from numbers import Real

from ..errors import ParameterError


def finite(name: str, value: object) -> float:
    """Return `value` as float, or raise if it is not a finite real number (bools refused)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(name, "must be a real number", value)
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(name, "must be finite (no NaN or infinity)", value)
    return v


def positive(name: str, value: object) -> float:
    v = finite(name, value)
    if not v > 0.0:
        raise ParameterError(name, "must be > 0", value)
    return v


def nonnegative(name: str, value: object) -> float:
    v = finite(name, value)
    if v < 0.0:
        raise ParameterError(name, "must be >= 0", value)
    return v


def in_range(name: str, value: object, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> float:
    v = finite(name, value)
    bad_lo = v <= lo if lo_open else v < lo
    bad_hi = v >= hi if hi_open else v > hi
    if bad_lo or bad_hi:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ParameterError(name, f"must lie in {lb}{lo:g}, {hi:g}{rb}", value)
    return v


def name_ok(name: str, value: object) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ParameterError(name, "must be a non-empty string", value)
    return value
