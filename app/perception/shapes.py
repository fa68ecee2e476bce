"""Shape completion of rectangular objects: a gable roof's shaded half joins its lit half.

A building under a low sun shows two roof halves of one colour (chromaticity) and two
lightnesses; the pixel classifier often keeps the lit half only and calls the dark half a
free surface (bridge, parking), which leaves half a building free for the planner. The
building grows into the connected pixels of its roof chromaticity around it, and the growth
is accepted only when the result is still one rectangle of plausible size.
"""

from __future__ import annotations

import cv2
import numpy as np

from app.perception.instances import Instance

#: classes completed to their rectangle
RECTANGULAR_CLASSES = frozenset({"building", "shed", "roof", "damaged_structure"})
#: chromaticity distance (CIELAB a, b units) of a pixel of the same roof; lightness may drop by this much
CHROMA_TOLERANCE = 6.0
DARKER_BY = 60.0
#: growth accepted up to this multiple of the area, when the result fills its rotated rectangle this well
MAX_GROWTH = 3.0
MIN_RECTANGULARITY = 0.85


def complete_rectangle(inst: Instance, lab: np.ndarray) -> Instance:
    """The instance grown into adjacent same-chromaticity pixels when the grown mask stays one
    rectangle; ``lab`` is the full image in CIELAB (float, L 0-100)."""
    if inst.label not in RECTANGULAR_CLASSES:
        return inst
    rows, cols = lab.shape[:2]
    x0, y0, x1, y1 = inst.bbox
    pad = max(x1 - x0, y1 - y0)
    cx0, cy0, cx1, cy1 = max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, cols), min(y1 + pad, rows)
    crop = lab[cy0:cy1, cx0:cx1]
    seed = np.zeros(crop.shape[:2], np.uint8)
    seed[y0 - cy0 : y1 - cy0, x0 - cx0 : x1 - cx0] = inst.mask
    inside = crop[seed > 0]
    if inside.size == 0:
        return inst
    mean = inside.mean(axis=0)
    chroma = np.hypot(crop[..., 1] - mean[1], crop[..., 2] - mean[2])
    same = (chroma < CHROMA_TOLERANCE) & (crop[..., 0] > mean[0] - DARKER_BY) & (crop[..., 0] < mean[0] + 15)
    same = cv2.morphologyEx((same | (seed > 0)).astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    same |= seed
    count, comp = cv2.connectedComponents(same, connectivity=4)
    labels = np.unique(comp[seed > 0])
    labels = labels[labels > 0]
    if labels.size == 0:
        return inst
    grown = np.isin(comp, labels)
    area, before = int(grown.sum()), int(seed.sum())
    if area <= before * 1.05 or area > MAX_GROWTH * before:
        return inst
    pts = cv2.findNonZero(grown.astype(np.uint8))
    (_, _), (w, h), _ = cv2.minAreaRect(pts)
    if area < MIN_RECTANGULARITY * w * h:
        return inst
    grown |= seed > 0
    ys, xs = np.nonzero(grown)
    gx0, gy0 = int(xs.min()), int(ys.min())
    mask = grown[gy0 : int(ys.max()) + 1, gx0 : int(xs.max()) + 1]
    return Instance(inst.label, mask, cx0 + gx0, cy0 + gy0, inst.score, inst.source,
                    {**inst.attributes, "completed": True})
