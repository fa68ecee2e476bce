"""``GET /healthz``: the store answers and the service is up (used by the Docker HEALTHCHECK)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter, Response

from app.routers.deps import ServiceDep
from app.routers.schemas import Health

router = APIRouter(tags=["health"])


def _version() -> str:
    try:
        return version("agenticswarm")
    except PackageNotFoundError:
        return "unknown"


@router.get("/healthz", response_model=Health, summary="Liveness and readiness")
async def healthz(service: ServiceDep, response: Response) -> Health:
    health = Health(**service.health(), version=_version())
    if health.status != "ok":
        response.status_code = 503
    return health
