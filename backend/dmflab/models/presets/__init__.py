"""The reference models of the four papers, as presets (name → Preset)."""

from __future__ import annotations

from ...errors import ParameterError
from ..parameters import Preset
from . import arc_spring, driveline, duffing, fractional, heavy_duty

PRESETS: dict[str, Preset] = {p.name: p for p in (
    arc_spring.PRESET, heavy_duty.PRESET_DMF, heavy_duty.PRESET_RIG, fractional.PRESET, driveline.PRESET,
    duffing.PRESET)}


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError("model", f"unknown preset; choose one of {', '.join(PRESETS)}", name) from None


def build_preset(name: str, overrides=None):
    """Model of preset `name` with parameter `overrides` (in the parameters' units)."""
    return get_preset(name).build(overrides)
