"""Boundary refinement of obstacle masks: snap them to the image's edges within a narrow band.

The pixel classifier decides from windows of fixed size in metres and its probabilities are
smoothed, so an obstacle's mask spills past the object onto the floor around it (a halo of
0.1-0.3 m: at indoor resolutions 5-15 pixels all round). That halo is most of the occupancy
envelope's spurious area. Here each obstacle mask is re-segmented with GrabCut (OpenCV's
colour-model graph cut), initialised from the mask itself: its core (the mask eroded by the band)
is certain foreground, the rest of the mask probable foreground, a ring of the same width outside
it probable background and everything beyond certain background. So a boundary moves by at most
:data:`BAND_M`, outward as well as inward.

Safety guard: a pixel leaves a mask only when it also looks like the non-obstacle surface around
it (CIELAB distance to the local mean of the pixels no obstacle covers at most
:data:`MAX_DELTA_E`). An obstacle pixel of any other colour stays occupied, whatever the colour
models say; the floor-coloured rim of a floor-coloured object is what the guard cannot keep.

Debris is not snapped: a pile is fragments of any colour, and its reference footprint is the
fragments' outline, so its mask becomes its convex hull instead (:func:`pile_hull`). Solar panels
(cells with gaps) and fences (thin lines) keep their masks.

A scattered mask (the leftover ``obstacle``: hundreds of blobs over the whole image) learns its
colour models once and is cut in small crops, clusters of nearby parts and tiles of sparse ones,
with those models frozen; large crops are cut at a reduced scale. A large crop whose band is too narrow for that
(a pixel or two: a sprawling leftover at 0.2-0.3 m/px, the whole image) is not cut but bounded
(:func:`frozen_cut_bounds`, session 9): the pixels GrabCut's energy proves to lie on the background leave the
mask, every other pixel of the band's reach stays occupied. So the bound only adds obstacle pixels to what the
cut would give, never removes one; it costs ~0.2 s where the cut cost ~0.65 s (a 1000x1000 crop).

Measured, built-in scenes / held-out styles / held-out layouts (``bench_perception.py``), before ->
after: occupancy IoU 69.8 -> 75.7 / 62.8 -> 68.2 / 65.0 -> 68.9, false-free 4.7 -> 4.7 /
9.8 -> 9.3 / 11.0 -> 10.1. Snapping debris as well gained 0.7 IoU for 0.8 more false-free.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from app.domain.ontology import is_obstacle
from app.perception.instances import Instance
from app.perception.kernels import disc, radius_px

#: the most a boundary moves, in or out [m]
BAND_M = 0.15
#: a pixel may leave a mask only within this CIELAB distance of the local non-obstacle surface
MAX_DELTA_E = 20.0
#: window of the local non-obstacle surface colour [m]
SURFACE_M = 1.0
#: the colour models of a snap learn from this much image around the mask [m]
CONTEXT_M = 1.0
#: a crop larger than this [pixels] is cut at a reduced scale (GrabCut costs ~1 us per pixel)
MAX_CUT_PX = 120_000
#: parts of a scattered mask closer than this [pixels] share one crop (a cut has ~1 ms of overhead)
CLUSTER_GAP_PX = 5
#: a part whose box is more than this many times its area is cut in tiles of TILE_PX
SPARSE_BOX = 8
TILE_PX = 64
#: GrabCut iterations (colour-model re-estimation and graph cut)
ITERATIONS = 1
#: OpenCV's seed before each GrabCut (0 is its fresh state, 0xffffffff: a process's first cut is as it was)
GRABCUT_SEED = 0
#: a snap that keeps less than this share of the mask is distrusted (the mask is kept as it was)
MIN_KEPT = 0.3
#: GrabCut's constants (OpenCV grabcut.cpp): the smoothness weight and the certain pixels' terminal weight
GC_GAMMA = 50.0
GC_LAMBDA = 9 * GC_GAMMA
#: a frozen-model cut of a crop over this many pixels that cannot be reduced (its band is a pixel or two) is
#: bounded, not cut (:func:`frozen_cut_bounds`): the cut of such a crop costs ~0.6 us a pixel, most of them certain
BOUND_PX = MAX_CUT_PX
#: the energy margin by which a pixel's side must be forced before :func:`frozen_cut_bounds` counts it as proven
#: (GrabCut's energies are O(1-1000) in doubles; the margin is far above their rounding)
BOUND_TOL = 1e-4
#: classes whose masks are not snapped: internal structure (panel cells, thin lines) the colour
#: models would cut apart
UNSNAPPED = frozenset({"solar_panel", "fence"})
#: classes whose footprint is the outline of their fragments
PILES = frozenset({"debris"})
#: classes whose edge cannot be seen, grown by a margin [m] instead of snapped: a plume thins out
#: to nothing (its faint fringe is still smoke, and it drifts)
MARGINS_M = {"smoke": 0.5}


def surface_like(lab: np.ndarray, obstacle: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """Boolean map: the pixel's colour is within :data:`MAX_DELTA_E` of the local mean colour of the
    pixels no obstacle covers (False where too few such pixels are near)."""
    free = (~obstacle).astype(np.float32)
    k = max(int(round(SURFACE_M / meters_per_pixel)), 3) | 1
    support = cv2.blur(free, (k, k))
    mean = cv2.blur(lab * free[..., None], (k, k)) / np.maximum(support, 1e-6)[..., None]
    distance = np.sqrt(((lab - mean) ** 2).sum(axis=2))
    return (distance <= MAX_DELTA_E) & (support > 0.02)


def clusters(inst: Instance, gap_px: int) -> list[Instance]:
    """The instance's mask as groups of its connected parts that lie within ``gap_px`` of each other
    (a scattered leftover becomes many small crops instead of one image-sized one)."""
    mask = inst.mask.astype(np.uint8)
    kernel = disc(gap_px)
    count, groups, stats, _ = cv2.connectedComponentsWithStats(cv2.dilate(mask, kernel), connectivity=8)
    if count <= 2:
        return [inst]
    out = []
    for g in range(1, count):
        x, y, w, h = (int(v) for v in stats[g, :4])
        part = (groups[y : y + h, x : x + w] == g) & inst.mask[y : y + h, x : x + w]
        if part.any():
            rows, cols = np.flatnonzero(part.any(axis=1)), np.flatnonzero(part.any(axis=0))
            r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
            out.append(Instance(inst.label, part[r0:r1, c0:c1], inst.x0 + x + int(c0), inst.y0 + y + int(r0),
                                inst.score, inst.source, inst.attributes))
    return out


def tiles(inst: Instance, tile_px: int) -> list[Instance]:
    """A sparse part (a long chain of thin pieces: its box mostly empty) cut along a square grid of
    ``tile_px``, so each crop stays small; a compact part is returned whole."""
    rows, cols = inst.mask.shape
    if rows * cols <= max(SPARSE_BOX * inst.area, tile_px * tile_px):
        return [inst]
    out = []
    for r in range(0, rows, tile_px):
        for c in range(0, cols, tile_px):
            piece = inst.mask[r : r + tile_px, c : c + tile_px]
            if piece.any():
                ys, xs = np.flatnonzero(piece.any(axis=1)), np.flatnonzero(piece.any(axis=0))
                out.append(Instance(inst.label, piece[ys[0] : ys[-1] + 1, xs[0] : xs[-1] + 1],
                                    inst.x0 + c + int(xs[0]), inst.y0 + r + int(ys[0]), inst.score, inst.source,
                                    inst.attributes))
    return out


def _grab_cut(*args) -> None:
    """``cv2.grabCut`` as a function of its inputs alone: its colour models start from k-means, which draws from
    OpenCV's per-thread random state, so without a fixed seed the same image perceived twice in one process (or
    in two request threads) gave different masks (s8-speed: 116 cells of small_city, 40 of them obstacle to
    passable). Seeded before every call, a cut no longer depends on the cuts before it."""
    cv2.setRNGSeed(GRABCUT_SEED)
    cv2.grabCut(*args)


def band_labels(mask: np.ndarray, band_px: int) -> np.ndarray:
    """GrabCut's initial labels from a mask: certain core, probable mask, probable ring, certain rest."""
    kernel = disc(band_px)
    labels = np.full(mask.shape, cv2.GC_BGD, np.uint8)
    labels[cv2.dilate(mask, kernel) > 0] = cv2.GC_PR_BGD
    labels[mask > 0] = cv2.GC_PR_FGD
    labels[cv2.erode(mask, kernel) > 0] = cv2.GC_FGD
    return labels


