"""Pure ASGI middleware of the HTTP surface (issue 16): browser safety (content types, ``Origin``) before any
state-changing route, and the audit trail (request ids, one log line per request, one audit row per
state-changing request)."""

from __future__ import annotations

import logging
import re
import time
import uuid

from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.services.auth import Principal, origin_allowed

log = logging.getLogger("agenticswarm.http")

STATE_CHANGING = frozenset({"POST", "PUT", "PATCH", "DELETE"})
BODY_TYPES = frozenset({"application/json", "multipart/form-data"})
_REQUEST_ID = re.compile(r"^[A-Za-z0-9._\-]{1,64}$")
_MISSION_PATH = re.compile(r"^/missions/([^/]{1,64})")


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers") or ():
        if key == name:
            return value.decode("latin-1")
    return None


class BrowserGuard:
    """What a web page can make a browser send without a CORS preflight ("simple" requests: text/plain or
    form bodies, or no body) never reaches a state-changing route: POST/PUT/PATCH need application/json
    or multipart/form-data (else 415), and a browser ``Origin`` other than the service's own or one of
    CORS_ORIGINS is a 403."""

    def __init__(self, app: ASGIApp, allowed_origins: list[str]) -> None:
        self.app, self.allowed = app, allowed_origins

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] not in STATE_CHANGING:
            await self.app(scope, receive, send)
            return
        origin = _header(scope, b"origin")
        if not origin_allowed(origin, allowed=self.allowed, host=_header(scope, b"host")):
            await _refusal(403, f"origin {origin!r} may not change anything here (AGENTICSWARM_CORS_ORIGINS)",
                           where="origin", family="ForbiddenError")(scope, receive, send)
            return
        content_type = (_header(scope, b"content-type") or "").split(";")[0].strip().lower()
        if scope["method"] != "DELETE" and content_type not in BODY_TYPES:
            await _refusal(415, f"content type {content_type or 'none'!r} is not accepted: send "
                           "'Content-Type: application/json' (or multipart/form-data to POST /missions), "
                           "even with an empty body", where="content-type", family="InputError")(scope, receive, send)
            return
        await self.app(scope, receive, send)


class AuditTrail:
    """Gives every HTTP request an id (``X-Request-ID``, the client's if it is sane), logs one structured line
    per request (who, from where, what, status, duration) and stores every state-changing one in the
    audit log, whatever its outcome (401s and 429s included)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        offered = _header(scope, b"x-request-id")
        request_id = offered if offered and _REQUEST_ID.match(offered) else uuid.uuid4().hex
        scope.setdefault("state", {})["request_id"] = request_id
        t0, status = time.perf_counter(), 500

        async def tap(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                message = {**message, "headers": [*message.get("headers", []),
                                                  (b"x-request-id", request_id.encode())]}
            await send(message)

        try:
            await self.app(scope, receive, tap)
        finally:
            self._record(scope, request_id, status, round(1000 * (time.perf_counter() - t0), 1))

    @staticmethod
    def _record(scope: Scope, request_id: str, status: int, duration_ms: float) -> None:
        principal: Principal | None = scope.get("state", {}).get("principal")
        client = scope.get("client")
        client_host = f"{client[0]}:{client[1]}" if client else None
        who = principal.name if principal is not None else None
        log.info("request", extra={"method": scope["method"], "path": scope["path"], "status": status,
                                   "duration_ms": duration_ms, "request_id": request_id, "principal": who,
                                   "client": client_host})
        if scope["method"] not in STATE_CHANGING:
            return
        match = _MISSION_PATH.match(scope["path"])
        try:
            scope["app"].state.access.record(
                request_id=request_id, principal=principal, client=client_host, method=scope["method"],
                path=scope["path"], mission_id=match.group(1) if match else None, status=status,
                duration_ms=duration_ms)
        except Exception:
            log.exception("audit write failed", extra={"request_id": request_id})


def _refusal(status: int, detail: str, *, where: str, family: str) -> JSONResponse:
    return JSONResponse({"detail": detail, "where": where, "error": family}, status_code=status)
