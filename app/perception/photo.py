"""The photograph path of the classical backend: a calibrated pixel classifier over coarse land cover
(open, building, road, water, vegetation, tree, small obstacle) learned from real imagery and renders
(:mod:`tools.perception.photo_training`), turned into a semantic map with safety when unsure.

Per pixel, the obstacle probability is the sum over building, tree and small obstacle. At least
:data:`OCCUPIED_AT` is occupied; from :data:`UNCERTAIN_AT` up, or an occupied blob too small to be an
object, the cell is *uncertain* (flown at a cost), never free. Occupied blobs become building / tree /
obstacle objects by their summed class probability; confident road, water and vegetation become free
objects. Probabilities are temperature-calibrated on the split's dev parts.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from app.domain.ontology import normalise_label
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.features import PHOTO_FEATURE_NAMES, photo_features
from app.perception.instances import Instance, to_semantic_map
from app.perception.mlp import PixelMLP

PHOTO_WEIGHTS = Path(__file__).with_name("data") / "photo_mlp.npz"
#: the second stage: class probabilities of the first averaged over neighbourhoods in metres
CONTEXT_WEIGHTS = Path(__file__).with_name("data") / "photo_context_mlp.npz"
#: neighbourhoods [m] of the second stage (a built-up block, a crown, a street)
CONTEXT_SCALES_M = (3.0, 10.0, 30.0, 60.0)
#: radii [m] of the block-level closing of the building probability (gardens and driveways between roofs)
BLOCK_CLOSING_M = (4.0, 8.0)
#: summed obstacle probability from which a cell is occupied / uncertain
OCCUPIED_AT = 0.5
UNCERTAIN_AT = 0.25
#: an occupied blob smaller than this (or than 4 px) is no object of its own: it joins one ``obstacle``
#: object of the small occupied blobs, which stays occupied [m^2]
MIN_OBJECT_M2 = 2.0
#: radius [m] of the block-level closing of occupied building cells (0: off; set on the dev parts: 0 / 4 / 8 / 10 / 15 m
#: gave Dubai dev building occupied 71.5 / 75.2 / 79.7 / 81.0 / 83.6 %, road + land flyable 88.1 / 86.9 / 84.3 / 83.6 / 82.2 %)
BLOCK_CLOSE_M = 10.0
#: a cell this sure of road or water is never filled into a block
BLOCK_FREE_SURE = 0.5
#: a free region (road, water, vegetation) smaller than this (or than 16 px) is not reported [m^2]
MIN_REGION_M2 = 100.0
#: probability smoothing [m]
SMOOTH_M = 0.3
OCCUPIED_CLASSES = ("building", "tree", "obstacle")
FREE_CLASSES = ("road", "water", "vegetation")
#: ontology label -> photo class for targeted finds
FIND_CLASS = {"building": "building", "roof": "building", "shed": "building", "tree": "tree", "road": "road",
              "water": "water", "vegetation": "vegetation", "grass": "vegetation", "vehicle": "obstacle",
              "debris": "obstacle"}
UNCERTAIN_LABEL = "obstacle"


class PhotoSegmenter:
    """Calibrated photo pixel model + thresholds; deterministic, CPU only."""

    name = "classical"

    def __init__(self, weights: Path = PHOTO_WEIGHTS, *, work_side: int = 768, occupied_at: float = OCCUPIED_AT,
                 uncertain_at: float = UNCERTAIN_AT, block_close_m: float | None = None,
                 block_min_p: float | None = None) -> None:
        self.model = PixelMLP.load(weights)
        context = weights.with_name(CONTEXT_WEIGHTS.name)
        self.context = PixelMLP.load(context) if context.is_file() else None
        self.work_side = work_side
        self.occupied_at, self.uncertain_at = occupied_at, uncertain_at
        self.block_close_m = BLOCK_CLOSE_M if block_close_m is None else block_close_m
        self.block_min_p = uncertain_at if block_min_p is None else block_min_p
        self._last = None

    def probabilities(self, image_rgb: np.ndarray, meters_per_pixel: float):
        """((rows, cols, K) calibrated probabilities on the working image, working m/px, full/working scale);
        the last image's are kept, so the targeted finds after the generic pass cost nothing more."""
        key = (image_rgb.shape, float(meters_per_pixel),
               hashlib.blake2b(np.ascontiguousarray(image_rgb).data, digest_size=16).digest())
        cached = self._last
        if cached is not None and cached[0] == key:
            return cached[1]
        result = self._probabilities(image_rgb, meters_per_pixel)
        self._last = (key, result)
        return result

    def _probabilities(self, image_rgb: np.ndarray, meters_per_pixel: float):
        rows, cols = image_rgb.shape[:2]
        factor = max(rows, cols) / self.work_side
        work, mpp, scale = image_rgb, meters_per_pixel, 1.0
        if factor > 1:
            size = (max(int(round(cols / factor)), 1), max(int(round(rows / factor)), 1))
            work = cv2.resize(image_rgb, size, interpolation=cv2.INTER_AREA)
            mpp, scale = meters_per_pixel * cols / size[0], cols / size[0]
        feats = photo_features(work, mpp)
        r, c, n = feats.shape
        assert n == len(PHOTO_FEATURE_NAMES)
        probs = self.model.probabilities(feats.reshape(-1, n)).reshape(r, c, -1)
        del feats
        if self.context is not None:
            ctx = context_features(probs, mpp)
            probs = self.context.probabilities(ctx.reshape(r * c, -1)).reshape(r, c, -1)
        sigma = SMOOTH_M / mpp
        if sigma >= 0.5:
            probs = cv2.GaussianBlur(probs, (0, 0), sigma)
        return probs, mpp, scale

    def _index(self, names: Sequence[str]) -> list[int]:
        return [self.model.classes.index(c) for c in names]

    def instances(self, image_rgb: np.ndarray, meters_per_pixel: float) -> list[Instance]:
        probs, mpp, _ = self.probabilities(image_rgb, meters_per_pixel)
        shape = image_rgb.shape[:2]
        occ_idx = self._index(OCCUPIED_CLASSES)
        p_occ = probs[..., occ_idx].sum(axis=2)
        occupied = (p_occ >= self.occupied_at).astype(np.uint8)
        if self.block_close_m > 0:
            occupied |= self.block_fill(probs, occupied.astype(bool), mpp).astype(np.uint8)
        uncertain = (p_occ >= self.uncertain_at) & ~occupied.astype(bool)
        out: list[Instance] = []
        count, comp, stats, _ = cv2.connectedComponentsWithStats(occupied, connectivity=8)
        min_px = max(MIN_OBJECT_M2 / mpp**2, 4)
        occ_probs = probs[..., occ_idx]
        small = np.zeros(count, bool)
        small[1:] = stats[1:, cv2.CC_STAT_AREA] < min_px
        if small.any():
            inst = self._full(UNCERTAIN_LABEL, small[comp], 0, 0, 0.5, mpp, shape, probs.shape[:2])
            inst.attributes["small_blobs"] = True
            out.append(inst)
        for c in np.flatnonzero(~small)[1:]:
            x, y, w, h, area = stats[c]
            local = comp[y : y + h, x : x + w] == c
            share = occ_probs[y : y + h, x : x + w][local].mean(axis=0)
            label = OCCUPIED_CLASSES[int(share.argmax())]
            out.append(self._full(label, local, x, y, float(share.sum()), mpp, shape, probs.shape[:2]))
        best = probs.argmax(axis=2)
        free_ok = ~(occupied.astype(bool) | uncertain)
        for name in FREE_CLASSES:
            mask = ((best == self.model.classes.index(name)) & free_ok).astype(np.uint8)
            count, comp, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
            for c in range(1, count):
                x, y, w, h, area = stats[c]
                if area * mpp**2 < MIN_REGION_M2 or area < 16:
                    continue
                local = comp[y : y + h, x : x + w] == c
                score = float(probs[y : y + h, x : x + w, self.model.classes.index(name)][local].mean())
                out.append(self._full(name, local, x, y, score, mpp, shape, probs.shape[:2]))
        if uncertain.any():
            inst = self._full(UNCERTAIN_LABEL, uncertain, 0, 0, 0.5, mpp, shape, probs.shape[:2])
            inst.attributes.update({"uncertain": True, "planning": "uncertain"})
            out.append(inst)
        return out

    def block_fill(self, probs: np.ndarray, occupied: np.ndarray, mpp: float) -> np.ndarray:
        """Cells between built-up cells that belong to their block: the occupied building cells closed
        over :data:`BLOCK_CLOSE_M` (gardens, driveways and yards between roofs), where the cell is itself
        unsure (obstacle probability at least the uncertain bar) and not confident road or water. Only
        adds occupied cells (the safe side)."""
        k = self.model.classes.index
        p_b = probs[..., k("building")]
        built = occupied & (p_b >= probs[..., k("tree")] + probs[..., k("obstacle")])
        if not built.any():
            return np.zeros_like(occupied)
        disc = _disc(self.block_close_m, mpp)
        closed = cv2.morphologyEx(built.astype(np.uint8), cv2.MORPH_CLOSE, disc).astype(bool)
        p_occ = p_b + probs[..., k("tree")] + probs[..., k("obstacle")]
        free_sure = (probs[..., k("road")] >= BLOCK_FREE_SURE) | (probs[..., k("water")] >= BLOCK_FREE_SURE)
        return closed & ~occupied & (p_occ >= self.block_min_p) & ~free_sure

    def _full(self, label, local, x, y, score, mpp, shape, work_shape) -> Instance:
        """An instance at full resolution from a working-resolution crop at (x, y)."""
        rows, cols = shape
        sy, sx = rows / work_shape[0], cols / work_shape[1]
        if sy == 1 and sx == 1:
            return Instance(label, local, int(x), int(y), score, attributes={"photo": True})
        h, w = local.shape
        x0, y0 = int(round(x * sx)), int(round(y * sy))
        x1, y1 = min(int(round((x + w) * sx)), cols), min(int(round((y + h) * sy)), rows)
        crop = cv2.resize(local.astype(np.uint8), (max(x1 - x0, 1), max(y1 - y0, 1)),
                          interpolation=cv2.INTER_NEAREST).astype(bool)
        return Instance(label, crop, x0, y0, score, attributes={"photo": True})

    def perceive(self, image_rgb: np.ndarray, *, meters_per_pixel: float, classes: Sequence[str]) -> SemanticMap:
        kept = [i for i in self.instances(image_rgb, meters_per_pixel) if i.mask.any()]
        smap = to_semantic_map(kept, shape=image_rgb.shape[:2], meters_per_pixel=meters_per_pixel)
        return smap.model_copy(update={"objects": [with_planning(o) for o in smap.objects]})

    def find(self, image_rgb: np.ndarray, label: str, *, meters_per_pixel: float) -> list[SemanticObject]:
        name = FIND_CLASS.get(normalise_label(label))
        if name is None:
            return []
        kept = [i for i in self.instances(image_rgb, meters_per_pixel) if i.label == name]
        for inst in kept:
            inst.label = normalise_label(label)
        return to_semantic_map(kept, shape=image_rgb.shape[:2], meters_per_pixel=meters_per_pixel).objects


