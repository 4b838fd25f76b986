"""Synchronous analyses: bounded work, answered within about two seconds (docs/api.md)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request

from ..schemas.hysteresis import HysteresisRequest, HysteresisResponse
from ..schemas.linear import CampbellRequest, CampbellResponse, ModesRequest, ModesResponse
from ..schemas.rig import BackCalculationRequest, BackCalculationResponse
from ..schemas.simulate import SimulateRequest, SimulateResponse
from .common import problems, require_json, run_sync

router = APIRouter(tags=["analyses"], dependencies=[Depends(require_json)])


@router.post("/api/simulate", response_model=SimulateResponse, responses=problems(413, 415, 422, 429, 503),
             summary="Simulate a preset (≤ 5 s simulated, ≤ 20 000 samples, ≤ 50 signals)")
async def simulate(body: SimulateRequest, request: Request):
    return await run_sync(request, "simulate", body)


@router.post("/api/hysteresis", response_model=HysteresisResponse, responses=problems(413, 415, 422, 429, 503),
             summary="Torsion-rig hysteresis loops (≤ 12 speed × amplitude pairs)")
async def hysteresis(body: HysteresisRequest, request: Request):
    return await run_sync(request, "hysteresis", body)


@router.post("/api/modes", response_model=ModesResponse, responses=problems(413, 415, 422, 429, 503),
             summary="Linearised natural frequencies, damping ratios and mode shapes at one speed")
async def modes(body: ModesRequest, request: Request):
    return await run_sync(request, "modes", body)


@router.post("/api/campbell", response_model=CampbellResponse, responses=problems(413, 415, 422, 429, 503),
             summary="Campbell diagram: modes tracked across ≤ 60 speeds, engine-order crossings")
async def campbell(body: CampbellRequest, request: Request):
    return await run_sync(request, "campbell", body)


@router.post("/api/rig/back-calculation", response_model=BackCalculationResponse,
             responses=problems(413, 415, 422, 429, 503),
             summary="Rig displacements and torques from torque-meter torque and primary speed (000 eqs 2–8)")
async def back_calculation(body: BackCalculationRequest, request: Request):
    return await run_sync(request, "back-calculation", body)
