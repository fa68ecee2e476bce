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

    def inflated(self, radius_m: float) -> OccupancyGrid:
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

    def coarsened(self, factor: int) -> OccupancyGrid:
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
        """True when the straight segment a-b [m] touches only passable cells."""
        rows, cols = self.segment_cells(a, b)
        return bool(np.all(self.cells[rows, cols] <= UNCERTAIN))

    def segment_cells(self, a: tuple[float, float], b: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of every cell the segment a-b touches (its supercover).

        The segment is cut at every grid line it crosses; each piece's midpoint names one
        cell. Where it passes exactly through a grid corner, all four cells around the
        corner count, so a path never squeezes diagonally between two blocked cells.
        """
        res = self.resolution_m
        x0, y0, x1, y1 = a[0] / res, a[1] / res, b[0] / res, b[1] / res
        dx, dy = x1 - x0, y1 - y0
        ts = [np.array([0.0, 1.0])]
        tx = ty = np.empty(0)
        if dx != 0.0:
            xs = np.arange(math.floor(min(x0, x1)) + 1, math.ceil(max(x0, x1)))
            tx = (xs - x0) / dx
            ts.append(tx)
        if dy != 0.0:
            ys = np.arange(math.floor(min(y0, y1)) + 1, math.ceil(max(y0, y1)))
            ty = (ys - y0) / dy
            ts.append(ty)
        t = np.unique(np.concatenate(ts))
        mid = np.concatenate(([0.0], (t[:-1] + t[1:]) / 2.0, [1.0]))
        px, py = x0 + mid * dx, y0 + mid * dy
        col_parts, row_parts = [np.floor(px)], [np.floor(py)]
        if tx.size and ty.size:
            corners = tx[np.isclose(tx[:, None], ty[None, :], atol=1e-9).any(axis=1)]
            if corners.size:
                cx, cy = np.round(x0 + corners * dx), np.round(y0 + corners * dy)
                for ox, oy in ((-1, -1), (-1, 0), (0, -1), (0, 0)):
                    col_parts.append(cx + ox)
                    row_parts.append(cy + oy)
        n_rows, n_cols = self.shape
        cols = np.clip(np.concatenate(col_parts), 0, n_cols - 1).astype(np.int64)
        rows = np.clip(np.concatenate(row_parts), 0, n_rows - 1).astype(np.int64)
        return rows, cols
