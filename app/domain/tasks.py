"""Executable tasks (paper eq. 7 after grounding) and the checks that make a task set plannable.

A task is a leaf of the mission: one object, one patch or one point. Relations:
``after`` lists tasks that must *end* before this one starts (any UAV); ``pair`` couples
this task to another that the *same* UAV must fly, the pair's first task before the
second (pickup before delivery, collect water before suppressing).
"""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field, field_validator

from app.domain.fleet import Point2

#: the widest approach radius a task may ask [m]: a fire front filmed from 200 m is a normal request; the planner's
#: approach search (app/planner/approach.py) scales with the radius squared and stays within a second up to here
MAX_STANDOFF_M = 300.0


class TaskKind(StrEnum):
    visit = "visit"
    inspect = "inspect"
    photograph = "photograph"
    scan = "scan"
    clean = "clean"
    pickup = "pickup"
    deliver = "deliver"
    suppress = "suppress"
    collect_water = "collect_water"
    patrol = "patrol"


#: Kinds that open a same-UAV coupling: when a pair names no order, these go first.
FIRST_OF_PAIR_KINDS = frozenset({TaskKind.pickup, TaskKind.collect_water})


class TaskTarget(BaseModel):
    """Where a task is served. ``position`` is the semantic target [m]; the planner may
    serve it from an approach point within ``standoff_m`` when the target is an obstacle."""

    model_config = ConfigDict(extra="forbid")

    object_id: str | None = None
    patch_id: str | None = None
    position: Point2
    extent_m: float = Field(
        0.0, ge=0, description="Half-diagonal of the target's footprint [m]; the approach radius is extent + standoff."
    )


class Task(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1, max_length=128)
    parent: str | None = None
    kind: TaskKind
    target: TaskTarget
    capabilities: list[str] = Field(default_factory=list, description="Required capabilities C^req_j.")
    priority: int = Field(0, ge=0, le=10, description="Importance rho_j; higher is more important.")
    required: bool = True
    service_time_s: float = Field(2.0, ge=0, le=3600, description="Time spent at the task [s].")
    service_energy: float = Field(0.0, ge=0, le=1, description="Task energy E_j, battery fraction.")
    after: list[str] = Field(default_factory=list, description="Tasks that must end before this starts.")
    pair: str | None = Field(None, description="Task the same UAV must also fly (coupling).")
    standoff_m: float | None = Field(None, ge=0, le=MAX_STANDOFF_M,
                                     description="Approach radius for obstacle targets [m].")
    payload_kg: float = Field(0.0, ge=0, description="Payload this task needs carried [kg].")
    uavs: list[str] | None = Field(None, description="If set, only these UAVs may fly the task.")
    inserted: bool = Field(False, description="Added by a runtime event after the mission started.")

    @field_validator("capabilities")
    @classmethod
    def _normalise_capabilities(cls, value: list[str]) -> list[str]:
        return sorted({c.strip().lower() for c in value if c.strip()})

    @field_validator("after")
    @classmethod
    def _unique_after(cls, value: list[str]) -> list[str]:
        return list(dict.fromkeys(value))
