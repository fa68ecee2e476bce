"""Region-level classification of candidate instances: whole connected regions, not pixels.

The pixel MLP decides each pixel from a small neighbourhood; many of its mistakes are only
visible at the level of the region (a lane mark is a thin bright stripe on a road, a landing
pad fragment is a ring piece, a duplicate vehicle is half a car). Each audited candidate gets
a feature vector (:func:`region_features`: size and shape in metres, mean pixel features and
mean class probabilities inside the mask and in a context ring around it, the pixel label) and
a small committed classifier (:data:`REGION_WEIGHTS`, trained by :mod:`app.perception.training`
on renders whose truth says what each candidate really is) gives its class or one of two
rejection classes: :data:`FRAGMENT` (pixels on a real obstacle, but not one whole object) and
:data:`CLUTTER` (no object there at all).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from app.perception.instances import Instance
from app.perception.mlp import PixelMLP

REGION_WEIGHTS = Path(__file__).with_name("data") / "region_mlp.npz"
#: the leftover classifier: is a blob of confident obstacle pixels no instance explains a real obstacle?
LEFTOVER_WEIGHTS = Path(__file__).with_name("data") / "leftover_mlp.npz"
LEFTOVER_CLASSES = ["_free", "obstacle"]
FRAGMENT = "_fragment"
CLUTTER = "_clutter"
#: context ring width [m] around a candidate
RING_M = 1.0
N_GEOMETRY = 10


def _working_crop(inst: Instance, scale: float, work_shape: tuple[int, int]):
    """(slice rows, slice cols, mask) of the instance on the working image."""
    x0, y0, x1, y1 = inst.bbox
    if scale == 1.0:
        return slice(y0, y1), slice(x0, x1), inst.mask
    rows, cols = work_shape
    wx0, wy0 = min(int(x0 / scale), cols - 1), min(int(y0 / scale), rows - 1)
    wx1, wy1 = max(min(int(np.ceil(x1 / scale)), cols), wx0 + 1), max(min(int(np.ceil(y1 / scale)), rows), wy0 + 1)
    mask = cv2.resize(inst.mask.astype(np.uint8), (wx1 - wx0, wy1 - wy0), interpolation=cv2.INTER_NEAREST) > 0
    if not mask.any():
        mask[mask.shape[0] // 2, mask.shape[1] // 2] = True
    return slice(wy0, wy1), slice(wx0, wx1), mask


def geometry(mask: np.ndarray, mpp: float) -> np.ndarray:
    """Size and shape of a mask: log area, log long/short side [m], elongation, rectangularity,
    solidity, extent, log perimeter^2/area, hole share, log thickness (mean distance to edge) [m]."""
    m8 = np.ascontiguousarray(mask.astype(np.uint8))
    area = float(m8.sum())
    contours, _ = cv2.findContours(m8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    pts = np.concatenate(contours) if contours else np.zeros((1, 1, 2), np.int32)
    (_, _), (w, h), _ = cv2.minAreaRect(pts)
    long_side, short_side = max(w, h, 1.0), max(min(w, h), 1.0)
    hull = cv2.contourArea(cv2.convexHull(pts)) if len(pts) >= 3 else area
    perimeter = sum(cv2.arcLength(c, True) for c in contours) + 1.0
    dist = cv2.distanceTransform(np.pad(m8, 1), cv2.DIST_L2, 3)[1:-1, 1:-1]
    thickness = float(dist[mask].mean()) if area else 0.0
    return np.array([
        np.log(area * mpp**2 + 1e-3), np.log(long_side * mpp), np.log(short_side * mpp), short_side / long_side,
        area / (w * h + 1.0), area / (hull + 1.0), area / mask.size, np.log(perimeter**2 / (area + 1.0)),
        float(len(contours) > 1), np.log(thickness * mpp + 1e-3),
    ], np.float32)


def region_features(inst: Instance, feats: np.ndarray, probs: np.ndarray, classes: Sequence[str],
                    *, meters_per_pixel: float, scale: float) -> np.ndarray:
    """Feature vector of one candidate; ``feats`` / ``probs`` are the working image's pixel features
    and class probabilities, ``meters_per_pixel`` the working resolution, ``scale`` full/working."""
    rows, cols = probs.shape[:2]
    sr, sc, mask = _working_crop(inst, scale, (rows, cols))
    ring_px = max(int(round(RING_M / meters_per_pixel)), 1)
    r0, r1 = max(sr.start - ring_px, 0), min(sr.stop + ring_px, rows)
    c0, c1 = max(sc.start - ring_px, 0), min(sc.stop + ring_px, cols)
    big = np.zeros((r1 - r0, c1 - c0), np.uint8)
    big[sr.start - r0 : sr.stop - r0, sc.start - c0 : sc.stop - c0] = mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * ring_px + 1,) * 2)
    ring = (cv2.dilate(big, kernel) > 0) & (big == 0)
    inside = big > 0
    f_crop, p_crop = feats[r0:r1, c0:c1], probs[r0:r1, c0:c1]
    f_in, p_in = f_crop[inside], p_crop[inside]
    f_ring = f_crop[ring] if ring.any() else f_in
    p_ring = p_crop[ring] if ring.any() else p_in
    onehot = np.zeros(len(classes), np.float32)
    if inst.label in classes:
        onehot[list(classes).index(inst.label)] = 1
    return np.concatenate([
        geometry(mask, meters_per_pixel), [inst.score, np.log(float(inst.attributes.get("fragments", 1)))],
        f_in.mean(axis=0), f_in.std(axis=0), f_ring.mean(axis=0) - f_in.mean(axis=0),
        p_in.mean(axis=0), p_ring.mean(axis=0), onehot,
    ]).astype(np.float32)


class RegionClassifier:
    """The committed region MLP: candidate features -> probabilities over classes + rejections."""

    def __init__(self, weights: Path = REGION_WEIGHTS) -> None:
        self.model = PixelMLP.load(weights)
        self.classes = self.model.classes

    def probabilities(self, x: np.ndarray) -> np.ndarray:
        return self.model.probabilities(x.astype(np.float32)) if len(x) else np.zeros((0, len(self.classes)))
