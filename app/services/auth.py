"""Who is calling: API keys, roles and what each role may do (issue 16).

A key's token is ``as_<id>_<secret>``. Keys made by ``agenticswarm keys create`` (or ``POST /admin/keys``)
are stored with a per-key salt and only ``sha256(salt + secret)``; keys configured in settings
(``AGENTICSWARM_API_KEYS``) carry the SHA-256 of the whole token. Every comparison is constant time
(:func:`hmac.compare_digest`). A principal is a key's *name*: several keys may share it, so a key is
rotated by making a new one under the same name and revoking the old.

Roles are ordered: ``viewer`` (read, stream) < ``operator`` (missions, events, execution, abort) <
``admin`` (keys, audit, settings). With no key configured at all, authentication is off: every caller
is the anonymous admin, and only loopback clients are served (the service refuses other bind addresses).
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import secrets
import time
from dataclasses import dataclass
from enum import StrEnum
from typing import ClassVar

from app.config import ConfiguredKey
from app.errors import AgenticSwarmError
from app.storage.security import AuditRecord, KeyRecord, SQLiteSecurityStore

TOKEN_PREFIX = "as_"
ANONYMOUS = "anonymous"


class Role(StrEnum):
    viewer = "viewer"
    operator = "operator"
    admin = "admin"

    @property
    def rank(self) -> int:
        return list(Role).index(self)


class AuthError(AgenticSwarmError):
    """No credentials, or credentials that match no active key."""

    status_code = 401
    headers: ClassVar[dict[str, str]] = {"WWW-Authenticate": 'Bearer realm="agenticswarm"'}


class ForbiddenError(AgenticSwarmError):
    """A valid key whose role does not allow this request."""

    status_code = 403


@dataclass(frozen=True)
class Principal:
    """The caller of one request."""

    name: str
    role: Role
    key_id: str | None = None
    own_missions: bool = False  # sees only missions it created
    anonymous: bool = False

    def require(self, role: Role) -> Principal:
        if self.role.rank < role.rank:
            raise ForbiddenError(f"this needs the {role.value} role; key {self.name!r} is {self.role.value}",
                                 where="authorization")
        return self

    def may_see(self, owner: str | None) -> bool:
        """Whether a mission created by ``owner`` is visible to this principal."""
        return not self.own_missions or owner == self.name

    @property
    def owner_filter(self) -> str | None:
        return self.name if self.own_missions else None


def sha256_hex(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def _hostname(host_header: str) -> str:
    """``127.0.0.1:8000`` -> ``127.0.0.1``; ``[::1]:8000`` -> ``::1``."""
    if host_header.startswith("["):
        return host_header[1:].split("]", 1)[0]
    return host_header.rsplit(":", 1)[0] if host_header.count(":") == 1 else host_header


def is_loopback(host: str | None) -> bool:
    if not host or host == "localhost":
        return host == "localhost"
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class AccessControl:
    """Authenticates tokens against the stored keys and the keys configured in settings; keeps the audit log."""

    def __init__(self, *, store: SQLiteSecurityStore, configured: list[ConfiguredKey]) -> None:
        self.store = store
        self.configured = list(configured)

    @property
    def enabled(self) -> bool:
        """Authentication is on once any key exists (configured, or active in the store)."""
        return bool(self.configured) or self.store.active_keys() > 0

    def authenticate(self, token: str | None, *, client_host: str | None, host_header: str | None = None
                     ) -> Principal:
        """The principal of ``token``; raises AuthError (401) when it is missing or matches no active key."""
        if not self.enabled:
            if not is_loopback(client_host):  # defence in depth: serve() already binds loopback only
                raise AuthError("authentication is off (no API key configured), so only loopback clients are "
                                "served: configure a key (agenticswarm keys create)", where="authorization")
            if host_header is not None and not is_loopback(_hostname(host_header)):
                # DNS rebinding: a page from evil.example resolving to 127.0.0.1 is "same origin" to the browser
                raise AuthError(f"authentication is off, so only requests addressed to a loopback host are served "
                                f"(Host {host_header[:60]!r}): use 127.0.0.1 or localhost, or configure a key",
                                where="host")
            return Principal(ANONYMOUS, Role.admin, anonymous=True)
        if not token:
            raise AuthError("send an API key: 'Authorization: Bearer <token>' or 'X-API-Key: <token>'",
                            where="authorization")
        principal = self._stored(token) or self._configured(token)
        if principal is None:
            raise AuthError("the API key is not valid (unknown, revoked or mistyped)", where="authorization")
        return principal

    def _stored(self, token: str) -> Principal | None:
        if not token.startswith(TOKEN_PREFIX) or token.count("_") < 2:
            return None
        key_id, secret = token[len(TOKEN_PREFIX):].split("_", 1)
        key = self.store.get_key(key_id) if key_id.isalnum() and len(key_id) <= 32 else None
        expected = key.hash if key is not None else "0" * 64
        salt = key.salt if key is not None else ""
        match = hmac.compare_digest(sha256_hex(salt + secret), expected)  # same work for unknown ids
        if key is None or not match or key.revoked_at is not None:
            return None
        return Principal(key.name, Role(key.role), key_id=key.id, own_missions=key.own_missions)

    def _configured(self, token: str) -> Principal | None:
        digest = sha256_hex(token)
        found = None
        for key in self.configured:  # no early exit: the time taken does not say which key matched
            if hmac.compare_digest(digest, key.sha256.lower()) and found is None:
                found = key
        if found is None:
            return None
        return Principal(found.name, Role(found.role), key_id=f"settings:{found.name}", own_missions=found.own_missions)

    # --- key management (admin) ------------------------------------------------------------

    def create(self, *, name: str, role: Role, own_missions: bool = False,
               created_by: str | None = None) -> tuple[KeyRecord, str]:
        """A new stored key and its token (the token is returned once and never stored)."""
        key_id, secret, salt = secrets.token_hex(6), secrets.token_urlsafe(32), secrets.token_hex(16)
        record = KeyRecord(id=key_id, name=name, role=Role(role).value, salt=salt, hash=sha256_hex(salt + secret),
                           own_missions=own_missions, created_at=time.time(), created_by=created_by)
        self.store.add_key(record)
        return record, f"{TOKEN_PREFIX}{key_id}_{secret}"

    def revoke(self, key_id: str) -> KeyRecord:
        return self.store.revoke_key(key_id)

    def list_keys(self) -> list[KeyRecord]:
        return self.store.keys()

    # --- audit log -------------------------------------------------------------------------

    def record(self, *, request_id: str, principal: Principal | None, client: str | None, method: str, path: str,
               mission_id: str | None, status: int, duration_ms: float) -> None:
        """One audit row: who (principal and key), when, from where, what and how it ended."""
        self.store.add_audit(AuditRecord(
            at=time.time(), request_id=request_id, principal=principal.name if principal is not None else None,
            key_id=principal.key_id if principal is not None else None, client=client, method=method,
            path=path[:300], mission_id=mission_id, status=status, duration_ms=duration_ms))

    def audit(self, *, limit: int, offset: int, mission_id: str | None = None,
              principal: str | None = None) -> list[AuditRecord]:
        return self.store.audit(limit=limit, offset=offset, mission_id=mission_id, principal=principal)


def make_configured_key(*, name: str, role: Role, own_missions: bool = False) -> tuple[ConfiguredKey, str]:
    """A token and its settings entry (``AGENTICSWARM_API_KEYS``) for keys kept outside the store."""
    token = f"{TOKEN_PREFIX}cfg_{secrets.token_urlsafe(32)}"
    return ConfiguredKey(name=name, role=Role(role).value, sha256=sha256_hex(token), own_missions=own_missions), token


def origin_allowed(origin: str | None, *, allowed: list[str], host: str | None) -> bool:
    """A browser's ``Origin`` is accepted when absent (not a browser), the service's own origin (its /docs
    page), or listed in CORS_ORIGINS (``*`` allows any)."""
    if origin is None:
        return True
    origin = origin.rstrip("/").lower()
    if "*" in allowed or origin in {o.rstrip("/").lower() for o in allowed}:
        return True
    return host is not None and origin in (f"http://{host.lower()}", f"https://{host.lower()}")


WS_SUBPROTOCOL = "agenticswarm"
WS_TOKEN_PREFIX = "bearer."


def stream_token(*, query: str | None, subprotocols: list[str], authorization: str | None,
                 api_key: str | None) -> str | None:
    """The token a WebSocket client sent at connect: ``?token=``, a ``bearer.<token>`` subprotocol (browsers,
    offered beside ``agenticswarm``), ``Authorization: Bearer`` or ``X-API-Key``."""
    if api_key:
        return api_key
    if authorization and authorization.lower().startswith("bearer "):
        return authorization[7:].strip()
    for offered in subprotocols:
        if offered.startswith(WS_TOKEN_PREFIX):
            return offered[len(WS_TOKEN_PREFIX):]
    return query or None
