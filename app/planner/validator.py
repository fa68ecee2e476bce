"""An independent plan validator: re-derives safety from the plan, the fleet, the tasks and the
grids, sharing no bookkeeping with the allocator.

Checks: every segment obstacle-free on the inflated grid (escape legs from a start or
home inside the margin on the uninflated grid), capabilities and payload, the load on board within
the payload bay (app/domain/load.py's rule, counted here on its own), energy with the
reserve over the whole flight-model timeline (take-off, legs, hover while waiting, landing),
precedence by time, arrivals and route durations the vehicle can fly (app.domain.flight),
couplings (same UAV, in order), failed UAVs idle, each task at most once and actually
visited, routes end at home, route duration within its limit, and (``accounted``) every task planned or
deferred with a reason, never dropped in silence. On a replan the timeline is the
one the fleet flies: a UAV finishing a service starts its route no earlier than that service
ends (``ready_s``), and work after a completed or still-running task starts no earlier than it
ends (``completed_end_s``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from app.domain import flight
from app.domain.checks import coupled_pairs
from app.domain.energy import EnergyModel, default_energy_model, route_overhead, starts_airborne
from app.domain.fleet import Fleet
from app.domain.grid import UNCERTAIN, OccupancyGrid
from app.domain.load import bay, unit_load
from app.domain.plan import Plan
from app.domain.tasks import Task, TaskKind

TOLERANCE_M = 1e-3
TIME_EPS = 1e-3


@dataclass(frozen=True)
class Violation:
    kind: str  # collision | capability | payload | energy | precedence | coupling | failed_uav | ...
    uav: str | None
    task: str | None
    detail: str

    def __str__(self) -> str:
        who = "/".join(x for x in (self.uav, self.task) if x)
        return f"{self.kind} [{who}]: {self.detail}"


def _sampled_blocked(grid: OccupancyGrid, a: Sequence[float], b: Sequence[float]) -> bool:
    """Dense sampling (a quarter cell apart) of the segment against blocked cells."""
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    n = max(int(math.ceil(length / (grid.resolution_m * 0.25))), 1) + 1
    t = np.linspace(0.0, 1.0, n)
    xs = a[0] + t * (b[0] - a[0])
    ys = a[1] + t * (b[1] - a[1])
    rows, cols = grid.shape
    c = np.clip(np.floor(xs / grid.resolution_m).astype(int), 0, cols - 1)
    r = np.clip(np.floor(ys / grid.resolution_m).astype(int), 0, rows - 1)
    outside = (xs < 0) | (ys < 0) | (xs > cols * grid.resolution_m) | (ys > rows * grid.resolution_m)
    return bool(np.any(grid.cells[r, c] > UNCERTAIN) or np.any(outside))


def validate_plan(
    plan: Plan,
    *,
    fleet: Fleet,
    tasks: Iterable[Task],
    fine: OccupancyGrid,
    raw: OccupancyGrid,
    completed: Iterable[str] = (),
    completed_end_s: dict[str, float] | None = None,
    ready_s: dict[str, float] | None = None,
    max_route_duration_s: float | None = None,
    energy_model: EnergyModel | None = None,
    check_capabilities: bool = True,
    default_standoff_m: float = 2.0,
    accounted: bool = False,
) -> list[Violation]:
    """Every violation of the plan; an empty list means the plan is safe to fly. ``accounted``: every task not
    completed is also either in a route or deferred (a plan of the whole mission, as the planner returns it)."""
    model = energy_model or default_energy_model()
    tasks = list(tasks)
    by_id = {t.id: t for t in tasks}
    done = set(completed)
    done_end = completed_end_s or {}
    out: list[Violation] = []
    where: dict[str, tuple[str, int]] = {}
    first_of = {second: first for first, second in coupled_pairs(tasks)}
    end_of: dict[str, float] = {}
    start_of: dict[str, float] = {}
    for route in plan.routes:
        uav = _uav(fleet, route.uav)
        if uav is None:
            out.append(Violation("unknown_uav", route.uav, None, "route for a UAV not in the fleet"))
            continue
        if not uav.operational and route.tasks:
            out.append(Violation("failed_uav", uav.id, None, f"failed UAV has {len(route.tasks)} tasks"))
        busy_until = (ready_s or {}).get(uav.id)
        if busy_until is not None and route.start_s + TIME_EPS < busy_until:
            out.append(Violation("schedule", uav.id, None,
                                 f"route starts at {route.start_s:.2f} s, its service in progress ends at {busy_until:.2f} s"))
        wps = route.waypoints
        if not wps:
            out.append(Violation("empty_route", uav.id, None, "route has no waypoints"))
            continue
        if math.dist(wps[0][:2], uav.position) > TOLERANCE_M:
            out.append(Violation("start", uav.id, None, f"route starts at {wps[0][:2]}, UAV is at {uav.position}"))
        if math.dist(wps[-1][:2], uav.home_point) > TOLERANCE_M:
            out.append(Violation("not_home", uav.id, None, f"route ends at {wps[-1][:2]}, home is {uav.home_point}"))
        for k, (a, b) in enumerate(zip(wps, wps[1:])):
            grid = fine
            if (k == 0 and fine.code_at(a[:2]) > UNCERTAIN) or (k == len(wps) - 2 and fine.code_at(b[:2]) > UNCERTAIN):
                grid = raw  # escape leg out of / into a start or home inside the margin
            if _sampled_blocked(grid, a, b):
                out.append(Violation("collision", uav.id, None, f"segment {k} {a[:2]} -> {b[:2]} crosses an obstacle"))
        distance = sum(math.dist(a[:2], b[:2]) for a, b in zip(wps, wps[1:]))
        lands = math.dist(wps[-1][:2], uav.home_point) <= TOLERANCE_M
        flies = bool(route.tasks) or distance > TOLERANCE_M or starts_airborne(uav, route.start_s)
        airborne = starts_airborne(uav, route.start_s)
        waits = sum(max(e.start_s - e.arrival_s, 0.0) for e in route.schedule)
        spent = model.travel_energy(uav, distance) + flight.hover_energy(model.profile(uav), waits)
        if flies:
            spent += route_overhead(model, uav, airborne=airborne, lands=lands)[1]
        for k, task_id in enumerate(route.tasks):
            task = by_id.get(task_id)
            if task is None:
                out.append(Violation("unknown_task", uav.id, task_id, "task not in the mission"))
                continue
            if task_id in where:
                out.append(Violation("duplicate", uav.id, task_id, f"also on {where[task_id][0]}"))
            if task_id in done:
                out.append(Violation("repeated_work", uav.id, task_id, "task is already completed"))
            where[task_id] = (uav.id, k)
            spent += model.task_energy(uav, task)
            if check_capabilities and not set(task.capabilities) <= set(uav.capabilities):
                missing = sorted(set(task.capabilities) - set(uav.capabilities))
                out.append(Violation("capability", uav.id, task_id, f"UAV lacks {missing}"))
            if check_capabilities and task.payload_kg > uav.payload_kg + 1e-9:
                out.append(Violation("payload", uav.id, task_id, f"needs {task.payload_kg} kg, carries {uav.payload_kg}"))
            if task.uavs is not None and uav.id not in task.uavs:
                out.append(Violation("not_allowed", uav.id, task_id, f"only {task.uavs} may fly it"))
            wp = route.task_waypoints.get(task_id)
            reach = task.target.extent_m + (task.standoff_m if task.standoff_m is not None else default_standoff_m)
            if wp is None or wp >= len(wps):
                out.append(Violation("not_visited", uav.id, task_id, "no waypoint serves the task"))
            elif math.dist(wps[wp][:2], task.target.position) > reach + TOLERANCE_M:
                out.append(Violation("not_visited", uav.id, task_id,
                                     f"served {math.dist(wps[wp][:2], task.target.position):.2f} m from its target"))
        for entry in route.schedule:
            start_of[entry.task] = entry.start_s
            end_of[entry.task] = entry.end_s
            if entry.start_s + TIME_EPS < entry.arrival_s or entry.end_s + TIME_EPS < entry.start_s:
                out.append(Violation("schedule", uav.id, entry.task, "starts before arrival or ends before start"))
        if [e.task for e in route.schedule] != route.tasks:
            out.append(Violation("schedule", uav.id, None, "schedule order differs from task order"))
        else:
            out.extend(_timing(route, uav, model, by_id, airborne=airborne, lands=lands, flies=flies))
        if check_capabilities:
            out.extend(_payload_bay(uav, [by_id[t] for t in route.tasks if t in by_id], first_of))
        reserve = fleet.reserve_of(uav)
        if uav.battery - spent < reserve - 1e-9:
            out.append(Violation("energy", uav.id, None,
                                 f"lands with {uav.battery - spent:.4f}, reserve is {reserve:.4f}"))
        if max_route_duration_s is not None and route.duration_s > max_route_duration_s + TIME_EPS:
            out.append(Violation("duration", uav.id, None, f"{route.duration_s:.1f} s > {max_route_duration_s:.1f} s"))

    for task_id, (uav_id, _) in where.items():
        task = by_id.get(task_id)
        if task is None:
            continue
        for pred in task.after:
            if pred in done:
                if done_end.get(pred, -math.inf) > start_of.get(task_id, math.inf) + TIME_EPS:
                    out.append(Violation("precedence", uav_id, task_id, f"starts before completed {pred} ended"))
                continue
            if pred not in where:
                out.append(Violation("precedence", uav_id, task_id, f"predecessor {pred} is neither done nor planned"))
            elif end_of.get(pred, math.inf) > start_of.get(task_id, -math.inf) + TIME_EPS:
                out.append(Violation("precedence", uav_id, task_id, f"starts before {pred} ends"))
    if accounted:  # nothing asked is dropped in silence: a unit of a delivery is flown or deferred with a reason
        deferred = {d.task for d in plan.deferred}
        for task in tasks:
            if task.id in done:
                continue
            if task.id not in where and task.id not in deferred:
                out.append(Violation("unaccounted", None, task.id, "neither planned nor deferred with a reason"))
            elif task.id in where and task.id in deferred:
                out.append(Violation("unaccounted", where[task.id][0], task.id, "both planned and deferred"))
    for first, second in coupled_pairs(tasks):
        a, b = where.get(first), where.get(second)
        if a is None and b is None:
            continue
        if first in done and b is not None:
            continue  # first half already flown (its UAV carries the payload)
        if a is None or b is None:
            missing = first if a is None else second
            out.append(Violation("coupling", (a or b)[0], missing, f"coupled pair {first}/{second} is split"))
        elif a[0] != b[0]:
            out.append(Violation("coupling", a[0], second, f"{first} on {a[0]} but {second} on {b[0]}"))
        elif a[1] > b[1]:
            out.append(Violation("coupling", a[0], second, f"{second} is flown before {first}"))
    return out


def _payload_bay(uav, order: list[Task], first_of: dict[str, str]) -> list[Violation]:
    """The load on board never above the UAV's bay (app/domain/load.py's units): a delivery whose pickup this
    route does not fly before it is on board from take-off; a pickup adds its load until its delivery."""
    position = {t.id: k for k, t in enumerate(order)}
    by_id = {t.id: t for t in order}
    carried = {}  # task whose load is on board -> its weight in bay units
    for task in order:
        first = first_of.get(task.id)
        if task.kind == TaskKind.deliver and (first is None or position.get(first, len(order)) > position[task.id]):
            carried[task.id] = unit_load(uav, task)
    second_of = {f: t for t, f in first_of.items()}
    cap = bay(uav)
    out = []
    if sum(carried.values()) > cap:
        out.append(Violation("payload_bay", uav.id, None, f"takes off with {sum(carried.values())} of {cap} bay units"))
    for task in order:
        if task.kind == TaskKind.pickup:
            second = second_of.get(task.id)
            second = second if second in by_id else None
            weight = unit_load(uav, task)
            if second is not None:
                weight = max(weight, unit_load(uav, by_id[second]))
            carried[second or task.id] = weight
            if sum(carried.values()) > cap:
                out.append(Violation("payload_bay", uav.id, task.id,
                                     f"carries {sum(carried.values())} of {cap} bay units after it"))
        elif task.kind == TaskKind.deliver:
            carried.pop(task.id, None)
    return out


def _timing(route, uav, model: EnergyModel, by_id: dict[str, Task], *, airborne: bool, lands: bool,
            flies: bool) -> list[Violation]:
    """Arrivals no earlier than the UAV can fly there (take-off, then stop-to-stop legs of the flight
    model), service times served in full, and a route duration that covers the way home and the
    landing: times are what precedence is checked on, so they must be physically possible."""
    out: list[Violation] = []
    wps = route.waypoints
    profile = model.profile(uav)
    clock, at = route.start_s + (0.0 if airborne or not flies else flight.takeoff_time(profile)), 0
    for entry in route.schedule:
        idx = route.task_waypoints.get(entry.task)
        task = by_id.get(entry.task)
        if idx is None or task is None or idx < at:
            continue
        earliest = clock + flight.leg_time(profile, wps[at : idx + 1])
        if entry.arrival_s + TIME_EPS < earliest:
            out.append(Violation("schedule", uav.id, entry.task,
                                 f"arrives at {entry.arrival_s:.2f} s, cannot be there before {earliest:.2f} s"))
        if entry.end_s - entry.start_s + TIME_EPS < task.service_time_s:
            out.append(Violation("schedule", uav.id, entry.task,
                                 f"served {entry.end_s - entry.start_s:.2f} s of {task.service_time_s:.2f} s"))
        clock, at = max(entry.end_s, earliest), idx
    if flies:
        end = clock + flight.leg_time(profile, wps[at:]) + (flight.landing_time(profile) if lands else 0.0)
        if route.start_s + route.duration_s + 10 * TIME_EPS < end:
            out.append(Violation("schedule", uav.id, None, f"route ends at {route.start_s + route.duration_s:.2f} s, "
                                 f"cannot be done before {end:.2f} s"))
    return out


def _uav(fleet: Fleet, uav_id: str):
    try:
        return fleet.get(uav_id)
    except KeyError:
        return None
