"""Residual mission construction (paper §III-G, eqs. 16-18): S_t = {T^R_t, U_t, P^C_t, M_nav}.

``residual_mission`` turns the execution state into the inputs of an ordinary planning call:
T^R = T \\ (T^C ∪ T^X), UAVs starting where they are with the battery they have, completed
work kept as ``completed`` (so precedence on it is satisfied), relations pruned of cancelled
work, a delivery whose pickup is done (or loaded at home, once its UAV has taken off) pinned to
the UAV carrying the payload, recalled UAVs given no work, and the installed plan as reassignment
reference and warm start.

A service running when the replan lands is not restarted: it is committed. The task counts as
completed at the time its service will end (``release_s``), its UAV is busy until then
(``ready_s``) and starts the residual problem with the service's remaining energy spent. The
schedule and the validator then see the timeline the vehicle will fly.
Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from app.domain.checks import coupled_pairs
from app.domain.energy import route_overhead
from app.domain.execution import ExecutionState, TaskStatus, VehicleMode
from app.domain.fleet import Fleet, UAVState
from app.domain.grid import OccupancyGrid
from app.domain.tasks import Task, TaskKind
from app.planner.feasibility import analyse
from app.planner.problem import PlannerConfig, PlanningProblem

#: battery margin [fraction] under which the exact path home is checked before replanning
HOME_CHECK_MARGIN = 0.1
#: warm-start trimming: straight-line detour factor and battery margin [fraction]
WARM_START_DETOUR = 1.3
WARM_START_MARGIN = 0.02
#: battery [fraction] left above the path home when a UAV returns on its reserve (integer rounding)
HOME_RESERVE_SLACK = 1e-3


@dataclass
class ResidualMission:
    fleet: Fleet  # U_t: current positions, batteries, states (reserves lowered for emergency returns)
    tasks: list[Task]  # T^R, relations rewritten for the residual problem
    completed: set[str]  # T^C as the planner sees it (empty when progress is forgotten)
    previous_assignment: dict[str, str]
    initial_routes: dict[str, list[str]]
    mission_time_s: float
    notes: list[str] = field(default_factory=list)
    ready_s: dict[str, float] = field(default_factory=dict)  # UAV -> end of the service it is finishing [s]
    release_s: dict[str, float] = field(default_factory=dict)  # committed task -> end of its service [s]


@dataclass(frozen=True)
class InService:
    """A service running at replan time: ``uav`` serves ``task`` until ``end_s`` (mission time),
    spending ``energy_left`` (battery fraction) more."""

    task: str
    uav: str
    end_s: float
    energy_left: float


def residual_mission(
    *,
    tasks: list[Task],
    fleet: Fleet,
    state: ExecutionState,
    forget_progress: bool = False,
    home_energy: dict[str, float] | None = None,
    in_service: Iterable[InService] = (),
    grounded: Iterable[str] = (),
) -> ResidualMission:
    """The residual planning inputs at ``state.t``.

    ``forget_progress`` is the §V-D ablation: completed tasks are planned again from scratch
    (no reassignment reference, no warm start). ``home_energy`` (UAV -> battery fraction its
    shortest path home costs) lets a UAV that cannot keep its reserve return on it instead of
    making the whole residual problem infeasible. ``in_service`` are the services to finish
    before the new routes start (ignored when progress is forgotten). ``grounded`` are UAVs that
    have not been seen in the air since they last stood on the ground (a vehicle reported flying at
    its landing spot may still be climbing): their routes start with a take-off, like a landed UAV's.
    """
    notes: list[str] = []
    done = set() if forget_progress else state.completed
    committed = {} if forget_progress else {s.task: s for s in in_service}
    done |= set(committed)
    cancelled = state.cancelled
    residual_ids = [t.id for t in tasks if t.id not in done and t.id not in cancelled]
    keep = set(residual_ids)
    carrier = {} if forget_progress else {
        second: uav.id for uav in state.uavs.values() for second in _deliveries(tasks, uav.carrying)
    }
    for s in committed.values():
        carrier.update({second: s.uav for second in _deliveries(tasks, [s.task])})
    if not forget_progress:
        # a delivery loaded at home (no pickup) is on board the UAV that took off with it: it stays there
        paired = {t for pair in coupled_pairs(tasks) for t in pair}
        for task in tasks:
            owner = state.assignment.get(task.id)
            if (task.kind == TaskKind.deliver and task.id not in paired and task.id in keep and owner is not None
                    and state.uavs[owner].operational and state.uavs[owner].mode != VehicleMode.landed):
                carrier.setdefault(task.id, owner)
    busy = {s.uav: s for s in committed.values()}
    on_ground = set(grounded)

    uavs = []
    for uav in fleet.uavs:
        now = state.uavs[uav.id]
        battery = now.battery - (busy[uav.id].energy_left if uav.id in busy else 0.0)
        update: dict = {"position": now.position, "battery": min(max(battery, 0.0), 1.0),
                        "state": UAVState.operational if now.operational else UAVState.failed}
        if now.mode in (VehicleMode.landed, VehicleMode.failed) or uav.id in on_ground:
            # on the ground wherever it is (restored where it came down), or still climbing from there: its
            # route starts with a whole take-off, later than it flies, never earlier (a successor elsewhere
            # waits for the planned end). Otherwise the position decides (at home: a take-off).
            update["airborne"] = False
        if now.operational and home_energy is not None and uav.id in home_energy:
            need = home_energy[uav.id]
            reserve = fleet.reserve_of(uav)
            if battery - need < reserve:
                if battery < need:
                    update["state"] = UAVState.failed
                    notes.append(f"{uav.id} cannot reach home ({battery:.3f} < {need:.3f}): lands where it is")
                else:
                    update["reserve"] = max(battery - need - HOME_RESERVE_SLACK, 0.0)
                    notes.append(f"{uav.id} returns home on its reserve ({battery:.3f} left, home costs {need:.3f})")
        uavs.append(uav.model_copy(update=update))
    residual_fleet = fleet.model_copy(update={"uavs": uavs})
    available = [u.id for u in uavs if u.operational and not state.uavs[u.id].recalled]

    out: list[Task] = []
    for task in tasks:
        if task.id not in keep:
            continue
        update = {"after": [p for p in task.after if p in keep or p in done]}
        allowed = task.uavs
        if task.pair is not None and task.pair not in keep:
            update["pair"] = None  # the other half is done (or cancelled): this one stands alone
        if task.id in carrier:
            allowed = [carrier[task.id]]
            if state.uavs[carrier[task.id]].recalled or not state.uavs[carrier[task.id]].operational:
                notes.append(f"{task.id}: its payload is on {carrier[task.id]}, which cannot fly it")
        unavailable = [u for u in (allowed or fleet.ids) if u not in available]
        if unavailable:
            allowed = [u for u in (allowed or fleet.ids) if u in available]
            if not allowed:
                allowed = [carrier.get(task.id) or unavailable[0]]  # keeps the task; feasibility defers it
        update["uavs"] = allowed
        out.append(task.model_copy(update=update))

    previous: dict[str, str] = {}
    initial: dict[str, list[str]] = {}
    if not forget_progress:
        # work of a failed or recalled UAV must move anyway: no penalty reference for it
        previous = {t: u for t, u in state.assignment.items() if t in keep and u in available}
        by_id = {t.id: t for t in out}
        for uav in uavs:
            if uav.id in available:
                route = [by_id[t] for t in state.unfinished_of(uav.id) if t in keep]
                initial[uav.id] = [t.id for t in _energy_prefix(uav, residual_fleet.reserve_of(uav), route)]
    return ResidualMission(residual_fleet, out, set(done), previous, initial, state.t, notes,
                           ready_s={s.uav: s.end_s for s in committed.values()},
                           release_s={s.task: s.end_s for s in committed.values()})


def _energy_prefix(uav, reserve: float, route: list[Task]) -> list[Task]:
    """The longest prefix of ``route`` a UAV can still fly and get home from with its reserve, on a
    conservative estimate (straight lines times ``WARM_START_DETOUR``, plus ``WARM_START_MARGIN``).
    A warm start the solver cannot read back costs it its whole first-solution phase."""
    budget = uav.battery - reserve - WARM_START_MARGIN
    spent, here, keep = 0.0, uav.position, 0
    for k, task in enumerate(route):
        spent += uav.energy_per_m * WARM_START_DETOUR * math.dist(here, task.target.position) + task.service_energy
        here = task.target.position
        if spent + uav.energy_per_m * WARM_START_DETOUR * math.dist(here, uav.home_point) > budget:
            break
        keep = k + 1
    prefix = route[:keep]
    # a coupling cut in half cannot be read back as a solution: keep both halves or neither
    ids = {t.id for t in prefix}
    return [t for t in prefix if t.pair is None or t.pair in ids or t.pair not in {r.id for r in route}]


def _deliveries(tasks: list[Task], pickups: list[str]) -> list[str]:
    """Second halves of the couplings whose first half is in ``pickups``."""
    firsts = set(pickups)
    return [second for first, second in coupled_pairs(tasks) if first in firsts]


def home_leg_energy(
    fleet: Fleet, *, grid: OccupancyGrid, fine: OccupancyGrid, raw: OccupancyGrid, config: PlannerConfig,
) -> dict[str, float]:
    """Battery fraction of the shortest path home, for operational UAVs low enough for it to
    matter (battery within ``HOME_CHECK_MARGIN`` plus three times the straight line of their reserve)."""
    low = [u for u in fleet.uavs if u.operational and u.battery - fleet.reserve_of(u)
           < HOME_CHECK_MARGIN + 3 * u.energy_per_m * math.dist(u.position, u.home_point)]
    if not low:
        return {}
    sub = fleet.model_copy(update={"uavs": low})
    problem = PlanningProblem(fleet=sub, tasks=[], grid=grid, fine=fine, raw=raw)
    feas = analyse(problem, config)
    model = problem.energy_model
    out = {}
    for uav in low:
        d = feas.distance(("start", uav.id), ("home", uav.id))
        landing = route_overhead(model, uav, airborne=True)[1]  # the way home ends with a landing
        out[uav.id] = model.travel_energy(uav, d) + landing if math.isfinite(d) else math.inf
    return out


def affected_tasks(state: ExecutionState, uav_id: str) -> list[str]:
    """Unfinished work assigned to ``uav_id``: what a failure or battery event on it puts at risk."""
    return [t for t in state.unfinished_of(uav_id) if state.status.get(t) in (TaskStatus.pending, TaskStatus.active)]
