"""Runtime-event intake: check an event against the running mission before anything changes.

``check_event`` raises NotFoundError / ConflictError / InputError / GroundingError with a
message a person can act on and leaves the mission untouched; on success it returns what
applying the event needs (the grounded leaves of a task insert, the leaves a cancel hits).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from app.domain.checks import check_tasks, coupled_pairs
from app.domain.events import EVENT_ADAPTER, Event, TaskCancel, TaskInsert
from app.domain.execution import AlertKind, ExecutionState, TaskStatus, VehicleAlert
from app.domain.fleet import Fleet
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.errors import ConflictError, GroundingError, InputError, NotFoundError
from app.mission.grounding import ground_mission
from app.mission.interpreter import MissionInterpreter


@dataclass
class CheckedEvent:
    event: Event
    new_tasks: list[Task] = field(default_factory=list)  # task_insert: grounded leaves
    cancel: list[str] = field(default_factory=list)  # task_cancel: leaves to cancel (pairs included)
    source: str = "request"  # "vehicle": raised by the vehicle itself (a fact, taken without checks)
    detail: str = ""


def vehicle_event(alert: VehicleAlert) -> CheckedEvent:
    """A vehicle's own report as a runtime event: link loss, battery, link back, a failsafe return."""
    fields: dict[str, Any] = {"type": alert.kind.value, "uav": alert.uav}
    if alert.kind in (AlertKind.battery_update, AlertKind.uav_restore) and alert.battery is not None:
        fields["battery"] = min(max(alert.battery, 0.0), 1.0)
    return CheckedEvent(EVENT_ADAPTER.validate_python(fields), source="vehicle", detail=alert.detail)


def interpret_insert(
    instruction: str, *, interpreter: MissionInterpreter | None, semantic_map: SemanticMap, existing_ids: list[str]
) -> list[TaskSpec]:
    """Mission-spec items of an inserted instruction, read by the mission's configured interpreter."""
    if interpreter is None:
        raise GroundingError("this mission has no interpreter configured: send the insert as structured 'tasks'",
                             where="event.task_insert.instruction")
    spec = interpreter.interpret(
        instruction, scene_classes=sorted({o.label for o in semantic_map.objects}), existing_ids=existing_ids)
    return list(spec.tasks)


def check_event(
    event: Event,
    *,
    fleet: Fleet,
    tasks: list[Task],
    state: ExecutionState,
    semantic_map: SemanticMap,
    shape: tuple[int, int],
    meters_per_pixel: float,
    interpreter: MissionInterpreter | None = None,
) -> CheckedEvent:
    """Validate ``event`` against the mission as it is now (nothing is changed)."""
    uav_id = getattr(event, "uav", None)
    if uav_id is not None and uav_id not in state.uavs:
        raise NotFoundError(f"unknown UAV {uav_id!r} (fleet has {sorted(state.uavs)})", where=f"event.{event.type}.uav")
    if event.type == "uav_failure" and not state.uavs[uav_id].operational:
        raise ConflictError(f"UAV {uav_id!r} has already failed", where="event.uav_failure.uav")
    if event.type == "uav_restore" and state.uavs[uav_id].operational:
        raise ConflictError(f"UAV {uav_id!r} is not failed; nothing to restore", where="event.uav_restore.uav")
    if event.type == "return_home" and not state.uavs[uav_id].operational:
        raise ConflictError(f"UAV {uav_id!r} has failed and cannot return home", where="event.return_home.uav")
    if isinstance(event, TaskCancel):
        return CheckedEvent(event, cancel=_cancel_targets(event.task, tasks, state))
    if isinstance(event, TaskInsert):
        return CheckedEvent(event, new_tasks=_ground_insert(
            event, fleet=fleet, tasks=tasks, state=state, semantic_map=semantic_map, shape=shape,
            meters_per_pixel=meters_per_pixel, interpreter=interpreter))
    return CheckedEvent(event)


def _cancel_targets(task_id: str, tasks: list[Task], state: ExecutionState) -> list[str]:
    leaves = [t.id for t in tasks if t.id == task_id] or [t.id for t in tasks if t.parent == task_id]
    if not leaves:
        raise NotFoundError(f"unknown task {task_id!r} (neither a task nor a mission item)", where="event.task_cancel.task")
    open_ = [t for t in leaves if state.status.get(t) not in (TaskStatus.done, TaskStatus.cancelled)]
    if not open_:
        raise ConflictError(f"task {task_id!r} is already done or cancelled", where="event.task_cancel.task")
    # A coupling is one job: cancelling either half cancels the other unless it is done.
    partner = {}
    for a, b in coupled_pairs(tasks):
        partner[a], partner[b] = b, a
    out = list(open_)
    for t in open_:
        mate = partner.get(t)
        if mate and mate not in out and state.status.get(mate) not in (TaskStatus.done, TaskStatus.cancelled):
            out.append(mate)
    return out


def _ground_insert(
    event: TaskInsert, *, fleet, tasks, state, semantic_map, shape, meters_per_pixel, interpreter
) -> list[Task]:
    existing = [t.id for t in tasks] + sorted({t.parent for t in tasks if t.parent})
    specs = event.tasks if event.tasks else interpret_insert(
        event.instruction or "", interpreter=interpreter, semantic_map=semantic_map, existing_ids=existing)
    clash = [s.id for s in specs if s.id in existing]
    if clash:
        raise InputError(f"inserted task ids {clash} already exist in the mission", where="event.task_insert.tasks")
    for spec in specs:
        unknown = [u for u in spec.uavs or () if u not in state.uavs]
        if unknown:
            raise NotFoundError(f"unknown UAV(s) {unknown} (fleet has {sorted(state.uavs)})",
                                where=f"event.task_insert.tasks[{spec.id}].uavs")
    grounded = ground_mission(MissionSpec(tasks=list(specs)), semantic_map, fleet=fleet, shape=shape,
                              meters_per_pixel=meters_per_pixel, existing_ids=existing)
    if not grounded.tasks:
        missing = ", ".join(f"{s}: {what}" for s, what in grounded.missing) or "nothing"
        raise GroundingError(f"the inserted tasks match nothing on the map ({missing})", where="event.task_insert")
    new = [t.model_copy(update={"inserted": True}) for t in grounded.tasks]
    check_tasks(fleet, [*tasks, *new])
    return new


def event_summary(event: Event) -> dict[str, Any]:
    return event.model_dump(mode="json", exclude_none=True)