def learn_models(image_bgr: np.ndarray, inst: Instance, band_px: int, context_px: int):
    """(background, foreground) GrabCut colour models of the instance against ``context_px`` of image
    around it, learnt at a reduced scale when large; None when they cannot be learnt."""
    crop, mask, _ = padded_crop(image_bgr, inst, max(3 * band_px + 2, context_px))
    crop, mask, factor = reduced(crop, mask)
    labels = band_labels(mask, max(int(round(band_px / factor)), 1))
    models = np.zeros((1, 65)), np.zeros((1, 65))
    try:
        _grab_cut(crop, labels, None, models[0], models[1], 0, cv2.GC_INIT_WITH_MASK)
    except cv2.error:
        return None
    return models


def reduced(crop_bgr: np.ndarray, mask: np.ndarray):
    """(crop, mask, factor): scaled down by ``factor`` so that the crop has at most :data:`MAX_CUT_PX`
    pixels (factor 1: unchanged)."""
    rows, cols = mask.shape
    factor = max(1.0, float(np.sqrt(rows * cols / MAX_CUT_PX)))
    if factor == 1.0:
        return crop_bgr, mask, factor
    size = (max(int(round(cols / factor)), 1), max(int(round(rows / factor)), 1))
    small_mask = cv2.resize(mask.astype(np.float32), size, interpolation=cv2.INTER_AREA) >= 0.5
    return cv2.resize(crop_bgr, size, interpolation=cv2.INTER_AREA), small_mask.astype(np.uint8), factor


