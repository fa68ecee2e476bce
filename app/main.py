"""The FastAPI app factory: settings, lifespan (store, backends, mission service, access control), routers,
the one error handler that maps app.errors families to HTTP, request-size limit, browser safety and the
audit trail (:mod:`app.routers.middleware`), CORS, JSON logs; and ``serve`` (secure by default: without an
API key it binds loopback only)."""

from __future__ import annotations

import json
import logging
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.openapi.utils import get_openapi
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.config import Settings, get_settings
from app.errors import AgenticSwarmError, InputError
from app.routers import admin, docs, execution, exports, health, missions, stream
from app.routers.middleware import AuditTrail, BrowserGuard
from app.routers.schemas import MissionCreate
from app.services.auth import AccessControl, is_loopback
from app.services.backends import build_backends
from app.services.missions import MissionService
from app.storage.files import MissionFiles
from app.storage.security import open_security_store
from app.storage.sqlite import open_repository

log = logging.getLogger("agenticswarm.http")


class PayloadTooLarge(InputError):
    status_code = 413


# --- logging ---------------------------------------------------------------------------------

_STANDARD = set(logging.makeLogRecord({}).__dict__) | {"message", "asctime", "color_message"}


class JsonFormatter(logging.Formatter):
    """One JSON object per line: time, level, logger, message and any ``extra=`` fields."""

    def format(self, record: logging.LogRecord) -> str:
        entry: dict[str, Any] = {"ts": round(record.created, 3), "level": record.levelname, "logger": record.name,
                                 "msg": record.getMessage()}
        entry.update({k: v for k, v in record.__dict__.items() if k not in _STANDARD})
        if record.exc_info:
            entry["exc"] = self.formatException(record.exc_info)
        return json.dumps(entry, default=str)


def configure_logging(settings: Settings) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if settings.log_json else logging.Formatter(
        "%(asctime)s %(levelname)s %(name)s %(message)s"))
    root = logging.getLogger("agenticswarm")
    root.handlers[:] = [handler]
    root.setLevel(settings.log_level.upper())
    root.propagate = False


# --- request size ----------------------------------------------------------------------------


class BodyLimit:
    """Refuse request bodies over ``limit`` bytes: by Content-Length up front, else while streaming."""

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers") or ()).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.limit:
            await _too_large(self.limit)(scope, receive, send)
            return
        seen = 0

        async def counted() -> Message:
            nonlocal seen
            message = await receive()
            seen += len(message.get("body", b""))
            if seen > self.limit:
                raise PayloadTooLarge(_too_large_text(self.limit), where="body")
            return message

        await self.app(scope, counted, send)


def _too_large_text(limit: int) -> str:
    return (f"request body over the upload limit of {limit} bytes: send a smaller image "
            "(or raise AGENTICSWARM_MAX_UPLOAD_BYTES)")


def _too_large(limit: int) -> JSONResponse:
    return JSONResponse({"detail": _too_large_text(limit), "where": "body", "error": "PayloadTooLarge"}, 413)


# --- errors ----------------------------------------------------------------------------------


def _error(status: int, detail: str, *, where: str | None, family: str,
           headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"detail": detail, "where": where, "error": family}, status_code=status, headers=headers)


async def domain_error(request: Request, exc: AgenticSwarmError) -> JSONResponse:
    if exc.status_code >= 500:
        log.error("request failed", extra={"path": request.url.path, "error": str(exc)})
    return _error(exc.status_code, exc.message, where=exc.where, family=type(exc).__name__,
                  headers=getattr(exc, "headers", None))


async def validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    parts = []
    for item in exc.errors():
        loc = ".".join(str(p) for p in item.get("loc", ()) if p not in ("body",)) or "body"
        parts.append(f"{loc}: {item.get('msg', 'invalid')}")
    first = exc.errors()[0].get("loc", ()) if exc.errors() else ()
    where = ".".join(str(p) for p in first if p != "body") or "body"
    return _error(422, "; ".join(parts), where=where, family="InputError")


async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    return _error(exc.status_code, str(exc.detail), where=None, family="HTTPError")


