"""Route expansion: grid paths per leg, collision-safe smoothing, schedule with waits, altitude.

Smoothing is greedy line-of-sight shortcutting on the inflated image-resolution grid.
A start or home that sits inside the inflation margin keeps its original escape leg
(checked against the uninflated grid when it was anchored). The schedule is recomputed
from the smoothed legs with the flight model (:mod:`app.domain.flight`: take-off, stop-to-stop legs with
corner speeds, landing); a task waits until every predecessor on any UAV has ended, hovering, and a
UAV finishing a service at replan time starts its route when that service ends.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from app.domain import flight
from app.domain.checks import precedence_edges
from app.domain.energy import route_overhead, starts_airborne
from app.domain.grid import OccupancyGrid
from app.domain.plan import Route, ScheduleEntry
from app.planner.feasibility import Feasibility

Point = tuple[float, float]


def leg_points(feas: Feasibility, a: tuple[str, str], b: tuple[str, str]) -> list[Point]:
    """Polyline [m] of the planned leg between two anchors, before smoothing: lead out of ``a`` to its
    cell centre, the grid path, the lead from ``b``'s cell centre into ``b`` (as ``distance_matrix`` costs it)."""
    anchor_a, anchor_b = feas._anchor(a), feas._anchor(b)
    assert anchor_a is not None and anchor_b is not None
    if feas.config.straight_line_costs or feas.paths is None:
        return _dedupe([anchor_a.point, anchor_b.point])
    if anchor_a.cell == anchor_b.cell and not (anchor_a.lead or anchor_b.lead):
        return _dedupe([anchor_a.point, anchor_b.point])
    grid = feas.problem.grid
    cols = grid.shape[1]
    if anchor_a.cell == anchor_b.cell:
        cells = [anchor_a.cell]
    elif a in feas.source_row:
        cells = feas.paths.cells_path(feas.source_row[a], anchor_b.cell)
    else:
        cells = feas.paths.cells_path(feas.source_row[b], anchor_a.cell)[::-1]
    centres = [grid.center_of(divmod(c, cols)) for c in cells]
    lead_a = anchor_a.lead_points(centres[0])
    lead_b = anchor_b.lead_points(centres[-1])[::-1]
    return _dedupe([*lead_a, *centres, *lead_b])


def flown_leg(feas: Feasibility, a: tuple[str, str], b: tuple[str, str]) -> list[Point]:
    """The smoothed polyline [m] the UAV flies from anchor ``a`` to ``b``, memoised on ``feas`` (anchors and
    paths are fixed once built): the idle-UAV pass times route legs on it, and expansion reuses it."""
    cache = feas.__dict__.setdefault("_flown_legs", {})
    leg = cache.get((a, b))
    if leg is None:
        leg = cache[(a, b)] = smooth(leg_points(feas, a, b), feas.problem.fine)
    return leg


def _dedupe(points: Sequence[Point]) -> list[Point]:
    out: list[Point] = []
    for p in points:
        if not out or math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) > 1e-9:
            out.append((float(p[0]), float(p[1])))
    return out if len(out) > 1 else out * 2 if out else out


def smooth(points: Sequence[Point], fine: OccupancyGrid) -> list[Point]:
    """Greedy line-of-sight shortcutting: from each kept point jump to the furthest point still
    in sight on ``fine``. Segments that already existed are always allowed (they were checked
    when planned), so smoothing can only remove corners, never add collisions."""
    pts = _turning_points(points)
    if len(pts) <= 2:
        return pts
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = i + 1
        # Endpoints inside the inflation margin keep their escape leg.
        if fine.code_at(pts[i]) <= 1:
            while j + 1 < len(pts) and fine.code_at(pts[j + 1]) <= 1 and fine.segment_free(pts[i], pts[j + 1]):
                j += 1
        out.append(pts[j])
        i = j
    return out