def padded_mask(inst: Instance, pad: int, shape: tuple[int, int]):
    """(uint8 mask, (x0, y0)) of the instance on its box grown by ``pad``, clipped to an image of ``shape``."""
    rows, cols = shape
    x0, y0, x1, y1 = inst.bbox
    cx0, cy0, cx1, cy1 = max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, cols), min(y1 + pad, rows)
    mask = np.zeros((cy1 - cy0, cx1 - cx0), np.uint8)
    mask[y0 - cy0 : y1 - cy0, x0 - cx0 : x1 - cx0] = inst.mask
    return mask, (cx0, cy0)


def padded_crop(image_bgr: np.ndarray, inst: Instance, pad: int):
    """(image crop, instance mask on it, (x0, y0) of the crop) of the instance's box grown by ``pad``."""
    mask, (cx0, cy0) = padded_mask(inst, pad, image_bgr.shape[:2])
    crop = image_bgr[cy0 : cy0 + mask.shape[0], cx0 : cx0 + mask.shape[1]]
    return np.ascontiguousarray(crop), mask, (cx0, cy0)


def cut(crop_bgr: np.ndarray, mask: np.ndarray, band_px: int, *, reduce: bool = True,
        models=None, fixed: np.ndarray | None = None) -> np.ndarray | None:
    """GrabCut foreground of a crop initialised from ``mask`` (None when it cannot run); crops larger
    than :data:`MAX_CUT_PX` are cut at a reduced scale and the result scaled back (the band is
    several pixels wide there, a pixel of rounding does not matter)."""
    rows, cols = mask.shape
    if reduce and rows * cols > MAX_CUT_PX and band_px >= np.sqrt(rows * cols / MAX_CUT_PX):
        small, small_mask, factor = reduced(crop_bgr, mask)
        if fixed is not None:
            fixed = cv2.resize(fixed.astype(np.uint8), small_mask.shape[::-1], interpolation=cv2.INTER_NEAREST) > 0
        fg = cut(small, small_mask, max(int(round(band_px / factor)), 1), reduce=False, models=models, fixed=fixed) \
            if small_mask.any() else None
        return None if fg is None else cv2.resize(fg.astype(np.uint8), (cols, rows), interpolation=cv2.INTER_NEAREST) > 0
    labels = band_labels(mask, band_px)
    if fixed is not None:
        labels[fixed] = cv2.GC_FGD  # the rest of the instance, cut in crops of its own
    if models is not None:
        try:  # colour models learnt beforehand: one graph cut with them frozen
            _grab_cut(crop_bgr, labels, None, models[0].copy(), models[1].copy(), 1, cv2.GC_EVAL_FREEZE_MODEL)
        except cv2.error:
            return None
        return (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
    if not (labels == cv2.GC_BGD).any():
        return None  # no certain background in reach: nothing to learn the surface from
    try:
        _grab_cut(crop_bgr, labels, None, np.zeros((1, 65)), np.zeros((1, 65)), ITERATIONS, cv2.GC_INIT_WITH_MASK)
    except cv2.error:
        return None  # a degenerate colour model (too few distinct pixels)
    return (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)


def _gmm_cost(model: np.ndarray, colours: np.ndarray) -> np.ndarray | None:
    """-log of a GrabCut colour model's density at each colour (OpenCV's GMM: 5 components of weight, mean and
    covariance in a (1, 65) array, densities without the (2 pi)^-3/2 both models share); None where OpenCV would
    refuse the model (a component of non-positive determinant)."""
    m = np.asarray(model, np.float64).ravel()
    coefs, means, covs = m[:5], m[5:20].reshape(5, 3), m[20:65].reshape(5, 3, 3)
    density = np.zeros(colours.shape[1])
    for c in np.flatnonzero(coefs > 0):
        det = float(np.linalg.det(covs[c]))
        if det <= np.finfo(np.float64).eps:
            return None
        inv = np.linalg.inv(covs[c])
        d0, d1, d2 = (colours[k] - means[c, k] for k in range(3))
        # the quadratic form term by term (a (n, 3) @ (3, 3) product is slower than this on one core)
        q = (inv[0, 0] * d0 + (inv[0, 1] + inv[1, 0]) * d1 + (inv[0, 2] + inv[2, 0]) * d2) * d0
        q += (inv[1, 1] * d1 + (inv[1, 2] + inv[2, 1]) * d2) * d1
        q += inv[2, 2] * d2 * d2
        q *= -0.5
        np.exp(q, out=q)
        density += coefs[c] / np.sqrt(det) * q
    with np.errstate(divide="ignore"):
        return -np.log(density)


#: GrabCut's 8 neighbour links: (row step, column step, straight)
_NEIGHBOURS = ((0, -1, True), (0, 1, True), (-1, 0, True), (1, 0, True),
               (-1, -1, False), (1, 1, False), (-1, 1, False), (1, -1, False))


def frozen_cut_bounds(crop_bgr: np.ndarray, labels: np.ndarray, models) -> tuple[np.ndarray, np.ndarray] | None:
    """(surely, maybe): pixels that one frozen-model GrabCut (``GC_EVAL_FREEZE_MODEL``, one iteration) of ``crop_bgr``
    from ``labels`` is proven to give the foreground, and those it may give it (``surely`` plus the undecided);
    without running the cut. None where the cut would raise.

    The cut minimises E = sum_p D_p(l_p) + sum_pq w_pq [l_p != l_q] over its probable pixels (OpenCV's energy,
    rebuilt here: D = -log of the frozen colour models, certain pixels a terminal weight lambda = 450, n-links
    w_pq = gamma exp(-beta |z_p - z_q|^2) over 8 neighbours, gamma / sqrt 2 on diagonals, beta from the whole crop).
    Flipping a single pixel p changes E by D_p(fg) - D_p(bg) + sum of w_pq over neighbours on the background -
    the sum over those on the foreground. When that change is positive (negative) by more than the links to the
    undecided neighbours can turn, every minimum has p on the background (foreground): otherwise flipping p would
    lower E. Decided pixels then bound their neighbours, until nothing more is decided. Certain pixels are decided
    from the start (lambda exceeds their 8 links, at most gamma (4 + 2 sqrt 2)). So the cut's foreground lies
    between the two bounds, whatever minimum it returns; the tests check it against ``cv2.grabCut``."""
    rows, cols = labels.shape
    im = crop_bgr
    total = 0.0  # OpenCV's calcBeta over the whole crop: squared colour steps to the left, up-left, up, up-right
    for a, b in ((im[:, 1:], im[:, :-1]), (im[1:, 1:], im[:-1, :-1]), (im[1:], im[:-1]), (im[1:, :-1], im[:-1, 1:])):
        total += cv2.norm(np.ascontiguousarray(a), np.ascontiguousarray(b), cv2.NORM_L2SQR)  # integers: exact
    beta = 0.0 if total == 0 else 1.0 / (2 * total / (4 * cols * rows - 3 * cols - 3 * rows + 2))
    z = crop_bgr.astype(np.int32)
    # the crop framed by one pixel that is no pixel (state 3), so every neighbour index exists
    width = cols + 2
    state = np.full((rows + 2, width), 3, np.int8)
    state[1:-1, 1:-1] = np.where(labels == cv2.GC_BGD, 0, np.where(labels == cv2.GC_FGD, 1, 2))
    state = state.ravel()
    idx = np.flatnonzero(state == 2)
    colour = np.zeros((3, rows + 2, width), np.int32)
    colour[:, 1:-1, 1:-1] = np.moveaxis(z, 2, 0)
    colour = colour.reshape(3, -1)
    own = colour[:, idx]
    # the colour models at each distinct colour once (a band has a tenth as many colours as pixels)
    distinct, which = np.unique((own[0] << 16) | (own[1] << 8) | own[2], return_inverse=True)
    planes = np.stack([distinct >> 16, (distinct >> 8) & 255, distinct & 255]).astype(np.float64)
    fg_cost, bg_cost = _gmm_cost(models[1], planes), _gmm_cost(models[0], planes)
    if fg_cost is None or bg_cost is None:
        return None
    with np.errstate(invalid="ignore"):
        unary = (fg_cost - bg_cost)[which]  # NaN (both models zero) is never decided
    offsets = np.array([dr * width + dc for dr, dc, _ in _NEIGHBOURS])
    neighbours = idx[None, :] + offsets[:, None]
    diagonal = GC_GAMMA / float(np.sqrt(np.float32(2.0)))  # OpenCV: gamma / std::sqrt(2.0f)
    step = np.zeros((8, len(idx)), np.int32)
    for j in range(3):
        d = colour[j][neighbours] - own[j]
        step += d * d
    # exp(-beta d^2) of every squared step d^2 (an integer up to 3 * 255^2) once, then looked up
    table = np.exp(-beta * np.arange(int(step.max()) + 1, dtype=np.float64))
    weights = table[step]
    weights[:4] *= GC_GAMMA
    weights[4:] *= diagonal
    # per undecided pixel: the energy change of putting it on the foreground, counting its decided neighbours
    # (a background neighbour's link is paid on the foreground, a foreground one's on the background), and the
    # links to undecided neighbours, which may turn that change either way
    s = state[neighbours]
    change = unary + np.where(s == 0, weights, 0.0).sum(axis=0) - np.where(s == 1, weights, 0.0).sum(axis=0)
    free = np.where(s == 2, weights, 0.0).sum(axis=0)
    del s
    position = np.full(state.size, -1, np.int64)
    position[idx] = np.arange(len(idx))
    active = np.arange(len(idx))
    open_ = np.ones(len(idx), bool)
    while len(active):
        to_bg = change[active] - free[active] > BOUND_TOL
        to_fg = change[active] + free[active] < -BOUND_TOL
        decided = to_bg | to_fg
        if not decided.any():
            break
        bg, fg = active[to_bg], active[to_fg]
        state[idx[bg]], state[idx[fg]] = 0, 1
        open_[bg], open_[fg] = False, False
        # each decided pixel's links now count on its side for its undecided neighbours (links are symmetric)
        done = active[decided]
        sign = np.where(to_bg[decided], 1.0, -1.0)
        near = position[neighbours[:, done]]
        w = weights[:, done]
        hit = (near >= 0) & open_[np.maximum(near, 0)]
        near, w, signed = near[hit], w[hit], (w * sign)[hit]
        active, at = np.unique(near, return_inverse=True)
        change[active] += np.bincount(at, weights=signed, minlength=len(active))
        free[active] -= np.bincount(at, weights=w, minlength=len(active))
    state = state.reshape(rows + 2, width)[1:-1, 1:-1]
    surely = state == 1
    return surely, surely | (state == 2)


def cut_bounds(crop_bgr: np.ndarray, mask: np.ndarray, band_px: int, *, models=None,
               fixed: np.ndarray | None = None, bound: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """(surely, maybe) foreground of :func:`cut`: both its result, except, with ``bound``, for a frozen-model cut
    of a crop over :data:`BOUND_PX` that cannot be reduced, which is bounded (:func:`frozen_cut_bounds`)."""
    rows, cols = mask.shape
    big = bound and rows * cols > BOUND_PX and band_px < np.sqrt(rows * cols / MAX_CUT_PX)
    if models is None or not big:
        fg = cut(crop_bgr, mask, band_px, models=models, fixed=fixed)
        return None if fg is None else (fg, fg)
    labels = band_labels(mask, band_px)
    if fixed is not None:
        labels[fixed] = cv2.GC_FGD
    return frozen_cut_bounds(crop_bgr, labels, models)


def snap(inst: Instance, image_bgr: np.ndarray, removable: np.ndarray, band_px: int, context_px: int = 0,
         models=None, whole: np.ndarray | None = None, *, bound: bool = False, extras: list | None = None) -> Instance:
    """The instance with its boundary re-segmented by GrabCut within ``band_px`` of where it was;
    only ``removable`` pixels may leave the mask; colour models see ``context_px`` around it, or are
    the given ``models``. ``whole`` (full image) is the mask this instance is a piece of: the other
    pieces stay foreground. ``bound``: a big frozen cut may be bounded (:func:`cut_bounds`); then the pixels
    the result holds that the cut itself might not are appended to ``extras`` as (x0, y0, mask)."""
    crop, mask, (cx0, cy0) = padded_crop(image_bgr, inst, max(3 * band_px + 2, 0 if models else context_px))
    fixed = None
    if whole is not None:
        fixed = whole[cy0 : cy0 + mask.shape[0], cx0 : cx0 + mask.shape[1]] & (mask == 0)
    bounds = cut_bounds(crop, mask, band_px, models=models, fixed=fixed, bound=bound)
    if bounds is None:
        return inst
    kernel = disc(band_px)
    core, reach = cv2.erode(mask, kernel) > 0, cv2.dilate(mask, kernel) > 0
    rows, cols = mask.shape
    kept = core | ((mask > 0) & ~removable[cy0 : cy0 + rows, cx0 : cx0 + cols])
    low, new = ((b & reach) | kept for b in bounds)
    if new.sum() < MIN_KEPT * inst.area:
        return inst  # (the cut's own result would be smaller still)
    if low.sum() < MIN_KEPT * inst.area:
        new |= mask > 0  # a bounded cut that may have fallen under the bar: the mask it would have kept as well
        low &= mask > 0  # (what the cut's result holds either way)
    if extras is not None and bounds[0] is not bounds[1] and (new & ~low).any():
        extras.append((cx0, cy0, new & ~low))
    full_rows, full_cols = np.flatnonzero(new.any(axis=1)), np.flatnonzero(new.any(axis=0))
    r0, r1, c0, c1 = full_rows[0], full_rows[-1] + 1, full_cols[0], full_cols[-1] + 1
    return Instance(inst.label, np.ascontiguousarray(new[r0:r1, c0:c1]), cx0 + int(c0), cy0 + int(r0), inst.score,
                    inst.source, {**inst.attributes, "snapped": True})


def grow(inst: Instance, margin_m: float, meters_per_pixel: float, shape: tuple[int, int]) -> Instance:
    """The instance's mask dilated by ``margin_m`` (a disc), clipped to the image of ``shape``."""
    margin_px = radius_px(margin_m, meters_per_pixel)
    mask, (cx0, cy0) = padded_mask(inst, margin_px, shape)
    kernel = disc(margin_px)
    return Instance(inst.label, cv2.dilate(mask, kernel) > 0, cx0, cy0, inst.score, inst.source,
                    {**inst.attributes, "margin_m": margin_m})


def pile_hull(inst: Instance) -> Instance:
    """A pile's mask filled to the convex hull of its fragments."""
    points = cv2.findNonZero(inst.mask.astype(np.uint8))
    if points is None or len(points) < 3:
        return inst
    filled = inst.mask.astype(np.uint8).copy()
    cv2.fillPoly(filled, [cv2.convexHull(points)], 1)
    return Instance(inst.label, filled.astype(bool), inst.x0, inst.y0, inst.score, inst.source,
                    {**inst.attributes, "hull": True})


def refine_boundaries(instances: Sequence[Instance], image_rgb: np.ndarray, meters_per_pixel: float, *,
                      bound: bool = False, extras: np.ndarray | None = None) -> list[Instance]:
    """Obstacle instances snapped to the image's edges (piles filled to their hull); others unchanged.
    Masks are at full image resolution, as ``image_rgb``. ``bound``: a big frozen cut that cannot be reduced is
    bounded instead (:func:`frozen_cut_bounds`: only ever more obstacle pixels than the cut); ``extras`` (a
    full-size bool array) then gets True where a result may hold more than the cut would have."""
    obstacles = [k for k, inst in enumerate(instances) if is_obstacle(inst.label)]
    if not obstacles:
        return list(instances)
    shape = image_rgb.shape[:2]
    envelope = np.zeros(shape, bool)
    for k in obstacles:
        x0, y0, x1, y1 = instances[k].bbox
        envelope[y0:y1, x0:x1] |= instances[k].mask
    lab = cv2.cvtColor(image_rgb.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)
    removable = surface_like(lab, envelope, meters_per_pixel)
    image_bgr = np.ascontiguousarray(image_rgb[..., ::-1])
    band_px = max(int(round(BAND_M / meters_per_pixel)), 1)
    context_px = int(round(CONTEXT_M / meters_per_pixel))
    gap_px = max(3 * band_px + 2, CLUSTER_GAP_PX)
    out = list(instances)
    for k in obstacles:
        inst = instances[k]
        if inst.label in PILES:
            out[k] = pile_hull(inst)
        elif inst.label in MARGINS_M:
            out[k] = grow(inst, MARGINS_M[inst.label], meters_per_pixel, shape)
        elif inst.label not in UNSNAPPED:
            parts = clusters(inst, gap_px)
            if len(parts) == 1:
                out[k] = snap(inst, image_bgr, removable, band_px, context_px)
                continue
            # scattered parts (the leftover): colour models learnt once over the whole instance, each
            # part cut with them frozen in a crop of its own
            models = learn_models(image_bgr, inst, band_px, context_px)
            if models is not None:
                whole = inst.full_mask(shape)
                pieces = [piece for part in parts for piece in tiles(part, TILE_PX)]
                added: list = []
                out[k] = merge(inst, [snap(piece, image_bgr, removable, band_px, models=models, whole=whole,
                                           bound=bound, extras=added) for piece in pieces])
                for x0, y0, extra in added if extras is not None else ():
                    extras[y0 : y0 + extra.shape[0], x0 : x0 + extra.shape[1]] |= extra
    return out


def merge(inst: Instance, parts: Sequence[Instance]) -> Instance:
    """One instance (label, score and attributes of ``inst``) covering the parts' masks."""
    x0, y0 = min(p.x0 for p in parts), min(p.y0 for p in parts)
    x1, y1 = max(p.bbox[2] for p in parts), max(p.bbox[3] for p in parts)
    mask = np.zeros((y1 - y0, x1 - x0), bool)
    for p in parts:
        px0, py0, px1, py1 = p.bbox
        mask[py0 - y0 : py1 - y0, px0 - x0 : px1 - x0] |= p.mask
    snapped = any(p.attributes.get("snapped") for p in parts)
    return Instance(inst.label, mask, x0, y0, inst.score, inst.source,
                    {**inst.attributes, "snapped": True} if snapped else inst.attributes)
