"""The photograph path of the classical backend: a calibrated pixel classifier over coarse land cover
(open, building, road, water, vegetation, tree, small obstacle) learned from real imagery and renders
(:mod:`tools.perception.photo_training`), turned into a semantic map with safety when unsure.

Per pixel, the obstacle probability is the sum over building, tree and small obstacle. At least
:data:`OCCUPIED_AT` is occupied; from :data:`UNCERTAIN_AT` up, or an occupied blob too small to be an
object, the cell is *uncertain* (flown at a cost), never free. Occupied blobs become building / tree /
obstacle objects by their summed class probability; confident road, water and vegetation become free
objects.

Three stages, each temperature-scaled on the split's dev parts: pixel features, the first stage's
probabilities in context (neighbourhoods in metres), and a segment stage (the pixel's superpixel and
its block: a residential block, houses + gardens + driveways, is built-up as a whole). The summed
obstacle probability then goes through an isotonic map fitted on the dev parts (:data:`CALIBRATION`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from app.domain.ontology import normalise_label
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.features import PHOTO_FEATURE_NAMES, _interleave, channel_sum, image_digest, photo_planes
from app.perception.instances import Instance, to_semantic_map
from app.perception.kernels import disc_m
from app.perception.mlp import PixelMLP, single_thread_blas

PHOTO_WEIGHTS = Path(__file__).with_name("data") / "photo_mlp.npz"
#: the second stage: class probabilities of the first averaged over neighbourhoods in metres
CONTEXT_WEIGHTS = Path(__file__).with_name("data") / "photo_context_mlp.npz"
#: the third stage: the second stage's probabilities with features of the pixel's superpixel and its block
SEGMENT_WEIGHTS = Path(__file__).with_name("data") / "photo_segment_mlp.npz"
#: isotonic map of the summed obstacle probability (knots), fitted on the split's dev parts after the stages'
#: temperatures (:mod:`tools.perception.photo_training`); the decision bars below are on the mapped scale
CALIBRATION = Path(__file__).with_name("data") / "photo_calibration.npz"
#: seed spacing of the superpixels [m]: fine (a house with its garden; at least 4 px) and coarse (a piece
#: of a block, bounded by the streets' edges)
SEGMENT_M = 12.0
SEGMENT_COARSE_M = 40.0
#: block scales [m] of the segment stage's context (a residential block, a neighbourhood)
SEGMENT_BLOCK_M = (30.0, 80.0)
#: first-stage features the segment stage averages over a superpixel (photo_features names)
SEGMENT_FEATURES = ("dark", "near_shadow", "coherence_obj", "coherence_wide", "std_wide", "exg", "L_robust_z",
                    "exg_robust_z", "r_grey_world", "g_grey_world", "b_grey_world", "edge_density")
#: neighbourhoods [m] of the second stage (a built-up block, a crown, a street)
CONTEXT_SCALES_M = (3.0, 10.0, 30.0, 60.0)
#: radii [m] of the block-level closing of the building probability (gardens and driveways between roofs)
BLOCK_CLOSING_M = (4.0, 8.0)
#: summed obstacle probability (calibrated, :data:`CALIBRATION`) from which a cell is occupied / uncertain.
#: Set on the dev parts (s5-photo sweep, block closing 15 m: occupied bar 0.36 / 0.38 / 0.40 gave Dubai
#: building occupied 92.5 / 90.4 / 87.0 %, road + land flyable 77.1 / 80.8 / 84.3 %; NEON crown centres
#: occupied 94.6 / 92.1 / 90.0 %, tile cover +25.3 / +18.1 / +11.5 points). A retrain that differed only in
#: float rounding put the same point at the 0.40 bar: the operating point moves by about 2 points between
#: retrains, so re-sweep after one. The uncertain bar: a calibrated 0.15 is an obstacle about one time in
#: seven, too often to leave free.
OCCUPIED_AT = 0.38
UNCERTAIN_AT = 0.15
#: an occupied blob smaller than this (or than 4 px) is no object of its own: it joins one ``obstacle``
#: object of the small occupied blobs, which stays occupied [m^2]
MIN_OBJECT_M2 = 2.0
#: radius [m] of the block-level closing of occupied building cells (0: off). Set on the dev parts with the
#: segment stage at the 0.38 bar: 15 / 20 m gave Dubai building occupied 90.4 / 92.0 %, road + land
#: flyable 80.8 / 78.3 % (10 m, earlier model at the 0.40 bar: 2.2 points fewer building pixels than 15 m)
BLOCK_CLOSE_M = 15.0
#: a closed cell joins its block from this obstacle probability up (unsure, not confidently open)
BLOCK_MIN_P = 0.25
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
        segment = weights.with_name(SEGMENT_WEIGHTS.name)
        self.segment = PixelMLP.load(segment) if segment.is_file() and self.context is not None else None
        calibration = weights.with_name(CALIBRATION.name)
        self.calibration = None
        if calibration.is_file() and self.segment is not None:
            with np.load(calibration) as data:
                self.calibration = (data["x"].astype(np.float32), data["y"].astype(np.float32))
        self.work_side = work_side
        self.occupied_at, self.uncertain_at = occupied_at, uncertain_at
        self.block_close_m = BLOCK_CLOSE_M if block_close_m is None else block_close_m
        self.block_min_p = BLOCK_MIN_P if block_min_p is None else block_min_p
        self._last = None

    def probabilities(self, image_rgb: np.ndarray, meters_per_pixel: float):
        """((rows, cols, K) calibrated probabilities on the working image, working m/px, full/working scale);
        the last image's are kept, so the targeted finds after the generic pass cost nothing more."""
        key = (image_digest(image_rgb), float(meters_per_pixel))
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
        probs, kept = self.stages(work, mpp)
        if self.segment is not None:
            probs = segment_probabilities(self.segment, probs, segment_tables(work, probs, kept, mpp))
        del kept
        sigma = SMOOTH_M / mpp
        if sigma >= 0.5:
            probs = cv2.GaussianBlur(probs, (0, 0), sigma)
        if self.calibration is not None:
            probs = calibrate_obstacle(probs, *self.calibration, self._index(OCCUPIED_CLASSES))
        return probs, mpp, scale

    def stages(self, work: np.ndarray, mpp: float) -> tuple[np.ndarray, np.ndarray]:
        """The first two stages on the working image: ((rows, cols, K) probabilities, (rows, cols, F) the
        first-stage features the segment stage averages, :data:`SEGMENT_FEATURES`)."""
        planes = photo_planes(work, mpp)
        feats = _interleave(planes)
        # the segment stage's planes, interleaved on their own after the MLP (the same float32 values as a
        # gather from feats, a tenth of the time); the other planes go now, so the peak memory is as before
        segment = [planes[PHOTO_FEATURE_NAMES.index(f)] for f in SEGMENT_FEATURES]
        del planes
        r, c, n = feats.shape
        assert n == len(PHOTO_FEATURE_NAMES)
        probs = self.model.probabilities(feats.reshape(-1, n)).reshape(r, c, -1)
        del feats
        kept = _interleave(segment)
        del segment
        if self.context is not None:
            ctx = context_features(probs, mpp)
            probs = self.context.probabilities(ctx.reshape(r * c, -1)).reshape(r, c, -1)
        return probs, kept

    def _index(self, names: Sequence[str]) -> list[int]:
        return [self.model.classes.index(c) for c in names]

    def instances(self, image_rgb: np.ndarray, meters_per_pixel: float) -> list[Instance]:
        probs, mpp, _ = self.probabilities(image_rgb, meters_per_pixel)
        shape = image_rgb.shape[:2]
        occ_idx = self._index(OCCUPIED_CLASSES)
        p_occ = channel_sum(probs, occ_idx)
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
        unsure (obstacle probability at least :data:`BLOCK_MIN_P`) and not confident road or water. Only
        adds occupied cells (the safe side)."""
        k = self.model.classes.index
        p_b = probs[..., k("building")]
        built = occupied & (p_b >= probs[..., k("tree")] + probs[..., k("obstacle")])
        if not built.any():
            return np.zeros_like(occupied)
        disc = disc_m(self.block_close_m, mpp)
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
    out[..., -5] = cv2.dilate(occ, disc_m(3.0, meters_per_pixel))
    building = np.ascontiguousarray(probs[..., 1])
    for j, radius in enumerate(BLOCK_CLOSING_M):
        out[..., -4 + j] = cv2.erode(cv2.dilate(building, disc_m(radius, meters_per_pixel)), disc_m(radius, meters_per_pixel))
    out[..., -2] = cv2.dilate(building, disc_m(8.0, meters_per_pixel))
    out[..., -1] = cv2.dilate(np.ascontiguousarray(probs[..., 2]), disc_m(3.0, meters_per_pixel))
    return out


def calibrate_obstacle(probs: np.ndarray, knots_x: np.ndarray, knots_y: np.ndarray, occupied: Sequence[int]) -> np.ndarray:
    """``probs`` with the summed obstacle probability p mapped through the isotonic knots (p -> q): the
    obstacle classes scaled by q / p, the free ones by (1 - q) / (1 - p), so each pixel still sums to 1."""
    occ = np.zeros(probs.shape[2], bool)
    occ[list(occupied)] = True
    p = channel_sum(probs, occ)
    q = np.interp(p, knots_x, knots_y).astype(np.float32)
    up, down = q / np.maximum(p, 1e-6), (1 - q) / np.maximum(1 - p, 1e-6)
    for k in range(probs.shape[2]):  # plane by plane in place: the products of the masked multiply, no gather
        probs[..., k] *= up if occ[k] else down
    return probs


def superpixels(image_rgb: np.ndarray, meters_per_pixel: float, size_m: float = SEGMENT_M) -> tuple[np.ndarray, int]:
    """(rows, cols) superpixel index 0..n-1 and n: a watershed of the lightly smoothed image from seeds on a
    grid of ``size_m`` (at least 4 px), so segment edges follow roof, road and garden edges."""
    rows, cols = image_rgb.shape[:2]
    step = max(size_m / meters_per_pixel, 4.0)
    # arange's float steps can overshoot its stop by a rounding error: a seed on row ``rows`` is dropped
    ys = np.arange(step / 2, rows, step).astype(int)
    xs = np.arange(step / 2, cols, step).astype(int)
    ys, xs = ys[ys < rows], xs[xs < cols]
    ys = ys if ys.size else np.array([rows // 2])  # an image smaller than half a step: one superpixel
    xs = xs if xs.size else np.array([cols // 2])
    markers = np.zeros((rows, cols), np.int32)
    markers[np.ix_(ys, xs)] = np.arange(1, ys.size * xs.size + 1, dtype=np.int32).reshape(ys.size, xs.size)
    cv2.watershed(np.ascontiguousarray(cv2.GaussianBlur(image_rgb, (0, 0), 1.0)), markers)
    edge = markers <= 0  # watershed lines take a neighbouring segment
    if edge.any():
        grown = cv2.dilate(np.where(edge, 0, markers).astype(np.float32), np.ones((3, 3), np.uint8))
        markers[edge] = np.maximum(grown[edge], 1).astype(np.int32)
    return markers - 1, ys.size * xs.size


def segment_tables(image_rgb: np.ndarray, probs: np.ndarray, kept: np.ndarray, meters_per_pixel: float):
    """(fine superpixel index, its (n, S) feature table, coarse superpixel index, its (m, C) table): the
    segment stage's inputs besides the pixel's own probabilities, all in metres. Fine superpixel
    (:func:`superpixels`): mean probabilities and the spread of its building and road probability; the
    means of :data:`SEGMENT_FEATURES` (shadow and its adjacency, orientation coherence, texture,
    greenness, colour under grey-world constancy, edge density) and the spread of its brightness;
    rectilinear edges (gradient orientation folded to 90 degrees: roofs and plots are rectilinear, lawn
    and sand are not) in the superpixel and over a block; gradient energy against the image's; block
    context (open, building, road, water, vegetation probability, shadow and edge density averaged over
    :data:`SEGMENT_BLOCK_M`); its area. Coarse superpixel (:data:`SEGMENT_COARSE_M`, a piece of a block
    whose edges follow the streets): mean probabilities, building spread, shadow, edges, rectilinearity."""
    labels, n = superpixels(image_rgb, meters_per_pixel)
    coarse, nc = superpixels(image_rgb, meters_per_pixel, SEGMENT_COARSE_M)
    grey = cv2.cvtColor(image_rgb, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
    gx = cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(grey, cv2.CV_32F, 0, 1, ksize=3)
    mag = np.sqrt(gx * gx + gy * gy)
    theta4 = 4 * np.arctan2(gy, gx)
    c4, s4 = mag * np.cos(theta4), mag * np.sin(theta4)
    dark = kept[..., SEGMENT_FEATURES.index("dark")]
    edges = kept[..., SEGMENT_FEATURES.index("edge_density")]
    w = max(int(round(SEGMENT_BLOCK_M[0] / meters_per_pixel)), 1) | 1
    block_rect = np.hypot(cv2.blur(c4, (w, w)), cv2.blur(s4, (w, w))) / (cv2.blur(mag, (w, w)) + 1e-6)
    k = probs.shape[2]
    brightness = kept[..., SEGMENT_FEATURES.index("L_robust_z")]
    # every per-pixel map a table needs, one column each; summed per superpixel in one sparse product
    maps = [probs.reshape(-1, k), kept.reshape(-1, kept.shape[2])]
    extra = [probs[..., 1] ** 2, probs[..., 2] ** 2, brightness**2, mag, c4, s4, block_rect]
    for size in SEGMENT_BLOCK_M:
        w = max(int(round(size / meters_per_pixel)), 1) | 1
        blurred = cv2.blur(np.ascontiguousarray(probs[..., :5]), (w, w), borderType=cv2.BORDER_REFLECT)
        maps.append(blurred.reshape(-1, 5))
        extra += [cv2.blur(dark, (w, w), borderType=cv2.BORDER_REFLECT),
                  cv2.blur(edges, (w, w), borderType=cv2.BORDER_REFLECT)]
    columns = [m.shape[1] for m in maps] + [1] * len(extra)
    stack = np.empty((labels.size, sum(columns)), np.float32)
    at = 0
    for block in [*maps, *(e.reshape(-1, 1) for e in extra)]:
        stack[:, at : at + block.shape[1]] = block
        at += block.shape[1]
    # columns: probabilities (k) | SEGMENT_FEATURES | 5 blurred probabilities per block scale | the extra maps
    i_kept, i_block = k, k + kept.shape[2]
    i_extra = i_block + 5 * len(SEGMENT_BLOCK_M)
    m = _segment_means(labels, n, stack)
    count = np.bincount(labels.ravel(), minlength=n).astype(np.float32)
    cols = [m[:, :k], _spread(m[:, 1], m[:, i_extra]), _spread(m[:, 2], m[:, i_extra + 1]), m[:, i_kept:i_block],
            _spread(m[:, i_kept + SEGMENT_FEATURES.index("L_robust_z")], m[:, i_extra + 2]),
            np.hypot(m[:, i_extra + 4], m[:, i_extra + 5]) / (m[:, i_extra + 3] + 1e-6), m[:, i_extra + 6],
            m[:, i_extra + 3] / (float(np.median(mag[::4, ::4])) + 1e-3)]
    for j in range(len(SEGMENT_BLOCK_M)):
        cols += [m[:, i_block + 5 * j : i_block + 5 * j + 5], m[:, i_extra + 7 + 2 * j : i_extra + 9 + 2 * j]]
    cols.append(np.log1p(count * meters_per_pixel**2))
    table = np.column_stack(cols).astype(np.float32)
    c = _segment_means(coarse, nc, stack)
    ccols = [c[:, :5], _spread(c[:, 1], c[:, i_extra]), c[:, i_kept + SEGMENT_FEATURES.index("dark")],
             c[:, i_kept + SEGMENT_FEATURES.index("edge_density")],
             np.hypot(c[:, i_extra + 4], c[:, i_extra + 5]) / (c[:, i_extra + 3] + 1e-6)]
    ctable = np.column_stack(ccols).astype(np.float32)
    return labels, table, coarse, ctable


def _segment_means(index: np.ndarray, n: int, stack: np.ndarray) -> np.ndarray:
    """(n, F) mean of each column of ``stack`` (pixels x F) over each segment of ``index``."""
    from scipy.sparse import csr_matrix

    flat = index.ravel()
    member = csr_matrix((np.ones(flat.size, np.float32), (flat, np.arange(flat.size))), shape=(n, flat.size))
    count = np.bincount(flat, minlength=n).astype(np.float32)
    return np.asarray(member @ stack) / np.maximum(count, 1)[:, None]


def _spread(mean: np.ndarray, mean_sq: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(mean_sq - mean**2, 0))


def segment_features(image_rgb: np.ndarray, probs: np.ndarray, kept: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """(rows, cols, K + S + C) segment-stage inputs per pixel: its second-stage probabilities, then its
    fine and coarse superpixel's tables (:func:`segment_tables`). Training reads these; inference
    uses :func:`segment_probabilities`, which never writes them out."""
    labels, table, coarse, ctable = segment_tables(image_rgb, probs, kept, meters_per_pixel)
    k = probs.shape[2]
    out = np.empty((*labels.shape, k + table.shape[1] + ctable.shape[1]), np.float32)
    out[..., :k] = probs
    out[..., k : k + table.shape[1]] = table[labels]
    out[..., k + table.shape[1] :] = ctable[coarse]
    return out


def segment_probabilities(model: PixelMLP, probs: np.ndarray, tables, *, batch: int = 65_536) -> np.ndarray:
    """``model`` on :func:`segment_features` without forming them: the first layer's share of a
    superpixel's table is computed once per superpixel and gathered (the same result, a fraction of
    the work). On one BLAS thread, as every other MLP of the default (:func:`~app.perception.mlp.single_thread_blas`):
    two threads spent 0.47 s of CPU here against 0.17 s for one on a loaded two-core machine, and the sums
    no longer depend on the machine's thread count (they move by up to 6e-7 against two threads)."""
    with single_thread_blas():
        return _segment_probabilities(model, probs, tables, batch)


