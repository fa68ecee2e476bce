"""``/missions``: create (multipart or JSON), list, read, pictures, abort."""

from __future__ import annotations

import asyncio
import base64
import binascii
import json
from typing import Any

from fastapi import APIRouter, Query, Request, Response
from pydantic import BaseModel, ValidationError
from starlette.datastructures import UploadFile

from app.config import Settings
from app.domain.fleet import Fleet
from app.errors import InputError, format_validation_error
from app.routers.deps import MissionId, Operator, ServiceDep, SettingsDep, Viewer, until_disconnected
from app.routers.examples import MISSION_CREATE_EXAMPLES, MULTIPART_SCHEMA
from app.routers.schemas import ERROR_RESPONSES, MissionCreate, MissionRead, MissionSummaryRead, SceneCreate
from app.services.mission_inputs import check_document
from app.services.missions import MissionStatus, NewMission

router = APIRouter(prefix="/missions", tags=["missions"], responses=ERROR_RESPONSES)


def _validate_sync(model: type[BaseModel], raw: str | bytes, field: str, settings: Settings) -> Any:
    try:
        document = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{'' if field == 'body' else field + ': '}invalid JSON ({exc})", where=field) from None
    check_document(document if field != "fleet" else {"fleet": document}, settings=settings,
                   where="body" if field == "fleet" else field)
    try:
        return model.model_validate(document)
    except ValidationError as exc:
        raise InputError(format_validation_error(exc, prefix=field if field != "body" else ""),
                         where=field) from None


async def _validate(model: type[BaseModel], raw: str | bytes, field: str, settings: Settings) -> Any:
    """Parse and validate off the event loop (a large body takes a while), count limits before validation."""
    return await asyncio.to_thread(_validate_sync, model, raw, field, settings)


async def _text(value: str | UploadFile | None, field: str) -> str | None:
    """A form field as text, whether sent as a value (-F f=...) or as a file part (-F f=@file.json)."""
    if value is None or isinstance(value, str):
        return value
    try:
        return (await value.read()).decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"'{field}' is not UTF-8 text", where=field) from None


async def _parse_create(request: Request, settings: Settings) -> NewMission:
    """multipart (image + instruction + fleet JSON + optional scene JSON) or a JSON MissionCreate."""
    content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if content_type == "application/json":
        body = await _validate(MissionCreate, await request.body(), "body", settings)
        image = None
        if body.image_base64 is not None:
            try:
                image = base64.b64decode(body.image_base64, validate=True)
            except (binascii.Error, ValueError):
                raise InputError("image_base64 is not valid base64 (standard alphabet, padded)",
                                 where="image_base64") from None
        return body.to_new_mission(fleet=body.fleet, instruction=body.instruction, image=image)
    if content_type == "multipart/form-data":
        form = await request.form(max_files=4, max_fields=8, max_part_size=settings.max_upload_bytes)
        unknown = sorted(set(form.keys()) - {"image", "instruction", "fleet", "scene"})
        if unknown:
            raise InputError(f"unknown form fields {unknown}: send image, instruction, fleet and optional scene",
                             where="form")
        upload = form.get("image")
        if upload is not None and not isinstance(upload, UploadFile):
            raise InputError("'image' must be a file part (curl -F image=@scene.png)", where="image")
        fleet_text = await _text(form.get("fleet"), "fleet")
        if fleet_text is None:
            raise InputError("the 'fleet' form field (JSON text or a JSON file part) is required", where="fleet")
        scene_text = await _text(form.get("scene"), "scene")
        instruction = await _text(form.get("instruction"), "instruction")
        fleet = await _validate(Fleet, fleet_text, "fleet", settings)
        scene = await _validate(SceneCreate, scene_text, "scene", settings) if scene_text is not None else SceneCreate()
        image = await upload.read() if upload is not None else None
        return scene.to_new_mission(fleet=fleet, instruction=instruction, image=image or None)
    raise InputError(f"unsupported content type {content_type or 'none'!r}: send multipart/form-data or "
                     "application/json", where="content-type")


@router.post(
    "", status_code=201, response_model=MissionRead, summary="Plan a new mission",
    description="Multipart (`image` file, `instruction`, `fleet` JSON, optional `scene` JSON) or a JSON body with "
    "`image_base64` or a ready `semantic_map`. Returns the planned mission; nothing is stored if it cannot be planned.",
    openapi_extra={"requestBody": {"required": True, "content": {
        "application/json": {"schema": {"$ref": "#/components/schemas/MissionCreate"},
                             "examples": MISSION_CREATE_EXAMPLES},
        "multipart/form-data": {"schema": MULTIPART_SCHEMA}}}},
)
async def create_mission(request: Request, service: ServiceDep, settings: SettingsDep,
                         principal: Operator) -> MissionRead:
    new = await _parse_create(request, settings)
    record = await until_disconnected(request, service.create(new, owner=None if principal.anonymous
                                                              else principal.name))
    return MissionRead.of_record(record, None)


@router.get("", response_model=list[MissionSummaryRead], summary="List missions, newest first")
async def list_missions(
    service: ServiceDep, principal: Viewer,
    limit: int = Query(100, ge=1, le=1000),
    offset: int = Query(0, ge=0, le=1_000_000),
    status: MissionStatus | None = None,
) -> list[MissionSummaryRead]:
    return [MissionSummaryRead.of(s) for s in service.list(limit=limit, offset=offset, status=status,
                                                           owner=principal.owner_filter)]


@router.get("/{mission_id}", response_model=MissionRead, summary="Semantic map, tasks, graph, plan and status")
async def read_mission(mission_id: MissionId, service: ServiceDep, _: Viewer) -> MissionRead:
    record = service.get(mission_id)
    return MissionRead.of_record(record, service.live(mission_id))


PNG = {200: {"content": {"image/png": {}}, "description": "PNG image"}}


@router.get("/{mission_id}/occupancy.png", response_class=Response, responses=PNG,
            summary="Inflated planning grid: 0 free, 128 uncertain, 255 occupied or no-fly")
async def occupancy_image(mission_id: MissionId, service: ServiceDep, _: Viewer) -> Response:
    return Response(await service.image(mission_id, "occupancy"), media_type="image/png")


@router.get("/{mission_id}/overlay.png", response_class=Response, responses=PNG,
            summary="The scene with objects, targets and the current routes")
async def overlay_image(request: Request, mission_id: MissionId, service: ServiceDep, _: Viewer) -> Response:
    # a render nobody waits for is stopped (in process mode its worker is killed and replaced)
    return Response(await until_disconnected(request, service.image(mission_id, "overlay")), media_type="image/png")


@router.post("/{mission_id}/abort", response_model=MissionSummaryRead, summary="Abort (planned, executing, interrupted)")
async def abort_mission(mission_id: MissionId, service: ServiceDep, _: Operator) -> MissionSummaryRead:
    return MissionSummaryRead.of(await service.abort(mission_id))
