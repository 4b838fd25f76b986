"""Preset metadata responses (GET /api/presets...)."""

from __future__ import annotations

from pydantic import Field

from .common import Out, onum


class ParameterInfo(Out):
    name: str
    value: float = onum("preset value", "the parameter's `unit`")
    unit: str = Field(..., description="unit of value, low and high")
    low: float = onum("low end of the plausible range", "the parameter's `unit`")
    high: float = onum("high end of the plausible range", "the parameter's `unit`")
    source: str = Field(..., description="paper table/equation, or 'assumed'")
    description: str
    si_scale: float = onum("factor from `unit` to SI", "SI unit per `unit`", range="> 0")
    rule: str = Field(..., description="positive | nonnegative | any | fraction")
    group: str
    assumed: bool
    accepted_min: float | None = Field(None, description="smallest value a request may give [the parameter's unit], "
                                                          "range any finite value; null: only the rule applies")
    accepted_max: float | None = Field(None, description="largest value a request may give [the parameter's unit], "
                                                         "range any finite value")


class RigSides(Out):
    driven: str = Field(..., description="node the torsion rig drives")
    held: str = Field(..., description="node the torsion rig holds (torque read there)")


class PresetResponse(Out):
    name: str
    title: str
    source: str
    description: str
    signals: list[str] = Field(..., description="signals worth showing first")
    rig: RigSides | None = Field(None, description="the torsion rig's sides; null: the model has no two sides "
                                                   "to twist (a single rotor)")
    parameters: list[ParameterInfo]


class SignalsResponse(Out):
    nodes: list[str]
    elements: list[str]
    signals: list[str] = Field(..., description="every signal name simulate accepts for this preset")
