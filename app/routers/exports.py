"""``/missions/{id}/export``: QGroundControl plans and GeoJSON (filled in by the exports service)."""

from fastapi import APIRouter

router = APIRouter(prefix="/missions/{mission_id}/export", tags=["exports"])
