"""Phi: the deterministic semantic -> occupancy conversion (paper eq. 4).

Each object's mask (polygon, RLE or, failing both, its box) is painted with its
planning semantics; overlaps keep the most severe code. Classes the mission says to
avoid become no-fly. Objects added by targeted grounding (``attributes["targeted"]``)
serve the mission only: they do not change the trusted navigation grid (paper §III-B). The result is at image resolution (one cell per pixel); inflation
and coarsening happen in the planner.
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import numpy as np

from app.domain.semantic import MaskRLE, SemanticMap, SemanticObject
from app.perception.ontology import Planning, normalise_label, planning_of
from app.planner.grid import CODE_OF, OccupancyGrid

#: cells codes per planning semantics
PLANNING_CODE = {p: CODE_OF[p.value] for p in Planning}


def decode_rle(rle: MaskRLE) -> np.ndarray:
    """Boolean mask (height, width) from alternating background/foreground runs."""
    height, width = rle.size
    flat = np.zeros(height * width, dtype=bool)
    position, value = 0, False
    for run in rle.counts:
        if value:
            flat[position : position + run] = True
        position += run
        value = not value
    return flat.reshape(height, width)


def encode_rle(mask: np.ndarray) -> MaskRLE:
    """Inverse of :func:`decode_rle` for a boolean (height, width) mask."""
    flat = np.asarray(mask, dtype=bool).ravel()
    changes = np.flatnonzero(np.diff(np.concatenate(([False], flat, [False])).astype(np.int8)))
    boundaries = np.concatenate(([0], changes, [flat.size]))
    counts = np.diff(boundaries).tolist()
    if counts and counts[-1] == 0:
        counts.pop()
    return MaskRLE(size=(int(mask.shape[0]), int(mask.shape[1])), counts=[int(c) for c in counts])


def object_mask(obj: SemanticObject, shape: tuple[int, int]) -> np.ndarray:
    """Boolean mask (rows, cols) of one object on an image of ``shape``."""
    rows, cols = shape
    if obj.mask_rle is not None:
        mask = decode_rle(obj.mask_rle)
        if mask.shape != (rows, cols):
            mask = cv2.resize(mask.astype(np.uint8), (cols, rows), interpolation=cv2.INTER_NEAREST).astype(bool)
        return mask
    canvas = np.zeros((rows, cols), dtype=np.uint8)
    if obj.polygon is not None:
        # Vertices are pixel coordinates of corners; fill covers pixels whose centres fall inside.
        pts = np.round(np.asarray(obj.polygon, dtype=np.float64) * 8).astype(np.int32)
        cv2.fillPoly(canvas, [pts], 1, lineType=cv2.LINE_8, shift=3)
    else:
        x0, y0, x1, y1 = (int(round(v)) for v in obj.bbox)
        canvas[max(y0, 0) : max(y1, 0), max(x0, 0) : max(x1, 0)] = 1
    return canvas.astype(bool)


def planning_semantics(obj: SemanticObject, avoid: Iterable[str] = ()) -> Planning:
    """Planning semantics of one object: its override, the mission's avoid list, then the ontology."""
    avoided = {normalise_label(a) for a in avoid}
    if normalise_label(obj.label) in avoided:
        return Planning.no_fly
    if obj.planning is not None:
        return Planning(obj.planning)
    return planning_of(obj.label)


def semantic_to_grid(
    semantic_map: SemanticMap, *, shape: tuple[int, int], meters_per_pixel: float, avoid: Iterable[str] = ()
) -> OccupancyGrid:
    """Phi: rasterise a semantic map into an image-resolution occupancy grid of ``shape`` (rows, cols)."""
    avoid = list(avoid)
    cells = np.zeros(shape, dtype=np.uint8)
    for obj in semantic_map.objects:
        if obj.attributes.get("targeted") is True:
            continue
        code = PLANNING_CODE[planning_semantics(obj, avoid)]
        if code == 0:
            continue
        mask = object_mask(obj, shape)
        cells[mask] = np.maximum(cells[mask], code)
    return OccupancyGrid(cells, meters_per_pixel)