async def unexpected_error(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error", extra={"path": request.url.path})
    return _error(500, "internal error (logged); please report it with the request that caused it",
                  where=None, family="InternalError")


# --- app -------------------------------------------------------------------------------------


def create_app(settings: Settings | None = None) -> FastAPI:
    """A new app; its lifespan opens the store in ``settings.data_dir`` and builds the backends."""
    settings = settings or get_settings()
    configure_logging(settings)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        store = open_repository(settings.data_dir)
        security = open_security_store(settings.data_dir, audit_max_rows=settings.audit_max_rows)
        access = AccessControl(store=security, configured=settings.api_keys)
        service = MissionService(store=store, files=MissionFiles(settings.data_dir), settings=settings,
                                 backends=build_backends(settings))
        interrupted = service.recover_after_restart()
        await service.start()  # planning worker processes start in the background
        app.state.missions, app.state.settings, app.state.access = service, settings, access
        if not access.enabled:
            log.warning("no API key configured: authentication is OFF and only loopback clients are served; "
                        "make one with `agenticswarm keys create --role admin --name NAME`")
        if settings.resume_interrupted:
            interrupted = await service.resume_interrupted()
        log.info("service started", extra={"data_dir": str(settings.data_dir), "interrupted": interrupted})
        try:
            yield
        finally:
            await service.shutdown(grace_s=settings.shutdown_grace_s)
            store.close()
            security.close()
            log.info("service stopped")

    app = FastAPI(
        title="AgenticSwarm", version="0.1.0", lifespan=lifespan,
        docs_url=None, redoc_url=None, openapi_url=None,  # served by app.routers.docs under the api_docs policy
        description="Plans and flies missions for heterogeneous UAV teams: post a scene, a mission and a fleet; "
        "fly it on the emulator; inject events; stream telemetry; export QGroundControl plans and GeoJSON.",
    )
    app.state.settings = settings
    app.add_exception_handler(AgenticSwarmError, domain_error)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(StarletteHTTPException, http_error)
    app.add_exception_handler(Exception, unexpected_error)
    app.add_middleware(BodyLimit, limit=settings.max_upload_bytes)
    app.add_middleware(BrowserGuard, allowed_origins=settings.cors_origins)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins, allow_methods=["*"],
                           allow_headers=["*"], expose_headers=["Retry-After", "X-Request-ID"])
    app.add_middleware(AuditTrail)
    for module in (health, missions, execution, stream, exports, admin, docs):
        app.include_router(module.router)

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = get_openapi(title=app.title, version=app.version, description=app.description,
                                 routes=app.routes)
            components = schema.setdefault("components", {}).setdefault("schemas", {})
            body = MissionCreate.model_json_schema(ref_template="#/components/schemas/{model}")
            for name, definition in body.pop("$defs", {}).items():
                components.setdefault(name, definition)
            components["MissionCreate"] = body
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
    return app


def auth_configured(settings: Settings) -> bool:
    """Whether any API key exists (configured in settings or stored in the data directory)."""
    if settings.api_keys:
        return True
    store = open_security_store(settings.data_dir)
    try:
        return store.active_keys() > 0
    finally:
        store.close()


def serve(host: str | None = None, port: int | None = None) -> int:
    """``agenticswarm serve``: uvicorn on the settings' host and port (flags override them). Without an API
    key it binds loopback only and refuses any other address."""
    import uvicorn

    settings = get_settings()
    host = host or settings.host
    if not is_loopback(host) and not auth_configured(settings):
        print(f"agenticswarm serve: refusing to listen on {host} without an API key: run `agenticswarm keys create "
              "--role admin --name NAME` (or set AGENTICSWARM_API_KEYS), or bind 127.0.0.1", file=sys.stderr)
        return 2
    # uvicorn's own lines go through the same JSON formatter; requests are logged by AuditTrail (app.routers.middleware).
    log_config = {"version": 1, "disable_existing_loggers": False,
                  "formatters": {"json": {"()": JsonFormatter} if settings.log_json else {"format": "%(message)s"}},
                  "handlers": {"default": {"class": "logging.StreamHandler", "formatter": "json",
                                           "stream": "ext://sys.stderr"}},
                  "loggers": {"uvicorn": {"handlers": ["default"], "level": settings.log_level.upper()},
                              "uvicorn.error": {"level": settings.log_level.upper()}}}
    # SIGTERM: open requests get shutdown_grace_s, then are cancelled; WebSocket clients that answer no
    # ping (they stopped reading) are closed; a client message larger than 64 KiB closes its stream.
    uvicorn.run(create_app(settings), host=host, port=port or settings.port,
                log_level=settings.log_level.lower(), access_log=False, log_config=log_config,
                timeout_graceful_shutdown=max(1, round(settings.shutdown_grace_s)),
                ws_ping_interval=settings.stream_ping_interval_s, ws_ping_timeout=settings.stream_ping_timeout_s,
                ws_max_size=65_536)
    return 0


def main_serve(args: Any) -> int:
    """CLI handler of ``agenticswarm serve``."""
    return serve(args.host, args.port)


__all__ = ["create_app", "main_serve", "serve"]
