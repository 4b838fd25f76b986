"""What the diagnosis can name (GET /api/diagnosis/vocabulary): the dashboard's baseline and model choices."""

from __future__ import annotations

from functools import lru_cache

from fastapi import APIRouter

from ..schemas.diagnosis import DiagnosisVocabularyResponse

router = APIRouter(tags=["diagnosis"])


@lru_cache(maxsize=1)
def _vocabulary() -> dict:
    from dmflab.diagnosis import EFFECTS
    from dmflab.models.presets import PRESETS

    from ..mappers import DIAGNOSIS_KINDS

    presets = [n for n, p in PRESETS.items() if "throttle" in p.names]
    return {"effects": [e.as_dict() for e in EFFECTS.values()], "kinds": list(DIAGNOSIS_KINDS),
            "order_track_presets": presets,
            "default_order_track_preset": "driveline-4cyl" if "driveline-4cyl" in presets else (presets or [None])[0]}


@router.get("/api/diagnosis/vocabulary", response_model=DiagnosisVocabularyResponse,
            summary="The effects the diagnosis names (its baseline vocabulary), its measurement kinds and the "
                    "presets order tracks are compared with")
def diagnosis_vocabulary():
    return _vocabulary()
