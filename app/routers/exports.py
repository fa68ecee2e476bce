"""``/missions/{id}/export``: a UAV's route as a QGroundControl ``.plan``, the whole plan as GeoJSON."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Path, Query
from fastapi.responses import JSONResponse

from app.routers.deps import MissionId, ServiceDep
from app.routers.schemas import ERROR_RESPONSES

router = APIRouter(prefix="/missions/{mission_id}/export", tags=["exports"], responses=ERROR_RESPONSES)
UavId = Annotated[str, Path(max_length=64, description="UAV id of a route in the plan.", examples=["Cam_1"])]


@router.get("/qgc/{uav}", summary="One UAV's route as a QGroundControl .plan file",
            responses={200: {"content": {"application/json": {}}, "description": "QGroundControl plan"}})
async def export_qgc(
    mission_id: MissionId, uav: UavId, service: ServiceDep,
    firmware: Annotated[Literal["px4", "ardupilot"] | None, Query(
        description="Autopilot flavour (QGC firmwareType 12 / 3); default: the fleet entry's firmware.")] = None,
) -> JSONResponse:
    plan = service.export(mission_id, "qgc", uav=uav, firmware=firmware)
    return JSONResponse(plan, headers={"content-disposition": f'attachment; filename="{mission_id}-{uav}.plan"'})


@router.get("/geojson", summary="Routes, targets, deferred tasks and no-fly zones as GeoJSON",
            responses={200: {"content": {"application/geo+json": {}}, "description": "FeatureCollection"}})
async def export_geojson(mission_id: MissionId, service: ServiceDep) -> JSONResponse:
    return JSONResponse(service.export(mission_id, "geojson"), media_type="application/geo+json")
