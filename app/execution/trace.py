"""S_t as the fleet reports it: services started and done, landings and drop-outs, each checked
against the mission's constraints as it is flown (capability, payload, precedence, coupling,
landing on the reserve).

The execution supervisor (:mod:`app.execution.supervisor`) owns one :class:`ExecutionTrace` and
subscribes it to the backend; planning and events read and change S_t through it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from app.domain.checks import coupled_pairs
from app.domain.execution import (
    ExecutionState,
    FleetMessage,
    TaskEvent,
    TaskEventKind,
    TaskStatus,
    UAVExecution,
)
from app.domain.fleet import Fleet
from app.domain.tasks import Task
from app.execution.report import RunRecorder


class ExecutionTrace:
    """Keeps S_t in step with the backend's task events and records what the flown trace violates."""

    def __init__(self, *, fleet: Fleet, tasks: Iterable[Task], state: ExecutionState, record: RunRecorder) -> None:
        self.fleet = fleet
        self.state = state
        self.record = record
        self.on_reserve: set[str] = set()  # UAVs an event left unable to keep their reserve
        self._by_id: dict[str, Task] = {}
        self._first_of: dict[str, str] = {}  # second task of a coupled pair -> its first
        self.index_tasks(tasks)

    def index_tasks(self, tasks: Iterable[Task]) -> None:
        """Look-ups over every leaf task of the mission; called again after a task insert."""
        tasks = list(tasks)
        self._by_id = {t.id: t for t in tasks}
        self._first_of = {b: a for a, b in coupled_pairs(tasks)}

    def on_message(self, message: FleetMessage) -> None:
        """A backend message: task events change S_t; telemetry is read by polling, not here."""
        if not isinstance(message, TaskEvent):
            return
        view = self.state.uavs[message.uav]
        if message.kind == TaskEventKind.started and message.task:
            self._check_service(message.uav, message.task, message.t)
            self.state.status[message.task] = TaskStatus.active
            view.active_task = message.task
        elif message.kind == TaskEventKind.done and message.task:
            self._done(message.uav, message.task, message.t)
        elif message.kind == TaskEventKind.landed:
            self.record.landings[message.uav] = message.t
            uav = self.fleet.get(message.uav)
            if (message.battery or 0.0) < self.fleet.reserve_of(uav) - 1e-6:
                if message.uav in self.on_reserve:  # the event left no way to keep it: not a planning fault
                    self.record.notes.append(f"{message.uav} landed on its reserve ({message.battery:.3f})")
                else:
                    self.record.violation("energy", message.uav, None, f"landed with {message.battery:.4f}")
        elif message.kind == TaskEventKind.failed:
            view.operational = False
            self.payload_lost(view)
            self.record.notes.append(f"t={message.t:.1f}s {message.uav} dropped out (battery {message.battery:.3f})")

    def payload_lost(self, uav: UAVExecution, how: str = "lost with") -> None:
        """A pickup's effect is the payload on board: if its carrier goes down (or heads home with it),
        the pickup is undone."""
        for pickup in uav.carrying:
            self.state.status[pickup] = TaskStatus.pending
            self.state.done_by.pop(pickup, None)
            self.state.done_at.pop(pickup, None)
            self.record.notes.append(f"t={self.state.t:.1f}s payload of {pickup} {how} {uav.id}: pickup re-queued")
        uav.carrying = []

    def _done(self, uav_id: str, task_id: str, t: float) -> None:
        state, view, task = self.state, self.state.uavs[uav_id], self._by_id[task_id]
        if state.status.get(task_id) == TaskStatus.done or task_id in state.done_by:
            self.record.repeats += 1
        state.status[task_id] = TaskStatus.done
        state.done_by.setdefault(task_id, uav_id)
        state.done_at[task_id] = t
        self.record.services.append((task_id, uav_id, t))
        if task.target.patch_id:
            state.completed_patches.add(task.target.patch_id)
        elif task.target.object_id:
            state.completed_targets.add(task.target.object_id)
        view.active_task = None
        view.route = [x for x in view.route if x != task_id]
        if task_id in self._first_of:
            view.carrying = [x for x in view.carrying if x != self._first_of[task_id]]
        elif any(a == task_id for a in self._first_of.values()):
            view.carrying.append(task_id)

    def _check_service(self, uav_id: str, task_id: str, t: float) -> None:
        """Trace checks at the start of a service: capability, payload, precedence, coupling."""
        task, uav = self._by_id[task_id], self.fleet.get(uav_id)
        missing = sorted(set(task.capabilities) - set(uav.capabilities))
        if missing:
            self.record.violation("capability", uav_id, task_id, f"served without {missing}")
        if task.payload_kg > uav.payload_kg + 1e-9:
            self.record.violation("payload", uav_id, task_id, f"needs {task.payload_kg} kg")
        for pred in task.after:
            if self.state.status.get(pred) == TaskStatus.cancelled:
                continue
            if self.state.done_at.get(pred, math.inf) > t + 1e-3:
                self.record.violation("precedence", uav_id, task_id, f"started before {pred} ended")
        first = self._first_of.get(task_id)
        if first and self.state.status.get(first) != TaskStatus.cancelled and (
                self.state.done_by.get(first) != uav_id or first not in self.state.uavs[uav_id].carrying):
            self.record.violation("coupling", uav_id, task_id, f"{first} was not flown by this UAV first")
