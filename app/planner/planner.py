"""The planning pipeline: feasibility -> allocation -> repair -> payload bays -> expansion -> deferred reasons.

``plan_mission`` never raises for an infeasible instance: it returns the maximum feasible
partial plan with a reason for every task left out. The caller validates the plan
independently (``validator.validate_plan``) before returning or installing it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from app.domain.checks import coupled_pairs, precedence_edges
from app.domain.load import LOAD_KINDS, BayProfile, over_capacity
from app.domain.plan import DeferReason, Deferred, Plan
from app.domain.tasks import TaskKind
from app.planner.allocation import Allocation, allocate
from app.planner.deconfliction import deconflict
from app.planner.feasibility import Feasibility, analyse
from app.planner.insertion import insert_missing
from app.planner.problem import PlannerConfig, PlanningProblem
from app.planner.rebalance import use_idle_uavs
from app.planner.routes import expand_routes


@dataclass
class PlanOutcome:
    plan: Plan
    feasibility: Feasibility
    allocation: Allocation
    timings: dict[str, float] = field(default_factory=dict)
    idle_moves: int = 0  # stretches of the longest route moved to idle UAVs (rebalance.py)


def repair_dependencies(problem: PlanningProblem, routes: dict[str, list[str]]) -> dict[str, str]:
    """Remove planned tasks whose predecessor is neither completed nor planned (the solver's
    precedence is vacuous when a node is dropped), and halves of split couplings, to a fixpoint.
    Returns removed task -> the task it needed."""
    removed: dict[str, str] = {}
    edges = precedence_edges(problem.tasks)
    pairs = coupled_pairs(problem.tasks)
    while True:
        planned = {t for order in routes.values() for t in order}
        drop: dict[str, str] = {}
        for before, after in edges:
            if after in planned and before not in planned and before not in problem.completed:
                drop.setdefault(after, before)
        for a, b in pairs:
            for x, y in ((a, b), (b, a)):
                if x in planned and y not in planned and y not in problem.completed:
                    drop.setdefault(x, y)
        if not drop:
            return removed
        removed.update(drop)
        for uav_id, route in routes.items():
            routes[uav_id] = [t for t in route if t not in drop]


def fit_payload_bays(problem: PlanningProblem, routes: dict[str, list[str]]) -> dict[str, str]:
    """Remove, route by route, the load that overfills a UAV's payload bay (app/domain/load.py), a coupling's two
    halves together, until every route fits. The allocation's load dimension and cheapest insertion keep bays
    already; this is the guarantee behind them (a lone pickup before a delivery loaded at home is the case the
    dimension's free start load cannot see). Returns removed task -> why."""
    partner = {}
    for first, second in coupled_pairs(problem.tasks):
        partner[first], partner[second] = second, first
    removed: dict[str, str] = {}
    for uav_id, route in routes.items():
        uav = problem.fleet.get(uav_id)
        while route and (k := over_capacity(uav, [problem.task(t) for t in route], partner)) is not None:
            order = [problem.task(t) for t in route]
            if k < 0:  # overfull at take-off: the last delivery carried from home goes
                before = {t: i for i, t in enumerate(route)}
                victim = next(t.id for t in reversed(order) if t.kind == TaskKind.deliver
                              and before.get(partner.get(t.id, ""), len(route)) > before[t.id])
            else:  # the latest load taken on up to the overfull point
                victim = next(t.id for t in reversed(order[: k + 1]) if t.kind in LOAD_KINDS)
            drop = {victim, partner.get(victim, victim)}
            for t in drop:
                removed[t] = f"{uav_id}'s payload bay is full there"
            route[:] = [t for t in route if t not in drop]
    return removed


def _fits_somewhere(problem: PlanningProblem, uav, route: list[str], task_id: str,
                    pairs: list[tuple[str, str]], partner: dict[str, str]) -> bool:
    """Whether ``task_id`` (with its coupling's other half next to it, in the coupling's order) fits ``uav``'s bay
    anywhere in ``route``."""
    block = [task_id]
    for first, second in pairs:
        if task_id in (first, second) and partner[task_id] not in route:
            block = [first, second]
            break
    profile = BayProfile(uav, [problem.task(t) for t in route], partner)
    return profile.fits_anywhere([problem.task(t) for t in block], partner)


def dropped_reason(feas: Feasibility, routes: dict[str, list[str]], task_id: str,
                   timed_out: bool) -> tuple[DeferReason, str]:
    """Why a plannable task is not in any route, from the routes' remaining budgets and whether the
    wall-time limit ended the search."""
    problem = feas.problem
    task = problem.task(task_id)
    if not task.required:
        return DeferReason.dropped_optional, "optional work dropped to keep required work and budgets"
    model = problem.energy_model
    energy_blocked = time_blocked = 0
    candidates = feas.feasible_uavs(task_id)
    if task.kind in LOAD_KINDS and candidates:
        pairs = coupled_pairs(problem.tasks)
        partner = {a: b for a, b in pairs} | {b: a for a, b in pairs}
        mine = [p for p in pairs if task_id in p]
        if not any(_fits_somewhere(problem, problem.fleet.get(u), routes.get(u, []), task_id, mine, partner)
                   for u in candidates):
            return DeferReason.payload_capacity, ("every capable UAV's payload bay is full on its route (a route is one "
                                                  "trip: a load taken at home is not topped up mid-mission)")
    for uav_id in candidates:
        uav = problem.fleet.get(uav_id)
        keys = [("start", uav_id), *(("task", t) for t in routes.get(uav_id, [])), ("home", uav_id)]
        legs = [feas.distance(a, b) for a, b in zip(keys, keys[1:])]
        length = sum(legs)
        best_extra = min(
            feas.distance(a, ("task", task_id)) + feas.distance(("task", task_id), b) - legs[k]
            for k, (a, b) in enumerate(zip(keys, keys[1:]))
        )
        spent = model.travel_energy(uav, length + best_extra) + model.task_energy(uav, task) + sum(
            model.task_energy(uav, problem.task(t)) for t in routes.get(uav_id, []))
        duration = model.travel_time(uav, length + best_extra) + task.service_time_s + sum(
            problem.task(t).service_time_s for t in routes.get(uav_id, []))
        if uav.battery - spent < problem.fleet.reserve_of(uav):
            energy_blocked += 1
        elif duration > feas.config.max_route_duration_s:
            time_blocked += 1
    if candidates and energy_blocked == len(candidates):
        return DeferReason.insufficient_energy, "no capable UAV has the energy left for it on top of its route"
    if candidates and energy_blocked + time_blocked == len(candidates):
        return DeferReason.over_time_limit, "every capable UAV would exceed the maximum route duration"
    if timed_out:
        return DeferReason.over_time_limit, ("the solver's time limit ended before it was placed; raise "
                                             "AGENTICSWARM_SOLVER_SAFETY_TIME_LIMIT_S (or the limit of AGENTICSWARM_SOLVER_STOP=time)")
    # the search finished and cheapest insertion found no place: for a task in a relation the
    # positions its predecessors or partner allow are full; otherwise it misses the energy margin
    if task.after or task.pair or any(task_id in t.after or t.pair == task_id for t in problem.tasks):
        return DeferReason.dependency_unmet, "no route has room for it where its predecessors or partner allow"
    return DeferReason.insufficient_energy, "no capable UAV keeps its reserve with it on top of its route"


def plan_mission(problem: PlanningProblem, config: PlannerConfig) -> PlanOutcome:
    """Plan every task that can be flown; defer the rest with reasons."""
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    feas = analyse(problem, config)
    timings["feasibility_s"] = time.perf_counter() - t0

    allocation = allocate(feas, config)
    timings["allocation_build_s"] = allocation.build_s
    timings["allocation_solve_s"] = allocation.solve_s
    routes = {u: list(order) for u, order in allocation.routes.items()}
    removed = repair_dependencies(problem, routes) if not config.ignore_capabilities else {}
    # whatever still fits goes in by cheapest insertion, so a task left out is blocked by energy or
    # duration on every capable UAV (a derived reason), not by where the search happened to stop
    planned = {t for order in routes.values() for t in order}
    missing = [t for t in feas.plannable if t not in planned and t not in removed]
    if missing and routes:
        routes = insert_missing(feas, routes, missing, config.max_route_duration_s,
                                with_precedence=not config.ignore_capabilities)
        removed.update(repair_dependencies(problem, routes) if not config.ignore_capabilities else {})
    idle_moves = 0
    if routes and not problem.initial_routes and not problem.previous_assignment:
        # a first plan: a UAV left at home takes work off the longest route where that pays (a replan
        # keeps its owners: reassignment has its own cost there)
        routes, idle_moves = use_idle_uavs(feas, routes, mode=config.idle_uavs, weight_makespan=config.weight_makespan,
                                           weight_route=config.weight_route,
                                           max_route_duration_s=config.max_route_duration_s)

    bay_removed = fit_payload_bays(problem, routes) if not config.ignore_capabilities else {}
    if bay_removed:
        removed.update(repair_dependencies(problem, routes))

    t1 = time.perf_counter()
    expanded = expand_routes(feas, routes, start_s=problem.mission_time_s)
    warnings: list[str] = []
    for uav in problem.fleet.uavs:
        if uav.operational and uav.id not in routes:
            where = "start" if feas.start[uav.id] is None else "home"
            warnings.append(f"{uav.id}: its {where} is inside an obstacle with no free space within "
                            f"{config.start_snap_m:g} m; it gets no route and should hold or be moved by hand")
    if config.deconfliction != "none":
        expanded, warnings = deconflict(expanded, problem.fleet, config)
    timings["expansion_s"] = time.perf_counter() - t1

    deferred = [Deferred(task=t, reason=r, detail=d) for t, (r, d) in feas.deferred.items()]
    planned = {t for order in routes.values() for t in order}
    for task_id in feas.plannable:
        if task_id in planned:
            continue
        if task_id in bay_removed:
            deferred.append(Deferred(task=task_id, reason=DeferReason.payload_capacity, detail=bay_removed[task_id]))
        elif task_id in removed:
            deferred.append(Deferred(task=task_id, reason=DeferReason.dependency_unmet,
                                     detail=f"needs {removed[task_id]}, which was not planned"))
        else:
            reason, detail = dropped_reason(feas, routes, task_id, allocation.timed_out)
            deferred.append(Deferred(task=task_id, reason=reason, detail=detail))
    order = {t.id: k for k, t in enumerate(problem.tasks)}
    deferred.sort(key=lambda d: order.get(d.task, math.inf))

    makespan = max((r.start_s + r.duration_s for r in expanded), default=problem.mission_time_s)
    owner = {t: u for u, order in routes.items() for t in order}
    moved = sum(1 for t, u in problem.previous_assignment.items() if t in owner and owner[t] != u)
    unsat = sum(
        (config.penalty_required if problem.task(d.task).required
         else config.penalty_optional_base + config.penalty_optional_per_priority * problem.task(d.task).priority)
        for d in deferred if d.reason not in (DeferReason.unreachable, DeferReason.no_capable_uav)
    )
    terms = {
        "makespan_s": round(makespan - problem.mission_time_s, 3),
        "route_m": round(sum(r.distance_m for r in expanded), 3),
        "reassignments": float(moved),
        "unsatisfied_penalty": float(unsat),
    }
    objective = (config.weight_makespan * terms["makespan_s"] + config.weight_route * terms["route_m"]
                 + config.weight_reassign * moved + config.weight_unsatisfied * unsat)
    timings["planning_s"] = time.perf_counter() - t0
    plan = Plan(
        routes=expanded, deferred=deferred, makespan_s=round(makespan, 3), objective=round(objective, 3),
        objective_terms=terms, timings={k: round(v, 4) for k, v in timings.items()}, warnings=warnings,
        solver_status=allocation.status,
    )
    return PlanOutcome(plan, feas, allocation, timings, idle_moves)
