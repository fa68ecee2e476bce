"""Cheapest feasible insertion, to complete a warm start before local search.

A residual warm start holds the previous routes; work orphaned by a failed or recalled
UAV is not in them, and greedy descent under a short limit often leaves it out. Inserting
it first (each task, or coupled pair as one block, where it adds least distance while the
route keeps its energy reserve, duration limit and payload bay) hands the solver a complete solution
to improve. Tasks in a precedence relation are left to the solver: placing them needs the
timing across routes that only its time dimension sees.
"""

from __future__ import annotations

import numpy as np

from app.domain.checks import coupled_pairs, precedence_edges
from app.domain.load import LOAD_KINDS, BayProfile
from app.planner.feasibility import Feasibility

ENERGY_MARGIN = 1e-4  # battery fraction


def insert_missing(
    feas: Feasibility,
    routes: dict[str, list[str]],
    candidates: list[str],
    max_route_duration_s: float,
    *,
    with_precedence: bool = False,
) -> dict[str, list[str]]:
    """``routes`` with as many ``candidates`` inserted as fit; the input is not modified.

    ``with_precedence`` also inserts tasks with explicit ``after`` relations: predecessors
    anywhere; a successor after its predecessors on the route that holds them all, or last on
    another route (where it may wait, but nothing after it can close a cyclic wait)."""
    problem = feas.problem
    model = problem.energy_model
    routes = {u: list(order) for u, order in routes.items()}
    planned = {t for order in routes.values() for t in order}
    vehicles = [problem.fleet.get(u) for u in routes]
    task_ids = [t.id for t in problem.tasks]
    keys = [("task", t) for t in task_ids] + [("start", u.id) for u in vehicles] + [("home", u.id) for u in vehicles]
    pos = {k: i for i, k in enumerate(keys)}
    dist = feas.distance_matrix(keys)
    first_of = {b: a for a, b in coupled_pairs(problem.tasks)}
    second_of = {a: b for a, b in coupled_pairs(problem.tasks)}
    partner = {**first_of, **second_of}
    # explicit 'after' relations only: a coupling's order is kept by inserting it as one block
    after_edges = precedence_edges(problem.tasks, pairs=[])
    related = {t for edge in after_edges for t in edge}
    preds: dict[str, set[str]] = {}
    for before, after in after_edges:
        preds.setdefault(after, set()).add(before)

    def route_nodes(uav_id: str) -> list[int]:
        return [pos[("start", uav_id)], *(pos[("task", t)] for t in routes[uav_id]), pos[("home", uav_id)]]

    def route_cost(uav_id: str, nodes: list[int]) -> tuple[float, float, float]:
        uav = problem.fleet.get(uav_id)
        length = float(sum(dist[a, b] for a, b in zip(nodes, nodes[1:])))
        tasks = [problem.task(t) for t in routes[uav_id]]
        energy = model.travel_energy(uav, length) + sum(model.task_energy(uav, t) for t in tasks)
        duration = model.travel_time(uav, length) + sum(t.service_time_s for t in tasks)
        return length, energy, duration

    depth: dict[str, int] = {}

    def level(t: str) -> int:  # predecessors first
        if t not in depth:
            depth[t] = 0
            depth[t] = 1 + max((level(p) for p in preds.get(t, ())), default=-1)
        return depth[t]

    order = sorted(
        (t for t in candidates if t not in planned and t not in first_of),
        key=lambda t: (level(t), not problem.task(t).required, -problem.task(t).priority, t),
    )
    for task_id in order:
        block = [task_id] + ([second_of[task_id]] if task_id in second_of else [])
        if any(b in planned for b in block):
            continue
        if any(b in related for b in block) and not with_precedence:
            continue  # timing across routes: the solver's own insertion places these
        if any(p not in planned and p not in problem.completed for b in block for p in preds.get(b, ())):
            continue
        block_tasks = [problem.task(b) for b in block]
        carries = any(t.kind in LOAD_KINDS for t in block_tasks)
        block_nodes = [pos[("task", b)] for b in block]
        inner = float(sum(dist[a, b] for a, b in zip(block_nodes, block_nodes[1:])))
        best: tuple[float, str, int] | None = None
        positions = _pred_positions(routes, block, preds, planned)
        owners = {u for u, _ in positions}
        earliest = {u: max(i for uu, i in positions if uu == u) + 1 for u in owners} if len(owners) == 1 else {}
        # a successor last on a route waits at most until its predecessors' routes are through
        wait_until = max((route_cost(u, route_nodes(u))[2] for u in owners), default=0.0)
        for uav in vehicles:
            if not all(feas.feasible(uav.id, b) for b in block):
                continue

            nodes = route_nodes(uav.id)
            _length, energy, duration = route_cost(uav.id, nodes)
            profile = BayProfile(uav, [problem.task(t) for t in routes[uav.id]], partner) if carries else None
            budget = uav.battery - problem.fleet.reserve_of(uav) - ENERGY_MARGIN  # arc energies round in the solver
            service_e = sum(model.task_energy(uav, t) for t in block_tasks)
            service_t = sum(t.service_time_s for t in block_tasks)
            legs = np.array([dist[a, b] for a, b in zip(nodes, nodes[1:])])
            into = np.array([dist[a, block_nodes[0]] for a in nodes[:-1]])
            out = np.array([dist[block_nodes[-1], b] for b in nodes[1:]])
            delta = into + inner + out - legs
            if uav.id in earliest:
                delta[: earliest[uav.id]] = np.inf  # not before its predecessors
            elif owners:
                delta[:-1] = np.inf  # another UAV's predecessors: only last, before home
                duration = max(duration, wait_until)
            for k in np.argsort(delta, kind="stable"):
                extra = float(delta[k])
                if not np.isfinite(extra):
                    break
                if energy + model.travel_energy(uav, extra) + service_e > budget + 1e-12:
                    break  # sorted by added length: later positions cost more energy
                if duration + model.travel_time(uav, extra) + service_t > max_route_duration_s - 1.0:
                    break
                if profile is not None and not profile.fits(block_tasks, int(k), partner):
                    continue  # the bay is full there: a later, dearer position may still fit
                if best is None or extra < best[0]:
                    best = (extra, uav.id, int(k))
                break
        if best is not None:
            _, uav_id, k = best
            routes[uav_id][k:k] = block
            planned.update(block)
    return routes


def _pred_positions(routes, block, preds, planned):
    """(UAV, index in its route) of every planned predecessor of the block's tasks."""
    return [(u, routes[u].index(p)) for b in block for p in preds.get(b, ()) if p in planned
            for u in routes if p in routes[u]]