def _segment_probabilities(model: PixelMLP, probs: np.ndarray, tables, batch: int) -> np.ndarray:
    labels, table, coarse, ctable = tables
    r, c, k = probs.shape
    w0 = (model.weights[0] / model.scale[:, None]).astype(np.float32)
    b0 = (model.biases[0] - (model.mean / model.scale) @ model.weights[0]).astype(np.float32)
    t = table.shape[1]
    fine_h = table @ w0[k : k + t] + b0
    coarse_h = ctable @ w0[k + t :]
    flat, fine, crs = probs.reshape(-1, k), labels.ravel(), coarse.ravel()
    out = np.empty((flat.shape[0], len(model.classes)), np.float32)
    for s in range(0, flat.shape[0], batch):  # batches that stay in cache
        h = flat[s : s + batch] @ w0[:k]
        h += np.take(fine_h, fine[s : s + batch], axis=0)
        h += np.take(coarse_h, crs[s : s + batch], axis=0)
        for w, b in zip(model.weights[1:], model.biases[1:]):
            np.maximum(h, 0, out=h)
            h = h @ w
            h += b
        h -= h.max(axis=1, keepdims=True)
        np.exp(h, out=h)
        h /= h.sum(axis=1, keepdims=True)
        out[s : s + batch] = h
    return out.reshape(r, c, -1)


def with_planning(obj: SemanticObject) -> SemanticObject:
    """The object with its ``planning`` attribute as the planning override (the uncertain region)."""
    planning = obj.attributes.get("planning")
    return obj.model_copy(update={"planning": planning}) if isinstance(planning, str) else obj
