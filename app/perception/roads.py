"""Roads and home pads from image geometry alone, in metres (issue 13): cues that survive a change of style.

The learned models read a road by its look, and another renderer or a photograph paints asphalt, lines and
verges in colours they never saw: on other looks the class-less leftover ``obstacle`` (confident obstacle
pixels no kept instance explains) and the pretrained cue's 2 m blobs spread over roads and over the painted
pads the UAVs stand on. Two geometric cues that need no colour model win that ground back.

**Roads** (:func:`road_mask`): the image is resampled to a working scale in metres (:data:`WORK_MPP`, coarser
for a wide image), smoothed, and cut along its edges (Canny on the smoothed L*, a*, b* channels, bars relative
to the image's own gradient spread); the edge-free regions are candidate surfaces. A road is a region that is

* a strip: its ridge (the distance transform's local maxima) has a roughly constant half-width
  (:data:`MAX_WIDTH_CV`), the width is that of a lane or a road (:data:`WIDTH_M`);
* long: its length (area / width) reaches :data:`MIN_LENGTH_M` and :data:`MIN_ELONGATION` widths. Lanes
  split by their markings are strips of their own; crossings join them into a network.

A field of parallel rows (the gaps of a solar array, an orchard, a car park's bays) is not a road
(:func:`without_rows`, :data:`ROW_COUNT`). The strips then grow over the edge-free surface of their own colour
and smoothness (:func:`grow_along`: junctions, stretches whose outline is broken), wide patches cut out
(:data:`BLOB_WIDTH`). They are closed over their own markings (gaps narrower than :data:`MARKING_M`), and what
stays open inside them (a car, a person, a box: anything bounded by its own edges and wider than a marking) is
a hole with a margin (:data:`MARGIN_M`) around it: never road.

**Pads** (:func:`pad_region`): at each UAV home the scenario states, the patch that stands out from the ground
ring around it (holes filled: an outlined pad, its H, the UAV on it), pad-sized (:data:`PAD_SIDE_M`), compact
and within :data:`PAD_REACH_M` of the home, is the pad.

**The learned cue's road group** (session 11, off by default): a cell whose P(road) from the pretrained head (the
head the fusion read for this image) reaches :data:`HEAD_ROAD_AT` is road surface too, under the same rules below;
on the third renderer's roads (paved yards, streets full of the leftover's speckle) the strips find a tenth of the
road. It is off because it freed a few reference obstacles on the dev scenes. **Larger pads** (session 11): where no drone-sized pad is found at a home, the ring, size and
reach are scaled up (:data:`PAD_SCALES`, up to :data:`PAD_MAX_SIDE_M`: a helipad at satellite resolution).

:func:`free_roads_and_pads` applies both to a semantic map. A road cuts only the class-less obstacle objects of
the default (the leftover ``obstacle`` and the pretrained cue's own objects, :func:`cuttable`), never a named
object (a vehicle, a building, smoke), nor a compact piece of a class-less one that lies on the road
(:data:`COMPACT_PIECE_M2`: small compact blobs on a road are cars, not road), nor a cell whose pretrained
P(obstacle) reaches :data:`SURE_OBSTACLE`. A pad cuts any occupied object inside it (never a no-fly one, such
as fire or smoke), except cells from :data:`PAD_SURE_OBSTACLE` on. Cut objects carry ``attributes["road_cue"]``
or ``["pad_cue"]``, and a found pad becomes a free ``landing_pad`` object marked ``pad_cue`` unless the map
already has one there. :func:`with_roads_and_pads` is the road cue of :mod:`app.perception.cues` (its
``MAP`` stage, in :func:`app.perception.scene.perceive_scene`).
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import numpy as np

from app.perception.kernels import disc, disc_m

#: working ground resolution [m/px]: finer images are reduced to it (a lane marking becomes a faint line)
WORK_MPP = 0.25
#: a working image is made coarser rather than pass this side [px]
MAX_WORK_SIDE = 1400
#: smoothing before the edges [m] (asphalt grain, gravel, noise)
SMOOTH_M = 0.35
#: Canny bars: multiples of the image's median gradient magnitude (style independent), with floors
EDGE_LOW, EDGE_HIGH = 2.0, 4.0
EDGE_FLOOR = (6.0, 14.0)
#: a region's core lies at least this far from an edge [m]
CORE_M = 0.6
#: a patch of a road region this many times wider than the road's median width is not road
BLOB_WIDTH = 1.6
#: growth along a road's colour: within this many of its colour spreads (0: off), from its largest strips,
#: the spread at least GROW_MIN_SPREAD (L*a*b*)
GROW_COLOUR = 2.0
GROW_SEEDS = 8
#: ... and no rougher than GROW_ROUGH times the strips' median roughness (L* spread in TEXTURE_M windows)
GROW_ROUGH = 2.5
TEXTURE_M = 1.0
GROW_MIN_SPREAD = 3.0
#: road (or lane) width [m]
WIDTH_M = (2.4, 16.0)
#: the ridge's half-width varies at most this much (coefficient of variation): a strip, not a blob
MAX_WIDTH_CV = 0.35
#: a road is at least this long [m] and this many widths long
MIN_LENGTH_M = 30.0
MIN_ELONGATION = 8.0
#: a strip with this many parallel strips (within ROW_ANGLE_DEG) across ROW_PROBE_M [m] either side is a row
ROW_COUNT = 4
ROW_ANGLE_DEG = 12.0
ROW_PROBE_M = 30.0
#: gaps narrower than this inside a road are its markings (closed) [m]
MARKING_M = 1.0
#: pixels this close to a hole inside a road, or to its border, stay as they were [m]
MARGIN_M = 0.5
#: a piece of a class-less obstacle inside a road that is at most this large and compact is a car: kept [m^2]
COMPACT_PIECE_M2 = 40.0
#: the class-less obstacle objects the cues may cut: the leftover and the pretrained cue's own objects
CUTTABLE_LABELS = frozenset({"obstacle", "tree"})
#: a pad's side [m] (the project's pads 0.8-3 m, the independent renderer's 3-4 m) and how far from the home
#: its outline may reach [m]
PAD_SIDE_M = (0.8, 5.0)
PAD_REACH_M = 3.6
#: a pad outline fills at least this share of its minimum-area rectangle (a square, a disc: 0.79)
PAD_FILL = 0.6
#: the ground around a pad is read in this ring around the home [m]; the pad must stand out from it by at
#: least this L*a*b* distance and reach within PAD_CENTRE_M of the home [m]; smoothing first [m]
PAD_RING_M = (3.8, 4.8)
PAD_CONTRAST = 12.0
#: the contrast bar is raised in these steps until the patch at the home is bounded
PAD_CONTRAST_STEPS = (1.0, 1.4, 2.0, 2.8, 4.0)
PAD_CENTRE_M = 0.6
PAD_SMOOTH_M = 0.12
#: larger pads (a helipad): the ring, size and reach times these, tried in turn where no smaller pad is found,
#: up to pads of PAD_MAX_SIDE_M [m]; a larger-scale pad covers at least PAD_MIN_PX pixels (1: drone pads only)
PAD_SCALES: tuple[float, ...] = (1.0, 2.0, 4.0, 8.0)
PAD_SCALE_STEP = 2.0
PAD_MAX_SIDE_M = 30.0
PAD_MIN_PX = 16
#: the found pad is grown by its blurred rim [m]
PAD_RIM_M = 0.2
#: the pretrained cue's P(obstacle) from which a cell is an obstacle the cue is sure of enough: never freed. The
#: cue's occupied bar for other looks (``pretrained.CUE_BARS["synthetic"]``): an obstacle at least as likely
#: as not. Chosen on the development sets (style shift, broad), where it keeps 85 % of the road the cues win
#: at 0.9 and frees a sixth of the reference obstacles 0.9 does
SURE_OBSTACLE = 0.5
#: a pad (the scenario says a UAV stands there, and the image shows the pad) frees cells up to the cue's own
#: "sure" bar: cells at 0.9-1.0 are obstacles 73-78 % of the time on the development sets
PAD_SURE_OBSTACLE = 0.9
ROAD_CUE = "road_cue"
PAD_CUE = "pad_cue"
#: the learned cue's road group: a cell whose P(road) reaches this is road surface to the road rule as well as the
#: geometric strips (None: geometry only). Off: at 0.9 it won 1.6 points of open road on the third renderer's
#: synthetic-route dev scenes (62.2 -> 63.8 %) but raised false-free on 6 of 29 (7.49 -> 7.50 %, session-11
#: note), and a road rule may not free a true obstacle
HEAD_ROAD_AT: float | None = None


def work_scale(shape: tuple[int, int], meters_per_pixel: float) -> float:
    """The working resolution [m/px] of an image of ``shape`` at ``meters_per_pixel``."""
    rows, cols = shape[:2]
    return max(WORK_MPP, float(meters_per_pixel), max(rows, cols) * float(meters_per_pixel) / MAX_WORK_SIDE)


def _median_gradient(grad: np.ndarray, *, exact_integers: bool) -> float:
    """``float(np.median(grad))``. For a uint8 channel's 3x3 Sobel magnitudes (|gx| + |gy|: whole numbers
    0-2040, exact in float32) it is read off their histogram: the same value (the middle one, or the mean of
    the two middle ones, exact in float32), without sorting a million floats."""
    if not exact_integers or grad.size == 0:
        return float(np.median(grad))
    counts = np.bincount(grad.astype(np.int32).ravel())
    below = np.cumsum(counts)
    n = grad.size
    lo = int(np.searchsorted(below, (n - 1) // 2, side="right"))
    hi = int(np.searchsorted(below, n // 2, side="right"))
    return (lo + hi) / 2.0


def edge_map(image_rgb: np.ndarray, mpp: float) -> np.ndarray:
    """Edges of a (working) image: Canny on each smoothed L*a*b* channel, bars relative to its gradient spread."""
    sigma = SMOOTH_M / mpp
    img = image_rgb[..., :3]
    if sigma >= 0.3:
        img = cv2.GaussianBlur(img, (0, 0), sigma)
    lab = cv2.cvtColor(img, cv2.COLOR_RGB2LAB)
    edges = np.zeros(img.shape[:2], np.uint8)
    for k in range(3):
        ch = lab[..., k]
        gx = cv2.Sobel(ch, cv2.CV_32F, 1, 0, ksize=3)
        gy = cv2.Sobel(ch, cv2.CV_32F, 0, 1, ksize=3)
        med = _median_gradient(np.abs(gx) + np.abs(gy), exact_integers=lab.dtype == np.uint8)
        lo, hi = max(EDGE_LOW * med, EDGE_FLOOR[0]), max(EDGE_HIGH * med, EDGE_FLOOR[1])
        edges |= cv2.Canny(ch, lo, hi, L2gradient=False)
    return edges > 0


def _dilate_disc(mask: np.ndarray, radius: int) -> np.ndarray:
    """``cv2.dilate(mask, ellipse of side 2 radius + 1)`` as uint8, computed only over each piece's bounding box
    grown by ``radius`` (the pieces' boxes, or one box round them all when that is less work): nothing farther
    from a set pixel can be reached, a dilation of a union is the union of the dilations, and the zeros cut off
    beyond a box add nothing to a maximum (as the default border does not): the same pixels as over the image.
    A few scattered pixels in wide boxes (a hundredth of the boxes' area or less) are stamped (:func:`_stamp`)."""
    src = mask.astype(np.uint8)
    out = np.zeros_like(src)
    count, _comp, stats, _ = cv2.connectedComponentsWithStats(src, connectivity=8)
    if count <= 1:
        return out
    kernel = disc(radius)
    rows, cols = src.shape
    x0 = np.maximum(stats[1:, cv2.CC_STAT_LEFT] - radius, 0)
    y0 = np.maximum(stats[1:, cv2.CC_STAT_TOP] - radius, 0)
    x1 = np.minimum(stats[1:, cv2.CC_STAT_LEFT] + stats[1:, cv2.CC_STAT_WIDTH] + radius, cols)
    y1 = np.minimum(stats[1:, cv2.CC_STAT_TOP] + stats[1:, cv2.CC_STAT_HEIGHT] + radius, rows)
    boxes = list(zip(y0.tolist(), y1.tolist(), x0.tolist(), x1.tolist()))
    whole = (min(y0), max(y1), min(x0), max(x1))
    if sum((b - a) * (d - c) for a, b, c, d in boxes) >= (whole[1] - whole[0]) * (whole[3] - whole[2]):
        boxes = [whole]
    if int(stats[1:, cv2.CC_STAT_AREA].sum()) * 100 < sum((b - a) * (d - c) for a, b, c, d in boxes):
        return _stamp(src, kernel, radius)  # a few scattered pixels in wide boxes: cheaper to stamp the kernel
    for a, b, c, d in boxes:
        np.maximum(out[a:b, c:d], cv2.dilate(np.ascontiguousarray(src[a:b, c:d]), kernel), out=out[a:b, c:d])
    return out


def _stamp(src: np.ndarray, kernel: np.ndarray, anchor: int) -> np.ndarray:
    """``cv2.dilate(src, kernel)`` (anchor at the centre) by stamping the kernel's rows, each a run of columns,
    at every set pixel: cv2's dst(p) = max over kernel cells k of src(p + k - anchor), so a set pixel s reaches
    p = s - (k - anchor). The runs are summed as +1/-1 at their ends and accumulated along each image row."""
    rows, cols = src.shape
    ys, xs = np.nonzero(src)
    out_y, starts, ends = [], [], []
    for i in range(kernel.shape[0]):
        on = np.flatnonzero(kernel[i])
        if len(on) == 0:
            continue
        if on[-1] - on[0] + 1 != len(on):  # not one run (never for an ellipse): each cell as its own run
            runs = [(j, j) for j in on]
        else:
            runs = [(int(on[0]), int(on[-1]))]
        for lo, hi in runs:
            out_y.append(ys - (i - anchor))
            starts.append(np.maximum(xs - (hi - anchor), 0))
            ends.append(np.minimum(xs - (lo - anchor), cols - 1) + 1)
    y = np.concatenate(out_y)
    a = np.concatenate(starts)
    b = np.concatenate(ends)
    inside = (y >= 0) & (y < rows) & (a < b)
    y, a, b = y[inside], a[inside], b[inside]
    width = cols + 1
    diff = np.bincount(y * width + a, minlength=rows * width) - np.bincount(y * width + b, minlength=rows * width)
    return (np.cumsum(diff.reshape(rows, width), axis=1)[:, :cols] > 0).astype(np.uint8)


def strip_regions(edges: np.ndarray, mpp: float) -> np.ndarray:
    """Edge-free regions that are long strips of a road's width (module docstring), as one mask. Regions are
    taken from their cores (at least :data:`CORE_M` from an edge), so a gap in an outline does not join a road
    to the ground beside it; each chosen core grows back over its own surface."""
    open_ = (~edges).astype(np.uint8)
    dist = cv2.distanceTransform(open_, cv2.DIST_L2, 3)
    core_px = max(CORE_M / mpp, 1.5)
    core = (dist >= core_px).astype(np.uint8)
    count, comp, stats, _ = cv2.connectedComponentsWithStats(core, connectivity=8)
    if count <= 1:
        return np.zeros(edges.shape, bool)
    ridge = core.astype(bool) & (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8)))
    lab = comp[ridge]
    d = dist[ridge].astype(np.float64)
    n = np.bincount(lab, minlength=count).astype(np.float64)
    s1 = np.bincount(lab, weights=d, minlength=count)
    s2 = np.bincount(lab, weights=d * d, minlength=count)
    mean = s1 / np.maximum(n, 1)
    cv = np.sqrt(np.maximum(s2 / np.maximum(n, 1) - mean**2, 0.0)) / np.maximum(mean, 1e-6)
    width_m = (2.0 * mean + 1.0) * mpp  # the edge pixel on each side belongs to the surface half and half
    core_w = np.maximum(width_m - 2.0 * core_px * mpp, mpp)  # the core is narrower by the core distance each side
    length_m = stats[:, cv2.CC_STAT_AREA] * mpp**2 / core_w
    keep = ((n >= 3) & (cv <= MAX_WIDTH_CV) & (width_m >= WIDTH_M[0]) & (width_m <= WIDTH_M[1])
            & (length_m >= MIN_LENGTH_M) & (length_m >= MIN_ELONGATION * width_m))
    keep[0] = False
    for c in np.flatnonzero(keep):  # and long in extent, not only in area / width
        x, y, w, h, _area = stats[c]
        ys, xs = np.nonzero(comp[y : y + h, x : x + w] == c)
        (_, _), (a, b), _ = cv2.minAreaRect(np.stack([xs, ys], axis=1).astype(np.float32))
        keep[c] = max(a, b) * mpp + 2.0 * core_px * mpp >= MIN_LENGTH_M
    chosen = keep[comp].astype(np.uint8)
    if not chosen.any():
        return chosen > 0
    # a wider patch joined to a road (a square roof, a yard) is not road: where the distance to an edge passes
    # BLOB_WIDTH times the road's median half-width, that patch is cut out with its own reach
    med = np.zeros(count, np.float64)
    for c in np.flatnonzero(keep):
        med[c] = float(np.median(d[lab == c]))
    bar = (BLOB_WIDTH * med)[comp]
    blob = (chosen > 0) & (dist > bar)
    chosen[blob] = 0
    k = int(np.ceil(core_px)) + 1
    grown = cv2.dilate(chosen, disc(k))
    if blob.any():
        b = int(np.ceil(BLOB_WIDTH * med.max())) + 1
        grown[_dilate_disc(blob, b) > 0] = 0
    return (grown > 0) & (open_ > 0)


