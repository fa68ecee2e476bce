"""Constrained allocation with OR-Tools routing (paper §III-F, eq. 10).

Each operational UAV starts where it is and ends at its own home. Dimensions:
energy (per-UAV transit, capacity battery − reserve, the leg home included, so every
whole route keeps its reserve), time (service times, waiting allowed, maximum route
duration, makespan), when replanning, reassignments, and the load on board when tasks carry one
(the payload bay, app/domain/load.py). Disjunction penalties make
required work strongly preferred and drop optional work first, priority-weighted.
Integer units: centimetres, deciseconds, micro-battery.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from app.domain.checks import coupled_pairs, precedence_edges
from app.domain.load import LOAD_KINDS, bay, load_transits
from app.planner import decompose, warmstart
from app.planner.feasibility import Feasibility
from app.planner.insertion import insert_missing
from app.planner.legtime import time_matrix
from app.planner.problem import PlannerConfig

CM = 100.0  # cost/distance units per metre
DS = 10.0  # time units per second
MICRO = 1_000_000.0  # energy units per battery fraction
BIG = 10**12  # arc value between anchors with no path (never taken: eligibility forbids it)

#: RoutingModel.status() codes
STATUS = {0: "not_solved", 1: "success", 2: "partial_success", 3: "fail", 4: "fail_timeout", 5: "invalid",
          6: "infeasible", 7: "optimal"}

METAHEURISTICS = {
    "guided_local_search": routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH,
    "greedy_descent": routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT,
    "simulated_annealing": routing_enums_pb2.LocalSearchMetaheuristic.SIMULATED_ANNEALING,
    "tabu_search": routing_enums_pb2.LocalSearchMetaheuristic.TABU_SEARCH,
}


@dataclass
class Allocation:
    routes: dict[str, list[str]]  # UAV id -> ordered task ids (operational UAVs only)
    dropped: list[str]  # plannable tasks the solver left out
    objective: float  # solver objective in metres-equivalent
    status: str
    solve_s: float
    build_s: float
    warm_start: str = "none"
    timed_out: bool = False  # the wall-time limit, not a count or a local optimum, ended the search
    seed_s: float = 0.0  # PyVRP (decompose.py) part of solve_s
    seed_steps: tuple = ()  # (cap [s] or None, route [m], makespan [s], placed) of each cap step


def drop_penalty(task_required: bool, priority: int, config: PlannerConfig) -> int:
    """Cost units the objective pays for leaving a task undone (w_u · C_unsat share)."""
    if task_required:
        base = config.penalty_required
    else:
        base = config.penalty_optional_base + config.penalty_optional_per_priority * priority
    return max(int(round(base * config.weight_unsatisfied * CM)), 1)


def allocate(feas: Feasibility, config: PlannerConfig) -> Allocation:
    """Solve the routing model over the plannable tasks of ``feas``."""
    t0 = time.perf_counter()
    problem = feas.problem
    vehicles = [u for u in problem.fleet.uavs if u.operational and feas.start[u.id] is not None and feas.home[u.id] is not None]
    task_ids = feas.plannable
    if not vehicles or not task_ids:
        return Allocation({u.id: [] for u in vehicles}, list(task_ids), 0.0, "empty", 0.0, 0.0)
    tasks = [problem.task(t) for t in task_ids]
    n_tasks, n_veh = len(tasks), len(vehicles)
    keys = [("task", t) for t in task_ids] + [("start", u.id) for u in vehicles] + [("home", u.id) for u in vehicles]
    n = len(keys)
    manager = pywrapcp.RoutingIndexManager(n, n_veh, list(range(n_tasks, n_tasks + n_veh)),
                                           list(range(n_tasks + n_veh, n)))
    routing = pywrapcp.RoutingModel(manager)

    # Distances [m] between every pair of nodes; start->start and home->anything are never used.
    dist = feas.distance_matrix(keys)
    dist[:, n_tasks : n_tasks + n_veh] = 0.0  # into a start node: never taken
    dist[n_tasks + n_veh :, :] = 0.0  # out of an end node: never taken

    def matrix(values: np.ndarray, scale: float) -> list[list[int]]:
        scaled = np.where(np.isfinite(values), np.round(values * scale), BIG)
        return np.minimum(scaled, BIG).astype(np.int64).tolist()

    service_time = np.array([t.service_time_s for t in tasks] + [0.0] * (2 * n_veh))
    cost_cb = routing.RegisterTransitMatrix(matrix(dist, CM * config.weight_route))
    routing.SetArcCostEvaluatorOfAllVehicles(cost_cb)

    # Vehicles with equal speed and energy rate share their time and energy matrices
    # (the energy model is applied to whole arrays: a linear model broadcasts).
    classes: dict[tuple, tuple[int, int]] = {}
    energy_cbs, time_cbs = [], []
    for uav in vehicles:
        key = (uav.speed_mps, uav.energy_per_m, problem.energy_model.profile(uav))  # flight model: per-UAV kinematics
        if key not in classes:
            model = problem.energy_model
            service_energy = np.array([model.task_energy(uav, t) for t in tasks] + [0.0] * (2 * n_veh))
            energy = model.travel_energy(uav, dist) + service_energy[:, None]
            # flown leg times: corners, take-off out of a start, landing into a home (legtime.py)
            duration = time_matrix(feas, uav, keys, dist) + service_time[:, None]
            classes[key] = (routing.RegisterTransitMatrix(matrix(energy, MICRO)),
                            routing.RegisterTransitMatrix(matrix(duration, DS)))
        energy_cbs.append(classes[key][0])
        time_cbs.append(classes[key][1])

    capacities = [max(int(math.floor((u.battery - problem.fleet.reserve_of(u)) * MICRO)), 0) for u in vehicles]
    routing.AddDimensionWithVehicleTransitAndCapacity(energy_cbs, 0, capacities, True, "energy")
    horizon = int(config.max_route_duration_s * DS)
    routing.AddDimensionWithVehicleTransitAndCapacity(time_cbs, horizon, [horizon] * n_veh, True, "time")
    time_dim = routing.GetDimensionOrDie("time")
    for v in range(n_veh):
        routing.SetVehicleUsedWhenEmpty(True, v)  # an idle airborne UAV still flies home
    # Makespan as a global span cost stalls local search from ~200 tasks (notes/ORTOOLS.md), and
    # even at 100 tasks greedy descent under it takes seconds: with a PyVRP seed it is a cap on
    # every route's duration instead, tightened step by step (decompose.py) and kept as a hard
    # bound here, and the search only polishes route length. A replan keeps the span cost (up to
    # the threshold).
    # a replan (previous routes or owners) stays with OR-Tools: PyVRP knows no reassignment cost
    seeded = bool(config.pyvrp_min_tasks and n_tasks >= config.pyvrp_min_tasks and not problem.initial_routes
                  and not problem.previous_assignment and warmstart.available() and warmstart.free_tasks(feas))
    if not seeded and n_tasks <= config.makespan_span_cost_max_tasks and config.weight_makespan > 0:
        time_dim.SetGlobalSpanCostCoefficient(max(int(round(config.weight_makespan * CM / DS)), 1))
        if config.balance_routes:
            # The max alone leaves a plateau (shortening one of several equally long routes does
            # not lower it), so search stops with idle UAVs; a small sum of squared spans
            # [ds^2] gives every route its own gradient and spreads the work.
            for v in range(n_veh):
                time_dim.SetQuadraticCostSoftSpanUpperBoundForVehicle(pywrapcp.BoundCost(0, 1), v)

    if not config.ignore_capabilities:  # the capability ablation drops couplings, and the bay with them
        _add_load_dimension(routing, feas, vehicles, tasks, n)
    index_of = {t: manager.NodeToIndex(i) for i, t in enumerate(task_ids)}
    penalties = {t.id: drop_penalty(t.required, t.priority, config) for t in tasks}
    edges = [] if config.ignore_capabilities else [
        e for e in precedence_edges(problem.tasks) if e[0] in index_of and e[1] in index_of
    ]
    # A predecessor also carries its successors' penalties: dropping it costs their work too.
    boosted = dict(penalties)
    for before, after in edges:
        boosted[before] += penalties[after]
    for t in tasks:
        idx = index_of[t.id]
        routing.AddDisjunction([idx], boosted[t.id])
        ineligible = [v for v, u in enumerate(vehicles) if not feas.feasible(u.id, t.id)]
        if ineligible:
            routing.VehicleVar(idx).RemoveValues(ineligible)
    if not config.ignore_capabilities:
        for first, second in coupled_pairs(problem.tasks):
            if first in index_of and second in index_of:
                routing.AddPickupAndDelivery(index_of[first], index_of[second])
        for before, after in edges:
            offset = int(round(problem.task(before).service_time_s * DS))
            time_dim.AddNodePrecedence(index_of[before], index_of[after], offset)

    if problem.previous_assignment and config.weight_reassign > 0:
        # One unary dimension with a per-vehicle transit: 1 at tasks another UAV held before.
        # (Separate per-vehicle dimensions with SetSpanCostCoefficientForVehicle lost the cost
        # for vehicles other than the first in OR-Tools 9.15.)
        moved_cbs = []
        for uav in vehicles:
            moved = [0] * n
            for i, t in enumerate(task_ids):
                prev = problem.previous_assignment.get(t)
                moved[i] = 1 if prev is not None and prev != uav.id else 0
            moved_cbs.append(routing.RegisterUnaryTransitVector(moved))
        routing.AddDimensionWithVehicleTransits(moved_cbs, 0, n_tasks + 1, True, "reassign")
        routing.GetDimensionOrDie("reassign").SetSpanCostCoefficientForAllVehicles(
            max(int(round(config.weight_reassign * CM)), 1))

    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PARALLEL_CHEAPEST_INSERTION
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT if config.deterministic
        else METAHEURISTICS[config.metaheuristic]
    )
    limit_s = search_limit_s(config, n_tasks)
    if config.stop == "count":
        params.solution_limit = config.solution_limit  # deterministic: the wall limit is only a safety net
    params.time_limit.FromMilliseconds(max(int(limit_s * 1000), 10))
    build_s = time.perf_counter() - t0

    t1 = time.perf_counter()
    initial = None
    warm = "none"
    seed_timed_out = False
    seed_s, seed_steps = 0.0, ()
    if problem.initial_routes:
        initial = _warm_start(routing, params, problem.initial_routes, vehicles, index_of, feas,
                              config.max_route_duration_s)
        warm = "previous_plan" if initial is not None else "previous_plan_rejected"
    elif seeded:
        free = [t for t in warmstart.free_tasks(feas) if t in index_of]
        iterations = config.pyvrp_iterations if config.stop == "count" else 10**9
        seed = decompose.decomposed_routes(
            feas, vehicles, free, penalties, weight_makespan=config.weight_makespan, group_tasks=config.group_tasks,
            iterations=iterations, cap_iterations=max(iterations // 4, 1), polish_iterations=iterations,
            seconds=limit_s * config.pyvrp_share)
        seed_timed_out = seed.timed_out
        seed_s, seed_steps = time.perf_counter() - t1, tuple(seed.steps)
        if config.weight_makespan > 0 and seed.makespan_s > 0:
            # the chosen cap: a soft bound at w_m per second over it on each route (over-counting the
            # makespan, so never cheaper than it) lets the polish trade a little makespan for route
            # the seed's few iterations left; one cap step above it is a hard bound
            cap = int(math.ceil(seed.makespan_s * DS)) + 1
            for v in range(n_veh):
                time_dim.SetSoftSpanUpperBoundForVehicle(
                    pywrapcp.BoundCost(cap, max(int(round(config.weight_makespan * CM / DS)), 1)), v)
                time_dim.CumulVar(routing.End(v)).SetMax(min(int(cap * (1 + warmstart.CAP_STEP)), horizon))
        initial = _warm_start(routing, params, seed.routes, vehicles, index_of, feas, config.max_route_duration_s)
        warm = "pyvrp" if initial is not None else "pyvrp_rejected"
        params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT
        remaining = max(limit_s - (time.perf_counter() - t1), 0.2 * limit_s)
        params.time_limit.FromMilliseconds(int(remaining * 1000))
    search_limit = params.time_limit.ToMilliseconds() / 1000.0
    t_search = time.perf_counter()
    solution = (routing.SolveFromAssignmentWithParameters(initial, params) if initial is not None
                else routing.SolveWithParameters(params))
    search_s = time.perf_counter() - t_search
    if solution is None and initial is not None:
        solution = initial  # the search ran out of time before improving it; the start is valid
    solve_s = time.perf_counter() - t1
    status = STATUS.get(routing.status(), str(routing.status()))
    # derived, not assumed: the wall limit ended the search only if it ran (almost) to the limit
    timed_out = seed_timed_out or search_s >= 0.97 * search_limit
    if solution is None:
        return Allocation({u.id: [] for u in vehicles}, list(task_ids), math.inf, status, solve_s, build_s, warm,
                          timed_out, seed_s, seed_steps)

    routes: dict[str, list[str]] = {}
    planned: set[str] = set()
    for v, uav in enumerate(vehicles):
        order = []
        index = routing.Start(v)
        while not routing.IsEnd(index):
            node = manager.IndexToNode(index)
            if node < n_tasks:
                order.append(task_ids[node])
            index = solution.Value(routing.NextVar(index))
        routes[uav.id] = order
        planned.update(order)
    dropped = [t for t in task_ids if t not in planned]
    return Allocation(routes, dropped, solution.ObjectiveValue() / CM, status, solve_s, build_s, warm, timed_out,
                      seed_s, seed_steps)


def _add_load_dimension(routing, feas: Feasibility, vehicles: list, tasks: list, n_nodes: int) -> None:
    """The payload bay as a capacity (app/domain/load.py): + at a pickup, - at its delivery, a delivery with no
    pickup on the route on board from the start (the start's load is free within the bay). Only when some task
    carries a load, so instances without deliveries keep their model."""
    if not any(t.kind in LOAD_KINDS for t in tasks):
        return
    ids = {t.id for t in tasks}
    partner = {}
    for first, second in coupled_pairs(feas.problem.tasks):
        if first in ids and second in ids:
            partner[first], partner[second] = second, first
    callbacks: dict[tuple, int] = {}
    per_vehicle = []
    for uav in vehicles:
        transits = load_transits(uav, tasks, partner)
        key = tuple(transits)
        if key not in callbacks:
            callbacks[key] = routing.RegisterUnaryTransitVector(transits + [0] * (n_nodes - len(tasks)))
        per_vehicle.append(callbacks[key])
    routing.AddDimensionWithVehicleTransitAndCapacity(per_vehicle, 0, [bay(u) for u in vehicles], False, "load")


def search_limit_s(config: PlannerConfig, n_tasks: int) -> float:
    """Wall-time limit of one allocation [s]: the setting (smaller problems stop earlier) when wall
    time is the stopping rule, else the safety net behind the solution and iteration counts."""
    if config.stop == "count":
        return config.safety_time_limit_s
    if config.time_per_task_s:
        return min(config.time_limit_s, 0.1 + config.time_per_task_s * n_tasks)
    return config.time_limit_s


def _warm_start(routing, params, initial_routes, vehicles, index_of, feas, max_route_duration_s):
    """Previous routes as a first solution: repaired to what is still plannable and eligible,
    then completed by cheapest insertion of the plannable tasks they lack."""
    pairs = coupled_pairs(feas.problem.tasks)
    kept: dict[str, list[str]] = {}
    for uav in vehicles:
        route = [t for t in initial_routes.get(uav.id, []) if t in index_of and feas.feasible(uav.id, t)]
        keep = set(route)
        for a, b in pairs:
            if (a in keep) != (b in keep):  # a split coupling breaks pickup-delivery
                keep.discard(a)
                keep.discard(b)
        kept[uav.id] = [t for t in route if t in keep]
    free = insert_missing(feas, kept, list(index_of), max_route_duration_s)
    full = insert_missing(feas, free, list(index_of), max_route_duration_s, with_precedence=True)
    routing.CloseModelWithParameters(params)
    for candidate in (full, free, kept):
        assignment = routing.ReadAssignmentFromRoutes([[index_of[t] for t in candidate[u.id]] for u in vehicles], True)
        if assignment is not None:
            return assignment
    return None
