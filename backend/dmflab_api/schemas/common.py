"""Building blocks of the request/response schemas: finite numbers with unit and range in their
description, integers that are not booleans, the model specification generated from the presets."""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, create_model

from dmflab.models.presets import PRESETS


class Schema(BaseModel):
    """Base of every request schema: unknown fields and non-finite numbers are rejected."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Out(BaseModel):
    """Base of every response schema."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def bound_text(v) -> str:
    """A bound as documented: the shortest text that reads back as exactly the enforced number
    (`:g` keeps 6 digits, so 1.0000000000000001e-07 was documented as 1e-07 and 1e-07 refused)."""
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)
    short = f"{v:g}"
    return short if float(short) == v else repr(float(v))


def _range_text(gt=None, ge=None, lt=None, le=None) -> str:
    lo = f"> {bound_text(gt)}" if gt is not None else (f">= {bound_text(ge)}" if ge is not None else "")
    hi = f"< {bound_text(lt)}" if lt is not None else (f"<= {bound_text(le)}" if le is not None else "")
    return " and ".join(x for x in (lo, hi) if x) or "any finite value"


def num(description: str, unit: str, default: Any = ..., *, gt=None, ge=None, lt=None, le=None, **kw):
    """A finite float field: ints accepted, booleans and strings rejected; description '<text> [unit], range …'."""
    desc = f"{description} [{unit}], range {_range_text(gt, ge, lt, le)}"
    return Field(default, description=desc, gt=gt, ge=ge, lt=lt, le=le, strict=True, allow_inf_nan=False, **kw)


def onum(description: str, unit: str, **kw):
    """An output float: finite, unit and meaning in the description (range: what it can be)."""
    rng = kw.pop("range", "any finite value")
    return Field(..., description=f"{description} [{unit}], range {rng}", **kw)


def _integer_like(v):
    # JSON Schema's integer includes 17.0; booleans and strings are not numbers (docs/api.md)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError("must be an integer, not a boolean or a string")
    if isinstance(v, float) and not (math.isfinite(v) and v.is_integer()):
        raise ValueError("must be a whole number")
    return int(v)


Integer = Annotated[int, BeforeValidator(_integer_like)]


def integer(description: str, unit: str, default: Any = ..., *, ge=None, le=None, **kw):
    desc = f"{description} [{unit}], range {_range_text(ge=ge, le=le)}"
    return Field(default, description=desc, ge=ge, le=le, **kw)


# ---------------------------------------------------------------------------------- model spec
#: accepted values extend the plausible range of a parameter this many times outside it: far
#: enough for exploration, close enough that the solver is not handed an inertia of 1e-300
HARD_FACTOR = 100.0


def _decimal(v: float) -> float:
    """`v` rounded to 12 significant digits: low/100 is 1.0000000000000001e-07 for a low of 1e-05 in
    binary floating point, a bound no client can type; the rounded one is the number the docs show."""
    return float(f"{v:.12g}")


def hard_bounds(spec) -> dict:
    """Field bounds (pydantic keywords) of a preset parameter from its rule and plausible range,
    each a short decimal number (documented and enforced alike)."""
    return {k: _decimal(v) for k, v in _hard_bounds(spec).items()}


def _hard_bounds(spec) -> dict:
    span = max(spec.high - spec.low, abs(spec.high), 1.0)
    if spec.rule == "fraction":
        return {"ge": 0.0, "le": 1.0}
    if spec.rule == "positive":
        lo = spec.low / HARD_FACTOR if spec.low > 0 else None
        return {"gt": 0.0, "le": spec.high * HARD_FACTOR} if lo is None else {"ge": lo, "le": spec.high * HARD_FACTOR}
    if spec.rule == "nonnegative":
        return {"ge": 0.0, "le": max(spec.high, 1.0) * HARD_FACTOR}
    return {"ge": spec.low - HARD_FACTOR * span, "le": spec.high + HARD_FACTOR * span}


def _camel(name: str) -> str:
    return "".join(part.capitalize() for part in re.split(r"[^A-Za-z0-9]+", name) if part)


def _preset_spec_model(preset):
    fields = {}
    for p in preset.parameters:
        b = hard_bounds(p)
        desc = (
            f"{p.description} [{p.unit}], plausible range {p.low:g} … {p.high:g}, accepted "
            f"{_range_text(**b)}; default {p.value:g} ({p.source})"
        )
        fields[p.name] = (float, Field(None, description=desc, strict=True, allow_inf_nan=False, **b))
    params = create_model(
        f"{_camel(preset.name)}Parameters",
        __base__=Schema,
        __doc__=f"Parameters of preset {preset.name!r} in their own units; omitted ones keep the preset value.",
        **fields,
    )
    spec = create_model(
        f"{_camel(preset.name)}ModelSpec",
        __base__=Schema,
        __doc__=f"{preset.title} ({preset.source}).",
        preset=(Literal[preset.name], Field(..., description="preset name (GET /api/presets)")),
        parameters=(params, Field(default_factory=params, description="parameter overrides, each in its own unit")),
    )
    return spec


PRESET_SPECS = {name: _preset_spec_model(p) for name, p in PRESETS.items()}


#: {"preset": name, "parameters": {...}}, validated against that preset's parameters
def _union(types):
    """X | Y | … of `types` (written out: `Union[tuple]` is what a linter's rewrite breaks)."""
    import functools
    import operator

    return functools.reduce(operator.or_, types)


ModelSpec = Annotated[_union(PRESET_SPECS.values()), Field(discriminator="preset")]  # type: ignore[valid-type]


def model_spec_of(names) -> object:
    """A ModelSpec accepting only the presets `names` (in their order): the published schema then states
    which presets an analysis is defined for (a `oneOf` with a discriminator) instead of a rule in words."""
    specs = tuple(PRESET_SPECS[n] for n in names)
    if len(specs) == 1:
        return specs[0]
    return Annotated[_union(specs), Field(discriminator="preset")]  # type: ignore[valid-type]


SIGNAL_PATTERN = r"^[A-Za-z0-9_]{1,64}\.(angle|speed|acceleration|torque|twist|twist_rate|capacity|state)$"
SignalName = Annotated[
    str,
    Field(
        pattern=SIGNAL_PATTERN,
        max_length=80,
        description="<node>.angle|speed|acceleration|torque or <element>.torque|twist|twist_rate|capacity|state",
    ),
]


class Problem(Out):
    """RFC 9457 problem details."""

    model_config = ConfigDict(extra="allow")
    type: str
    title: str
    status: int = Field(..., description="HTTP status code [-], range 400 … 599")
    detail: str = ""
    errors: list[dict] = Field(
        default_factory=list, description="offending fields: {field, rule} (row, column for data)"
    )


class Page(Out):
    """Pagination of a list answer: `next` is the URL of the following page (null on the last)."""

    total: int = Field(..., description="items in the whole list [-], range >= 0")
    limit: int = Field(..., description="most items in this page [-], range 1 … 200")
    offset: int = Field(..., description="items skipped before this page [-], range >= 0")
    next: str | None = Field(None, description="URL of the next page; null when this is the last")