def _colour_distance(colours: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(pixels - centre, axis=-1)`` for ``colours`` = the pixels' channels as rows (3, n): the
    same float32 operations in the same order (the square of each channel's difference, summed from the first
    channel on, its square root), bit for bit, without numpy's slow reduction over a length-3 axis."""
    diff = colours[0] - centre[0]
    total = diff * diff
    for ch in range(1, colours.shape[0]):
        diff = colours[ch] - centre[ch]
        total += diff * diff
    return np.sqrt(total)


def grow_along(work: np.ndarray, edges: np.ndarray, strips: np.ndarray, mpp: float) -> np.ndarray:
    """The strips grown over the edge-free surface of their own colour (junctions, stretches whose outline
    is broken): pixels within :data:`GROW_COLOUR` spreads of a strip's median L*a*b* colour, connected to
    it without crossing an edge; a patch wider than :data:`BLOB_WIDTH` road half-widths is cut out."""
    sigma = SMOOTH_M / mpp
    img = cv2.GaussianBlur(work, (0, 0), sigma) if sigma >= 0.3 else work
    lab = cv2.cvtColor(img.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)
    _count, comp, stats, _ = cv2.connectedComponentsWithStats(strips.astype(np.uint8), connectivity=8)
    # as smooth as the road (rubble, gravel and mottled roofs of the road's grey are rougher) and off the edges:
    # found first, so the colour distances are taken only there (the same float32 arithmetic pixel by pixel)
    light = lab[..., 0]
    k = max(int(round(TEXTURE_M / mpp)) | 1, 3)
    mean = cv2.blur(light, (k, k))
    rough = np.sqrt(np.maximum(cv2.blur(light * light, (k, k)) - mean * mean, 0.0))
    smooth_road = float(np.median(rough[strips]))
    smooth = ~edges & (rough <= max(GROW_ROUGH * smooth_road, smooth_road + 1.0))
    colours = np.ascontiguousarray(lab[smooth].T)  # channel by channel: the same sums as a norm over axis 2
    near = np.zeros(colours.shape[1], bool)
    for c in np.argsort(-stats[1:, cv2.CC_STAT_AREA])[:GROW_SEEDS] + 1:
        x, y, w, h, _area = stats[c]
        px = lab[y : y + h, x : x + w][comp[y : y + h, x : x + w] == c]
        centre = np.median(px, axis=0)
        spread = max(float(np.median(np.linalg.norm(px - centre, axis=1))), GROW_MIN_SPREAD)
        near |= _colour_distance(colours, centre) <= GROW_COLOUR * spread
    similar = np.zeros(strips.shape, bool)
    similar[smooth] = near
    _count, comp = cv2.connectedComponents(similar.astype(np.uint8), connectivity=4)
    touched = np.zeros(_count, bool)
    touched[comp[strips & similar]] = True
    touched[0] = False
    grown = touched[comp] | strips
    # the strips' own half-width bounds the growth: no wide patch (a yard, a roof of the road's grey)
    dist_s = cv2.distanceTransform(strips.astype(np.uint8), cv2.DIST_L2, 3)
    ridge = strips & (dist_s >= cv2.dilate(dist_s, np.ones((3, 3), np.uint8))) & (dist_s >= 1)
    if not ridge.any():
        return strips
    half = float(np.median(dist_s[ridge]))
    dist_g = cv2.distanceTransform(grown.astype(np.uint8), cv2.DIST_L2, 3)
    blob = grown & (dist_g > BLOB_WIDTH * half + 1)
    if blob.any():
        b = int(np.ceil(BLOB_WIDTH * half)) + 2
        grown &= _dilate_disc(blob, b) == 0
    return grown | strips


def without_rows(road: np.ndarray, mpp: float) -> np.ndarray:
    """``road`` without the fields of parallel rows (the gaps of a solar array, an orchard, a crop field, a car
    park's bays): a strip with :data:`ROW_COUNT` or more parallel strips, each with other surface between (wider
    than a marking: lanes split by markings were closed into one road before), within :data:`ROW_PROBE_M` across
    it is a row, not a road."""
    count, comp, stats, centroids = cv2.connectedComponentsWithStats(road.astype(np.uint8), connectivity=8)
    if count <= ROW_COUNT:
        return road
    angle = np.zeros(count)
    for c in range(1, count):
        x, y, w, h, _area = stats[c]
        ys, xs = np.nonzero(comp[y : y + h, x : x + w] == c)
        (_, _), (a, b), theta = cv2.minAreaRect(np.stack([xs, ys], axis=1).astype(np.float32))
        angle[c] = np.radians(theta if a >= b else theta + 90.0)  # the long side's direction
    rows_, cols_ = road.shape
    steps = np.arange(-ROW_PROBE_M, ROW_PROBE_M + mpp, mpp) / mpp
    # every strip's probe across it at once (the same float64 arithmetic element by element; the sines one by
    # one, as numpy's scalar path takes them): the distinct strips each probe meets, and how many are parallel
    normal = np.array([(-np.sin(angle[c]), np.cos(angle[c])) for c in range(1, count)])
    px = np.round(centroids[1:, 0, None] + steps[None, :] * normal[:, 0, None]).astype(int)
    py = np.round(centroids[1:, 1, None] + steps[None, :] * normal[:, 1, None]).astype(int)
    inside = (px >= 0) & (px < cols_) & (py >= 0) & (py < rows_)
    probe = np.broadcast_to(np.arange(1, count)[:, None], px.shape)[inside]
    hit = comp[py[inside], px[inside]]
    pairs = np.unique(probe.astype(np.int64) * count + hit)
    probe, hit = pairs // count, pairs % count
    probe, hit = probe[hit > 0], hit[hit > 0]
    diff = np.abs((angle[hit] - angle[probe] + np.pi / 2) % np.pi - np.pi / 2)
    parallel = np.bincount(probe[diff <= np.radians(ROW_ANGLE_DEG)], minlength=count)
    row = parallel >= ROW_COUNT
    row[0] = False
    return road & ~row[comp] if row.any() else road


def road_mask(image_rgb: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """(rows, cols) pixels the image's geometry shows to be road surface (module docstring), at full size."""
    rows, cols = image_rgb.shape[:2]
    mpp = work_scale((rows, cols), meters_per_pixel)
    f = meters_per_pixel / mpp
    work = image_rgb[..., :3]
    if f < 1.0:
        size = (max(int(round(cols * f)), 8), max(int(round(rows * f)), 8))
        work = cv2.resize(work, size, interpolation=cv2.INTER_AREA)
    mpp = meters_per_pixel * cols / work.shape[1]
    edges = edge_map(work, mpp)
    strips = strip_regions(edges, mpp)
    if not strips.any():
        return np.zeros((rows, cols), bool)
    strips = without_rows(strips, mpp)  # before growing: the gaps of a row field join up as they grow
    if not strips.any():
        return np.zeros((rows, cols), bool)
    strips = grow_along(work, edges, strips, mpp).astype(np.uint8) if GROW_COLOUR > 0 else strips.astype(np.uint8)
    r = int(MARKING_M / 2 / mpp)  # rounded down: a car (1.8 m) is never a gap this closes
    road = strips
    if r >= 1:
        road = cv2.morphologyEx(strips, cv2.MORPH_CLOSE, disc(r))
    road = without_rows(road > 0, mpp).astype(np.uint8)
    road = cv2.erode(road, disc_m(MARGIN_M, mpp))
    if road.shape != (rows, cols):
        road = cv2.resize(road, (cols, rows), interpolation=cv2.INTER_NEAREST)
    return road > 0


def _pad_piece(stands_out: np.ndarray, dist_m: np.ndarray, mpp: float, k: float = 1.0) -> np.ndarray | None:
    """The pad-like piece of ``stands_out`` (a crop's pixels unlike the ground) at the home, or None; ``k``: the
    scale (:data:`PAD_SCALES`) the pad's size, reach and centre bounds are multiplied by."""
    reach, centre = PAD_REACH_M * k, PAD_CENTRE_M if k == 1.0 else max(PAD_CENTRE_M * k, 1.5 * mpp)
    mask = (stands_out & (dist_m <= reach)).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))  # thin joins to the ground
    count, comp = cv2.connectedComponents(mask, connectivity=8)
    near = mask.astype(bool) & (dist_m <= centre)
    if count <= 1 or not near.any():
        return None
    labels = np.unique(comp[near])
    piece = np.isin(comp, labels[labels > 0])
    # holes filled: the ground-coloured inside of an outlined pad, the UAV on it
    flood = np.pad(piece.astype(np.uint8), 1)
    cv2.floodFill(flood, None, (0, 0), 1)
    piece = piece | (flood[1:-1, 1:-1] == 0)
    area = piece.sum() * mpp**2
    low = PAD_SIDE_M[0] if k == 1.0 else PAD_SIDE_M[1] * k / PAD_SCALE_STEP  # a larger scale: only larger pads
    high = PAD_SIDE_M[1] if k == 1.0 else min(PAD_SIDE_M[1] * k, PAD_MAX_SIDE_M)
    if not low**2 <= area <= high**2 or dist_m[piece].max() >= reach - mpp:
        return None
    if k > 1.0 and piece.sum() < PAD_MIN_PX:
        return None
    ys, xs = np.nonzero(piece)
    (_, _), (w, h), _ = cv2.minAreaRect(np.stack([xs, ys], axis=1).astype(np.float32))
    if piece.sum() < PAD_FILL * (w + 1) * (h + 1):
        return None
    return piece


