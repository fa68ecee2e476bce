"""Dependencies shared by the routers (``Annotated`` aliases, full-stack-fastapi-template style).

Authentication uses FastAPI's security utilities (``X-API-Key`` header or ``Authorization: Bearer``, both
in the OpenAPI schema); the role a route needs is the security scope of its dependency
(``Viewer``, ``Operator``, ``Admin``), so the schema lists it per operation.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Coroutine
from typing import Annotated, Any, TypeVar

from fastapi import Depends, Path, Request, Security
from fastapi.security import APIKeyHeader, HTTPAuthorizationCredentials, HTTPBearer, SecurityScopes

from app.config import Settings
from app.errors import AgenticSwarmError, NotFoundError
from app.services.auth import AccessControl, Principal, Role
from app.services.missions import MissionService


async def get_service(request: Request) -> MissionService:
    return request.app.state.missions


async def get_access(request: Request) -> AccessControl:
    return request.app.state.access


async def get_settings_dep(request: Request) -> Settings:
    return request.app.state.settings


api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False, scheme_name="APIKey",
                              description="An API key token (`agenticswarm keys create`).")
bearer_token = HTTPBearer(auto_error=False, scheme_name="Bearer",
                          description="The same API key token as `Authorization: Bearer <token>`.")


async def current_principal(
    request: Request, scopes: SecurityScopes,
    api_key: Annotated[str | None, Depends(api_key_header)],
    bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_token)],
) -> Principal:
    """The caller, authenticated (401) and authorized for the route's role (403); a key limited to its own
    missions sees any other mission as unknown (404)."""
    access: AccessControl = request.app.state.access
    token = api_key or (bearer.credentials if bearer is not None else None)
    principal = access.authenticate(token, client_host=request.client.host if request.client else None,
                                    host_header=request.headers.get("host"))
    request.state.principal = principal  # the audit log records who, even when the role is refused
    principal.require(max((Role(s) for s in scopes.scopes), key=lambda r: r.rank, default=Role.viewer))
    mission_id = request.path_params.get("mission_id")
    if (mission_id is not None and principal.own_missions
            and not principal.may_see(request.app.state.missions.owner_of(mission_id))):
        raise NotFoundError(f"no mission {mission_id!r} (GET /missions lists them)", where="mission_id")
    return principal


T = TypeVar("T")
DISCONNECT_POLL_S = 0.25


class ClientGone(AgenticSwarmError):
    """The client hung up while its request was being worked on (logged and audited as 499)."""

    status_code = 499


async def until_disconnected(request: Request, work: Coroutine[Any, Any, T]) -> T:
    """Await ``work``, cancelling it when the client hangs up (a plan nobody waits for is told to stop)."""
    task = asyncio.ensure_future(work)
    try:
        while True:
            done, _ = await asyncio.wait({task}, timeout=DISCONNECT_POLL_S)
            if done:
                return task.result()
            if await request.is_disconnected():
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
                raise ClientGone("the client disconnected before the answer; the work was stopped",
                                 where="connection")
    finally:
        if not task.done():
            task.cancel()


ServiceDep = Annotated[MissionService, Depends(get_service)]
AccessDep = Annotated[AccessControl, Depends(get_access)]
SettingsDep = Annotated[Settings, Depends(get_settings_dep)]
Viewer = Annotated[Principal, Security(current_principal, scopes=[Role.viewer.value])]
Operator = Annotated[Principal, Security(current_principal, scopes=[Role.operator.value])]
Admin = Annotated[Principal, Security(current_principal, scopes=[Role.admin.value])]
MissionId = Annotated[str, Path(description="Mission id from POST /missions.", max_length=64,
                                examples=["m-3f2a9c1d04be"])]
