"""Which targets a UAV can physically reach: Phi, inflation, flood fill from the homes.

Used by the build (to check each scene's declared unreachable objects) and by the tests. A
target counts as reachable when its cell, or some cell within its extent plus standoff, lies in
a home's connected component.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from scipy import ndimage

from app.domain.fleet import Fleet
from app.domain.grid import OccupancyGrid
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.perception.occupancy import semantic_to_grid

INFLATION_M = 0.6  # uav_radius_m + safety_margin_m of the default settings
DEFAULT_STANDOFF_M = 2.0
PLANNING_CELL_M = 0.5  # planning_cell_m of the default settings
MAX_PLANNING_CELLS = 90_000


def reachable_cells(grid: OccupancyGrid, starts: Iterable[tuple[float, float]], snap_m: float = 1.5) -> np.ndarray:
    """Boolean mask of passable cells 4-connected to any start [m] (a start inside an obstacle snaps
    to the nearest passable cell within ``snap_m``)."""
    passable = grid.passable
    labels, _ = ndimage.label(passable)
    keep: set[int] = set()
    for point in starts:
        r, c = grid.cell_of(point)
        if labels[r, c]:
            keep.add(int(labels[r, c]))
            continue
        k = int(math.ceil(snap_m / grid.resolution_m))
        window = labels[max(r - k, 0) : r + k + 1, max(c - k, 0) : c + k + 1]
        keep.update(int(v) for v in np.unique(window) if v)
    return np.isin(labels, sorted(keep)) if keep else np.zeros_like(passable)


def planning_grid(semantic_map: SemanticMap, shape: tuple[int, int], mpp: float, avoid: Sequence[str] = (),
                  inflation_m: float = INFLATION_M, coarsen_to_m: float | None = None,
                  max_cells: int = MAX_PLANNING_CELLS) -> OccupancyGrid:
    """Phi + inflation, optionally max-pooled to about ``coarsen_to_m`` cells, growing the cell
    until at most ``max_cells`` remain (as the planning pipeline does)."""
    grid = semantic_to_grid(semantic_map, shape=shape, meters_per_pixel=mpp, avoid=avoid).inflated(inflation_m)
    if coarsen_to_m:
        factor = max(int(round(coarsen_to_m / mpp)), 1)
        while math.ceil(shape[0] / factor) * math.ceil(shape[1] / factor) > max_cells:
            factor += 1
        grid = grid.coarsened(factor)
    return grid


def target_reachable(task: Task, grid: OccupancyGrid, reach: np.ndarray) -> bool:
    """True when the target's cell, or a cell within its extent plus standoff, is reachable
    (the approach rule of DESIGN.md: obstacles are served from the nearest reachable free cell)."""
    x, y = task.target.position
    if reach[grid.cell_of((x, y))]:
        return True
    standoff = task.standoff_m if task.standoff_m is not None else DEFAULT_STANDOFF_M
    radius = max(task.target.extent_m + standoff, grid.resolution_m)
    res = grid.resolution_m
    r0, c0 = grid.cell_of((x - radius, y - radius))
    r1, c1 = grid.cell_of((x + radius, y + radius))
    rr, cc = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    near = np.hypot((cc + 0.5) * res - x, (rr + 0.5) * res - y) <= radius
    return bool((reach[r0 : r1 + 1, c0 : c1 + 1] & near).any())


def unreachable_tasks(tasks: Sequence[Task], semantic_map: SemanticMap, fleet: Fleet, shape: tuple[int, int],
                      mpp: float, avoid: Sequence[str] = (), coarsen_to_m: float | None = None,
                      max_cells: int = MAX_PLANNING_CELLS) -> list[str]:
    """Ids of the tasks whose target no UAV home connects to on the inflated grid."""
    grid = planning_grid(semantic_map, shape, mpp, avoid, coarsen_to_m=coarsen_to_m, max_cells=max_cells)
    reach = reachable_cells(grid, [u.home_point for u in fleet.uavs])
    return [task.id for task in tasks if not target_reachable(task, grid, reach)]
