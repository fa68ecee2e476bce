"""S_t as the fleet reports it: services started and done, landings and drop-outs, each checked
against the mission's constraints as it is flown (capability, payload, the payload bay at each pickup,
precedence, coupling, landing on the reserve). Precedence is judged by times, whatever order the vehicles report in;
a service started again after a replan interrupted it is repeated work.

The execution supervisor (:mod:`app.execution.supervisor`) owns one :class:`ExecutionTrace` and
subscribes it to the backend; planning and events read and change S_t through it.
"""

from __future__ import annotations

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
from app.domain.load import bay, unit_load
from app.domain.tasks import Task, TaskKind
from app.execution.report import RunRecorder

TIME_EPS = 1e-3  # [s] the schedule's resolution


class ExecutionTrace:
    """Keeps S_t in step with the backend's task events and records what the flown trace violates."""

    def __init__(self, *, fleet: Fleet, tasks: Iterable[Task], state: ExecutionState, record: RunRecorder) -> None:
        self.fleet = fleet
        self.state = state
        self.record = record
        self.on_reserve: set[str] = set()  # UAVs an event left unable to keep their reserve
        self.started_at: dict[str, float] = {}  # task -> start of its service in progress [s]
        self._awaiting: list[tuple[str, str, str, float]] = []  # (predecessor, UAV, task, start) not yet ended
        self.redo: set[str] = set()  # pickups done once whose payload was lost: flying them again is repeated work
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
            if message.task in self.started_at:
                # a service interrupted by a replan, not by a failure, started again: repeated work
                self.record.repeats += 1
                self.record.notes.append(f"t={message.t:.1f}s {message.task} restarted on {message.uav}: counted as repeated work")
            self.started_at[message.task] = message.t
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
            self.service_lost(message.uav)
            view.operational = False
            self.payload_lost(view)
            self.record.notes.append(f"t={message.t:.1f}s {message.uav} dropped out (battery {message.battery:.3f})")

    def service_lost(self, uav_id: str) -> None:
        """A UAV that goes down loses the service it was in: flying it again later is not repeated work."""
        self.started_at = {t: s for t, s in self.started_at.items() if self.state.uavs[uav_id].active_task != t}

    def payload_lost(self, uav: UAVExecution, how: str = "lost with") -> None:
        """A pickup's effect is the payload on board: if its carrier goes down (or heads home with it),
        the pickup is undone."""
        for pickup in uav.carrying:
            self.redo.add(pickup)
            self.state.status[pickup] = TaskStatus.pending
            self.state.done_by.pop(pickup, None)
            self.state.done_at.pop(pickup, None)
            self.record.notes.append(f"t={self.state.t:.1f}s payload of {pickup} {how} {uav.id}: pickup re-queued")
        uav.carrying = []

    def _done(self, uav_id: str, task_id: str, t: float) -> None:
        state, view, task = self.state, self.state.uavs[uav_id], self._by_id[task_id]
        if state.status.get(task_id) == TaskStatus.done or task_id in state.done_by or task_id in self.redo:
            self.record.repeats += 1
            self.redo.discard(task_id)
        state.status[task_id] = TaskStatus.done
        state.done_by.setdefault(task_id, uav_id)
        state.done_at[task_id] = t
        self.started_at.pop(task_id, None)
        self._settle(task_id, t)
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

    def _settle(self, pred: str, end: float | None) -> None:
        """Precedence checks waiting on ``pred``: met if it ended no later than the successor started."""
        waiting = [w for w in self._awaiting if w[0] == pred]
        self._awaiting = [w for w in self._awaiting if w[0] != pred]
        for _, uav_id, task_id, start in waiting:
            if end is None or end > start + TIME_EPS:
                self.record.violation("precedence", uav_id, task_id, f"started before {pred} ended")

    def flush(self) -> None:
        """End of the run: a successor whose predecessor never ended started too early."""
        for pred in {w[0] for w in self._awaiting}:
            self._settle(pred, None)

    def _check_service(self, uav_id: str, task_id: str, t: float) -> None:
        """Trace checks at the start of a service: capability, payload, precedence, coupling."""
        task, uav = self._by_id[task_id], self.fleet.get(uav_id)
        missing = sorted(set(task.capabilities) - set(uav.capabilities))
        if missing:
            self.record.violation("capability", uav_id, task_id, f"served without {missing}")
        if task.payload_kg > uav.payload_kg + 1e-9:
            self.record.violation("payload", uav_id, task_id, f"needs {task.payload_kg} kg")
        if task.kind == TaskKind.pickup:  # the loads picked up and not yet delivered, and this one, fit the bay
            on_board = unit_load(uav, task) + sum(unit_load(uav, self._by_id[p])
                                                  for p in self.state.uavs[uav_id].carrying if p in self._by_id)
            if on_board > bay(uav):
                self.record.violation("payload_bay", uav_id, task_id, f"{on_board} of {bay(uav)} bay units on board")
        for pred in task.after:
            if self.state.status.get(pred) == TaskStatus.cancelled:
                continue
            if pred not in self.state.done_at:
                # its end may be reported later in the same instant (vehicles report one after another)
                self._awaiting.append((pred, uav_id, task_id, t))
            elif self.state.done_at[pred] > t + TIME_EPS:
                self.record.violation("precedence", uav_id, task_id, f"started before {pred} ended")
        first = self._first_of.get(task_id)
        if first and self.state.status.get(first) != TaskStatus.cancelled and (
                self.state.done_by.get(first) != uav_id or first not in self.state.uavs[uav_id].carrying):
            self.record.violation("coupling", uav_id, task_id, f"{first} was not flown by this UAV first")