def pad_region(image_rgb: np.ndarray, meters_per_pixel: float, home: tuple[float, float]) -> np.ndarray | None:
    """The painted pad under a stated UAV home [m], as a full-size mask, or None when the image shows no pad
    there. The ground's colour is the median of a ring :data:`PAD_RING_M` from the home; the pad is the patch
    that stands out from it (L*a*b* distance beyond :data:`PAD_CONTRAST` and the ring's own spread) around the
    home, holes filled (a marking on a pad of the ground's colour outlines it). It must be pad-sized
    (:data:`PAD_SIDE_M`), compact (:data:`PAD_FILL` of its minimum-area rectangle) and reach no further than
    :data:`PAD_REACH_M` from the home. Where no drone pad is found, the larger pads of :data:`PAD_SCALES` (a
    helipad is 15-30 m) are tried with the ring, the size and the reach scaled alike."""
    for k in PAD_SCALES:
        found = _pad_region_at(image_rgb, meters_per_pixel, home, k)
        if found is not None:
            return found
    return None


def _pad_region_at(image_rgb: np.ndarray, meters_per_pixel: float, home: tuple[float, float],
                   k: float) -> np.ndarray | None:
    """:func:`pad_region` at one scale ``k``."""
    rows, cols = image_rgb.shape[:2]
    mpp = float(meters_per_pixel)
    cx, cy = home[0] / mpp - 0.5, home[1] / mpp - 0.5
    if not (0 <= cx < cols and 0 <= cy < rows):
        return None
    ring_m = (PAD_RING_M[0] * k, PAD_RING_M[1] * k)
    half = int(np.ceil(ring_m[1] / mpp)) + 1
    r0, r1 = max(int(round(cy)) - half, 0), min(int(round(cy)) + half + 1, rows)
    c0, c1 = max(int(round(cx)) - half, 0), min(int(round(cx)) + half + 1, cols)
    crop = np.ascontiguousarray(image_rgb[r0:r1, c0:c1, :3])
    if min(crop.shape[:2]) < 5:
        return None
    sigma = PAD_SMOOTH_M / mpp
    if sigma >= 0.3:
        crop = cv2.GaussianBlur(crop, (0, 0), sigma)
    lab = cv2.cvtColor(crop.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)
    yy, xx = np.mgrid[r0:r1, c0:c1]
    dist_m = np.hypot(xx - cx, yy - cy) * mpp
    ring = (dist_m >= ring_m[0]) & (dist_m <= ring_m[1])
    if ring.sum() < 8:
        return None
    ground = np.median(lab[ring], axis=0)
    diff = np.linalg.norm(lab - ground, axis=2)
    spread = float(np.median(diff[ring]))
    base = max(PAD_CONTRAST, 2.0 * spread)
    for step in PAD_CONTRAST_STEPS:  # the lowest contrast at which the patch around the home is a bounded pad
        piece = _pad_piece(diff > base * step, dist_m, mpp, k)
        if piece is not None:
            break
    else:
        return None
    piece = cv2.dilate(piece.astype(np.uint8), disc_m(PAD_RIM_M, mpp)) > 0  # the blurred rim is paint too
    mask = np.zeros((rows, cols), bool)
    mask[r0:r1, c0:c1] = piece
    return mask


