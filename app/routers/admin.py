"""``/admin``: API keys (make, list, revoke), the audit log and the effective settings. Admin role only."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path, Query

from app.routers.deps import AccessDep, Admin, SettingsDep
from app.routers.schemas import ERROR_RESPONSES, AuditRead, KeyCreate, KeyCreated, KeyRead
from app.services.auth import Role

router = APIRouter(prefix="/admin", tags=["admin"], responses=ERROR_RESPONSES)
KeyId = Annotated[str, Path(max_length=32, pattern=r"^[0-9a-f]+$", description="Key id from GET /admin/keys.")]


@router.get("/keys", response_model=list[KeyRead], summary="Stored API keys (never their secrets)")
async def list_keys(access: AccessDep, _: Admin) -> list[KeyRead]:
    return [KeyRead.of(k) for k in access.list_keys()]


@router.post("/keys", status_code=201, response_model=KeyCreated, summary="Make an API key (its token is shown once)")
async def create_key(body: KeyCreate, access: AccessDep, principal: Admin) -> KeyCreated:
    key, token = access.create(name=body.name, role=Role(body.role), own_missions=body.own_missions,
                               created_by=principal.name)
    return KeyCreated(**KeyRead.of(key).model_dump(), token=token)


@router.delete("/keys/{key_id}", response_model=KeyRead, summary="Revoke an API key (at once, for good)")
async def revoke_key(key_id: KeyId, access: AccessDep, _: Admin) -> KeyRead:
    return KeyRead.of(access.revoke(key_id))


@router.get("/audit", response_model=list[AuditRead], summary="State-changing requests, newest first")
async def read_audit(
    access: AccessDep, _: Admin,
    limit: int = Query(100, ge=1, le=1000), offset: int = Query(0, ge=0, le=10_000_000),
    mission_id: str | None = Query(None, max_length=64), principal: str | None = Query(None, max_length=64),
) -> list[AuditRead]:
    return [AuditRead.of(e) for e in access.audit(limit=limit, offset=offset, mission_id=mission_id,
                                                  principal=principal)]


@router.get("/settings", summary="Effective settings (secrets redacted)")
async def read_settings(settings: SettingsDep, _: Admin) -> dict[str, Any]:
    values = settings.model_dump(mode="json")
    values["api_keys"] = [{"name": k.name, "role": k.role, "own_missions": k.own_missions} for k in settings.api_keys]
    if values.get("llm_api_key"):
        values["llm_api_key"] = "**********"
    return values
