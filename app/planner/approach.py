"""Anchors: where a UAV starts, lands or serves a task, tied to a planning-grid cell.

A task whose target is an obstacle is served from an approach point within its extent plus
standoff. On the coarse planning grid such a point may not exist although the image-
resolution grid has free ground there (a coarse cell is blocked as soon as any of its fine
cells is), so when no coarse cell qualifies the approach is searched on the fine grid: the
free fine cell within reach with the shortest fine path to a passable coarse cell of a
UAV-connected component. That fine path is the anchor's ``lead``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from app.domain.grid import OccupancyGrid
from app.planner.paths import grid_graph

Point = tuple[float, float]
#: fine search windows reach this many planning cells beyond the approach radius, doubling up to the whole grid
WINDOW_MARGIN_CELLS = 2


@dataclass(frozen=True)
class Anchor:
    point: Point  # where the UAV actually is / serves [m]
    cell: int  # flat index on the planning grid
    offset_m: float  # length of the leg between point and cell centre [m]
    #: that leg as a polyline from ``point`` to the cell centre when it is not straight (a fine-grid path)
    lead: tuple[Point, ...] = ()

    def lead_points(self, centre: Point) -> list[Point]:
        """Polyline [m] from ``point`` to the cell centre ``centre``."""
        return list(self.lead) if self.lead else [self.point, centre]


def flat(grid: OccupancyGrid, cell: tuple[int, int]) -> int:
    return cell[0] * grid.shape[1] + cell[1]


def cells_within(grid: OccupancyGrid, point: Point, radius_m: float) -> list[tuple[int, int]]:
    """Passable cells whose centres lie within ``radius_m`` of ``point``, nearest first."""
    res = grid.resolution_m
    r0, c0 = grid.cell_of(point)
    span = int(math.ceil(radius_m / res)) + 1
    rows, cols = grid.shape
    rr, cc = np.mgrid[max(r0 - span, 0) : min(r0 + span + 1, rows), max(c0 - span, 0) : min(c0 + span + 1, cols)]
    d = np.hypot((cc + 0.5) * res - point[0], (rr + 0.5) * res - point[1])
    ok = (d <= radius_m + 1e-9) & grid.passable[rr, cc]
    rs, cs, ds = rr[ok], cc[ok], d[ok]
    order = np.lexsort((cs, rs, ds))
    return list(zip(rs[order].tolist(), cs[order].tolist()))


def approach_anchor(grid: OccupancyGrid, fine: OccupancyGrid, point: Point, radius_m: float,
                    reachable: np.ndarray, uncertain_cost: float = 1.0) -> Anchor | None:
    """Where a target at ``point`` is served: the target itself when its planning cell is reachable,
    else the nearest reachable planning cell within ``radius_m``, else a fine-grid approach.
    ``reachable`` marks planning cells connected to a UAV."""
    cell = grid.cell_of(point)
    if reachable[cell]:  # the target itself is open ground
        return Anchor(point, flat(grid, cell), math.dist(point, grid.center_of(cell)))
    for cand in cells_within(grid, point, max(radius_m, 0.5 * grid.resolution_m)):
        if reachable[cand]:
            return Anchor(grid.center_of(cand), flat(grid, cand), 0.0)
    return fine_approach(grid, fine, point, radius_m, reachable, uncertain_cost)


def fine_approach(grid: OccupancyGrid, fine: OccupancyGrid, point: Point, radius_m: float,
                  reachable: np.ndarray, uncertain_cost: float = 1.0) -> Anchor | None:
    """A free fine cell within ``radius_m`` of ``point`` joined by a fine path to a reachable planning
    cell; the one with the shortest such path (then nearest the target). None if there is none."""
    rows, cols = fine.shape
    res = fine.resolution_m
    if not _connected_within(grid, fine, point, radius_m, reachable):
        return None  # no fine path can exist: skip the window search, which would grow to the whole grid
    margin = radius_m + WINDOW_MARGIN_CELLS * grid.resolution_m
    r0, c0 = fine.cell_of(point)
    while True:
        span = int(math.ceil(margin / res)) + 1
        lo_r, hi_r, lo_c, hi_c = max(r0 - span, 0), min(r0 + span + 1, rows), max(c0 - span, 0), min(c0 + span + 1, cols)
        window = OccupancyGrid(fine.cells[lo_r:hi_r, lo_c:hi_c], res)
        rr, cc = np.mgrid[lo_r:hi_r, lo_c:hi_c]
        xs, ys = (cc + 0.5) * res, (rr + 0.5) * res
        passable = window.passable
        g_rows = np.clip(np.floor(ys / grid.resolution_m).astype(int), 0, grid.shape[0] - 1)
        g_cols = np.clip(np.floor(xs / grid.resolution_m).astype(int), 0, grid.shape[1] - 1)
        goal = passable & reachable[g_rows, g_cols]
        near = passable & (np.hypot(xs - point[0], ys - point[1]) <= radius_m + 1e-9)
        whole = (lo_r, lo_c, hi_r, hi_c) == (0, 0, rows, cols)
        if not near.any():
            return None  # no free ground within reach: a larger window cannot add any
        if goal.any():
            found = _best_lead(window, goal, near, uncertain_cost)
            if found is not None:
                cells, length = found
                pts = [((lo_c + c + 0.5) * res, (lo_r + r + 0.5) * res) for r, c in cells]
                target_cell = grid.cell_of(pts[-1])
                centre = grid.center_of(target_cell)
                pts.append(centre)
                return Anchor(pts[0], flat(grid, target_cell), length + math.dist(pts[-2], centre), tuple(pts))
        if whole:
            return None
        margin *= 2


def _connected_within(grid: OccupancyGrid, fine: OccupancyGrid, point: Point, radius_m: float,
                      reachable: np.ndarray) -> bool:
    """Whether some free fine cell within ``radius_m`` of ``point`` shares a 4-connected component of the
    fine grid with a fine cell of a reachable planning cell. The fine graph (:func:`grid_graph`) moves
    diagonally only where both orthogonal neighbours are passable, so its components are exactly these."""
    passable = fine.passable
    labels, goal_labels = _fine_components(grid, fine, reachable)
    res = fine.resolution_m
    r0, c0 = fine.cell_of(point)
    span = int(math.ceil(radius_m / res)) + 1
    rr, cc = np.mgrid[max(r0 - span, 0) : min(r0 + span + 1, fine.shape[0]),
                      max(c0 - span, 0) : min(c0 + span + 1, fine.shape[1])]
    near = passable[rr, cc] & (np.hypot((cc + 0.5) * res - point[0], (rr + 0.5) * res - point[1]) <= radius_m + 1e-9)
    near_labels = np.unique(labels[rr, cc][near])
    if near_labels.size == 0:
        return False
    return bool(np.isin(near_labels, goal_labels).any())


def _fine_components(grid: OccupancyGrid, fine: OccupancyGrid, reachable: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(component labels of the fine grid, labels that hold a fine cell of a reachable planning cell),
    computed once per grid pair and ``reachable`` mask (a scene asks for hundreds of approaches).

    The cache lives on ``fine``, whose cells are made read-only the first time (:func:`freeze_cells`): they
    cannot change under it, so only the planning grid's shape and the (planning-sized) mask key it."""
    key = (grid.shape, grid.resolution_m,
           hashlib.blake2b(np.ascontiguousarray(reachable).tobytes(), digest_size=16).digest())
    cached = fine.__dict__.get("_components")
    if cached is not None and cached[0] == key:
        return cached[1], cached[2]
    freeze_cells(fine)
    passable = fine.passable
    labels, _ = ndimage.label(passable)
    res = fine.resolution_m
    f_rows = np.minimum((np.arange(fine.shape[0]) + 0.5) * res // grid.resolution_m, grid.shape[0] - 1).astype(int)
    f_cols = np.minimum((np.arange(fine.shape[1]) + 0.5) * res // grid.resolution_m, grid.shape[1] - 1).astype(int)
    goal = passable & reachable[np.ix_(f_rows, f_cols)]
    goal_labels = np.unique(labels[goal])
    object.__setattr__(fine, "_components", (key, labels, goal_labels))  # the grid is frozen; a cache is not its value
    return labels, goal_labels


def freeze_cells(grid: OccupancyGrid) -> None:
    """Make ``grid``'s cells read-only, so a cache kept on the (frozen) grid stays valid: a writable array
    is swapped for a read-only copy once (no one holding the old array can change the grid's cells)."""
    if grid.cells.flags.writeable or grid.cells.base is not None:
        cells = np.array(grid.cells, copy=True)
        cells.setflags(write=False)
        object.__setattr__(grid, "cells", cells)  # the grid is frozen; its value is unchanged


def _best_lead(window: OccupancyGrid, goal: np.ndarray, near: np.ndarray, uncertain_cost: float) -> tuple[list[tuple[int, int]], float] | None:
    """Cells (window row, col) of the shortest fine path from a ``near`` cell to any ``goal`` cell, and its
    cost [m]; ties go to the lowest flat index, so the choice is deterministic."""
    cols = window.shape[1]
    graph = grid_graph(window, uncertain_cost)
    goals = np.flatnonzero(goal.ravel())
    dist, pred, _source = dijkstra(graph, directed=True, indices=goals, min_only=True, return_predecessors=True)
    cand = np.flatnonzero(near.ravel())
    cand = cand[np.isfinite(dist[cand])]
    if cand.size == 0:
        return None
    best = int(cand[np.lexsort((cand, dist[cand]))[0]])
    path = [best]
    while pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    return [divmod(c, cols) for c in path], float(dist[best])