def _turning_points(points: Sequence[Point]) -> list[Point]:
    """Drop interior points that lie on a straight run (grid paths are mostly such runs)."""
    pts = list(points)
    if len(pts) <= 2:
        return pts
    out = [pts[0]]
    for prev, cur, nxt in zip(pts, pts[1:], pts[2:]):
        cross = (cur[0] - prev[0]) * (nxt[1] - cur[1]) - (cur[1] - prev[1]) * (nxt[0] - cur[0])
        if abs(cross) > 1e-9:
            out.append(cur)
    out.append(pts[-1])
    return out


def polyline_length(points: Sequence[Point]) -> float:
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:]))


def expand_routes(feas: Feasibility, routes: dict[str, list[str]], *, start_s: float = 0.0) -> list[Route]:
    """Waypoints, distances, energy and a precedence-consistent schedule for every route."""
    problem = feas.problem
    model = problem.energy_model
    legs: dict[str, list[list[Point]]] = {}
    for uav_id, order in routes.items():
        keys = [("start", uav_id), *(("task", t) for t in order), ("home", uav_id)]
        legs[uav_id] = [flown_leg(feas, a, b) for a, b in zip(keys, keys[1:])]

    schedule = compute_schedule(feas, routes, legs, start_s=start_s)
    out: list[Route] = []
    for uav_id, order in routes.items():
        uav = problem.fleet.get(uav_id)
        profile = model.profile(uav)
        waypoints: list[Point] = [legs[uav_id][0][0]]
        task_wp: dict[str, int] = {}
        for k, leg in enumerate(legs[uav_id]):
            waypoints.extend(leg[1:])
            if k < len(order):
                task_wp[order[k]] = len(waypoints) - 1
        home = uav.home_point
        lands = math.hypot(waypoints[-1][0] - home[0], waypoints[-1][1] - home[1]) < 1e-6
        distance = sum(polyline_length(leg) for leg in legs[uav_id])
        waits = sum(schedule[t].start_s - schedule[t].arrival_s for t in order)
        landing_s = route_overhead(model, uav, airborne=True, lands=lands)[0]
        energy = (model.travel_energy(uav, distance) + sum(model.task_energy(uav, problem.task(t)) for t in order)
                  + route_overhead(model, uav, airborne=starts_airborne(uav, start_s), lands=lands)[1]
                  + flight.hover_energy(profile, waits))
        last_leg = legs[uav_id][-1]
        begin_s = problem.ready_s.get(uav_id, start_s)  # later when it finishes a service first
        depart = schedule[order[-1]].end_s if order else begin_s + _takeoff_s(model, uav, start_s)
        end_s = depart + flight.leg_time(profile, last_leg) + landing_s
        if not order and distance < 1e-6 and not starts_airborne(uav, start_s):
            energy, end_s = 0.0, begin_s  # idle at home: it stays on the ground
        out.append(Route(
            uav=uav_id,
            tasks=list(order),
            schedule=[schedule[t] for t in order],
            waypoints=[(x, y, uav.altitude_m) for x, y in waypoints],
            task_waypoints=task_wp,
            distance_m=round(distance, 3),
            energy=round(energy, 6),
            battery_at_home=round(uav.battery - energy, 6),
            duration_s=round(end_s - begin_s, 3),
            ends_at_home=lands,
            start_s=begin_s,
        ))
    return out


def compute_schedule(
    feas: Feasibility, routes: dict[str, list[str]], legs: dict[str, list[list[Point]]], *, start_s: float
) -> dict[str, ScheduleEntry]:
    """Arrival, start and end [s, mission time] of every planned task; a task starts when its UAV
    has arrived and every planned or committed predecessor has ended (fixpoint over routes)."""
    problem = feas.problem
    model = problem.energy_model
    preds, released = wait_inputs(feas, routes)
    leg_s = {u: [flight.leg_time(model.profile(problem.fleet.get(u)), leg) for leg in legs[u][: len(order)]]
             for u, order in routes.items()}
    departs = {u: problem.ready_s.get(u, start_s) + _takeoff_s(model, problem.fleet.get(u), start_s) for u in routes}
    times = wait_schedule(feas, routes, leg_s, departs, preds, released, round_up=_ms_up)
    return {t: ScheduleEntry(task=t, arrival_s=round(arrival, 3), start_s=start, end_s=finish)
            for t, (arrival, start, finish) in times.items()}


