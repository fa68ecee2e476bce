"""The mission emulator: a real fleet backend with time-stepped kinematics and a battery model.

Each vehicle flies the flight model of :mod:`app.domain.flight` (the one the planner schedules
with): it takes off when it starts from the ground, flies its uploaded waypoints leg by leg from
stop to stop (every task waypoint is a stop) with the model's speed profile and corner speeds,
spends energy per metre flown and per second hovered, waits at a task until its scheduled start,
serves it for its service time spending the task's energy, and lands at home. Motion inside a step
is evaluated from the profile, so task times do not depend on the step; the step only sets how
often the clock yields (and, in real-time mode, sleeps). ``speedup = 0`` runs as fast as possible
(tests, benchmarks); ``speedup = 20`` flies 20 simulated seconds per wall second (demos).
Waits are on the clock (the schedule's start times), not on other vehicles' reports. A route
uploaded while a service runs replaces it, unless its first item is that service at waypoint 0:
then the service goes on for the item's (remaining) time, without a second ``started``.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from app.domain import flight
from app.domain.energy import EnergyModel, default_energy_model, starts_airborne
from app.domain.execution import FleetMessage, RouteUpload, TaskEvent, TaskEventKind, TaskItem, Telemetry, VehicleMode
from app.domain.fleet import UAV, Fleet, Point2
from app.errors import FleetError, NotFoundError
from app.fleet.backend import Listener

HOME_TOLERANCE_M = 1e-3
MOVING = (VehicleMode.flying, VehicleMode.serving, VehicleMode.waiting)


@dataclass
class _Vehicle:
    uav: UAV
    position: Point2
    battery: float
    mode: VehicleMode = VehicleMode.landed
    waypoints: list[Point2] = field(default_factory=list)
    reached: int = 0  # index of the last waypoint reached
    items: list[TaskItem] = field(default_factory=list)  # still to serve, in route order
    current: TaskItem | None = None
    service_left_s: float = 0.0
    odometer_m: float = 0.0
    battery_out: bool = False
    airborne: bool = False
    phase: str | None = None  # "takeoff" | "land" while one runs
    phase_left_s: float = 0.0
    phase_rate: float = 0.0  # battery fraction per second of the vertical phase
    leg: list[flight.Move] | None = None  # speed profile from the last stop to the next
    leg_index: int = 0  # move of ``leg`` being flown (joins waypoints reached and reached + 1)
    move_s: float = 0.0  # time into that move [s]


class MissionEmulator:
    """In-process fleet backend (see :class:`app.fleet.backend.FleetBackend`)."""

    def __init__(
        self,
        fleet: Fleet,
        *,
        energy_model: EnergyModel | None = None,
        step_s: float = 0.25,
        telemetry_period_s: float = 1.0,
        speedup: float = 0.0,
        start_s: float = 0.0,
    ) -> None:
        if step_s <= 0 or speedup < 0:
            raise FleetError(f"emulator needs step_s > 0 and speedup >= 0, got {step_s}, {speedup}")
        self._model = energy_model or default_energy_model()
        self._step_s = step_s
        self._telemetry_period_s = telemetry_period_s
        self._speedup = speedup
        self._t = start_s
        self._next_telemetry = start_s
        self._running = False
        self._listeners: list[Listener] = []
        # Resumed mid-mission (start_s > 0) away from home, a vehicle is in the air (as the planner assumes).
        self._vehicles = {
            u.id: _Vehicle(u, u.position, u.battery, VehicleMode.landed if u.operational else VehicleMode.failed,
                           airborne=starts_airborne(u, start_s))
            for u in fleet.uavs
        }

    # --- FleetBackend ------------------------------------------------------------------------

    @property
    def now_s(self) -> float:
        return self._t

    async def upload(self, route: RouteUpload) -> None:
        v = self._vehicle(route.uav)
        if v.mode == VehicleMode.failed:
            raise FleetError(f"UAV {route.uav!r} has failed and cannot take a route")
        if len(route.waypoints) < 1:
            raise FleetError(f"route for {route.uav!r} has no waypoints")
        serving = v.current if v.mode == VehicleMode.serving else None
        # The route was planned from a snapshot; fly from where the vehicle really is.
        v.waypoints = [v.position, *((w[0], w[1]) for w in route.waypoints[1:])]
        v.reached = 0
        v.items = sorted(route.items, key=lambda item: item.waypoint)
        v.current = None
        v.service_left_s = 0.0
        v.leg = None
        if v.phase == "land":  # a new route while landing: climb back into the mission
            v.phase = None
        if serving is not None and v.items and v.items[0].task == serving.task and v.items[0].waypoint == 0:
            # The new route opens with the rest of the service in progress: go on serving, don't restart it.
            v.current = v.items.pop(0)
            v.service_left_s = v.current.service_s
            v.mode = VehicleMode.serving
        elif self._running:
            self._begin(v)

    async def start(self) -> None:
        self._running = True
        for v in self._vehicles.values():
            if v.mode != VehicleMode.failed and v.waypoints:
                self._begin(v)

    def _begin(self, v: _Vehicle) -> None:
        """Fly the uploaded route; from the ground that starts with a take-off (unless there is nothing to fly)."""
        v.mode = VehicleMode.flying
        moves = v.items or flight.path_length(v.waypoints) > HOME_TOLERANCE_M
        if not v.airborne and v.phase is None and moves:
            profile = self._model.profile(v.uav)
            v.phase, v.phase_left_s = "takeoff", flight.takeoff_time(profile)
            v.phase_rate = flight.takeoff_energy(profile) / v.phase_left_s if v.phase_left_s > 0 else 0.0

    async def hold(self, uav_id: str) -> None:
        v = self._vehicle(uav_id)
        if v.mode in MOVING:
            v.mode = VehicleMode.holding
        v.waypoints, v.items, v.current, v.leg = [v.position], [], None, None

    async def return_home(self, uav_id: str) -> None:
        v = self._vehicle(uav_id)
        await self.upload(RouteUpload(uav_id, ((*v.position, 0.0), (*v.uav.home_point, 0.0))))
        self._begin(v)

    async def advance(self, until_s: float) -> float:
        wall0, sim0 = time.perf_counter(), self._t
        ticks = 0
        while self._t < until_s - 1e-9:
            if not self._running or not any(v.mode in MOVING for v in self._vehicles.values()):
                if self._speedup > 0:
                    await asyncio.sleep((until_s - self._t) / self._speedup)
                self._t = until_s
                self._publish_telemetry(force=True)
                break
            dt = min(self._step_s, until_s - self._t)
            for v in self._vehicles.values():
                self._step(v, self._t, dt)
            self._t += dt
            self._publish_telemetry()
            ticks += 1
            if self._speedup > 0:
                lag = (self._t - sim0) / self._speedup - (time.perf_counter() - wall0)
                await asyncio.sleep(max(lag, 0.0))
            else:
                await asyncio.sleep(0)  # let live events (and other missions) in
        return self._t

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener) if listener in self._listeners else None

    def snapshot(self) -> dict[str, Telemetry]:
        return {uid: self._telemetry(v) for uid, v in self._vehicles.items()}

    # --- FaultInjection ----------------------------------------------------------------------

    def inject_failure(self, uav_id: str) -> None:
        v = self._vehicle(uav_id)
        self._fail(v, self._t)

    def set_battery(self, uav_id: str, battery: float) -> None:
        self._vehicle(uav_id).battery = min(max(battery, 0.0), 1.0)

    def restore(self, uav_id: str, battery: float | None = None) -> None:
        v = self._vehicle(uav_id)
        if battery is not None:
            v.battery = battery
        v.battery_out = False
        if v.mode == VehicleMode.failed:
            v.mode = VehicleMode.landed
            v.waypoints, v.items, v.current, v.leg = [v.position], [], None, None
            v.airborne, v.phase = False, None

    # --- kinematics --------------------------------------------------------------------------

    def _step(self, v: _Vehicle, now: float, dt: float) -> None:
        """Fly, wait and serve for ``dt`` seconds of mission time starting at ``now``."""
        profile = self._model.profile(v.uav)
        left = dt
        while left > 1e-12 and v.mode in MOVING:
            if v.phase is not None:  # take-off or landing: hover-rate energy, position fixed
                use = self._affordable(v, min(v.phase_left_s, left), v.phase_rate)
                v.battery -= v.phase_rate * use
                v.phase_left_s -= use
                now, left = now + use, left - use
                if self._depleted(v, now):
                    return
                if v.phase_left_s <= 1e-9:
                    landing, v.phase = v.phase == "land", None
                    v.airborne = not landing
                    if landing:
                        v.mode = VehicleMode.landed
                        self._emit(TaskEvent(TaskEventKind.landed, v.uav.id, now, None, v.position, v.battery))
                        return
                continue
            if v.current is not None:
                item = v.current
                if v.mode == VehicleMode.waiting:
                    wait = item.not_before_s - now
                    if wait > 1e-9:
                        rate = profile.hover_energy_per_s
                        use = self._affordable(v, min(wait, left), rate)
                        v.battery -= rate * use
                        now, left = now + use, left - use
                        if self._depleted(v, now):
                            return
                        continue
                    v.mode = VehicleMode.serving
                    v.service_left_s = item.service_s
                    self._emit(TaskEvent(TaskEventKind.started, v.uav.id, now, item.task, v.position, v.battery))
                use = min(v.service_left_s, left)
                share = use / item.service_s if item.service_s > 0 else 1.0
                v.battery -= item.energy * share
                v.service_left_s -= use
                now, left = now + use, left - use
                if v.service_left_s <= 1e-9:
                    v.current = None
                    v.mode = VehicleMode.flying
                    self._emit(TaskEvent(TaskEventKind.done, v.uav.id, now, item.task, v.position, v.battery))
                if self._depleted(v, now):
                    return
                continue
            if v.items and v.items[0].waypoint <= v.reached:
                v.current = v.items.pop(0)
                v.mode = VehicleMode.waiting
                v.leg = None  # a task waypoint is a stop: the next leg starts from rest
                continue
            if v.reached < len(v.waypoints) - 1:
                if v.leg is None:
                    stop = min((it.waypoint for it in v.items if it.waypoint > v.reached), default=len(v.waypoints) - 1)
                    v.leg, v.leg_index, v.move_s = flight.leg_moves(profile, v.waypoints[v.reached : stop + 1]), 0, 0.0
                move = v.leg[v.leg_index]
                start, target = v.waypoints[v.reached], v.waypoints[v.reached + 1]
                use = min(move.duration - v.move_s, left)
                s0, s1 = move.distance_at(v.move_s), move.distance_at(v.move_s + use)
                cost = self._model.travel_energy(v.uav, s1 - s0)
                if cost > v.battery and cost > 0:  # the battery runs out on this stretch
                    use, v.battery_out = use * v.battery / cost * (1 - 1e-12), True
                    s1 = move.distance_at(v.move_s + use)
                    cost = self._model.travel_energy(v.uav, s1 - s0)
                v.move_s += use
                if v.move_s >= move.duration - 1e-12 and not v.battery_out:
                    v.position, v.reached = target, v.reached + 1
                    v.leg_index, v.move_s = v.leg_index + 1, 0.0
                    if v.leg_index >= len(v.leg):
                        v.leg = None
                else:
                    f = s1 / move.length if move.length > 0 else 1.0
                    v.position = (start[0] + f * (target[0] - start[0]), start[1] + f * (target[1] - start[1]))
                v.odometer_m += s1 - s0
                v.battery -= cost
                now, left = now + use, left - use
                if self._depleted(v, now):
                    return
                continue
            # end of route
            if math.dist(v.position, v.uav.home_point) <= HOME_TOLERANCE_M:
                if v.airborne:
                    v.phase, v.phase_left_s = "land", flight.landing_time(profile)
                    v.phase_rate = flight.landing_energy(profile) / v.phase_left_s if v.phase_left_s > 0 else 0.0
                    continue
                v.mode = VehicleMode.landed
                self._emit(TaskEvent(TaskEventKind.landed, v.uav.id, now, None, v.position, v.battery))
            else:
                v.mode = VehicleMode.holding
            return

    def _affordable(self, v: _Vehicle, use: float, rate: float) -> float:
        """``use`` [s], or the part of it the battery lasts at ``rate`` [fraction/s] (then it runs out)."""
        if rate * use > v.battery and rate > 0:
            v.battery_out = True
            return v.battery / rate * (1 - 1e-12)
        return use

    def _depleted(self, v: _Vehicle, now: float) -> bool:
        if v.battery > 1e-9 and not v.battery_out:
            return False
        v.battery = 0.0
        self._fail(v, now)
        return True

    def _fail(self, v: _Vehicle, now: float) -> None:
        if v.mode == VehicleMode.failed:
            return
        v.mode = VehicleMode.failed
        v.waypoints, v.items, v.current, v.leg, v.phase = [v.position], [], None, None, None
        self._emit(TaskEvent(TaskEventKind.failed, v.uav.id, now, None, v.position, v.battery))

    # --- publishing --------------------------------------------------------------------------

    def _telemetry(self, v: _Vehicle) -> Telemetry:
        return Telemetry(v.uav.id, self._t, v.position, round(v.battery, 9), v.mode, v.odometer_m)

    def _publish_telemetry(self, force: bool = False) -> None:
        if not force and self._t + 1e-9 < self._next_telemetry:
            return
        self._next_telemetry = self._t + self._telemetry_period_s
        for v in self._vehicles.values():
            self._emit(self._telemetry(v))

    def _emit(self, message: FleetMessage) -> None:
        for listener in list(self._listeners):
            listener(message)

    def _vehicle(self, uav_id: str) -> _Vehicle:
        try:
            return self._vehicles[uav_id]
        except KeyError:
            raise NotFoundError(f"unknown UAV {uav_id!r} (fleet has {sorted(self._vehicles)})") from None
