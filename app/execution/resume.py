"""Resuming an emulated mission a restart interrupted: rebuild S_t from the last saved snapshot and
plan the residual mission from there (the same residual construction the supervisor replans with).

The vehicles restart where the snapshot saw them, with its batteries and failures; done and
cancelled work stays done; a service that was running restarts. At most the last progress period
(about a second of wall time) is flown again.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from app.config import Settings
from app.domain.execution import ExecutionState, TaskStatus, UAVExecution, VehicleMode
from app.domain.fleet import Fleet, UAVState
from app.domain.plan import Plan
from app.domain.tasks import Task
from app.errors import ConflictError, PlanningError
from app.execution.supervisor import MissionContext
from app.planner.residual import residual_mission
from app.planner.session import plan_and_validate


@dataclass
class Resumption:
    state: ExecutionState  # S_t as saved
    vehicles: Fleet  # the fleet as the backend must start: snapshot positions, batteries, failures
    plan: Plan  # validated residual plan from S_t
    fleet: Fleet  # the residual fleet and tasks the plan was made for (what the supervisor installs)
    tasks: list[Task]


def state_from_json(data: dict[str, Any]) -> ExecutionState:
    """Inverse of :func:`app.execution.runs.state_to_json`; an active service becomes pending."""
    uavs = {}
    for uid, u in data["uavs"].items():
        mode = VehicleMode(u["mode"])
        if mode in (VehicleMode.flying, VehicleMode.serving, VehicleMode.waiting):
            mode = VehicleMode.holding  # it stopped where the snapshot saw it
        uavs[uid] = UAVExecution(
            id=uid, position=tuple(u["position"]), battery=u["battery"], operational=u["operational"],
            recalled=u["recalled"], mode=mode, route=list(u["route"]), active_task=None,
            carrying=list(u["carrying"]), odometer_m=u["odometer_m"])
    status = {k: TaskStatus.pending if v == "active" else TaskStatus(v) for k, v in data["status"].items()}
    return ExecutionState(
        t=data["t"], uavs=uavs, status=status, done_by=dict(data["done_by"]), done_at=dict(data["done_at"]),
        completed_targets=set(data["completed_targets"]), completed_patches=set(data["completed_patches"]),
        assignment=dict(data["assignment"]))


def resume(context: MissionContext, snapshot: dict[str, Any] | None, *, settings: Settings) -> Resumption:
    """The residual plan from a saved snapshot; raises ConflictError without one, PlanningError if unsafe."""
    if not snapshot or "state" not in snapshot:
        raise ConflictError("no saved execution state to resume from: the mission was interrupted before its "
                            "first progress save", where="mission.status")
    state = state_from_json(snapshot["state"])
    vehicles = context.fleet.model_copy(update={"uavs": [
        u.model_copy(update={"position": state.uavs[u.id].position,
                             "battery": min(max(state.uavs[u.id].battery, 0.0), 1.0),
                             "state": UAVState.operational if state.uavs[u.id].operational else UAVState.failed})
        for u in context.fleet.uavs]})
    res = residual_mission(tasks=context.tasks, fleet=context.fleet, state=state)
    config = replace(context.planner, metaheuristic=settings.replan_metaheuristic, stop=settings.replan_stop,
                     time_limit_s=settings.replan_time_limit_s)
    outcome, violations = plan_and_validate(
        fleet=res.fleet, tasks=res.tasks, grids=context.grids, config=config, completed=res.completed,
        previous_assignment=res.previous_assignment, initial_routes=res.initial_routes,
        mission_time_s=res.mission_time_s)
    if violations:
        raise PlanningError("the residual plan to resume from failed validation: "
                            + "; ".join(str(v) for v in violations[:3]))
    return Resumption(state=state, vehicles=vehicles, plan=outcome.plan, fleet=res.fleet, tasks=res.tasks)
