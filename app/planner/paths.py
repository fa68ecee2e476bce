"""Shortest paths on the planning grid: single-query A* and a batched distance/path matrix.

Moves are 8-connected without corner cutting (a diagonal needs both orthogonal
neighbours passable). A move costs its length [m] times the mean of the two cells'
multipliers: 1 on free cells, ``1 + uncertain_cost`` on uncertain ones. Because the
multipliers are >= 1, path cost is an upper bound on path length, which keeps energy
estimates made from it on the safe side.
"""

from __future__ import annotations

import hashlib
import heapq
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from app.domain.grid import UNCERTAIN, OccupancyGrid

SQRT2 = math.sqrt(2.0)
#: (d_row, d_col, length in cells) of the 8 moves
MOTIONS = ((0, 1, 1.0), (1, 0, 1.0), (0, -1, 1.0), (-1, 0, 1.0), (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2))
#: sources per Dijkstra call; bounds the float64 distance block held at once
SOURCE_CHUNK = 64


def cell_multipliers(grid: OccupancyGrid, uncertain_cost: float) -> np.ndarray:
    return np.where(grid.cells == UNCERTAIN, 1.0 + uncertain_cost, 1.0)


def grid_graph(grid: OccupancyGrid, uncertain_cost: float) -> csr_matrix:
    """Sparse symmetric adjacency [m] of passable cells (flat index ``row * cols + col``)."""
    rows, cols = grid.shape
    passable = grid.passable
    mult = cell_multipliers(grid, uncertain_cost)
    index = np.arange(rows * cols).reshape(rows, cols)
    heads, tails, weights = [], [], []

    def add(a: tuple[slice, slice], b: tuple[slice, slice], ok: np.ndarray, length: float) -> None:
        src, dst = index[a][ok], index[b][ok]
        w = grid.resolution_m * length * 0.5 * (mult[a][ok] + mult[b][ok])
        heads.extend((src, dst))
        tails.extend((dst, src))
        weights.extend((w, w))

    a, b = (slice(None), slice(0, -1)), (slice(None), slice(1, None))
    add(a, b, passable[a] & passable[b], 1.0)
    a, b = (slice(0, -1), slice(None)), (slice(1, None), slice(None))
    add(a, b, passable[a] & passable[b], 1.0)
    # down-right: (r, c) -> (r+1, c+1) needs (r, c+1) and (r+1, c)
    a, b = (slice(0, -1), slice(0, -1)), (slice(1, None), slice(1, None))
    ok = passable[a] & passable[b] & passable[0:-1, 1:] & passable[1:, 0:-1]
    add(a, b, ok, SQRT2)
    # down-left: (r, c) -> (r+1, c-1) needs (r, c-1) and (r+1, c)
    a, b = (slice(0, -1), slice(1, None)), (slice(1, None), slice(0, -1))
    ok = passable[a] & passable[b] & passable[0:-1, 0:-1] & passable[1:, 1:]
    add(a, b, ok, SQRT2)
    n = rows * cols
    if not heads:
        return csr_matrix((n, n))
    return csr_matrix((np.concatenate(weights), (np.concatenate(heads), np.concatenate(tails))), shape=(n, n))


def astar(
    grid: OccupancyGrid, start: tuple[int, int], goal: tuple[int, int], uncertain_cost: float = 1.0
) -> tuple[float, list[tuple[int, int]]] | None:
    """Cheapest path between two cells (octile heuristic); ``(cost [m], cells)`` or None if unreachable."""
    passable = grid.passable
    rows, cols = grid.shape
    if not (passable[start] and passable[goal]):
        return None
    mult = cell_multipliers(grid, uncertain_cost)
    res = grid.resolution_m

    def heuristic(cell: tuple[int, int]) -> float:
        dr, dc = abs(cell[0] - goal[0]), abs(cell[1] - goal[1])
        return res * (max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc))

    best = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    open_heap = [(heuristic(start), 0.0, start)]
    closed: set[tuple[int, int]] = set()
    while open_heap:
        _, cost, cell = heapq.heappop(open_heap)
        if cell in closed:
            continue
        if cell == goal:
            path = [cell]
            while path[-1] in parent:
                path.append(parent[path[-1]])
            return cost, path[::-1]
        closed.add(cell)
        r, c = cell
        for dr, dc, length in MOTIONS:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or not passable[nr, nc]:
                continue
            if dr and dc and not (passable[r, nc] and passable[nr, c]):
                continue  # no corner cutting
            new_cost = cost + res * length * 0.5 * (mult[r, c] + mult[nr, nc])
            if new_cost < best.get((nr, nc), math.inf):
                best[(nr, nc)] = new_cost
                parent[(nr, nc)] = cell
                heapq.heappush(open_heap, (new_cost + heuristic((nr, nc)), new_cost, (nr, nc)))
    return None


@dataclass
class PathMatrix:
    """Costs [m] from every source cell to every target cell, and the paths behind them.

    A source's sweep may be limited to ``limit_m`` (large instances): targets it reaches within the
    limit get their exact shortest cost; any other pair goes via the hub ``h`` (a cell swept in full:
    the UAVs' starts and homes and landmarks spread over the tasks) that minimises
    ``d(h, source) + d(h, target)``, the length of a real path, so never below the shortest one and
    exact whenever either end is a hub. ``cells_path`` returns the path that cost belongs to."""

    grid: OccupancyGrid
    sources: np.ndarray  # flat cell indices, shape (S,)
    targets: np.ndarray  # flat cell indices, shape (T,)
    cost: np.ndarray  # (S, T) float64, inf where unreachable
    predecessors: np.ndarray  # (S, cells) int32, -9999 where none (beyond the limit of a limited sweep)
    hubs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # (H,) flat cells swept in full
    hub_dist: np.ndarray | None = None  # (H, cells) float64
    hub_pred: np.ndarray | None = None  # (H, cells) int32
    limit_m: float = math.inf

    def cells_path(self, source_row: int, target_cell: int) -> list[int]:
        """Flat cells from source ``source_row`` to ``target_cell`` (inclusive); empty if unreachable."""
        start = int(self.sources[source_row])
        path = _trace(self.predecessors[source_row], start, int(target_cell))
        if path or self.hub_dist is None or not len(self.hubs):
            return path
        h = _best_hub(self.hub_dist, start, int(target_cell))
        if h is None:
            return []
        hub = int(self.hubs[h])
        to_source = _trace(self.hub_pred[h], hub, start)
        to_target = _trace(self.hub_pred[h], hub, int(target_cell))
        if not to_source or not to_target:
            return []
        return to_source[::-1] + to_target[1:]