def context_features(probs: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """(rows, cols, K * (1 + scales) + 5) second-stage inputs: the first stage's class probabilities, their
    means over :data:`CONTEXT_SCALES_M`, the largest obstacle probability within 3 m (a crown is a blob,
    a lawn is not) and the block-level cues: the building probability closed (dilated, then eroded) over
    :data:`BLOCK_CLOSING_M` and its largest value within 8 m (a residential block, houses + gardens +
    driveways, is built-up as a whole; a street between blocks is wider than the closing bridges), and
    the largest road probability within 3 m (a street stays a street next to a block)."""
    rows, cols, k = probs.shape
    out = np.empty((rows, cols, k * (1 + len(CONTEXT_SCALES_M)) + 5), np.float32)
    out[..., :k] = probs
    for j, size in enumerate(CONTEXT_SCALES_M):
        w = max(int(round(size / meters_per_pixel)), 1) | 1
        out[..., k * (j + 1) : k * (j + 2)] = cv2.blur(probs, (w, w), borderType=cv2.BORDER_REFLECT)
    occ = probs[..., 1] + probs[..., 5] + probs[..., 6]  # building, tree, obstacle (photo_training.PHOTO_CLASSES)
    out[..., -5] = cv2.dilate(occ, _disc(3.0, meters_per_pixel))
    building = np.ascontiguousarray(probs[..., 1])
    for j, radius in enumerate(BLOCK_CLOSING_M):
        out[..., -4 + j] = cv2.erode(cv2.dilate(building, _disc(radius, meters_per_pixel)), _disc(radius, meters_per_pixel))
    out[..., -2] = cv2.dilate(building, _disc(8.0, meters_per_pixel))
    out[..., -1] = cv2.dilate(np.ascontiguousarray(probs[..., 2]), _disc(3.0, meters_per_pixel))
    return out


def _disc(radius_m: float, meters_per_pixel: float) -> np.ndarray:
    r = max(int(round(radius_m / meters_per_pixel)), 1)
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2)


def with_planning(obj: SemanticObject) -> SemanticObject:
    """The object with its ``planning`` attribute as the planning override (the uncertain region)."""
    planning = obj.attributes.get("planning")
    return obj.model_copy(update={"planning": planning}) if isinstance(planning, str) else obj
