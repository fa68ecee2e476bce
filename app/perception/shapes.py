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

from app.perception.instances import Instance, union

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
    _count, comp = cv2.connectedComponents(same, connectivity=4)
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


#: thin-structure classes whose collinear runs join across small gaps (junctions, shadow breaks)
COLLINEAR_CLASSES = frozenset({"wall", "fence"})
#: largest gap joined [m]: a junction or a broken pixel run, not a doorway
COLLINEAR_GAP_M = 0.4


def join_collinear(instances: list[Instance], meters_per_pixel: float) -> list[Instance]:
    """Runs of a thin-structure class on one line (overlapping across their width) and at most
    :data:`COLLINEAR_GAP_M` apart along it become one instance; other instances pass unchanged."""
    gap = max(int(round(COLLINEAR_GAP_M / meters_per_pixel)), 1)
    out = [i for i in instances if i.label not in COLLINEAR_CLASSES]
    runs = [i for i in instances if i.label in COLLINEAR_CLASSES]
    for horizontal in (True, False):
        group = [i for i in runs if (i.mask.shape[1] >= i.mask.shape[0]) == horizontal]
        # along = the run's axis, across = its width
        def span(i: Instance, horizontal: bool = horizontal):
            x0, y0, x1, y1 = i.bbox
            return ((x0, x1), (y0, y1)) if horizontal else ((y0, y1), (x0, x1))
        group.sort(key=lambda i: span(i)[0][0])
        merged: list[Instance] = []
        for inst in group:
            (a0, a1), (c0, c1) = span(inst)
            for k, other in enumerate(merged):
                (b0, b1), (d0, d1) = span(other)
                shared = min(c1, d1) - max(c0, d0)
                if other.label == inst.label and shared >= 0.5 * min(c1 - c0, d1 - d0) and a0 - b1 <= gap \
                        and b0 - a1 <= gap:
                    merged[k] = union(other, inst, score=max(other.score, inst.score))
                    break
            else:
                merged.append(inst)
        out += merged
    return out


def trim_thin(inst: Instance, lab: np.ndarray) -> Instance:
    """A thin-structure run cut across its width to the band that stands out from the surface on
    either side (the wall's top, not its soft edge or the strip of shadow next to it); ``lab`` is
    the full image in CIELAB."""
    if inst.label not in COLLINEAR_CLASSES:
        return inst
    rows, cols = lab.shape[:2]
    x0, y0, x1, y1 = inst.bbox
    horizontal = (x1 - x0) >= (y1 - y0)
    width = (y1 - y0) if horizontal else (x1 - x0)
    if width < 4:
        return inst
    lightness = lab[..., 0]
    if horizontal:
        profile = np.array([lightness[y, x0:x1][inst.mask[y - y0]].mean() if inst.mask[y - y0].any() else np.nan
                            for y in range(y0, y1)])
        outside = [lightness[y, x0:x1].mean() for y in (y0 - 1, y1) if 0 <= y < rows]
    else:
        profile = np.array([lightness[y0:y1, x][inst.mask[:, x - x0]].mean() if inst.mask[:, x - x0].any()
                            else np.nan for x in range(x0, x1)])
        outside = [lightness[y0:y1, x].mean() for x in (x0 - 1, x1) if 0 <= x < cols]
    if not outside or np.isnan(profile).all():
        return inst
    contrast = np.nan_to_num(np.abs(profile - np.mean(outside)))
    peak = int(contrast.argmax())
    if contrast[peak] < 5.0:
        return inst
    keep = contrast >= 0.5 * contrast[peak]
    lo, hi = peak, peak
    while lo > 0 and keep[lo - 1]:
        lo -= 1
    while hi < len(keep) - 1 and keep[hi + 1]:
        hi += 1
    if hi - lo + 1 >= width:
        return inst
    mask = inst.mask[lo : hi + 1] if horizontal else inst.mask[:, lo : hi + 1]
    if not mask.any():
        return inst
    nx0, ny0 = (x0, y0 + lo) if horizontal else (x0 + lo, y0)
    return Instance(inst.label, np.ascontiguousarray(mask), nx0, ny0, inst.score, inst.source,
                    {**inst.attributes, "trimmed": True})


#: small compact obstacles whose candidate often holds their cast shadow too
COMPACT_CLASSES = frozenset({"pillar"})


def trim_compact(inst: Instance, lab: np.ndarray) -> Instance:
    """A compact obstacle cut to the connected part that stands out from the surrounding floor with
    the sign of its strongest contrast (a lit pillar top, not the dark shadow beside it); ``lab``
    is the full image in CIELAB."""
    if inst.label not in COMPACT_CLASSES or inst.area < 16:
        return inst
    rows, cols = lab.shape[:2]
    x0, y0, x1, y1 = inst.bbox
    cx0, cy0, cx1, cy1 = max(x0 - 3, 0), max(y0 - 3, 0), min(x1 + 3, cols), min(y1 + 3, rows)
    mask = np.zeros((cy1 - cy0, cx1 - cx0), np.uint8)
    mask[y0 - cy0 : y1 - cy0, x0 - cx0 : x1 - cx0] = inst.mask
    ring = (cv2.dilate(mask, np.ones((5, 5), np.uint8)) > 0) & (mask == 0)
    if not ring.any():
        return inst
    lightness = lab[cy0:cy1, cx0:cx1, 0]
    contrast = (lightness - float(np.median(lightness[ring]))) * (mask > 0)
    peak = np.unravel_index(int(np.abs(contrast).argmax()), contrast.shape)
    sign = 1.0 if contrast[peak] > 0 else -1.0
    if abs(contrast[peak]) < 8.0:
        return inst
    strong = ((contrast * sign >= 0.5 * abs(contrast[peak])) & (mask > 0)).astype(np.uint8)
    _, comp = cv2.connectedComponents(strong, connectivity=8)
    part = comp == comp[peak]
    if part.sum() < 0.15 * inst.area or part.sum() > 0.9 * inst.area:
        return inst
    ys, xs = np.nonzero(part)
    px0, py0 = int(xs.min()), int(ys.min())
    crop = part[py0 : int(ys.max()) + 1, px0 : int(xs.max()) + 1]
    return Instance(inst.label, crop, cx0 + px0, cy0 + py0, inst.score, inst.source,
                    {**inst.attributes, "trimmed": True})