def _trace(pred: np.ndarray, start: int, target: int) -> list[int]:
    path = [target]
    while path[-1] != start:
        prev = int(pred[path[-1]])
        if prev < 0:
            return []
        path.append(prev)
    return path[::-1]


def _best_hub(hub_dist: np.ndarray, a: int, b: int) -> int | None:
    """The hub of the cheapest a -> hub -> b path (the first on ties, as :func:`via_hubs` has it)."""
    via = hub_dist[:, a] + hub_dist[:, b]
    h = int(np.argmin(via))
    return h if np.isfinite(via[h]) else None


def via_hubs(hub_dist: np.ndarray, sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(S, T) cost of the cheapest path source -> hub -> target over all hubs (inf if none)."""
    out = np.full((sources.size, targets.size), np.inf)
    for h in range(hub_dist.shape[0]):  # one (S, T) pass per hub keeps memory at two (S, T) blocks
        np.minimum(out, hub_dist[h, sources][:, None] + hub_dist[h, targets][None, :], out=out)
    return out


def batched_paths(
    grid: OccupancyGrid, sources: np.ndarray, targets: np.ndarray, uncertain_cost: float = 1.0,
    *, hubs: np.ndarray | None = None, limit_m: float = math.inf,
) -> PathMatrix:
    """One Dijkstra sweep per distinct source cell over the grid graph; sources that are not ``hubs``
    stop at ``limit_m`` and reach further targets via the hubs (see :class:`PathMatrix`).

    Sweeps are memoised on the grid (keyed by its cells' digest and the uncertain cost): residual
    replanning asks again for the same task sources, and only new UAV starts need a sweep."""
    sources = np.asarray(sources, dtype=np.int64)
    targets = np.asarray(targets, dtype=np.int64)
    hubs = np.unique(np.asarray(hubs if hubs is not None else [], dtype=np.int64))
    limited = math.isfinite(limit_m) and hubs.size > 0
    unique, inverse = np.unique(sources, return_inverse=True)
    n_cells = grid.cells.size
    cache = _sweep_cache(grid, uncertain_cost)

    def limit_of(cell: int) -> float:
        return limit_m if limited and cell not in hub_set else math.inf

    hub_set = set(hubs.tolist())
    wanted = {(c, limit_of(c)) for c in unique.tolist()} | {(c, math.inf) for c in hubs.tolist()}
    missing = sorted(k for k in wanted if k not in cache)
    if missing:
        graph = cache.get("graph")
        if graph is None:
            graph = cache["graph"] = grid_graph(grid, uncertain_cost)
        for lim in sorted({lim for _, lim in missing}):
            cells = np.array([c for c, l in missing if l == lim], dtype=np.int64)
            for lo in range(0, cells.size, SOURCE_CHUNK):
                chunk = cells[lo : lo + SOURCE_CHUNK]
                dist, pred = dijkstra(graph, directed=True, indices=chunk, return_predecessors=True, limit=lim)
                for k, cell in enumerate(chunk.tolist()):
                    cache[(cell, lim)] = (dist[k], pred[k].astype(np.int32))
    cost_u = np.empty((unique.size, targets.size))
    pred_u = np.empty((unique.size, n_cells), dtype=np.int32)
    for k, cell in enumerate(unique.tolist()):
        dist, pred = cache[(cell, limit_of(cell))]
        cost_u[k] = dist[targets]
        pred_u[k] = pred
    hub_dist = hub_pred = None
    if limited:
        hub_dist = np.stack([cache[(c, math.inf)][0] for c in hubs.tolist()])
        hub_pred = np.stack([cache[(c, math.inf)][1] for c in hubs.tolist()])
        cost_u = np.where(np.isfinite(cost_u), cost_u, via_hubs(hub_dist, unique, targets))
    # Evict oldest sweeps only after this call has read its own (a call may need more than the cap).
    while len(cache) > SWEEP_CACHE_SOURCES + 1:
        cache.pop(next(k for k in cache if k != "graph"))
    return PathMatrix(grid, sources, targets, cost_u[inverse], pred_u[inverse], hubs, hub_dist, hub_pred,
                      limit_m if limited else math.inf)


#: single-source sweeps kept per grid (each holds a distance and a predecessor row)
SWEEP_CACHE_SOURCES = 512


def _sweep_cache(grid: OccupancyGrid, uncertain_cost: float) -> dict:
    """(source cell, sweep limit [m]) -> (distance row, predecessor row), plus the grid graph under \"graph\"."""
    key = (hashlib.blake2b(grid.cells.tobytes(), digest_size=16).digest(), grid.resolution_m, uncertain_cost)
    store = grid.__dict__.get("_sweeps")
    if store is None or store[0] != key:
        store = (key, {})
        object.__setattr__(grid, "_sweeps", store)  # the grid is frozen; the cache is not part of its value
    return store[1]