def cuttable(obj) -> bool:
    """A class-less obstacle object the cues may cut: the leftover or the pretrained cue's own objects."""
    attrs = obj.attributes
    return obj.label in CUTTABLE_LABELS and (attrs.get("leftover") is True or attrs.get("pretrained_cue") is True)


def _keep_compact_pieces(mask: np.ndarray, road: np.ndarray, mpp: float) -> np.ndarray:
    """``road`` without the pieces of ``mask`` (an object's) that are small, compact and mostly on the road:
    cars and the like, which a road must not free."""
    count, comp, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if count <= 1:
        return road
    out = road.copy()
    small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] * mpp**2 <= COMPACT_PIECE_M2)
    for c in small:
        if c == 0:
            continue
        x, y, w, h, _area = stats[c]
        piece = comp[y : y + h, x : x + w] == c
        on_road = road[y : y + h, x : x + w][piece].mean()
        elongation = max(w, h) / max(min(w, h), 1)
        if on_road >= 0.5 and elongation <= 4.0:
            out[y : y + h, x : x + w][piece] = False
    return out


def free_roads_and_pads(semantic_map, image_rgb: np.ndarray, meters_per_pixel: float,
                        homes: Iterable[tuple[float, float]] = (), *, p_obstacle: np.ndarray | None = None,
                        p_road: np.ndarray | None = None):
    """The map with its class-less obstacles (:func:`cuttable`) cut where the image's geometry shows a road
    (:func:`road_mask`) or a pad under a stated home (:func:`pad_region`); ``p_obstacle``: the learned cue's
    full-size P(obstacle): a road never frees a cell from :data:`SURE_OBSTACLE` on, a pad none from
    :data:`PAD_SURE_OBSTACLE` on. A pad found where the map holds no
    ``landing_pad`` becomes a free ``landing_pad`` object marked :data:`PAD_CUE`. Nothing is added that is
    not free, and no named object is touched."""
    from app.domain.masks import encode_rle, object_mask
    from app.domain.ontology import Planning
    from app.perception.occupancy import planning_semantics

    shape = image_rgb.shape[:2]
    mpp = float(meters_per_pixel)
    objects = list(semantic_map.objects)
    targets = {i for i, o in enumerate(objects) if cuttable(o)}
    homes = [(float(h[0]), float(h[1])) for h in homes]
    if not targets and not homes:
        return semantic_map
    road = road_mask(image_rgb, mpp) if targets else np.zeros(shape, bool)
    if targets and p_road is not None and HEAD_ROAD_AT is not None:
        road |= p_road >= HEAD_ROAD_AT
    pads = []
    for home in homes:
        pad = pad_region(image_rgb, mpp, home)
        if pad is not None:
            pads.append(pad)
    pad_any = np.zeros(shape, bool)
    for pad in pads:
        pad_any |= pad
    if p_obstacle is not None:
        road &= p_obstacle < SURE_OBSTACLE
        pad_any &= p_obstacle < PAD_SURE_OBSTACLE
    road_any, pads_any = bool(road.any()), bool(pad_any.any())
    if road_any or pads_any:
        for i, obj in enumerate(objects):
            on_pad = pads_any and obj.attributes.get("targeted") is not True \
                and planning_semantics(obj) is Planning.occupied
            if not (on_pad or (i in targets and road_any)):
                continue
            full = object_mask(obj, shape)
            # within the mask's box (session 10): its pieces and cuts lie inside it, so the same cut as over the
            # image; at 6000x6000 each object's full-size steps cost 0.3-0.5 s
            rows_in, cols_in = np.flatnonzero(full.any(axis=1)), np.flatnonzero(full.any(axis=0))
            if not rows_in.size:
                continue
            box = (slice(int(rows_in[0]), int(rows_in[-1]) + 1), slice(int(cols_in[0]), int(cols_in[-1]) + 1))
            mask = full[box]
            cut_road = _keep_compact_pieces(mask, road[box], mpp) & mask if i in targets and road_any else None
            cut_pad = mask & pad_any[box] if on_pad else None
            cut = np.zeros(mask.shape, bool)
            marks = {**obj.attributes}
            if cut_road is not None and cut_road.any():
                cut |= cut_road
                marks[ROAD_CUE] = True
            if cut_pad is not None and cut_pad.any():
                cut |= cut_pad
                marks[PAD_CUE] = True
            if not cut.any():
                continue
            full[box] &= ~cut  # the kept pixels
            objects[i] = None if not full.any() else obj.model_copy(
                update={"mask_rle": encode_rle(full), "polygon": None, "attributes": marks})
        objects = [o for o in objects if o is not None]
    if pads:
        from app.domain.semantic import SemanticObject

        have = np.zeros(shape, bool)
        for o in objects:
            if o.label == "landing_pad" and o.attributes.get("targeted") is not True:
                have |= object_mask(o, shape)
        taken = {o.id for o in objects}
        for k, pad in enumerate(pads):
            if (pad & have).any():
                continue
            ys, xs = np.nonzero(pad)
            oid = f"pad_cue_{k}"
            while oid in taken:
                oid += "_"
            objects.append(SemanticObject(
                id=oid, label="landing_pad", score=0.5,
                bbox=[int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1],
                mask_rle=encode_rle(pad), source=PAD_CUE, attributes={PAD_CUE: True}))
    return semantic_map.model_copy(update={"objects": objects})


