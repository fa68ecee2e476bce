"""Masks of semantic-map objects: run-length encoding and rasterising one object (polygon, RLE or box).

Shared by Phi (perception), grounding (mission) and evaluation; pixels are image (row, col).
"""

from __future__ import annotations

import cv2
import numpy as np

from app.domain.semantic import MaskRLE, SemanticObject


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
