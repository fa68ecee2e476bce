"""OR-Tools against PyVRP on the sub-problem PyVRP can model (issue 2: routing quality).

Sub-problem: heterogeneous fleet with own start/end depots, capability eligibility,
energy budget with return reserve (as a maximum distance per vehicle type, service
energy folded into the distance out of each task), prize-collecting optional tasks and
required tasks; no makespan, no precedence, no pickup-delivery. Both solvers get the same
obstacle-aware distance matrix and equal wall time; both solutions are scored by one
evaluator (route metres + drop penalties) and checked for energy and eligibility.

    python benchmarks/bench_pyvrp.py [--sizes 8x100 10x200 20x500 30x1000] [--limits 1 5]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_planning import scene

from app.config import Settings
from app.planner.allocation import allocate, drop_penalty
from app.planner.feasibility import analyse
from app.planner.problem import PlanningProblem
from app.services.pipeline import build_grids, planner_config

CM = 100


def subproblem(n_uav: int, n_task: int):
    raw, fleet, tasks = scene(n_uav, n_task, seed=0)
    tasks = [t.model_copy(update={"pair": None, "after": [], "kind": "inspect"}) for t in tasks]
    settings = Settings()
    grids = build_grids(raw, settings)
    config = planner_config(settings, weight_makespan=0.0)
    problem = PlanningProblem(fleet=fleet, tasks=tasks, grid=grids.planning, fine=grids.fine, raw=grids.raw)
    return problem, analyse(problem, config), config


def score(feas, config, routes: dict[str, list[str]]) -> tuple[float, int]:
    """Route metres + drop penalties (metres-equivalent), and the number of broken routes."""
    problem = feas.problem
    planned = {t for r in routes.values() for t in r}
    total, broken = 0.0, 0
    for uav_id, order in routes.items():
        uav = problem.fleet.get(uav_id)
        keys = [("start", uav_id), *(("task", t) for t in order), ("home", uav_id)]
        length = sum(feas.distance(a, b) for a, b in zip(keys, keys[1:]))
        energy = uav.energy_per_m * length + sum(problem.task(t).service_energy for t in order)
        if uav.battery - energy < problem.fleet.reserve_of(uav) - 1e-9 or any(not feas.feasible(uav_id, t) for t in order):
            broken += 1
        total += length
    for t in feas.plannable:
        if t not in planned:
            task = problem.task(t)
            total += drop_penalty(task.required, task.priority, config) / CM
    return total, broken


def base_matrix(feas) -> tuple[list[tuple[float, float]], np.ndarray, list[str]]:
    """Depot points (UAV starts/homes), and the obstacle-aware metre matrix over depots + tasks."""
    problem = feas.problem
    uavs = [u for u in problem.fleet.uavs if u.operational]
    points: list[tuple[float, float]] = []
    for u in uavs:
        for point in (u.position, u.home_point):
            if point not in points:
                points.append(point)
    # depots as sources use some UAV's start anchor there, as targets some UAV's home anchor
    as_source = {p: next(("start", u.id) for u in uavs if u.position == p) for p in points
                 if any(u.position == p for u in uavs)}
    as_target = {p: next(("home", u.id) for u in uavs if u.home_point == p) for p in points
                 if any(u.home_point == p for u in uavs)}
    task_ids = feas.plannable
    n_dep = len(points)
    n = n_dep + len(task_ids)
    matrix = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(n):
            if i == j:
                matrix[i, j] = 0.0
                continue
            a = ("task", task_ids[i - n_dep]) if i >= n_dep else as_source.get(points[i])
            b = ("task", task_ids[j - n_dep]) if j >= n_dep else as_target.get(points[j])
            if a is not None and b is not None:
                matrix[i, j] = feas.distance(a, b)
    depot_key = points
    return list(depot_key), matrix, task_ids


def solve_pyvrp(feas, config, seconds: float, base=None) -> dict[str, list[str]]:
    import pyvrp
    from pyvrp.stop import MaxRuntime

    problem = feas.problem
    uavs = [u for u in problem.fleet.uavs if u.operational]
    depots, matrix, task_ids = base or base_matrix(feas)
    n_dep = len(depots)
    locations = [pyvrp.Location(x=int(p[0] * CM), y=int(p[1] * CM)) for p in depots]
    locations += [pyvrp.Location(x=int(problem.task(t).target.position[0] * CM),
                                 y=int(problem.task(t).target.position[1] * CM)) for t in task_ids]
    clients = []
    for k, t in enumerate(task_ids):
        task = problem.task(t)
        clients.append(pyvrp.Client(location=n_dep + k, required=task.required,
                                    prize=0 if task.required else drop_penalty(False, task.priority, config)))
    depot_objs = [pyvrp.Depot(location=i) for i in range(n_dep)]
    service = np.array([problem.task(t).service_energy for t in task_ids])
    big = 10**9
    vehicle_types, distances, durations = [], [], []
    for p, u in enumerate(uavs):
        d = matrix.copy()
        d[n_dep:, :] += (service / u.energy_per_m)[:, None]  # service energy folded into the leg out
        eligible = np.array([feas.feasible(u.id, t) for t in task_ids])
        d_int = np.where(np.isfinite(d), np.round(d * CM), big).astype(np.int64)
        d_int[n_dep:][~eligible, :] = big
        d_int[:, n_dep:][:, ~eligible] = big
        np.fill_diagonal(d_int, 0)
        distances.append(d_int)
        durations.append(np.zeros_like(d_int))
        vehicle_types.append(pyvrp.VehicleType(
            num_available=1, start_depot=depots.index(u.position), end_depot=depots.index(u.home_point),
            max_distance=int((u.battery - problem.fleet.reserve_of(u)) / u.energy_per_m * CM), profile=p, name=u.id))
    data = pyvrp.ProblemData(locations, clients, depot_objs, vehicle_types, distances, durations)
    result = pyvrp.solve(data, stop=MaxRuntime(seconds), seed=1, display=False)
    routes: dict[str, list[str]] = {u.id: [] for u in uavs}
    for route in result.best.routes():
        uav = uavs[route.vehicle_type()]
        routes[uav.id] = [task_ids[a.idx] for a in route if a.is_client()]  # idx counts clients only
    return routes


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", nargs="*", default=["8x100", "10x200", "20x500", "30x1000"])
    parser.add_argument("--limits", nargs="*", type=float, default=[1.0, 5.0])
    args = parser.parse_args()
    for size in args.sizes:
        n_uav, n_task = (int(x) for x in size.split("x"))
        _problem, feas, config = subproblem(n_uav, n_task)
        base = base_matrix(feas)
        for limit in args.limits:
            cfg = planner_config(Settings(solver_time_limit_s=limit), weight_makespan=0.0)
            ort = allocate(feas, cfg).routes
            ort_cost, ort_broken = score(feas, config, ort)
            pv = solve_pyvrp(feas, config, limit, base)
            pv_cost, pv_broken = score(feas, config, pv)
            print(json.dumps({"size": size, "limit_s": limit, "ortools": round(ort_cost, 1), "pyvrp": round(pv_cost, 1),
                              "gap_pct": round(100 * (ort_cost - pv_cost) / pv_cost, 2),
                              "broken_routes": [ort_broken, pv_broken]}), flush=True)


if __name__ == "__main__":
    main()