def wait_inputs(feas: Feasibility, routes: dict[str, list[str]]) -> tuple[dict[str, list[str]], dict[str, list[float]]]:
    """(planned predecessors, release times [s] of committed predecessors) of every planned task."""
    problem = feas.problem
    planned = {t for order in routes.values() for t in order}
    preds: dict[str, list[str]] = {}
    # Without dependency reasoning (ablation) nobody waits: the validator counts what breaks.
    edges = [] if feas.config.ignore_capabilities else precedence_edges(problem.tasks)
    for before, after in edges:
        if before in planned and after in planned:
            preds.setdefault(after, []).append(before)
    released = {t: [problem.release_s[p] for p in problem.task(t).after if p in problem.release_s] for t in planned}
    return preds, released


def wait_schedule(feas: Feasibility, routes: dict[str, list[str]], leg_s: dict[str, Sequence[float]],
                  departs: dict[str, float], preds: dict[str, list[str]], released: dict[str, list[float]], *,
                  round_up: Callable[[float], float] | None = None) -> dict[str, tuple[float, float, float]]:
    """(arrival, start, end) [s, mission time] of every task of ``routes``, with precedence waits: route
    ``u`` leaves at ``departs[u]`` and takes ``leg_s[u][k]`` into its k-th task; a task starts when its
    UAV has arrived, its committed predecessors' ``released`` times have passed and its planned
    predecessors ``preds`` have ended (a fixpoint over routes). ``round_up`` rounds every start and end
    (the plan's schedule: up to the millisecond). One implementation for the plan's schedule
    (:func:`compute_schedule`, on flown polylines) and the idle-UAV pass's flown ends
    (:func:`app.planner.relocation._flown_ends`, on its leg-time matrices)."""
    problem = feas.problem
    planned = {t for order in routes.values() for t in order}
    service = {t: problem.task(t).service_time_s for t in planned}
    gated = {t for t in planned if released.get(t) or preds.get(t)}  # the tasks that may wait
    end: dict[str, float] = {}
    times: dict[str, tuple[float, float, float]] = {}
    for _ in range(len(planned) + 2):
        changed = False
        for uav_id, order in routes.items():
            clock = departs.get(uav_id, 0.0)
            for k, task_id in enumerate(order):
                start = arrival = clock + leg_s[uav_id][k]
                if task_id in gated:
                    start = max([arrival, *released.get(task_id, ()),
                                 *(end.get(p, math.inf if p in planned else 0.0) for p in preds.get(task_id, ()))])
                    if not math.isfinite(start):
                        start = arrival  # predecessor not reached yet in this sweep
                if round_up is not None:
                    start = round_up(start)  # the executor waits for start_s: never before it can really begin
                finish = start + service[task_id]
                if round_up is not None:
                    finish = round_up(finish)
                if end.get(task_id) != finish:
                    changed = True
                end[task_id] = finish
                times[task_id] = (arrival, start, finish)
                clock = finish
        if not changed:
            return times
    raise RuntimeError("precedence across routes does not settle: cyclic wait between UAVs")


def _takeoff_s(model, uav, start_s: float) -> float:
    """Take-off time [s] of a route starting at ``start_s`` (none when it starts in the air)."""
    return 0.0 if starts_airborne(uav, start_s) else flight.takeoff_time(model.profile(uav))


def _ms_up(t: float) -> float:
    """``t`` [s] rounded up to the millisecond the schedule is written in: a task's start and end are
    then never earlier than the flight reaches them, so a successor waiting for a rounded end never
    starts before its predecessor has really ended."""
    return math.ceil(t * 1000.0 - 1e-6) / 1000.0
