"""Who the server takes the caller for (GET /api/whoami): the dashboard's sign-in check."""

from __future__ import annotations

from fastapi import APIRouter, Request
from pydantic import BaseModel, ConfigDict, Field

from ..auth import principal
from .common import problems, state

router = APIRouter(tags=["session"])


class WhoAmIResponse(BaseModel):
    model_config = ConfigDict(extra="forbid")
    auth: str = Field(..., description='authentication mode of the server: "none" or "token"')
    user: str | None = Field(None, description="the signed-in user (null with authentication off)")
    admin: bool = Field(..., description="sees every user's datasets and jobs")
    via: str = Field(..., description='how the caller was identified: "none", "token" or "oidc"')


@router.get("/api/whoami", response_model=WhoAmIResponse, responses=problems(401),
            summary="The caller's identity (401 without a valid bearer token when authentication is on)")
async def whoami(request: Request):
    p = principal(request)
    return {"auth": state(request).settings.auth, "user": p.user, "admin": p.admin, "via": p.via}
