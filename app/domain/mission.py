"""The interpreted mission specification Q = {tau_j, C^req_j, rho_j, D_j} (paper eq. 7), before grounding.

This is the interpreter's output schema (rules or LLM) and the structured ``tasks`` of
scenario.json. A spec item names *what* and *which*, never *who* or *how*: grounding
expands it into executable leaf tasks, the planner decides the rest.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, field_validator

from app.domain.fleet import Point2
from app.domain.tasks import MAX_STANDOFF_M, TaskKind


class TaskSpec(BaseModel):
    """One mission-level task; grounding turns it into one leaf per matching object or patch."""

    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1, max_length=96, pattern=r"^[A-Za-z0-9_.\-]+$")
    kind: TaskKind
    target_class: str | None = Field(None, description="Ontology class; expands to every matching object.")
    object_ids: list[str] | None = Field(None, description="Explicit semantic-map objects.")
    position: Point2 | None = Field(None, description="An explicit point [m] when no object is meant.")
    qualifiers: list[str] = Field(
        default_factory=list,
        description=(
            "Filters on the matches: 'reachable' (keeps all; the planner defers the unreachable with a reason), "
            "'damaged' (damaged_structure, or objects whose attributes say damaged), 'near:<class>', "
            "'on:<class>', 'in:<class>' (spatial relation to an anchor class), other words match object attributes."
        ),
    )
    count: int | None = Field(None, ge=1, description="Keep only this many matches (nearest to the fleet).")
    capabilities: list[str] | None = Field(None, description="Required capabilities; None = inferred.")
    priority: int = Field(0, ge=0, le=10)
    required: bool = True
    after: list[str] = Field(default_factory=list, description="Spec ids whose every leaf must end first.")
    pair_with: str | None = Field(
        None, description="Spec id whose leaves the same UAV flies with this one's (that one first)."
    )
    standoff_m: float | None = Field(None, ge=0, le=MAX_STANDOFF_M)
    service_time_s: float | None = Field(None, ge=0, le=3600)
    service_energy: float | None = Field(None, ge=0, le=1)
    payload_kg: float = Field(0.0, ge=0)
    uavs: list[str] | None = None
    patch_size_m: float | None = Field(None, gt=0, le=500, description="Side of recon patches for area tasks [m].")
    name: str | None = Field(
        None, max_length=96,
        description="The object as named ('battery', 'office'); grounding prefers objects whose id or label carries it.",
    )
    item: str | None = Field(
        None, max_length=96, description="What is carried or imaged ('medical supplies', 'number plate'); informative."
    )
    item_count: int | None = Field(
        None, ge=1, le=10_000,
        description=("How many of the carried thing a delivery takes, when the words say ('two boxes'). A delivery paired "
                     "with no pickup is loaded at a matching map object by grounding, or at home when the map has none."),
    )
    source: str | None = Field(None, max_length=400, description="The words of the instruction this item came from.")

    @field_validator("capabilities")
    @classmethod
    def _normalise(cls, value: list[str] | None) -> list[str] | None:
        return None if value is None else sorted({c.strip().lower() for c in value if c.strip()})


class MissionSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    tasks: list[TaskSpec] = Field(default_factory=list)
    avoid: list[str] = Field(default_factory=list, description="Classes flown around as no-fly zones.")
    return_home: bool = True
