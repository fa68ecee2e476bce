"""``/openapi.json``, ``/docs`` and ``/redoc``, served under the ``api_docs`` policy.

``viewer`` (the default): with API keys configured, the schema and both documentation pages need a key
of any role, like every other read (without keys the service serves loopback clients only, so they are
open to those). ``public``: open to anyone who reaches the service (the schema holds no secret, but it
maps the whole attack surface: routes, roles, bounds). ``off``: not served at all (404).
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.security import HTTPAuthorizationCredentials, SecurityScopes

from app.errors import NotFoundError
from app.routers.deps import api_key_header, bearer_token, current_principal
from app.services.auth import Role

router = APIRouter(include_in_schema=False)


async def docs_allowed(
    request: Request,
    api_key: Annotated[str | None, Depends(api_key_header)],
    bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_token)],
) -> None:
    """404 when the docs are off, a viewer key when they are behind authentication."""
    policy = request.app.state.settings.api_docs
    if policy == "off":
        raise NotFoundError("the API documentation is not served here (AGENTICSWARM_API_DOCS=off)", where="path")
    if policy == "viewer":
        await current_principal(request, SecurityScopes([Role.viewer.value]), api_key, bearer)


DocsAllowed = Annotated[None, Depends(docs_allowed)]


@router.get("/openapi.json")
async def openapi_schema(request: Request, _: DocsAllowed) -> JSONResponse:
    schema: dict[str, Any] = request.app.openapi()
    return JSONResponse(schema)


@router.get("/docs")
async def swagger_ui(request: Request, _: DocsAllowed) -> HTMLResponse:
    return get_swagger_ui_html(openapi_url="/openapi.json", title=f"{request.app.title} - API")


@router.get("/redoc")
async def redoc(request: Request, _: DocsAllowed) -> HTMLResponse:
    return get_redoc_html(openapi_url="/openapi.json", title=f"{request.app.title} - API")
