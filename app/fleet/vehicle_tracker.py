"""What one real vehicle is doing, from its telemetry: task progress, landings and runtime events.

Pure (samples in, :class:`~app.domain.execution.FleetMessage` out, no MAVSDK), so the MAVSDK backend
stays a thin I/O layer and these rules are tested on their own. A task starts when the vehicle is at
its waypoint (and its scheduled start has come) and is done when the mission moves past that
waypoint, i.e. after the hold that is its service. Times are mission seconds [s], positions map metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from app.domain.energy import EnergyModel, default_energy_model
from app.domain.execution import (
    AlertKind,
    FleetMessage,
    TaskEvent,
    TaskEventKind,
    TaskItem,
    Telemetry,
    VehicleAlert,
    VehicleMode,
)
from app.domain.fleet import UAV, Point2
from app.fleet.mission_items import MissionLayout

SELF_RETURN_MODES = ("RETURN_TO_LAUNCH", "LAND")
MOVING = (VehicleMode.flying, VehicleMode.serving, VehicleMode.waiting)


@dataclass(frozen=True)
class TrackerConfig:
    battery_low: float = 0.15  # a battery_update is raised once below this fraction
    battery_drop: float = 0.08  # ... and whenever it falls this much more than the flight since the last sample explains
    arrival_m: float = 0.8  # a vehicle this close to its current waypoint is there [m]


@dataclass
class _Task:
    item: TaskItem
    seq: int
    started: float | None = None


@dataclass
class VehicleTracker:
    uav: UAV
    config: TrackerConfig = field(default_factory=TrackerConfig)
    position: Point2 = (math.nan, math.nan)
    altitude_m: float = 0.0
    battery: float = math.nan
    mode: VehicleMode = VehicleMode.landed
    odometer_m: float = 0.0
    in_air: bool = False
    armed: bool = False
    flight_mode: str = "UNKNOWN"
    lost: bool = False
    refused: str = ""  # why the vehicle could not start (it is out of the mission)
    self_return: bool = False  # returning or landing on its own (failsafe)
    layout: MissionLayout | None = None
    targets: list[Point2] = field(default_factory=list)
    tasks: list[_Task] = field(default_factory=list)
    current: int = -1
    synced: bool = False  # the vehicle reports the installed mission (stale progress is ignored)
    expected: str = ""  # mode we commanded last: mission | hold | rtl
    launched_at: bool = False  # a mission was started (and the vehicle has not landed since)
    flew: bool = False  # seen in the air since the mission started
    done_here: set[str] = field(default_factory=set)  # tasks this vehicle reported done (never flown twice)
    energy: EnergyModel = field(default_factory=default_energy_model)
    _low_alerted: bool = False
    _odometer_at_sample: float = 0.0

    def __post_init__(self) -> None:
        self.position = self.uav.position

    @property
    def failed(self) -> bool:
        return self.lost or bool(self.refused)

    def telemetry(self, t: float) -> Telemetry:
        """The latest sample; the battery, streamed more slowly than positions, is brought up to date by the
        energy model over the distance flown since its sample (replans must not count on charge spent)."""
        battery = self.uav.battery if math.isnan(self.battery) else self.battery
        battery -= self.energy.travel_energy(self.uav, self.odometer_m - self._odometer_at_sample)
        return Telemetry(self.uav.id, t, self.position, round(max(battery, 0.0), 4), self.mode,
                         round(self.odometer_m, 3))

    # --- commands ------------------------------------------------------------------------------

    def install(self, layout: MissionLayout, items: tuple[TaskItem, ...], targets: list[Point2]) -> None:
        """A new mission was uploaded (``targets``: its waypoints in map metres): track its tasks; progress
        is stale until the vehicle reports the new mission."""
        self.layout, self.targets, self.synced, self.current = layout, targets, False, -1
        self.tasks = [_Task(item, layout.task_seq[item.task]) for item in sorted(items, key=lambda i: i.waypoint)]
        self.self_return = False

    def launched(self) -> None:
        """The mission was started; the vehicle counts as landed again only once it has been seen flying."""
        self.launched_at, self.expected = True, "mission"
        self.current = self.layout.first_seq if self.layout else -1
        self.mode = VehicleMode.flying

    def commanded(self, what: str) -> None:
        """We told the vehicle to ``hold`` or ``rtl``: what it does next is not a failsafe."""
        self.expected, self.tasks = what, []
        if what == "hold" and self.mode in MOVING:
            self.mode = VehicleMode.holding
        elif what == "rtl" and not self.failed:
            self.mode = VehicleMode.flying

    def unchanged(self, items: tuple[TaskItem, ...], lands: bool) -> bool:
        """The new route serves the tasks this vehicle is flying, in the same order (keep flying)."""
        if self.layout is None or self.mode not in MOVING or self.expected != "mission" or not self.synced:
            return False
        ahead = [t.item for t in self.tasks]
        new = sorted(items, key=lambda i: i.waypoint)
        return lands == self.layout.lands and [i.task for i in new] == [i.task for i in ahead] and all(
            abs(a.not_before_s - b.not_before_s) < 1.0 for a, b in zip(new, ahead))

    # --- samples -------------------------------------------------------------------------------

    def on_position(self, t: float, position: Point2, altitude_m: float) -> list[FleetMessage]:
        if not math.isnan(self.position[0]) and (self.in_air or self.launched_at):
            self.odometer_m += math.dist(self.position, position)
        self.position, self.altitude_m = position, altitude_m
        return self._arrivals(t)

    def on_progress(self, t: float, current: int, total: int = 0) -> list[FleetMessage]:
        if self.layout is None or (total and total != len(self.layout.items)):
            return []  # no mission, or the previous one's count
        if not self.synced:
            if current > self.layout.first_seq:
                return []  # the previous mission's numbering
            self.synced = True
        self.current = current
        out: list[FleetMessage] = []
        while self.tasks and self.tasks[0].seq < current:
            out += self._finish(self.tasks.pop(0), t)
        return out + self._arrivals(t)

    def on_battery(self, t: float, battery: float) -> list[FleetMessage]:
        if math.isnan(battery):
            return []
        before, self.battery = self.battery, battery
        # a drop beyond what the flight since the last sample explains (energy model, plus any service)
        flown, self._odometer_at_sample = self.odometer_m - self._odometer_at_sample, self.odometer_m
        serving = sum(t.item.energy for t in self.tasks if t.started is not None)
        explained = self.energy.travel_energy(self.uav, flown) + serving
        dropped = not math.isnan(before) and before - battery - explained >= self.config.battery_drop
        low = battery < self.config.battery_low and not self._low_alerted
        if not (dropped or low) or self.failed:
            return []
        self._low_alerted = self._low_alerted or battery < self.config.battery_low
        why = f"dropped {before:.2f} -> {battery:.2f}" if dropped else f"below {self.config.battery_low:.2f}"
        return [VehicleAlert(AlertKind.battery_update, self.uav.id, t, battery, why)]

    def on_flight_mode(self, t: float, flight_mode: str) -> list[FleetMessage]:
        self.flight_mode = flight_mode
        airborne = self.in_air or self.altitude_m > 0.3  # landed state streams slower than position
        if flight_mode in SELF_RETURN_MODES and airborne and self.expected == "mission" and not self.self_return \
                and not self.failed:
            self.self_return, self.tasks, self.expected = True, [], "rtl"
            self.mode = VehicleMode.flying
            return [VehicleAlert(AlertKind.return_home, self.uav.id, t, self._battery(),
                                 f"the vehicle switched to {flight_mode} by itself")]
        return []

    def on_landed(self, t: float, in_air: bool, armed: bool) -> list[FleetMessage]:
        self.in_air, self.armed = in_air, armed
        if in_air and self.launched_at:
            self.flew = True
        if in_air or armed or not self.flew or self.mode in (VehicleMode.landed, VehicleMode.failed):
            return []
        self.flew, self.launched_at, self.tasks, self.layout = False, False, [], None
        self.mode = VehicleMode.landed
        return [TaskEvent(TaskEventKind.landed, self.uav.id, t, None, self.position, self._battery())]

    def on_link(self, t: float, alive: bool, why: str = "") -> list[FleetMessage]:
        if not alive and not self.lost:
            self.lost, self.tasks, self.layout, self.mode = True, [], None, VehicleMode.failed
            return [VehicleAlert(AlertKind.uav_failure, self.uav.id, t, self._battery(), why or "link lost")]
        if alive and self.lost:
            self.lost = False
            self.mode = VehicleMode.holding if self.in_air else VehicleMode.landed
            self.flew, self.expected = self.in_air, "hold"
            return [VehicleAlert(AlertKind.uav_restore, self.uav.id, t, self._battery(), "link back")]
        return []

    def on_refused(self, t: float, why: str) -> list[FleetMessage]:
        """The vehicle would not start (a refused command): it is out of the mission."""
        self.refused, self.tasks, self.mode = why, [], VehicleMode.failed
        return [VehicleAlert(AlertKind.uav_failure, self.uav.id, t, self._battery(), why)]

    def tick(self, t: float) -> list[FleetMessage]:
        """Timers: a waiting task whose start has come, a service that ended where progress cannot say, and
        the end of a route that does not land (the vehicle hovers there: holding)."""
        out = self._arrivals(t)
        lay = self.layout
        if lay is not None and not lay.lands and not self.tasks and self.mode == VehicleMode.flying \
                and self.current >= lay.waypoint_seq[-1] and math.dist(self.position, self.targets[-1]) <= 1.0:
            self.mode = VehicleMode.holding
        head = self.tasks[0] if self.tasks else None
        if head is not None and head.started is not None and t >= head.started + head.item.service_s and (
                len(self.tasks) > 1 and self.tasks[1].seq == head.seq
                or self.layout is not None and head.seq == self.layout.items[-1].seq):
            out += self._finish(self.tasks.pop(0), t)
            out += self._arrivals(t)
        return out

    # --- helpers -------------------------------------------------------------------------------

    def _battery(self) -> float | None:
        return None if math.isnan(self.battery) else self.battery

    def _arrivals(self, t: float) -> list[FleetMessage]:
        if not self.tasks or not self.synced or self.layout is None or self.failed:
            return []
        head = self.tasks[0]
        if head.started is not None or self.current != head.seq:
            return []
        target = self.targets[self.layout.waypoint_seq.index(head.seq)]
        if math.dist(self.position, target) > self.config.arrival_m:
            return []
        if t + 1e-6 < head.item.not_before_s:
            self.mode = VehicleMode.waiting
            return []
        head.started, self.mode = t, VehicleMode.serving
        return [TaskEvent(TaskEventKind.started, self.uav.id, t, head.item.task, self.position, self._battery())]

    def _finish(self, task: _Task, t: float) -> list[FleetMessage]:
        out: list[FleetMessage] = []
        if task.started is None:
            task.started = t
            out.append(TaskEvent(TaskEventKind.started, self.uav.id, t, task.item.task, self.position, self._battery()))
        out.append(TaskEvent(TaskEventKind.done, self.uav.id, t, task.item.task, self.position, self._battery()))
        self.done_here.add(task.item.task)
        if self.mode in (VehicleMode.serving, VehicleMode.waiting):
            self.mode = VehicleMode.flying
        return out
