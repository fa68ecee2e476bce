"""Feasibility f_ij = e_cap · e_path · e_energy (paper eq. 8), with a reason for every zero.

Anchors tie map points to planning-grid cells: a UAV start or home inside an inflated
obstacle snaps to nearby free space; a task whose target is an obstacle is served from
an approach point within its extent plus standoff in free space connected to a UAV, found on
the fine grid when the planning grid has none (app/planner/approach.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy import ndimage

from app.domain.checks import coupled_pairs, precedence_edges
from app.domain.plan import DeferReason
from app.domain.tasks import Task
from app.planner.approach import Anchor, approach_anchor, cells_within, flat
from app.planner.paths import PathMatrix, batched_paths
from app.planner.problem import PlannerConfig, PlanningProblem

#: how far a UAV-task pair got before failing; the furthest stage names a task's reason
STAGES = {
    "uav_failed": 0, "no_capability": 0, "payload": 0, "not_allowed": 0,
    "start_blocked": 1, "home_blocked": 1, "no_approach": 1, "no_path": 1,
    "insufficient_energy": 2, "pair_energy": 2, "over_time_limit": 3,
}
#: a limited sweep reaches this many times the (Euclidean) k-th neighbour distance
SWEEP_MARGIN = 1.5
STAGE_REASON = {0: DeferReason.no_capable_uav, 1: DeferReason.unreachable,
                2: DeferReason.insufficient_energy, 3: DeferReason.over_time_limit}


def snap_anchor(problem: PlanningProblem, point: tuple[float, float], radius_m: float) -> Anchor | None:
    """Anchor for a UAV start or home: its own cell if passable, else the nearest passable cell
    within ``radius_m`` reachable by a straight leg that crosses no (uninflated) obstacle."""
    grid = problem.grid
    cell = grid.cell_of(point)
    if grid.passable[cell]:
        return Anchor(point, flat(grid, cell), math.dist(point, grid.center_of(cell)))
    for cand in cells_within(grid, point, radius_m):
        centre = grid.center_of(cand)
        if problem.raw.segment_free(point, centre):
            return Anchor(point, flat(grid, cand), math.dist(point, centre))
    return None


def task_anchor(problem: PlanningProblem, task: Task, reachable: np.ndarray, config: PlannerConfig) -> Anchor | None:
    """Where a task is served (:func:`app.planner.approach.approach_anchor`) within its extent plus standoff."""
    standoff = task.standoff_m if task.standoff_m is not None else config.default_standoff_m
    return approach_anchor(problem.grid, problem.fine, task.target.position, task.target.extent_m + standoff,
                           reachable, config.uncertain_cost)


@dataclass
class Feasibility:
    """Feasibility of every UAV-task pair, the distances behind it and a reason for every zero."""

    problem: PlanningProblem
    config: PlannerConfig
    start: dict[str, Anchor | None]
    home: dict[str, Anchor | None]
    service: dict[str, Anchor | None]
    paths: PathMatrix | None
    source_row: dict[tuple[str, str], int]
    target_col: dict[tuple[str, str], int]
    pair_reason: dict[tuple[str, str], str | None] = field(default_factory=dict)
    deferred: dict[str, tuple[DeferReason, str]] = field(default_factory=dict)

    def distance(self, a: tuple[str, str], b: tuple[str, str]) -> float:
        """Planned length [m] between two anchors ``("start"|"task"|"home", id)``; inf if no path.
        An entry of :meth:`distance_matrix` over every anchor, so the two never disagree."""
        index, matrix = self._anchor_distances
        i, j = index.get(a), index.get(b)
        return math.inf if i is None or j is None else float(matrix[i, j])

    @cached_property
    def _anchor_distances(self) -> tuple[dict[tuple[str, str], int], np.ndarray]:
        """:meth:`distance_matrix` of every anchor that exists, computed on the first scalar query
        (anchors and paths are fixed once :func:`analyse` has built them)."""
        keys = [(kind, ident) for kind, anchors in (("start", self.start), ("home", self.home), ("task", self.service))
                for ident, anchor in anchors.items() if anchor is not None]
        return {k: i for i, k in enumerate(keys)}, self.distance_matrix(keys)

    def distance_matrix(self, keys: list[tuple[str, str]]) -> np.ndarray:
        """Planned length [m] for every ordered pair of ``keys`` at once, as an (n, n) array: inf where
        an anchor is missing or no path joins them, 0 on the diagonal. The one place the anchor rule
        lives: legs within one cell (or every leg, with straight-line costs) are straight unless an
        anchor has a fine-grid lead; others are the offsets (leads) to the cell centres plus the grid path, looked up a -> b or, on the symmetric
        graph, b -> a."""
        n = len(keys)
        anchors = [self._anchor(k) for k in keys]
        present = np.array([a is not None for a in anchors])
        xy = np.array([a.point if a is not None else (np.nan, np.nan) for a in anchors], dtype=float).reshape(n, 2)
        euclid = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        if self.config.straight_line_costs or self.paths is None:
            out = euclid
        else:
            src = np.array([self.source_row.get(k, -1) for k in keys])
            tgt = np.array([self.target_col.get(k, -1) for k in keys])
            valid = (src >= 0)[:, None] & (tgt >= 0)[None, :]
            grid_cost = np.full((n, n), np.inf)
            rows, cols = np.nonzero(valid)
            grid_cost[rows, cols] = self.paths.cost[src[rows], tgt[cols]]
            grid_cost = np.where(valid, grid_cost, grid_cost.T)  # symmetric graph: use b -> a
            offsets = np.array([a.offset_m if a is not None else 0.0 for a in anchors])
            out = offsets[:, None] + grid_cost + offsets[None, :]
            cells = np.array([a.cell if a is not None else -1 for a in anchors])
            # within one passable cell a straight leg is free; a fine-grid lead goes via the cell centre
            straight = np.array([a is not None and not a.lead for a in anchors])
            same = (cells[:, None] == cells[None, :]) & straight[:, None] & straight[None, :]
            out = np.where(same, euclid, out)
        out = np.where(present[:, None] & present[None, :], out, np.inf)
        np.fill_diagonal(out, 0.0)
        return out

    def _anchor(self, key: tuple[str, str]) -> Anchor | None:
        kind, ident = key
        return {"start": self.start, "home": self.home, "task": self.service}[kind].get(ident)

    def feasible(self, uav_id: str, task_id: str) -> bool:
        return self.pair_reason.get((uav_id, task_id), "unknown") is None

    def feasible_uavs(self, task_id: str) -> list[str]:
        return [u.id for u in self.problem.fleet.uavs if self.feasible(u.id, task_id)]

    @property
    def plannable(self) -> list[str]:
        """Tasks at least one UAV may fly."""
        return [t.id for t in self.problem.tasks if t.id not in self.deferred]


def analyse(problem: PlanningProblem, config: PlannerConfig) -> Feasibility:
    """Anchors, batched paths and the pairwise feasibility table of the whole problem."""
    grid = problem.grid
    fleet = problem.fleet
    active = [u for u in fleet.uavs if u.operational]
    start = {u.id: snap_anchor(problem, u.position, config.start_snap_m) for u in fleet.uavs}
    home = {u.id: snap_anchor(problem, u.home_point, config.start_snap_m) for u in fleet.uavs}
    labels, _ = ndimage.label(grid.passable)  # 4-connectivity: diagonals need both sides free anyway
    flat_labels = labels.ravel()
    components = {int(flat_labels[a.cell]) for a in start.values() if a is not None} - {0}
    reachable = np.isin(labels, sorted(components))
    service = {t.id: task_anchor(problem, t, reachable, config) for t in problem.tasks}

    source_keys = [("task", t) for t, a in service.items() if a is not None]
    source_keys += [("start", u.id) for u in active if start[u.id] is not None]
    target_keys = [("task", t) for t, a in service.items() if a is not None]
    target_keys += [("home", u.id) for u in active if home[u.id] is not None]
    anchors = {**{("task", k): v for k, v in service.items()}, **{("start", k): v for k, v in start.items()},
               **{("home", k): v for k, v in home.items()}}
    paths = None
    if source_keys and target_keys and not config.straight_line_costs:
        task_anchors = [a for a in service.values() if a is not None]
        hubs, limit = sweep_plan(grid, task_anchors, [start[u.id] for u in active] + [home[u.id] for u in active], config)
        paths = batched_paths(
            grid,
            np.array([anchors[k].cell for k in source_keys]),  # type: ignore[union-attr]
            np.array([anchors[k].cell for k in target_keys]),  # type: ignore[union-attr]
            config.uncertain_cost, hubs=hubs, limit_m=limit,
        )
    feas = Feasibility(
        problem, config, start, home, service, paths,
        {k: i for i, k in enumerate(source_keys)}, {k: i for i, k in enumerate(target_keys)},
    )
    _pairwise(feas)
    _couplings(feas)
    _propagate(feas)
    return feas


def sweep_plan(grid, task_anchors: list[Anchor], fleet_anchors: list[Anchor | None],
               config: PlannerConfig) -> tuple[np.ndarray, float]:
    """(hub cells, sweep limit [m]) for :func:`batched_paths`. Up to ``sweep_full_max_tasks`` task
    anchors every sweep is complete (no hubs, no limit). Beyond, a task's sweep stops at the grid
    distance that holds about ``sweep_neighbours`` other tasks (from the Euclidean distance to the
    k-th nearest, a lower bound of the grid distance, with a margin), so every short leg a good route
    takes is exact; longer legs go via hubs: the UAVs' starts and homes and ``sweep_landmarks`` task
    anchors spread by farthest-point sampling, each swept in full."""
    n = len(task_anchors)
    if n <= config.sweep_full_max_tasks or config.sweep_neighbours <= 0:
        return np.zeros(0, dtype=np.int64), math.inf
    xy = np.array([a.point for a in task_anchors], dtype=float)
    k = min(config.sweep_neighbours, n - 1)
    kth = np.empty(n)
    for lo in range(0, n, 256):  # (256, n) blocks of the Euclidean distance matrix
        d = np.hypot(xy[lo : lo + 256, None, 0] - xy[None, :, 0], xy[lo : lo + 256, None, 1] - xy[None, :, 1])
        kth[lo : lo + 256] = np.partition(d, k, axis=1)[:, k]
    limit = SWEEP_MARGIN * float(np.quantile(kth, 0.9))
    chosen = [0]
    gap = np.hypot(*(xy - xy[0]).T)
    for _ in range(min(config.sweep_landmarks, n) - 1):
        nxt = int(np.argmax(gap))
        if gap[nxt] <= 0:
            break
        chosen.append(nxt)
        gap = np.minimum(gap, np.hypot(*(xy - xy[nxt]).T))
    cells = [task_anchors[i].cell for i in chosen] + [a.cell for a in fleet_anchors if a is not None]
    return np.unique(np.array(cells, dtype=np.int64)), limit


def _static_reason(feas: Feasibility, uav, task: Task) -> str | None:
    """The checks of a UAV-task pair that need no distance (capability, payload, anchors)."""
    config = feas.config
    if not uav.operational:
        return "uav_failed"
    if not config.ignore_capabilities:
        if not set(task.capabilities) <= set(uav.capabilities):
            return "no_capability"
        if task.payload_kg > uav.payload_kg + 1e-9:
            return "payload"
    if task.uavs is not None and uav.id not in task.uavs:
        return "not_allowed"
    if feas.start[uav.id] is None:
        return "start_blocked"
    if feas.home[uav.id] is None:
        return "home_blocked"
    if feas.service[task.id] is None:
        return "no_approach"
    return None


def _pairwise(feas: Feasibility) -> None:
    """Every UAV-task pair: the static checks, then out-and-back path, energy and duration for all
    tasks of a UAV at once (the flight model's travel time is evaluated on whole arrays)."""
    problem, config = feas.problem, feas.config
    model = problem.energy_model
    tasks = problem.tasks
    index, matrix = feas._anchor_distances
    for uav in problem.fleet.uavs:
        static = [_static_reason(feas, uav, t) for t in tasks]
        open_ = [k for k, r in enumerate(static) if r is None]
        if open_:
            cols = np.array([index[("task", tasks[k].id)] for k in open_])
            out = matrix[index[("start", uav.id)], cols]
            back = matrix[cols, index[("home", uav.id)]]
            service_e = np.array([model.task_energy(uav, tasks[k]) for k in open_], dtype=float)
            service_t = np.array([tasks[k].service_time_s for k in open_], dtype=float)
            finite = np.isfinite(out) & np.isfinite(back)
            out_f, back_f = np.where(finite, out, 0.0), np.where(finite, back, 0.0)
            left = uav.battery - (np.asarray(model.travel_energy(uav, out_f), dtype=float) + service_e
                                  + np.asarray(model.travel_energy(uav, back_f), dtype=float))
            duration = (np.asarray(model.travel_time(uav, out_f), dtype=float) + service_t
                        + np.asarray(model.travel_time(uav, back_f), dtype=float))
            reserve = problem.fleet.reserve_of(uav)
            for i, k in enumerate(open_):
                if not finite[i]:
                    static[k] = "no_path"
                elif left[i] < reserve - 1e-12:
                    static[k] = "insufficient_energy"
                elif duration[i] > config.max_route_duration_s:
                    static[k] = "over_time_limit"
        for task, reason in zip(tasks, static):
            feas.pair_reason[(uav.id, task.id)] = reason


def _couplings(feas: Feasibility) -> None:
    """A coupled pair is feasible for a UAV only if it can fly both, in order, and get home."""
    problem = feas.problem
    model = problem.energy_model
    for first, second in coupled_pairs(problem.tasks):
        t1, t2 = problem.task(first), problem.task(second)
        for uav in problem.fleet.uavs:
            if not (feas.feasible(uav.id, first) and feas.feasible(uav.id, second)):
                for tid in (first, second):
                    if feas.pair_reason[(uav.id, tid)] is None:
                        feas.pair_reason[(uav.id, tid)] = "pair_partner"
                continue
            legs = (feas.distance(("start", uav.id), ("task", first)) + feas.distance(("task", first), ("task", second))
                    + feas.distance(("task", second), ("home", uav.id)))
            spend = model.travel_energy(uav, legs) + model.task_energy(uav, t1) + model.task_energy(uav, t2)
            if uav.battery - spend < problem.fleet.reserve_of(uav) - 1e-12:
                feas.pair_reason[(uav.id, first)] = feas.pair_reason[(uav.id, second)] = "pair_energy"


def _reason_for(feas: Feasibility, task_id: str) -> tuple[DeferReason, str]:
    reasons = {u.id: feas.pair_reason[(u.id, task_id)] for u in feas.problem.fleet.uavs if u.operational}
    if not reasons:
        return DeferReason.no_capable_uav, "no operational UAV"
    if all(r == "pair_partner" for r in reasons.values()):
        return DeferReason.dependency_unmet, "no UAV can fly its coupled partner task"
    stage = max(STAGES.get(r or "", 0) for r in reasons.values())
    detail = ", ".join(f"{u}: {r}" for u, r in sorted(reasons.items()))
    return STAGE_REASON[stage], detail


def _propagate(feas: Feasibility) -> None:
    """Defer tasks no UAV can fly, then their dependants and coupled partners, to a fixpoint."""
    problem = feas.problem
    for task in problem.tasks:
        if not feas.feasible_uavs(task.id):
            feas.deferred[task.id] = _reason_for(feas, task.id)
    edges = precedence_edges(problem.tasks)
    pairs = coupled_pairs(problem.tasks)
    changed = True
    while changed:
        changed = False
        for before, after in edges:
            if before in feas.deferred and after not in feas.deferred:
                feas.deferred[after] = (DeferReason.dependency_unmet, f"needs {before}, which cannot be flown")
                changed = True
        for a, b in pairs:
            for x, y in ((a, b), (b, a)):
                if x in feas.deferred and y not in feas.deferred:
                    feas.deferred[y] = (DeferReason.dependency_unmet, f"coupled to {x}, which cannot be flown")
                    changed = True
