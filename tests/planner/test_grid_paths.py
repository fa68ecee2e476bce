"""Grid geometry, inflation, coarsening, A* and the batched matrix on tiny documented grids."""

import math

import numpy as np
import pytest

from app.domain.grid import FREE, NO_FLY, OCCUPIED, UNCERTAIN, OccupancyGrid
from app.planner.paths import astar, batched_paths
from tests.factories import corridor_grid


def test_cell_centres_follow_the_map_frame():
    grid = OccupancyGrid(np.zeros((4, 6), np.uint8), 0.5)
    assert grid.center_of((1, 2)) == (1.25, 0.75)
    assert grid.cell_of((1.25, 0.75)) == (1, 2)
    assert grid.size_m == (3.0, 2.0)


def test_inflation_grows_obstacles_by_the_radius_and_keeps_severity():
    cells = np.zeros((9, 9), np.uint8)
    cells[4, 4] = OCCUPIED
    cells[0, 0] = NO_FLY
    grown = OccupancyGrid(cells, 1.0).inflated(1.0).cells
    assert grown[4, 5] == OCCUPIED and grown[3, 4] == OCCUPIED and grown[4, 6] == FREE
    assert grown[0, 1] == NO_FLY


def test_coarsening_is_conservative():
    cells = np.zeros((4, 4), np.uint8)
    cells[0, 1] = OCCUPIED
    cells[3, 3] = UNCERTAIN
    coarse = OccupancyGrid(cells, 1.0).coarsened(2)
    assert coarse.resolution_m == 2.0
    assert coarse.cells.tolist() == [[OCCUPIED, FREE], [FREE, UNCERTAIN]]


def test_astar_goes_round_the_wall_without_corner_cutting():
    grid = corridor_grid()
    cost, path = astar(grid, (0, 0), (0, 4))
    assert path[0] == (0, 0) and path[-1] == (0, 4)
    assert all(grid.passable[c] for c in path)
    for (r0, c0), (r1, c1) in zip(path, path[1:]):
        if r0 != r1 and c0 != c1:
            assert grid.passable[r0, c1] and grid.passable[r1, c0]
    # to the gap (4, 1) octile 3 + sqrt2, through the gap 2, up again 3 + sqrt2
    assert cost == pytest.approx(2 * (3 + math.sqrt(2)) + 2)


def test_astar_reports_unreachable():
    cells = np.zeros((5, 5), np.uint8)
    cells[:, 2] = OCCUPIED
    assert astar(OccupancyGrid(cells, 1.0), (0, 0), (0, 4)) is None


def test_uncertain_cells_cost_extra():
    cells = np.zeros((1, 5), np.uint8)
    cells[0, 2] = UNCERTAIN
    grid = OccupancyGrid(cells, 1.0)
    cost, _ = astar(grid, (0, 0), (0, 4), uncertain_cost=1.0)
    assert cost == pytest.approx(5.0)  # two half-moves into and out of the uncertain cell cost double


def test_batched_matrix_equals_astar_on_random_grids():
    rng = np.random.default_rng(7)
    for _ in range(3):
        cells = (rng.random((30, 40)) < 0.3).astype(np.uint8) * OCCUPIED
        cells[rng.random((30, 40)) < 0.1] = UNCERTAIN
        grid = OccupancyGrid(cells, 0.5)
        free = np.flatnonzero(grid.passable.ravel())
        pts = rng.choice(free, 12, replace=False)
        matrix = batched_paths(grid, pts, pts, uncertain_cost=0.7)
        for i in range(12):
            for j in range(12):
                a, b = divmod(int(pts[i]), 40), divmod(int(pts[j]), 40)
                ref = astar(grid, a, b, uncertain_cost=0.7)
                if ref is None:
                    assert math.isinf(matrix.cost[i, j])
                else:
                    assert matrix.cost[i, j] == pytest.approx(ref[0])
                    cells_path = matrix.cells_path(i, int(pts[j]))
                    assert cells_path[0] == pts[i] and cells_path[-1] == pts[j]


def test_segment_supercover_counts_corner_neighbours():
    cells = np.zeros((3, 3), np.uint8)
    cells[0, 1] = OCCUPIED
    grid = OccupancyGrid(cells, 1.0)
    # the anti-diagonal passes exactly through the corner shared with blocked cell (0, 1)
    assert not grid.segment_free((0.0, 2.0), (2.0, 0.0))
    assert grid.segment_free((0.5, 2.5), (2.5, 2.5))
    assert grid.segment_free((0.5, 0.5), (0.5, 2.5))


def test_limited_sweeps_are_exact_within_the_limit_and_real_paths_beyond():
    """Large instances stop task sweeps at a limit and join farther pairs via fully swept hubs:
    within the limit the cost is the shortest one; beyond it, the cost of a real path (never below
    the shortest, exact when an end is a hub) that ``cells_path`` returns."""
    rng = np.random.default_rng(3)
    cells = (rng.random((40, 50)) < 0.25).astype(np.uint8) * OCCUPIED
    grid = OccupancyGrid(cells, 0.5)
    free = np.flatnonzero(grid.passable.ravel())
    pts = rng.choice(free, 30, replace=False)
    hubs = pts[:5]
    full = batched_paths(grid, pts, pts)
    limited = batched_paths(grid, pts, pts, hubs=hubs, limit_m=4.0)
    checked_via = 0
    for i in range(len(pts)):
        for j in range(len(pts)):
            exact, got = full.cost[i, j], limited.cost[i, j]
            if math.isinf(exact):
                assert math.isinf(got)
                continue
            if exact <= 4.0 or pts[i] in hubs or pts[j] in hubs:
                assert got == pytest.approx(exact)
            else:
                assert got >= exact - 1e-9
            path = limited.cells_path(i, int(pts[j]))
            assert path[0] == pts[i] and path[-1] == pts[j]
            length = 0.0
            for a, b in zip(path, path[1:]):
                (r0, c0), (r1, c1) = divmod(a, 50), divmod(b, 50)
                assert max(abs(r0 - r1), abs(c0 - c1)) == 1 and grid.passable[r1, c1]
                length += 0.5 * math.hypot(r1 - r0, c1 - c0)
            assert length == pytest.approx(got)  # the cost is that path's length
            checked_via += exact > 4.0
    assert checked_via > 100
