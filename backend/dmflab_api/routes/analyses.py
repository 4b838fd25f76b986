"""Synchronous analyses: bounded work, answered within about two seconds (docs/api.md)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request

from ..schemas.hysteresis import HysteresisRequest, HysteresisResponse
from ..schemas.simulate import SimulateRequest, SimulateResponse
from .common import problems, require_json, run_sync

router = APIRouter(tags=["analyses"], dependencies=[Depends(require_json)])


@router.post("/api/simulate", response_model=SimulateResponse, responses=problems(413, 415, 422, 503),
             summary="Simulate a preset (≤ 5 s simulated, ≤ 20 000 samples, ≤ 50 signals)")
async def simulate(body: SimulateRequest, request: Request):
    return await run_sync(request, "simulate", body)


@router.post("/api/hysteresis", response_model=HysteresisResponse, responses=problems(413, 415, 422, 503),
             summary="Torsion-rig hysteresis loops (≤ 12 speed × amplitude pairs)")
async def hysteresis(body: HysteresisRequest, request: Request):
    return await run_sync(request, "hysteresis", body)
