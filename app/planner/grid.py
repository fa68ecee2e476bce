"""Occupancy grids in the map frame (DESIGN.md): cell (row, col) covers
``[col·res, (col+1)·res) × [row·res, (row+1)·res)`` metres, origin at the map origin.

Cell codes are ordered by severity so that overlaying and pooling take the maximum:
FREE < UNCERTAIN < OCCUPIED < NO_FLY. Occupied and no-fly cells are impassable;
uncertain cells are passable at an extra cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

FREE = 0
UNCERTAIN = 1
OCCUPIED = 2
NO_FLY = 3

CODE_NAMES = {FREE: "free", UNCERTAIN: "uncertain", OCCUPIED: "occupied", NO_FLY: "no_fly"}
CODE_OF = {name: code for code, name in CODE_NAMES.items()}


@dataclass(frozen=True)
class OccupancyGrid:
    """A 2D grid of cell codes with its cell size ``resolution_m`` [m]."""

    cells: np.ndarray  # uint8, shape (rows, cols)
    resolution_m: float

    def __post_init__(self) -> None:
        if self.cells.ndim != 2 or self.cells.size == 0:
            raise ValueError("occupancy grid must be a non-empty 2D array")
        if self.resolution_m <= 0:
            raise ValueError("resolution_m must be positive")
        if self.cells.dtype != np.uint8:
            object.__setattr__(self, "cells", self.cells.astype(np.uint8))

    @property
    def shape(self) -> tuple[int, int]:
        return self.cells.shape  # type: ignore[return-value]

    @property
    def size_m(self) -> tuple[float, float]:
        """(width, height) of the covered area [m]."""
        rows, cols = self.shape
        return cols * self.resolution_m, rows * self.resolution_m

    def contains(self, point: tuple[float, float]) -> bool:
        width, height = self.size_m
        return 0.0 <= point[0] < width and 0.0 <= point[1] < height

    def cell_of(self, point: tuple[float, float]) -> tuple[int, int]:
        """(row, col) of the cell holding a map point [m], clipped to the grid."""
        rows, cols = self.shape
        col = min(max(int(math.floor(point[0] / self.resolution_m)), 0), cols - 1)
        row = min(max(int(math.floor(point[1] / self.resolution_m)), 0), rows - 1)
        return row, col

    def center_of(self, cell: tuple[int, int]) -> tuple[float, float]:
        """Map point [m] at the centre of a (row, col) cell."""
        return ((cell[1] + 0.5) * self.resolution_m, (cell[0] + 0.5) * self.resolution_m)

    def code_at(self, point: tuple[float, float]) -> int:
        return int(self.cells[self.cell_of(point)])

    @property
    def passable(self) -> np.ndarray:
        """Boolean mask of cells a UAV may enter."""
        return self.cells <= UNCERTAIN

    def inflated(self, radius_m: float) -> "OccupancyGrid":
        """Grow every non-free code by a disk of ``radius_m`` [m] (maximum filter)."""
        radius_cells = int(math.ceil(radius_m / self.resolution_m - 1e-9))
        if radius_cells <= 0:
            return self
        size = 2 * radius_cells + 1
        yy, xx = np.mgrid[-radius_cells : radius_cells + 1, -radius_cells : radius_cells + 1]
        # A cell is inside the disk when its nearest point is within the radius (conservative).
        gap_x = np.maximum(np.abs(xx) - 0.5, 0.0)
        gap_y = np.maximum(np.abs(yy) - 0.5, 0.0)
        kernel = ((gap_x**2 + gap_y**2) * self.resolution_m**2 <= radius_m**2 + 1e-12).astype(np.uint8)
        assert kernel.shape == (size, size)
        grown = cv2.dilate(self.cells, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        return OccupancyGrid(grown, self.resolution_m)

    def coarsened(self, factor: int) -> "OccupancyGrid":
        """Max-pool by ``factor``: a coarse cell takes its worst fine cell, so a path that is free on the
        coarse grid is free on the fine grid. Partial edge blocks count as they are."""
        if factor <= 1:
            return self
        rows, cols = self.shape
        out_rows, out_cols = -(-rows // factor), -(-cols // factor)
        padded = np.full((out_rows * factor, out_cols * factor), NO_FLY, dtype=np.uint8)
        padded[:rows, :cols] = self.cells
        pooled = padded.reshape(out_rows, factor, out_cols, factor).max(axis=(1, 3))
        return OccupancyGrid(pooled, self.resolution_m * factor)

    def segment_free(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """True when the straight segment a-b [m] crosses only passable cells (supercover traversal)."""
        return not any(self.cells[cell] > UNCERTAIN for cell in self.segment_cells(a, b))

    def segment_cost(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        """Fraction of the segment's cells that are uncertain (0 when all free)."""
        cells = self.segment_cells(a, b)
        return sum(1 for c in cells if self.cells[c] == UNCERTAIN) / max(len(cells), 1)

    def segment_cells(self, a: tuple[float, float], b: tuple[float, float]) -> list[tuple[int, int]]:
        """Every cell the segment a-b touches (Amanatides-Woo traversal, corners count both sides)."""
        res = self.resolution_m
        x0, y0 = a[0] / res, a[1] / res
        x1, y1 = b[0] / res, b[1] / res
        rows, cols = self.shape
        col, row = int(math.floor(x0)), int(math.floor(y0))
        dx, dy = x1 - x0, y1 - y0
        step_c = 1 if dx > 0 else -1
        step_r = 1 if dy > 0 else -1
        t_delta_c = abs(1.0 / dx) if dx != 0 else math.inf
        t_delta_r = abs(1.0 / dy) if dy != 0 else math.inf
        t_max_c = ((col + (step_c > 0)) - x0) / dx if dx != 0 else math.inf
        t_max_r = ((row + (step_r > 0)) - y0) / dy if dy != 0 else math.inf
        cells: list[tuple[int, int]] = []

        def add(r: int, c: int) -> None:
            cells.append((min(max(r, 0), rows - 1), min(max(c, 0), cols - 1)))

        add(row, col)
        while t_max_c <= 1.0 or t_max_r <= 1.0:
            if abs(t_max_c - t_max_r) < 1e-12:
                # Passing exactly through a corner: both side neighbours are touched.
                add(row, col + step_c)
                add(row + step_r, col)
                col += step_c
                row += step_r
                t_max_c += t_delta_c
                t_max_r += t_delta_r
            elif t_max_c < t_max_r:
                col += step_c
                t_max_c += t_delta_c
            else:
                row += step_r
                t_max_r += t_delta_r
            add(row, col)
        return cells
