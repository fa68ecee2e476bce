"""PyVRP for the capacitated core, and makespan as a route-duration cap tightened step by step.

PyVRP's hybrid genetic search beats OR-Tools' local search by 15-80 % on large
prize-collecting instances (benchmarks/bench_pyvrp.py), but models neither cross-UAV
precedence, pickup-and-delivery nor makespan. It routes the tasks without such relations
under the same distances, eligibility and energy budgets (service energy folded into the
leg out, budget battery − reserve as a maximum distance). Makespan enters as a cap on every
route's duration: solve without a cap, then tighten it below the last makespan while the
objective route + w_m · makespan improves and no task is lost (decompose.py). OR-Tools
then completes that solution with the related tasks and checks it under the full model.

Every solve stops after an iteration count (deterministic for a seed) or, as a safety net,
a wall time; ``timed_out`` says which.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.domain.checks import coupled_pairs, precedence_edges
from app.domain.load import LOAD_KINDS
from app.planner.feasibility import Feasibility
from app.planner.legtime import time_matrix

CM = 100
DS = 10
BIG = 10**9
ENERGY_MARGIN = 0.002  # battery fraction: OR-Tools rounds each arc's energy; a route packed to the limit would not read back
CAP_STEP = 0.12  # each cap is this much below the last makespan
MAX_CAP_STEPS = 8
#: granular neighbourhood of the seed's local search: 30 nearest clients instead of PyVRP's 50 cut an
#: iteration's time by ~40 % at 100-200 clients with routes within ~1 % (route-only and capped)
NEIGHBOURS = 30


def available() -> bool:
    try:
        import pyvrp  # noqa: F401
    except ImportError:
        return False
    return True


def free_tasks(feas: Feasibility) -> list[str]:
    """Plannable tasks in no coupling and no precedence relation that carry no load (a delivery loaded at home
    fills a payload bay PyVRP does not model; the allocation's load dimension places it)."""
    problem = feas.problem
    related = {t for edge in precedence_edges(problem.tasks) for t in edge}
    related |= {t for pair in coupled_pairs(problem.tasks) for t in pair}
    related |= {t.id for t in problem.tasks if t.kind in LOAD_KINDS}
    return [t for t in feas.plannable if t not in related]


@dataclass
class SeedResult:
    routes: dict[str, list[str]]
    route_m: float
    makespan_s: float
    iterations: int = 0
    timed_out: bool = False
    steps: list[tuple[float | None, float, float, int]] = field(default_factory=list)  # (cap, route, makespan, placed)


class PyvrpModel:
    """The PyVRP instance of ``task_ids`` on ``vehicles``, built once and re-solved under several caps."""

    def __init__(self, feas: Feasibility, vehicles: list, task_ids: list[str], penalties: dict[str, int]):
        import pyvrp

        problem = feas.problem
        self.vehicles, self.task_ids = vehicles, task_ids
        n_veh = len(vehicles)
        keys = [("start", u.id) for u in vehicles] + [("home", u.id) for u in vehicles] + [("task", t) for t in task_ids]
        self.dist = feas.distance_matrix(keys)
        self.n_dep = n_dep = 2 * n_veh
        points = [feas.start[u.id].point for u in vehicles] + [feas.home[u.id].point for u in vehicles]
        points += [feas.service[t].point for t in task_ids]
        locations = [pyvrp.Location(x=int(p[0] * CM), y=int(p[1] * CM)) for p in points]
        # required work stays optional here with its (large) drop penalty as prize: an over-full
        # instance still returns a solution, and a drop is the solver's choice, never a failure
        clients = [pyvrp.Client(location=n_dep + k, required=False, prize=int(penalties[t])) for k, t in enumerate(task_ids)]
        depots = [pyvrp.Depot(location=i) for i in range(n_dep)]
        self.service_s = np.array([problem.task(t).service_time_s for t in task_ids])
        profiles: dict[tuple, int] = {}
        matrices, durations, self.vehicle_types, self.leg_s = [], [], [], []
        for v, uav in enumerate(vehicles):
            service = np.array([problem.energy_model.task_energy(uav, problem.task(t)) for t in task_ids])
            eligible = np.array([feas.feasible(uav.id, t) for t in task_ids], dtype=bool)
            key = (uav.energy_per_m, uav.speed_mps, problem.energy_model.profile(uav), eligible.tobytes(),
                   service.tobytes())
            if key not in profiles:
                d = self.dist.copy()
                d[n_dep:, :] += (service / uav.energy_per_m)[:, None]
                d_int = np.where(np.isfinite(d), np.round(d * CM), BIG).astype(np.int64)
                blocked = np.concatenate([np.zeros(n_dep, dtype=bool), ~eligible])
                d_int[blocked, :] = BIG
                d_int[:, blocked] = BIG
                np.fill_diagonal(d_int, 0)
                profiles[key] = len(matrices)
                matrices.append(np.minimum(d_int, BIG))
                t = time_matrix(feas, uav, keys, self.dist)  # as OR-Tools' time dimension has it
                t[n_dep:, :] += self.service_s[:, None]
                t_int = np.where(np.isfinite(t), np.round(t * DS), BIG).astype(np.int64)
                np.fill_diagonal(t_int, 0)
                durations.append(np.minimum(t_int, BIG))
            budget = (uav.battery - problem.fleet.reserve_of(uav) - ENERGY_MARGIN) / uav.energy_per_m
            self.vehicle_types.append(pyvrp.VehicleType(
                num_available=1, start_depot=v, end_depot=n_veh + v, max_distance=max(int(budget * CM), 0),
                profile=profiles[key], name=uav.id))
            self.leg_s.append(durations[profiles[key]])
        self.data = pyvrp.ProblemData(locations, clients, depots, self.vehicle_types, matrices, durations)

    def solve(self, *, iterations: int, seconds: float, seed: int, shift_s: float | None = None, initial=None,
              neighbours: int | None = NEIGHBOURS):
        """(PyVRP result, timed_out) under a cap ``shift_s`` on every route's duration [s]; ``neighbours``
        per client in the local search's granular neighbourhood (None: PyVRP's default)."""
        import pyvrp
        from pyvrp.search import NeighbourhoodParams
        from pyvrp.solve import SolveParams
        from pyvrp.stop import MaxIterations, MaxRuntime, MultipleCriteria

        data = self.data
        if shift_s is not None:
            data = data.replace(vehicle_types=[vt.replace(shift_duration=int(shift_s * DS)) for vt in self.vehicle_types])
        stop = MultipleCriteria([MaxIterations(max(iterations, 1)), MaxRuntime(max(seconds, 0.05))])
        if initial is not None:
            initial = pyvrp.Solution(data, [pyvrp.Route(data, r, v) for v, r in enumerate(initial) if r])
        params = SolveParams() if neighbours is None else SolveParams(neighbourhood=NeighbourhoodParams(num_neighbours=neighbours))
        result = pyvrp.solve(data, stop=stop, seed=seed, display=False, collect_stats=False, initial_solution=initial,
                             params=params)
        return result, result.num_iterations < iterations

    def measure(self, solution) -> tuple[dict[str, list[str]], list[list[int]], float, float]:
        """(routes by UAV, node routes, route length [m], makespan [s]) of a PyVRP solution."""
        routes: dict[str, list[str]] = {u.id: [] for u in self.vehicles}
        nodes: list[list[int]] = [[] for _ in self.vehicles]
        length = makespan = 0.0
        for route in solution.routes():
            v = route.vehicle_type()
            clients = [self.n_dep + a.idx for a in route if a.is_client()]
            routes[self.vehicles[v].id] = [self.task_ids[c - self.n_dep] for c in clients]
            nodes[v] = [c - self.n_dep for c in clients]  # client indices, as pyvrp.Route takes them
            path = [v, *clients, len(self.vehicles) + v]
            length += float(sum(self.dist[a, b] for a, b in zip(path, path[1:])))
            # legs out of a task carry its service time, as in PyVRP's duration matrix [ds]
            makespan = max(makespan, float(sum(self.leg_s[v][a, b] for a, b in zip(path, path[1:]))) / DS)
        return routes, [nodes[v] for v in range(len(self.vehicles))], length, makespan
