"""Dependencies shared by the routers (``Annotated`` aliases, full-stack-fastapi-template style)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Request

from app.config import Settings
from app.services.missions import MissionService


def get_service(request: Request) -> MissionService:
    return request.app.state.missions


def get_settings_dep(request: Request) -> Settings:
    return request.app.state.settings


ServiceDep = Annotated[MissionService, Depends(get_service)]
SettingsDep = Annotated[Settings, Depends(get_settings_dep)]
MissionId = Annotated[str, Path(description="Mission id from POST /missions.", max_length=64,
                                examples=["m-3f2a9c1d04be"])]
