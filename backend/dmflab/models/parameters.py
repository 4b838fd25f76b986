"""Parameter metadata and presets.

A preset is a function from a dictionary of named parameters to a Model, plus the metadata of every
parameter: its value in the unit the source paper uses (or the engineering unit: rpm, °, N·m/°), that
unit and its factor to SI, a plausible range, the source (paper table/equation, or "assumed") and a
description. The API and the dashboard's sliders are generated from this metadata.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterError
from .network import Model

RULES = ("positive", "nonnegative", "any", "fraction")


@dataclass(frozen=True, kw_only=True)
class ParameterSpec:
    """One preset parameter. `value`, `low`, `high` are in `unit`; SI value = value × si_scale."""

    name: str
    value: float
    unit: str
    low: float
    high: float
    source: str
    description: str
    si_scale: float = 1.0
    rule: str = "positive"
    group: str = "model"

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"{self.name}: unknown rule {self.rule}")
        if not (self.low <= self.value <= self.high):
            raise ValueError(
                f"preset parameter {self.name}: value {self.value} outside its range [{self.low}, {self.high}]"
            )

    @property
    def assumed(self) -> bool:
        return self.source.lower().startswith("assumed")

    def check(self, value: object) -> float:
        """Validate a user value (in `unit`): finite and obeying the physical rule."""
        if isinstance(value, bool):
            raise ParameterError(self.name, "must be a number, not a boolean", value)
        try:
            v = float(value)  # type: ignore[arg-type]  # anything float() takes; the rest is refused below
        except (TypeError, ValueError):
            raise ParameterError(self.name, f"must be a number [{self.unit}]", value) from None
        if not math.isfinite(v):
            raise ParameterError(self.name, "must be finite (no NaN or infinity)", value)
        if self.rule == "positive" and not v > 0:
            raise ParameterError(self.name, f"must be > 0 [{self.unit}]", value)
        if self.rule == "nonnegative" and v < 0:
            raise ParameterError(self.name, f"must be >= 0 [{self.unit}]", value)
        if self.rule == "fraction" and not 0 <= v <= 1:
            raise ParameterError(self.name, "must lie in [0, 1]", value)
        return v

    def as_dict(self) -> dict[str, Any]:
        return dict(
            name=self.name,
            value=self.value,
            unit=self.unit,
            low=self.low,
            high=self.high,
            source=self.source,
            description=self.description,
            si_scale=self.si_scale,
            rule=self.rule,
            group=self.group,
            assumed=self.assumed,
        )


@dataclass(frozen=True, kw_only=True)
class Preset:
    """A reference model from a paper. build(overrides) validates names and values, then builds."""

    name: str
    title: str
    source: str
    description: str
    parameters: tuple[ParameterSpec, ...]
    builder: Callable[[Mapping[str, float]], Model] = field(repr=False)
    signals: tuple[str, ...] = ()  # signals worth showing first (dashboard, CLI default)

    def parameter(self, name: str) -> ParameterSpec:
        for p in self.parameters:
            if p.name == name:
                return p
        raise ParameterError(name, f"unknown parameter of preset {self.name!r}; known: {', '.join(self.names)}", name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.value for p in self.parameters}

    def values(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        """Preset values (in their units) with `overrides` applied and validated."""
        vals = self.defaults()
        for k, v in (overrides or {}).items():
            vals[k] = self.parameter(k).check(v)
        return vals

    def si_values(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        vals = self.values(overrides)
        return {p.name: vals[p.name] * p.si_scale for p in self.parameters}

    def build(self, overrides: Mapping[str, float] | None = None) -> Model:
        return self.builder(self.si_values(overrides))

    def metadata(self) -> dict[str, Any]:
        return dict(
            name=self.name,
            title=self.title,
            source=self.source,
            description=self.description,
            signals=list(self.signals),
            parameters=[p.as_dict() for p in self.parameters],
        )


_UNIT_SUFFIX = {
    "rpm": ("rpm", 2 * math.pi / 60),
    "deg": ("°", math.pi / 180),
    "rad": ("rad", 1.0),
    "hz": ("Hz", 1.0),
    "nm/deg": ("N·m/°", 180 / math.pi),
}


def parse_assignment(text: str, preset: Preset) -> tuple[str, float]:
    """Parse a CLI `NAME=VALUE` (VALUE in the parameter's unit, e.g. `speed=800`)."""
    if "=" not in text:
        raise ParameterError("--set", "expects NAME=VALUE", text)
    name, raw = text.split("=", 1)
    name = name.strip()
    spec = preset.parameter(name)
    m = re.fullmatch(r"\s*([-+0-9.eE]+|nan|inf|-inf)\s*([A-Za-z/°·]*)\s*", raw)
    if not m:
        raise ParameterError(name, f"value must be a number in {spec.unit}", raw)
    value = m.group(1)
    suffix = m.group(2)
    if suffix and suffix.lower() not in (spec.unit.lower(), spec.unit.replace("°", "deg").lower()):
        raise ParameterError(name, f"is given in {spec.unit}; drop the unit or use {spec.unit}", raw)
    return name, spec.check(value)
