from __future__ import annotations

from functools import lru_cache

from fastapi import APIRouter, Path

from dmflab.models.presets import PRESETS

from .. import mappers
from ..schemas.presets import PresetResponse, SignalsResponse
from .common import problems

router = APIRouter(tags=["presets"])

PresetName = Path(..., max_length=100, description="preset name (GET /api/presets)")


@lru_cache(maxsize=None)
def _preset(name: str) -> dict:
    return mappers.preset_response(PRESETS[name])


@lru_cache(maxsize=None)
def _signals(name: str) -> dict:
    return mappers.preset_signals(PRESETS[name])


@router.get("/api/presets", response_model=list[PresetResponse], summary="Presets with their parameter metadata")
def list_presets():
    return [_preset(n) for n in PRESETS]


@router.get("/api/presets/{name}", response_model=PresetResponse, responses=problems(404, 422),
            summary="One preset")
def get_preset(name: str = PresetName):
    mappers.lookup_preset(name)
    return _preset(name)


@router.get("/api/presets/{name}/signals", response_model=SignalsResponse, responses=problems(404, 422),
            summary="Nodes, elements and every signal name of a preset")
def get_signals(name: str = PresetName):
    mappers.lookup_preset(name)
    return _signals(name)
