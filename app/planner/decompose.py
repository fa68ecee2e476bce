"""Large instances: cluster the fleet by home, route each cluster's share with PyVRP, then
tighten one makespan cap over all clusters step by step (issue 14: 30 UAVs / 1,000 targets).

PyVRP's iterations cost ~50 ms at 1,000 clients against ~3 ms at 200, so a fleet whose homes
are spread out is split into groups of nearby homes, each task goes to the group that reaches
it most cheaply (balanced by the groups' sizes), and every group is a small, independent
problem. A fleet at one depot stays one group. Makespan is then a cap on every route's
duration, lowered ``CAP_STEP`` below the makespan at a time while route + w_m · makespan
improves and no task is lost; only groups whose routes exceed the cap are solved again, and
a last, longer solve per group at the chosen cap shortens the routes.
"""

from __future__ import annotations

import math
import time

import numpy as np

from app.planner.feasibility import Feasibility
from app.planner.warmstart import CAP_STEP, MAX_CAP_STEPS, PyvrpModel, SeedResult

BALANCE_SLACK = 1.15  # a group takes at most this times its fleet share of the tasks
CAP_PATIENCE = 1  # tighter caps tried after one that did not pay


def home_groups(vehicles: list, n_groups: int) -> list[list[int]]:
    """Vehicle indices in ``n_groups`` groups of nearby homes (deterministic k-means, farthest-point start)."""
    homes = np.array([v.home_point for v in vehicles], dtype=float)
    n_groups = max(1, min(n_groups, len(vehicles), len(np.unique(homes, axis=0))))
    centres = [homes[0]]
    while len(centres) < n_groups:
        d = np.min([np.hypot(*(homes - c).T) for c in centres], axis=0)
        centres.append(homes[int(np.argmax(d))])
    centres = np.array(centres)
    for _ in range(20):
        label = np.argmin(np.hypot(homes[:, None, 0] - centres[None, :, 0], homes[:, None, 1] - centres[None, :, 1]), axis=1)
        new = np.array([homes[label == g].mean(axis=0) if np.any(label == g) else centres[g] for g in range(n_groups)])
        if np.allclose(new, centres):
            break
        centres = new
    groups = [sorted(int(i) for i in np.flatnonzero(label == g)) for g in range(n_groups)]
    return [g for g in groups if g]


def assign_tasks(feas: Feasibility, vehicles: list, groups: list[list[int]], task_ids: list[str]) -> list[list[str]]:
    """Each task to the group with the cheapest out-and-back from one of its UAVs that may fly it,
    moved to its next-best group (least extra cost first) while a group holds more than its share."""
    keys = [("task", t) for t in task_ids]
    out = feas.distance_matrix([("start", v.id) for v in vehicles] + keys)[: len(vehicles), len(vehicles):]
    back = feas.distance_matrix(keys + [("home", v.id) for v in vehicles])[: len(task_ids), len(task_ids):].T
    trip = out + back
    for v, uav in enumerate(vehicles):
        trip[v, [not feas.feasible(uav.id, t) for t in task_ids]] = math.inf
    cost = np.array([trip[g].min(axis=0) for g in groups])  # (groups, tasks)
    share = np.array([len(g) for g in groups]) / len(vehicles)
    limit = np.ceil(share * len(task_ids) * BALANCE_SLACK).astype(int)
    choice = np.argmin(cost, axis=0)
    load = np.bincount(choice, minlength=len(groups))
    for g in np.argsort(-(load - limit), kind="stable"):
        while load[g] > limit[g]:
            members = np.flatnonzero(choice == g)
            alt = cost[:, members].copy()
            alt[g] = math.inf
            alt[load >= limit] = math.inf
            if not np.isfinite(alt).any():
                break
            best_alt = np.argmin(alt, axis=0)
            regret = alt[best_alt, np.arange(members.size)] - cost[g, members]
            k = int(np.argmin(regret))
            choice[members[k]] = best_alt[k]
            load[g] -= 1
            load[best_alt[k]] += 1
    return [[t for t, c in zip(task_ids, choice) if c == g] for g in range(len(groups))]


