"""Plans as users see them (DESIGN.md "Outputs users see")."""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field


class DeferReason(StrEnum):
    unreachable = "unreachable"
    no_capable_uav = "no_capable_uav"
    insufficient_energy = "insufficient_energy"
    dependency_unmet = "dependency_unmet"
    over_time_limit = "over_time_limit"
    dropped_optional = "dropped_optional"
    payload_capacity = "payload_capacity"  # every capable UAV's payload bay is full where the task could go


class ScheduleEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")

    task: str
    arrival_s: float
    start_s: float
    end_s: float


class Route(BaseModel):
    model_config = ConfigDict(extra="forbid")

    uav: str
    tasks: list[str]
    schedule: list[ScheduleEntry]
    waypoints: list[tuple[float, float, float]] = Field(description="[x, y, z] map metres.")
    task_waypoints: dict[str, int] = Field(
        default_factory=dict, description="Index into waypoints where each task is served."
    )
    distance_m: float
    energy: float = Field(description="Battery fraction the route spends, service energy included.")
    battery_at_home: float = Field(description="Battery fraction left on landing.")
    duration_s: float
    ends_at_home: bool
    start_s: float = Field(0.0, description="Mission time at which the route starts [s].")


class Deferred(BaseModel):
    model_config = ConfigDict(extra="forbid")

    task: str
    reason: DeferReason
    detail: str = ""


class Plan(BaseModel):
    model_config = ConfigDict(extra="forbid")

    routes: list[Route] = Field(default_factory=list)
    deferred: list[Deferred] = Field(default_factory=list)
    makespan_s: float = 0.0
    objective: float = 0.0
    objective_terms: dict[str, float] = Field(default_factory=dict)
    timings: dict[str, float] = Field(default_factory=dict, description="Wall time per stage [s].")
    warnings: list[str] = Field(default_factory=list)
    solver_status: str = ""

    def route_of(self, uav_id: str) -> Route | None:
        for route in self.routes:
            if route.uav == uav_id:
                return route
        return None

    def assignment(self) -> dict[str, str]:
        """task id -> UAV id for every planned task."""
        return {task: route.uav for route in self.routes for task in route.tasks}
