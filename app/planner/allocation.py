"""Constrained allocation with OR-Tools routing (paper §III-F, eq. 10).

Each operational UAV starts where it is and ends at its own home. Dimensions:
energy (per-UAV transit, capacity battery − reserve, the leg home included, so every
whole route keeps its reserve), time (service times, waiting allowed, maximum route
duration, makespan) and, when replanning, reassignments. Disjunction penalties make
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
from app.planner import warmstart
from app.planner.feasibility import Feasibility
from app.planner.insertion import insert_missing
from app.planner.problem import PlannerConfig

CM = 100.0  # cost/distance units per metre
DS = 10.0  # time units per second
MICRO = 1_000_000.0  # energy units per battery fraction
BIG = 10**12  # arc value between anchors with no path (never taken: eligibility forbids it)
SHIFT_SLACK = 1.6  # PyVRP seed: route duration cap = this x the balanced-makespan estimate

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
            duration = model.travel_time(uav, dist) + service_time[:, None]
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
    # Makespan as a global span cost stalls local search from ~200 tasks (notes/ORTOOLS.md); above
    # the threshold every route gets a soft cap at a balanced-makespan estimate instead: linear
    # per route, cheap for search, and still pulling the longest routes in.
    if n_tasks > config.makespan_span_cost_max_tasks and config.weight_makespan > 0:
        cap = int(round(balanced_makespan_s(dist, tasks, vehicles, feas) * DS))
        for v in range(n_veh):
            time_dim.SetSoftSpanUpperBoundForVehicle(
                pywrapcp.BoundCost(cap, max(int(round(config.weight_makespan * CM / DS)), 1)), v)
    elif config.weight_makespan > 0:
        time_dim.SetGlobalSpanCostCoefficient(max(int(round(config.weight_makespan * CM / DS)), 1))
        if config.balance_routes:
            # The max alone leaves a plateau (shortening one of several equally long routes does
            # not lower it), so search stops with idle UAVs; a small sum of squared spans
            # [ds^2] gives every route its own gradient and spreads the work.
            for v in range(n_veh):
                time_dim.SetQuadraticCostSoftSpanUpperBoundForVehicle(pywrapcp.BoundCost(0, 1), v)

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
    limit_s = min(config.time_limit_s, 0.1 + config.time_per_task_s * n_tasks) if config.time_per_task_s else config.time_limit_s
    params.time_limit.FromMilliseconds(max(int(limit_s * 1000), 10))
    build_s = time.perf_counter() - t0

    t1 = time.perf_counter()
    initial = None
    warm = "none"
    if problem.initial_routes:
        initial = _warm_start(routing, params, problem.initial_routes, vehicles, index_of, feas,
                              config.max_route_duration_s)
        warm = "previous_plan" if initial is not None else "previous_plan_rejected"
    elif config.pyvrp_min_tasks and n_tasks >= config.pyvrp_min_tasks and warmstart.available():
        t_pv = time.perf_counter()
        free = [t for t in warmstart.free_tasks(feas) if t in index_of]
        shift = balanced_makespan_s(dist, tasks, vehicles, feas) * SHIFT_SLACK if config.weight_makespan > 0 else None
        seeded = warmstart.pyvrp_routes(feas, vehicles, free, penalties, limit_s * config.pyvrp_share, shift_s=shift)
        initial = _warm_start(routing, params, seeded, vehicles, index_of, feas, config.max_route_duration_s)
        warm = "pyvrp" if initial is not None else "pyvrp_rejected"
        # PyVRP can overrun its share on large instances; local search still gets a fifth
        remaining = max(limit_s - (time.perf_counter() - t_pv), 0.2 * limit_s)
        params.time_limit.FromMilliseconds(int(remaining * 1000))
    solution = (routing.SolveFromAssignmentWithParameters(initial, params) if initial is not None
                else routing.SolveWithParameters(params))
    if solution is None and initial is not None:
        solution = initial  # the search ran out of time before improving it; the start is valid
    solve_s = time.perf_counter() - t1
    status = STATUS.get(routing.status(), str(routing.status()))
    if solution is None:
        return Allocation({u.id: [] for u in vehicles}, list(task_ids), math.inf, status, solve_s, build_s, warm)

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
    return Allocation(routes, dropped, solution.ObjectiveValue() / CM, status, solve_s, build_s, warm)


def balanced_makespan_s(dist: np.ndarray, tasks: list, vehicles: list, feas: Feasibility) -> float:
    """A makespan the fleet could reach if the work split evenly [s]: every task's service time
    plus the flight to its nearest other task, shared by all UAVs, but never below the longest
    single out-and-back trip any task needs. A soft cap, so an estimate is enough."""
    n_tasks = len(tasks)
    speed = float(np.mean([u.speed_mps for u in vehicles]))
    between = dist[:n_tasks, :n_tasks].copy()
    np.fill_diagonal(between, np.inf)
    nearest = np.where(np.isfinite(between.min(axis=1)), between.min(axis=1), 0.0) if n_tasks > 1 else np.zeros(n_tasks)
    work = float(np.sum(nearest)) / speed + sum(t.service_time_s for t in tasks)
    trips = []
    for i, task in enumerate(tasks):
        best = math.inf
        for v, uav in enumerate(vehicles):
            if feas.feasible(uav.id, task.id):
                out, back = dist[n_tasks + v, i], dist[i, n_tasks + len(vehicles) + v]
                best = min(best, (out + back) / uav.speed_mps + task.service_time_s)
        if math.isfinite(best):
            trips.append(best)
    return max(work / max(len(vehicles), 1), max(trips, default=0.0))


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
