"""``/missions/{id}/execution``, ``/events`` and ``/report``: fly a mission, change it while it flies, read the figures."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Request

from app.domain.events import Event
from app.routers.deps import MissionId, Operator, ServiceDep, Viewer, until_disconnected
from app.routers.examples import EVENT_EXAMPLES
from app.routers.schemas import ERROR_RESPONSES, EventRead, ExecutionCreate, MissionSummaryRead, ReportRead

router = APIRouter(prefix="/missions/{mission_id}", tags=["execution"], responses=ERROR_RESPONSES)


@router.post("/execution", status_code=202, response_model=MissionSummaryRead,
             summary="Start flying a planned mission (planned -> executing)")
async def start_execution(
    request: Request, mission_id: MissionId, service: ServiceDep, _: Operator,
    body: ExecutionCreate = Body(default_factory=ExecutionCreate, openapi_examples={
        "demo": {"summary": "emulator, 20x real time", "value": {"backend": "emulator", "speedup": 20}},
        "fast": {"summary": "as fast as possible", "value": {"backend": "emulator", "speedup": 0}},
        "px4_sitl": {"summary": "MAVSDK: two PX4 SITL instances at real time", "value": {
            "backend": "mavsdk", "speedup": 1, "vehicles": {
                "BigDrone_1": {"url": "udpin://0.0.0.0:14540", "system_id": 1, "autopilot": "px4"},
                "SmallDrone_1": {"url": "udpin://0.0.0.0:14541", "system_id": 2, "autopilot": "px4"}}}}}),
) -> MissionSummaryRead:
    # Cancelled with its client only while the context is rebuilt (every await comes before the mission's status
    # changes), so a start either happens whole or not at all.
    return MissionSummaryRead.of(await until_disconnected(request, service.start_execution(
        mission_id, backend=body.backend, speedup=body.speedup, vehicles=body.vehicles, clock=body.clock)))


@router.post("/events", response_model=EventRead, summary="Apply one runtime event now and replan",
             description="Validated against the running mission first (a rejected event changes nothing). With a "
             "`client_id` the event is applied at most once: a repeat returns the stored outcome with "
             "`duplicate: true`.")
async def post_event(mission_id: MissionId, service: ServiceDep, principal: Operator,
                     event: Annotated[Event, Body(openapi_examples=EVENT_EXAMPLES)]) -> EventRead:
    # Not cancelled when the client hangs up: an event changes a flying mission and is applied whole or not at
    # all (its replan is bounded by replan_time_limit_s); a client that lost the answer resends the same
    # client_id and gets the stored outcome.
    record, duplicate = await service.post_event(mission_id, event,
                                                 principal=None if principal.anonymous else principal.name)
    return EventRead.of(record, duplicate)


@router.get("/events", response_model=list[EventRead], summary="Events applied over HTTP, in order, with who posted each")
async def list_events(mission_id: MissionId, service: ServiceDep, _: Viewer) -> list[EventRead]:
    return [EventRead.of(e) for e in service.events(mission_id)]


@router.get("/report", response_model=ReportRead, summary="Run figures (paper Table III)")
async def read_report(mission_id: MissionId, service: ServiceDep, _: Viewer) -> ReportRead:
    return ReportRead.model_validate(await service.report(mission_id))
