"""A first solution from PyVRP for large instances (issue 2: routing quality).

PyVRP's hybrid genetic search beats OR-Tools' local search by 15-80 % on large
prize-collecting instances (benchmarks/bench_pyvrp.py), but models neither cross-UAV
precedence, pickup-and-delivery nor makespan. It therefore only *starts* the search: it
routes the tasks without such relations under the same distances, eligibility and energy
budgets (service energy folded into the leg out, budget battery − reserve as a maximum
distance), and OR-Tools completes and improves that solution under the full model.
"""

from __future__ import annotations

import numpy as np

from app.domain.checks import coupled_pairs, precedence_edges
from app.planner.feasibility import Feasibility

CM = 100
DS = 10
BIG = 10**9
ENERGY_MARGIN = 0.002  # battery fraction


def available() -> bool:
    try:
        import pyvrp  # noqa: F401
    except ImportError:
        return False
    return True


def free_tasks(feas: Feasibility) -> list[str]:
    """Plannable tasks in no coupling and no precedence relation."""
    problem = feas.problem
    related = {t for edge in precedence_edges(problem.tasks) for t in edge}
    related |= {t for pair in coupled_pairs(problem.tasks) for t in pair}
    return [t for t in feas.plannable if t not in related]


def pyvrp_routes(
    feas: Feasibility,
    vehicles: list,
    task_ids: list[str],
    penalties: dict[str, int],
    seconds: float,
    seed: int = 1,
    shift_s: float | None = None,
) -> dict[str, list[str]]:
    """Routes for ``vehicles`` over ``task_ids`` from PyVRP within ``seconds``; ``shift_s`` caps
    every route's duration (PyVRP itself ignores makespan: without a cap it loads a few UAVs).

    ``penalties`` are drop penalties in OR-Tools cost units (centimetres); required tasks
    stay optional here so an over-full instance still returns a solution."""
    import pyvrp
    from pyvrp.stop import MaxRuntime

    problem = feas.problem
    n_veh = len(vehicles)
    keys = [("start", u.id) for u in vehicles] + [("home", u.id) for u in vehicles] + [("task", t) for t in task_ids]
    dist = feas.distance_matrix(keys)
    n_dep = 2 * n_veh
    points = [feas.start[u.id].point for u in vehicles] + [feas.home[u.id].point for u in vehicles]
    points += [feas.service[t].point for t in task_ids]
    locations = [pyvrp.Location(x=int(p[0] * CM), y=int(p[1] * CM)) for p in points]
    clients = [pyvrp.Client(location=n_dep + k, required=problem.task(t).required,
                            prize=0 if problem.task(t).required else int(penalties[t])) for k, t in enumerate(task_ids)]
    depots = [pyvrp.Depot(location=i) for i in range(n_dep)]
    service = np.array([problem.energy_model.task_energy(vehicles[0], problem.task(t)) for t in task_ids])
    service_s = np.array([problem.task(t).service_time_s for t in task_ids])
    profiles: dict[tuple, int] = {}
    matrices: list[np.ndarray] = []
    durations: list[np.ndarray] = []
    vehicle_types = []
    for v, uav in enumerate(vehicles):
        eligible = np.array([feas.feasible(uav.id, t) for t in task_ids], dtype=bool)
        key = (uav.energy_per_m, uav.speed_mps, eligible.tobytes())
        if key not in profiles:
            d = dist.copy()
            d[n_dep:, :] += (service / uav.energy_per_m)[:, None]
            d_int = np.where(np.isfinite(d), np.round(d * CM), BIG).astype(np.int64)
            blocked = np.concatenate([np.zeros(n_dep, dtype=bool), ~eligible])
            d_int[blocked, :] = BIG
            d_int[:, blocked] = BIG
            np.fill_diagonal(d_int, 0)
            profiles[key] = len(matrices)
            matrices.append(np.minimum(d_int, BIG))
            t = dist / uav.speed_mps
            t[n_dep:, :] += service_s[:, None]
            t_int = np.where(np.isfinite(t), np.round(t * DS), BIG).astype(np.int64)
            np.fill_diagonal(t_int, 0)
            durations.append(np.minimum(t_int, BIG))
        # a small margin: OR-Tools rounds each arc's energy, and a route packed to the exact limit
        # would not read back as a solution
        budget = (uav.battery - problem.fleet.reserve_of(uav) - ENERGY_MARGIN) / uav.energy_per_m
        vehicle_types.append(pyvrp.VehicleType(
            num_available=1, start_depot=v, end_depot=n_veh + v, max_distance=max(int(budget * CM), 0),
            shift_duration=int(shift_s * DS) if shift_s else BIG, profile=profiles[key], name=uav.id))
    data = pyvrp.ProblemData(locations, clients, depots, vehicle_types, matrices, durations)
    result = pyvrp.solve(data, stop=MaxRuntime(max(seconds, 0.05)), seed=seed, display=False)
    routes: dict[str, list[str]] = {u.id: [] for u in vehicles}
    if not result.best.is_feasible():
        return routes
    for route in result.best.routes():
        routes[vehicles[route.vehicle_type()].id] = [task_ids[a.idx] for a in route if a.is_client()]
    return routes