def head_road_applies(route: str, semantic_map) -> bool:
    """Whether the head's road group (:data:`HEAD_ROAD_AT`) is read for an image on gate ``route``: on other looks
    only. On the render route it is read only where the fusion took the image for another look (a cue object
    keyed ``render_other``): the project's own renders keep the geometric strips alone (on Table I's built-in six
    the road group freed reference obstacles: false-free 4.1 -> 5.4 %)."""
    if route != "render":
        return True
    return any(o.attributes.get("cue_route") == "render_other" for o in semantic_map.objects)


def with_roads_and_pads(backend, semantic_map, image_rgb: np.ndarray, meters_per_pixel: float,
                        homes: Iterable[tuple[float, float]] = ()):
    """:func:`free_roads_and_pads` for a backend's map (the hook in :func:`app.perception.scene.perceive_scene`):
    only for a backend that fuses the pretrained cue (the gated default), whose P(obstacle) bounds what is freed. Any other backend's map is returned as it is."""
    head = getattr(backend, "cue", None)
    if head is None or not hasattr(head, "obstacle_map"):
        return semantic_map
    if not any(cuttable(o) for o in semantic_map.objects) and not homes:
        return semantic_map
    p_road = None
    if HEAD_ROAD_AT is not None and hasattr(head, "probabilities") and head_road_applies(
            backend.route(image_rgb, meters_per_pixel) if hasattr(backend, "route") else "", semantic_map):
        from app.perception.pretrained import GROUPS, upsample_cells

        probs, cell_m = head.probabilities(image_rgb, meters_per_pixel)
        p_road = upsample_cells(probs[..., GROUPS.index("road")], cell_m, meters_per_pixel, image_rgb.shape[:2])
    return free_roads_and_pads(semantic_map, image_rgb, meters_per_pixel, homes,
                               p_obstacle=head.obstacle_map(image_rgb, meters_per_pixel), p_road=p_road)
