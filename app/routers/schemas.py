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

    instruction: str | None = Field(None, description="The mission in plain language "
                                    "(at most AGENTICSWARM_MAX_INSTRUCTION_CHARS characters).")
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
    clock: Literal["wall", "vehicles"] = Field(
        "wall", description="MAVSDK only: where mission time comes from. wall = the service's clock x speedup; "
        "vehicles = the vehicles' own time since boot (GPS_RAW_INT), for vehicles started together whose time "
        "may lag or stand still (a simulator, SITL under load).")


# --- responses --------------------------------------------------------------------------------


class MissionSummaryRead(BaseModel):
    id: str
    name: str
    status: MissionStatus
    status_detail: str = ""
    created_at: float = Field(description="Unix time [s].")
    updated_at: float
    owner: str | None = Field(None, description="The principal (API key name) that created it.")

    @classmethod
    def of(cls, item: MissionSummary | MissionRecord) -> MissionSummaryRead:
        return cls(id=item.id, name=item.name, status=item.status, status_detail=item.status_detail,
                   created_at=item.created_at, updated_at=item.updated_at, owner=item.owner)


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
    principal: str | None = Field(None, description="Who posted it (API key name); null when auth is off.")
    created_at: float = Field(0.0, description="Unix time [s] it was applied.")
    duplicate: bool = Field(False, description="True when this client_id was already applied: nothing changed.")
    event: dict[str, Any]
    outcome: dict[str, Any]

    @classmethod
    def of(cls, record: EventRecord, duplicate: bool = False) -> EventRead:
        return cls(mission_id=record.mission_id, seq=record.seq, client_id=record.client_id,
                   principal=record.principal, created_at=record.created_at, duplicate=duplicate,
                   event=record.event, outcome=record.outcome)


class ReportRead(ExecutionReport):
    status: MissionStatus
    final: bool = Field(description="False while the mission is still executing (figures so far).")


class ErrorRead(BaseModel):
    detail: str = Field(description="What is wrong and what to do about it.")
    where: str | None = Field(None, description="The offending input, e.g. fleet.uavs.1.battery.")
    error: str = Field(description="Error family, e.g. InputError, NotFoundError, ConflictError.")


class Health(BaseModel):
    """Open to anyone (liveness): nothing here names a mission, a key, a path or an error text."""

    status: Literal["ok", "degraded"]
    version: str
    store: bool
    perception: Literal["ready", "unavailable"]
    interpreter: Literal["ready", "unavailable"]


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    code: {"model": ErrorRead, "description": text}
    for code, text in ((401, "No API key, or one that is not valid"), (403, "The key's role does not allow this"),
                       (404, "Unknown mission id"), (409, "Illegal in the mission's current state"),
                       (413, "Request body over the upload limit"),
                       (415, "State-changing requests take application/json (or multipart/form-data)"),
                       (422, "Invalid input (message names the field)"),
                       (429, "Busy: retry after Retry-After seconds"), (503, "Over the planning deadline"))
}


# --- admin: keys, audit, settings -------------------------------------------------------------


class KeyCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.@\-]+$",
                      description="Principal; reuse a name to rotate its key (then revoke the old one).")
    role: Literal["viewer", "operator", "admin"]
    own_missions: bool = Field(False, description="The key sees only missions its principal created.")


class KeyRead(BaseModel):
    id: str
    name: str
    role: str
    own_missions: bool
    created_at: float
    created_by: str | None = None
    revoked_at: float | None = None

    @classmethod
    def of(cls, key: Any) -> KeyRead:
        """The stored key's public fields (never its salt or hash)."""
        return cls.model_validate(key, from_attributes=True)


class KeyCreated(KeyRead):
    token: str = Field(description="The secret, shown this once: send it as 'Authorization: Bearer <token>'.")


class AuditRead(BaseModel):
    """One state-changing request: who, when, from where, what, and how it ended."""

    seq: int
    at: float = Field(description="Unix time [s].")
    request_id: str
    principal: str | None
    key_id: str | None
    client: str | None
    method: str
    path: str
    mission_id: str | None
    status: int
    duration_ms: float | None = None

    @classmethod
    def of(cls, entry: Any) -> AuditRead:
        return cls.model_validate(entry, from_attributes=True)
