"""Execution state S_t (paper §III-G) and the messages a fleet backend exchanges with the supervisor.

The supervisor owns one :class:`ExecutionState`; backends only ever see :class:`RouteUpload`
(what to fly) and publish :class:`Telemetry` and :class:`TaskEvent` (what happened).
No I/O here: plain dataclasses, mission time in seconds [s], positions in map metres [m].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from app.domain.fleet import Point2


class TaskStatus(StrEnum):
    pending = "pending"  # not started (planned or waiting for a plan)
    active = "active"  # being served right now
    done = "done"  # T^C
    cancelled = "cancelled"  # T^X
    deferred = "deferred"  # left out of the installed plan, with a reason


class VehicleMode(StrEnum):
    """What a vehicle is doing, as a backend reports it."""

    landed = "landed"  # on the ground at home (or never took off)
    flying = "flying"
    serving = "serving"  # at a task, service running
    waiting = "waiting"  # at a task, waiting for its scheduled start (a predecessor elsewhere)
    holding = "holding"  # hovering on command
    failed = "failed"  # out of the mission (fault, forced landing, depleted battery)


# --- what a backend is told to fly ------------------------------------------------------------


@dataclass(frozen=True)
class TaskItem:
    """One task on an uploaded route: served at ``waypoint`` for ``service_s`` [s], not before
    ``not_before_s`` (mission time), spending ``energy`` (battery fraction) while served."""

    task: str
    waypoint: int
    service_s: float
    energy: float
    not_before_s: float = 0.0


@dataclass(frozen=True)
class RouteUpload:
    """A route in backend terms: waypoints [x, y, z] in map metres and the tasks served on them.
    The first waypoint is where the vehicle is; the last is its home."""

    uav: str
    waypoints: tuple[tuple[float, float, float], ...]
    items: tuple[TaskItem, ...] = ()


# --- what a backend reports ------------------------------------------------------------------


@dataclass(frozen=True)
class Telemetry:
    uav: str
    t: float  # mission time [s]
    position: Point2
    battery: float
    mode: VehicleMode
    odometer_m: float  # distance flown since the mission started [m]


class TaskEventKind(StrEnum):
    started = "started"
    done = "done"
    landed = "landed"  # route finished at home
    failed = "failed"  # vehicle dropped out (battery depleted, fault)


@dataclass(frozen=True)
class TaskEvent:
    kind: TaskEventKind
    uav: str
    t: float
    task: str | None = None
    position: Point2 | None = None
    battery: float | None = None


class AlertKind(StrEnum):
    """Runtime events a vehicle raises by itself (DESIGN.md event types)."""

    uav_failure = "uav_failure"  # heartbeat or link lost
    battery_update = "battery_update"  # below the configured level, or a sudden drop
    uav_restore = "uav_restore"  # the link is back
    return_home = "return_home"  # it returns or lands on its own (a failsafe)


@dataclass(frozen=True)
class VehicleAlert:
    """A runtime event a real vehicle reported; the supervisor takes it like a posted event."""

    kind: AlertKind
    uav: str
    t: float
    battery: float | None = None
    detail: str = ""


FleetMessage = Telemetry | TaskEvent | VehicleAlert


# --- the supervisor's state S_t --------------------------------------------------------------


@dataclass
class UAVExecution:
    """x_i(t): where a vehicle is, what it has left, and the tasks still ahead of it."""

    id: str
    position: Point2
    battery: float
    operational: bool = True
    recalled: bool = False  # told to return home: gets no further work
    mode: VehicleMode = VehicleMode.landed
    route: list[str] = field(default_factory=list)  # tasks of the installed route not yet done, in order
    active_task: str | None = None
    carrying: list[str] = field(default_factory=list)  # pickups done whose delivery is still ahead
    odometer_m: float = 0.0


@dataclass
class ExecutionState:
    """T, T^C, T^X, U_t and P^C_t at mission time ``t``."""

    t: float = 0.0
    uavs: dict[str, UAVExecution] = field(default_factory=dict)
    status: dict[str, TaskStatus] = field(default_factory=dict)
    done_by: dict[str, str] = field(default_factory=dict)  # task -> UAV that completed it
    done_at: dict[str, float] = field(default_factory=dict)  # task -> end of its service [s]
    completed_targets: set[str] = field(default_factory=set)  # semantic object ids served
    completed_patches: set[str] = field(default_factory=set)  # recon patch ids covered
    assignment: dict[str, str] = field(default_factory=dict)  # task -> UAV in the installed plan

    def with_status(self, *statuses: TaskStatus) -> list[str]:
        return [t for t, s in self.status.items() if s in statuses]

    @property
    def completed(self) -> set[str]:
        return set(self.with_status(TaskStatus.done))

    @property
    def cancelled(self) -> set[str]:
        return set(self.with_status(TaskStatus.cancelled))

    def unfinished_of(self, uav_id: str) -> list[str]:
        """Work the installed plan gives ``uav_id`` that is not done yet (active first)."""
        uav = self.uavs[uav_id]
        head = [uav.active_task] if uav.active_task else []
        return head + [t for t in uav.route if t != uav.active_task and self.status.get(t) == TaskStatus.pending]