def decomposed_routes(feas: Feasibility, vehicles: list, task_ids: list[str], penalties: dict[str, int], *,
                      weight_makespan: float, group_tasks: int, iterations: int, seconds: float,
                      cap_iterations: int | None = None, polish_iterations: int = 0, seed: int = 1) -> SeedResult:
    """Routes for ``task_ids`` on ``vehicles``: groups by home, PyVRP per group, one makespan cap over all."""
    deadline = time.perf_counter() + seconds
    first_round = time.perf_counter() + seconds / 2  # under a wall-time rule the cap steps get the other half
    groups = home_groups(vehicles, math.ceil(len(task_ids) / max(group_tasks, 1)))
    shares = assign_tasks(feas, vehicles, groups, task_ids)
    parts: list[tuple[PyvrpModel | None, SeedResult, list[list[int]] | None]] = []
    total = SeedResult({v.id: [] for v in vehicles}, 0.0, 0.0)
    for k, (group, share) in enumerate(zip(groups, shares)):
        members = [vehicles[i] for i in group]
        if not share:
            parts.append((None, SeedResult({v.id: [] for v in members}, 0.0, 0.0), None))
            continue
        model = PyvrpModel(feas, members, share, penalties)
        left = max(first_round - time.perf_counter(), 0.05) / (len(groups) - k)  # an even share of what is left
        result, timed_out = model.solve(iterations=iterations, seconds=left, seed=seed)
        part = SeedResult({v.id: [] for v in members}, 0.0, 0.0, result.num_iterations, timed_out)
        nodes = None
        if result.best.is_feasible():
            part.routes, nodes, part.route_m, part.makespan_s = model.measure(result.best)
        parts.append((model, part, nodes))
        total.iterations += part.iterations
        total.timed_out |= timed_out

    def merged() -> tuple[dict[str, list[str]], float, float, int]:
        routes = {v.id: [] for v in vehicles}
        for _, part, _ in parts:
            routes.update(part.routes)
        return (routes, sum(p.route_m for _, p, _ in parts), max((p.makespan_s for _, p, _ in parts), default=0.0),
                sum(len(r) for r in routes.values()))

    routes, length, makespan, placed = merged()
    total.steps.append((None, length, makespan, placed))
    best_parts, best_cost = parts, length + weight_makespan * makespan
    current = makespan
    misses = 0
    for _ in range(MAX_CAP_STEPS if weight_makespan > 0 else 0):
        if time.perf_counter() >= deadline:
            total.timed_out = True
            break
        cap = current * (1 - CAP_STEP)
        trial = list(parts)
        lost = False
        over = [k for k, (model, part, _) in enumerate(parts) if model is not None and part.makespan_s > cap]
        for n_done, k in enumerate(over):
            model, part, nodes = parts[k]
            left = max(deadline - time.perf_counter(), 0.05) / (len(over) - n_done)
            result, timed_out = model.solve(iterations=cap_iterations or iterations, seconds=left, seed=seed,
                                            shift_s=cap, initial=nodes)
            total.iterations += result.num_iterations
            total.timed_out |= timed_out
            new = SeedResult({}, 0.0, 0.0)
            if result.best.is_feasible():
                new.routes, new_nodes, new.route_m, new.makespan_s = model.measure(result.best)
            if not result.best.is_feasible() or sum(map(len, new.routes.values())) < sum(map(len, part.routes.values())):
                lost = True  # the cap costs work: no tighter cap is worth it
                break
            trial[k] = (model, new, new_nodes)
        if lost:
            break
        parts = trial
        _, t_len, t_mk, t_placed = merged()
        total.steps.append((cap, t_len, t_mk, t_placed))
        current = t_mk
        if t_len + weight_makespan * t_mk < best_cost:
            best_parts, best_cost, misses = parts, t_len + weight_makespan * t_mk, 0
        else:
            misses += 1  # route length jumps as groups re-balance: one more step may still pay
            if misses > CAP_PATIENCE:
                break
    parts = best_parts
    routes, length, makespan, placed = merged()
    if polish_iterations and len(total.steps) > 1 and time.perf_counter() < deadline:
        # the steps only found the cap; a longer solve at it shortens the routes that need it
        cap = makespan
        for k, (model, part, nodes) in enumerate(parts):
            if model is None or time.perf_counter() >= deadline:
                continue
            result, timed_out = model.solve(iterations=polish_iterations, seconds=deadline - time.perf_counter(),
                                            seed=seed, shift_s=cap, initial=nodes)
            total.iterations += result.num_iterations
            total.timed_out |= timed_out
            if result.best.is_feasible():
                new = SeedResult({}, 0.0, 0.0)
                new.routes, new_nodes, new.route_m, new.makespan_s = model.measure(result.best)
                if sum(map(len, new.routes.values())) >= sum(map(len, part.routes.values())) and new.route_m < part.route_m:
                    parts[k] = (model, new, new_nodes)
        routes, length, makespan, placed = merged()
        total.steps.append((cap, length, makespan, placed))
    total.routes, total.route_m, total.makespan_s = routes, length, makespan
    return total
