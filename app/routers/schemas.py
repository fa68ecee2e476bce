"""API-tier schemas (``MissionCreate`` / ``MissionRead`` ...): what the HTTP surface accepts and returns.

Domain models (Fleet, TaskSpec, SemanticMap, Plan, Task) are reused as fields where they *are*
the contract (DESIGN.md "Outputs users see"); conversion to service inputs happens here, at
the boundary (:meth:`MissionCreate.to_new_mission`).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from app.config import VehicleConnection
from app.domain.events import Event
from app.domain.fleet import Fleet
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.plan import Plan
from app.domain.scenario import GeoReference
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.execution.report import ExecutionReport
from app.services.missions import EventRecord, MissionRecord, MissionStatus, MissionSummary, NewMission

# --- requests ---------------------------------------------------------------------------------


class SceneCreate(BaseModel):
    """Scene and mission parameters; the multipart ``scene`` field carries this as JSON."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field("mission", min_length=1, max_length=128)
    meters_per_pixel: float | None = Field(None, gt=0, le=100, description="Ground resolution [m/px].")
    georef: GeoReference | None = Field(None, description="Geodetic pose of the image origin (for exports, MAVSDK).")
    scene_profile: str | None = Field(None, max_length=400, description="Scene type hint for perception.")
    tasks: list[TaskSpec] | None = Field(None, description="Structured mission; skips the interpreter.")
    avoid: list[str] = Field(default_factory=list, description="Classes flown around as no-fly zones.")
    return_home: bool = True
    image_size: tuple[int, int] | None = Field(None, description="[width, height] px when no image is sent.")
    semantic_map: SemanticMap | None = Field(None, description="Ready semantic map; skips perception.")
    events: list[Event] = Field(default_factory=list, description="Scheduled events (mission time t) for execution.")

    def to_new_mission(self, *, fleet: Fleet, instruction: str | None, image: bytes | None) -> NewMission:
        spec = MissionSpec(tasks=self.tasks, avoid=self.avoid, return_home=self.return_home) if self.tasks else None
        return NewMission(
            fleet=fleet, name=self.name, meters_per_pixel=self.meters_per_pixel, georef=self.georef,
            instruction=instruction, spec=spec, avoid=self.avoid, return_home=self.return_home,
            semantic_map=self.semantic_map, image=image, image_size=self.image_size,
            scene_profile=self.scene_profile, events=list(self.events),
        )


class MissionCreate(SceneCreate):
    """JSON body of ``POST /missions``: a fleet, a mission (instruction or tasks) and a scene
    (``semantic_map`` and/or ``image_base64``)."""

    instruction: str | None = Field(None, max_length=4000, description="The mission in plain language.")
    fleet: Fleet
    image_base64: str | None = Field(None, description="PNG or JPEG, base64 (standard alphabet).")


class ExecutionCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    backend: Literal["emulator", "mavsdk"] = "emulator"
    speedup: float | None = Field(
        None, ge=0, le=10_000, description="Mission seconds per wall second. Emulator: 0 = as fast as possible, "
        "default 20. MAVSDK: the vehicles' own time scale (SITL speed-up), default 1.")
    vehicles: dict[str, VehicleConnection] | None = Field(
        None, description="MAVSDK only: per UAV id, its connection URL and system id (else the service's settings).")


# --- responses --------------------------------------------------------------------------------


class MissionSummaryRead(BaseModel):
    id: str
    name: str
    status: MissionStatus
    status_detail: str = ""
    created_at: float = Field(description="Unix time [s].")
    updated_at: float

    @classmethod
    def of(cls, item: MissionSummary | MissionRecord) -> MissionSummaryRead:
        return cls(id=item.id, name=item.name, status=item.status, status_detail=item.status_detail,
                   created_at=item.created_at, updated_at=item.updated_at)


class MissionGraph(BaseModel):
    nodes: list[dict[str, Any]]
    edges: list[dict[str, Any]]


class MissionRead(MissionSummaryRead):
    """The planned mission (DESIGN.md "Outputs users see") with its lifecycle status and live state."""

    meters_per_pixel: float
    image_size: tuple[int, int] = Field(description="[width, height] px.")
    georef: GeoReference | None = None
    instruction: str | None = None
    semantic_map: SemanticMap
    fleet: Fleet
    mission: MissionSpec
    tasks: list[Task]
    graph: MissionGraph
    plan: Plan
    occupancy: dict[str, Any]
    grounding: dict[str, Any]
    validation: dict[str, Any]
    timings: dict[str, float]
    execution: dict[str, Any] | None = Field(None, description="Backend, speedup and the execution state S_t.")
    links: dict[str, str]

    @classmethod
    def of_record(cls, record: MissionRecord, live: dict[str, Any] | None) -> MissionRead:
        planned, inputs = record.planned, record.inputs
        base = f"/missions/{record.id}"
        execution = None
        if record.execution is not None:
            execution = {k: v for k, v in record.execution.items() if k != "snapshot"}
            execution["live"] = live
        rows, cols = inputs["shape"]
        return cls(
            **MissionSummaryRead.of(record).model_dump(), meters_per_pixel=inputs["meters_per_pixel"],
            image_size=(cols, rows), georef=inputs.get("georef"), instruction=inputs.get("instruction"),
            semantic_map=planned["semantic_map"], fleet=planned["fleet"], mission=planned["mission"], tasks=planned["tasks"],
            graph=planned["graph"], plan=planned["plan"], occupancy=planned["occupancy"],
            grounding=planned["grounding"], validation=planned["validation"], timings=planned["timings"],
            execution=execution,
            links={"self": base, "execution": f"{base}/execution", "events": f"{base}/events",
                   "report": f"{base}/report", "stream": f"{base}/stream", "overlay": f"{base}/overlay.png",
                   "occupancy": f"{base}/occupancy.png", "geojson": f"{base}/export/geojson",
                   "qgc": f"{base}/export/qgc/{{uav}}"},
        )


class EventRead(BaseModel):
    """One applied runtime event and the replanning outcome (``installed``: a validated residual plan is flying)."""

    mission_id: str
    seq: int
    client_id: str | None = None
    duplicate: bool = Field(False, description="True when this client_id was already applied: nothing changed.")
    event: dict[str, Any]
    outcome: dict[str, Any]

    @classmethod
    def of(cls, record: EventRecord, duplicate: bool = False) -> EventRead:
        return cls(mission_id=record.mission_id, seq=record.seq, client_id=record.client_id, duplicate=duplicate,
                   event=record.event, outcome=record.outcome)


class ReportRead(ExecutionReport):
    status: MissionStatus
    final: bool = Field(description="False while the mission is still executing (figures so far).")


class ErrorRead(BaseModel):
    detail: str = Field(description="What is wrong and what to do about it.")
    where: str | None = Field(None, description="The offending input, e.g. fleet.uavs.1.battery.")
    error: str = Field(description="Error family, e.g. InputError, NotFoundError, ConflictError.")


class Health(BaseModel):
    status: Literal["ok", "degraded"]
    version: str
    store: bool
    missions_executing: int
    perception: str
    interpreter: str


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorRead, "description": text}
    for code, text in ((404, "Unknown mission id"), (409, "Illegal in the mission's current state"),
                       (413, "Request body over the upload limit"), (422, "Invalid input (message names the field)"))
}
