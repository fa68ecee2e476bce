"""Height from cast shadows (issue 13): an elevated object casts a shadow, and the shadow's sun side says
which neighbour is tall.

The cue reads three things meant to survive a change of camera, season, palette and renderer:

* **cast shadows** (:func:`shadow_mask`): pixels darker than :data:`SHADOW_RATIO` of their surround (the lit
  ground nearby: colour averaged over :data:`SURROUND_M`, dark pixels left out, so a wide shadow is still darker
  than it) whose chromaticity is kept while the luminance drops (a render's shadow) or shifted by the image's
  own skylight tint (bluer, less red: a photograph's shadow), and which are not more saturated than the
  surround beyond that tint. A dark green crown on sand or dark red paint changes colour and is no shadow; a
  dark region longer than :data:`MAX_SHADOW_M` (a road network, a lake) is a dark surface;
* **the sun direction** (:func:`sun_direction`), one per image: where a shadow meets the object that casts
  it, the pixel beyond the edge is another surface (a larger luminance step and colour change); its far edge
  continues the same ground, lit. For each of :data:`N_DIRECTIONS` directions the median step and the median
  colour change over the shadow edges facing it are compared with the opposite direction's; the sun is where
  both margins together peak, and the peak is the confidence;
* **casters and ground shadows** (:func:`cast_shadows`): a shadow component whose sun edge is the stronger
  step (by :data:`CAST_MARGIN`) is a cast shadow; :data:`CASTER_M` beyond its contact edge, towards the sun, is
  the caster (an elevated object); the shadow from :data:`GROUND_CLEAR_M` off the caster is open ground.

The default uses it in one place, the shadow cue of :mod:`app.perception.cues` (its ``PROBABILITY`` stage in
``PretrainedHead.fuse_route``; on with :data:`app.perception.pretrained.SHADOW_CUE`): :func:`adjust_obstacle_probability` moves the learned cue's unsure band only (P(obstacle) from
the route's uncertain bar up to its occupied bar): caster pixels up to the occupied bar (obstacle evidence) and,
on photographs, ground-shadow pixels below the uncertain bar; :func:`clear_ground_shadows` cuts cast shadows on
open ground out of a photograph's tree / vegetation / class-less objects where the learned cue's P is below its
uncertain bar (shadowed ground is not an obstacle for being dark). A pixel the learned cue puts at or above its
occupied bar is never freed, a mission-critical object never cut, and the render route's occupied-only bars
have no unsure band, so the project's own look is untouched. The counts moved are reported on the objects.

Limits, measured: the sun direction is right when the shadow mask is (on the style-shifted development renders
with their exact shadows it is within 45 degrees on every image it answers), but on those renders the detector
also takes dark paint and asphalt for shadow, so only photographs free cells with it; coarser than
:data:`MAX_MPP` a house's shadow is a pixel or two and the cue reads nothing. Bars were set on the project's own
renders, the real split's train and dev tiles and drawn test scenes, never on the independent renderer. About
0.25 s CPU at 1000 x 1000 (:data:`WORK_MPP`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

#: the cue's work ground resolution [m/px] (the image's own when coarser)
WORK_MPP = 0.25
#: coarser than this [m/px] the cue reads nothing: a house's shadow is a pixel or two wide (the Dubai tiles
#: at 1 m/px gave sun directions that differ between the parts of one tile)
MAX_MPP = 0.5
#: the surround a shadow is darker than: Gaussian sigma [m]
SURROUND_M = 6.0
#: a shadow pixel: luminance below this share of its surround's
SHADOW_RATIO = 0.62
#: the surround averages the pixels at least this share of the image's 60th luminance percentile (lit ground)
LIT_SHARE = 0.75
#: luminance smoothing before the comparison [m] (texture is not shadow)
SMOOTH_M = 0.3
#: a shadow's chromaticity differs from its surround's by at most this (per channel share, after the tint)
SURROUND_CHROMA_TOL = 0.06
#: the image's shadow tint counts only as skylight's: blue share up, red share down, green within this
MAX_GREEN_TINT = 0.05
#: a shadow is not more saturated than its surround by more than this (after the image's own shadow tint)
SAT_TOL = 0.08
#: a shadow component smaller than this is texture, not a cast shadow [m^2]
MIN_SHADOW_M2 = 0.75
#: a dark region whose bounding box's diagonal is longer than this is a dark surface, not a shadow [m]
MAX_SHADOW_M = 40.0
#: the distances beyond a shadow's edge [m] at which the lit side is probed
PROBE_M = (1.0, 2.0)
#: the soft edge of a shadow [m]: edge pixels are taken this far inside it
PENUMBRA_M = 0.3
#: a crossing along u counts only where the edge's outward normal is within acos(FACING) of u
FACING = 0.7
#: the number of sun directions tried (the circle in equal steps)
N_DIRECTIONS = 24
#: a sun direction needs this many facing edge crossings in every direction, and this confidence (the peak of
#: :func:`sun_direction`'s score: 1 when the step and the colour cue both peak there at full strength)
MIN_CROSSINGS = 40
MIN_CONFIDENCE = 0.5
#: a shadow component is a cast shadow when it has at least this many edge pixels on each side [px]
MIN_EDGE_PX = 3
#: ... and its sun edge's mean luminance step exceeds its far edge's by this (log units)
CAST_MARGIN = 0.15
#: a sun-side crossing reaches the caster when its luminance step (log) or its chromaticity change exceeds
#: the image's median far-edge crossing by this much
CONTACT_STEP = 0.2
CONTACT_CHROMA = 0.02
#: a cast shadow's pixels count as open ground from this far from its caster band [m]
GROUND_CLEAR_M = 1.0
#: the caster band's depth beyond a shadow's contact edge, towards the sun [m]
CASTER_M = 2.0


@dataclass
class Shadows:
    """The cue on the work grid: masks (rows, cols) at ``mpp`` metres per pixel."""

    mpp: float
    shadow: np.ndarray
    ground: np.ndarray
    caster: np.ndarray
    sun: tuple[float, float] | None = None  # unit vector towards the sun, image frame (x = columns, y = rows)
    confidence: float = 0.0
    score: np.ndarray = field(default_factory=lambda: np.zeros(0))  # per direction: the sun score
    agreement: float = 0.0  # share of the shadows' edges whose shadow agrees with the image's sun direction

    @property
    def sun_azimuth_deg(self) -> float | None:
        """Direction the light comes from (0 = +x, 90 = +y), as tools/scenes' styles state it."""
        return None if self.sun is None else math.degrees(math.atan2(self.sun[1], self.sun[0])) % 360.0

    def at(self, shape: tuple[int, int], name: str) -> np.ndarray:
        """One of the masks (``shadow``, ``ground``, ``caster``) at an image's resolution ``shape``."""
        mask = getattr(self, name)
        if mask.shape == tuple(shape):
            return mask
        return cv2.resize(mask.astype(np.uint8), (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST) > 0


def _working(image_rgb: np.ndarray, meters_per_pixel: float) -> tuple[np.ndarray, float]:
    img = image_rgb[..., :3]
    if meters_per_pixel >= WORK_MPP:
        return img.astype(np.float32) / 255.0, meters_per_pixel
    f = meters_per_pixel / WORK_MPP
    rows, cols = img.shape[:2]
    size = (max(int(round(cols * f)), 1), max(int(round(rows * f)), 1))
    small = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    return small.astype(np.float32) / 255.0, meters_per_pixel * cols / size[0]


def _shift(a: np.ndarray, dx: int, dy: int, fill=0) -> np.ndarray:
    """``a`` moved by (dx, dy) pixels: out[y + dy, x + dx] = a[y, x]; uncovered pixels take ``fill``."""
    out = np.full_like(a, fill)
    rows, cols = a.shape[:2]
    if abs(dx) >= cols or abs(dy) >= rows:
        return out
    ys, yd = (slice(0, rows - dy), slice(dy, rows)) if dy >= 0 else (slice(-dy, rows), slice(0, rows + dy))
    xs, xd = (slice(0, cols - dx), slice(dx, cols)) if dx >= 0 else (slice(-dx, cols), slice(0, cols + dx))
    out[yd, xd] = a[ys, xs]
    return out


def _directions(n: int = N_DIRECTIONS) -> np.ndarray:
    a = np.arange(n) * 2 * np.pi / n
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def _surround(stack: np.ndarray, sigma: float) -> np.ndarray:
    """A wide Gaussian blur of ``stack`` (rows, cols, k) with sigma ``sigma`` [px], computed on a grid a
    quarter of sigma fine and resampled back (the same blur to within a grey level, a tenth of the time)."""
    rows, cols = stack.shape[:2]
    f = min(1.0, 4.0 / max(sigma, 1e-6))
    if f >= 0.5:
        return cv2.GaussianBlur(stack, (0, 0), sigma)
    small = cv2.resize(stack, (max(int(cols * f), 1), max(int(rows * f), 1)), interpolation=cv2.INTER_AREA)
    small = cv2.GaussianBlur(small, (0, 0), sigma * small.shape[1] / cols)
    return cv2.resize(small, (cols, rows), interpolation=cv2.INTER_LINEAR)


def _channels(image: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return image[..., 0], image[..., 1], image[..., 2]


def _saturation(image: np.ndarray) -> np.ndarray:
    r, g, b = _channels(image)
    return 1.0 - np.minimum(np.minimum(r, g), b) / (np.maximum(np.maximum(r, g), b) + 1e-3)


def _largest_change(a: np.ndarray, b: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """max over the channels of |a - b - offset| (per pixel, three channels)."""
    d = [np.abs(a[..., k] - b[..., k] - offset[k]) for k in range(3)]
    return np.maximum(np.maximum(d[0], d[1]), d[2])


def shadow_mask(work: np.ndarray, mpp: float) -> tuple[np.ndarray, np.ndarray]:
    """(shadow mask, smoothed luminance) of a work image in [0, 1]. The surround is the lit ground nearby:
    luminance and colour averaged over :data:`SURROUND_M`, over pixels that are not dark themselves (so a
    wide shadow is still darker than its surround)."""
    r, g, b = _channels(work)
    total = r + g + b
    lum = cv2.GaussianBlur(total / 3.0, (0, 0), max(SMOOTH_M / mpp, 0.5))
    chroma = work / (total[..., None] + 1e-3)
    lit = (lum >= LIT_SHARE * float(np.percentile(lum[::4, ::4], 60))).astype(np.float32)
    surround = _surround(np.concatenate([work * lit[..., None], lit[..., None]], axis=2), SURROUND_M / mpp)
    surround = surround[..., :3] / (surround[..., 3:] + 1e-4)
    s_total = surround[..., 0] + surround[..., 1] + surround[..., 2]
    s_chroma = surround / (s_total[..., None] + 1e-3)
    dark = lum < SHADOW_RATIO * s_total / 3.0
    if dark.sum() < 10:
        return np.zeros(lum.shape, bool), lum
    # the image's shadow tint: the typical change of chromaticity and saturation from surround to dark pixel
    # (from every fourth dark pixel: a median needs no more)
    sat_change = _saturation(work) - _saturation(surround)
    tint = np.median((chroma - s_chroma)[dark][::4], axis=0)
    if not (tint[2] >= 0.0 >= tint[0] and abs(tint[1]) <= MAX_GREEN_TINT):
        tint = np.zeros(3, np.float32)  # not skylight's tint (bluer, less red): dark paint, not shadow
    sat_tint = float(np.median(sat_change[dark][::4]))
    # kept chromaticity (a render's shadow) or the image's own tint (skylight): either is a shadow's colour
    none = np.zeros(3, np.float32)
    kept = (_largest_change(chroma, s_chroma, none) <= SURROUND_CHROMA_TOL) & (sat_change <= SAT_TOL)
    tinted = (_largest_change(chroma, s_chroma, tint) <= SURROUND_CHROMA_TOL) & (sat_change <= sat_tint + SAT_TOL)
    shadow = dark & (kept | tinted)
    shadow = cv2.morphologyEx(shadow.astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
    _count, comp, stats, _ = cv2.connectedComponentsWithStats(shadow, connectivity=8)
    # a dark region wider than a shadow can be (a road network, a lake, an asphalt yard) is a dark surface
    extent = np.hypot(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]) * mpp
    keep = (stats[:, cv2.CC_STAT_AREA] * mpp**2 >= MIN_SHADOW_M2) & (extent <= MAX_SHADOW_M)
    keep[0] = False
    return keep[comp], lum


@dataclass
class _Edges:
    """The shadow pixels near a shadow's edge (coordinates), the edge's outward normal there, and the
    smoothed luminance of the work image."""

    ys: np.ndarray
    xs: np.ndarray
    normal: np.ndarray  # (n, 2) outward unit normal (x, y) of the shadow's edge at each edge pixel
    shadow: np.ndarray
    lum: np.ndarray
    chroma: np.ndarray
    mpp: float

    def crossings(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(whether the edge faces ``u`` and a lit pixel lies a probe step along it, the largest luminance step
        log(lit / shadowed) over the lit probes of :data:`PROBE_M`, the largest chromaticity change there
        (channel share)) per edge pixel. The largest, because the nearest probe may fall on the blurred rim
        between a shadow and its caster."""
        n = len(self.ys)
        cross = np.zeros(n, bool)
        step = np.full(n, -np.inf, np.float32)
        change = np.zeros(n, np.float32)
        rows, cols = self.shadow.shape
        todo = np.flatnonzero(self.normal[:, 0] * u[0] + self.normal[:, 1] * u[1] >= FACING)
        py0, px0 = self.ys[todo], self.xs[todo]
        for d_m in PROBE_M:
            d = max(d_m / self.mpp, 1.0)
            qy, qx = py0 + int(round(u[1] * d)), px0 + int(round(u[0] * d))
            inside = (qy >= 0) & (qy < rows) & (qx >= 0) & (qx < cols)
            idx, py, px, qy, qx = todo[inside], py0[inside], px0[inside], qy[inside], qx[inside]
            lit = ~self.shadow[qy, qx]
            idx, py, px, qy, qx = idx[lit], py[lit], px[lit], qy[lit], qx[lit]
            s = np.log((self.lum[qy, qx] + 1e-3) / (self.lum[py, px] + 1e-3))
            diff = np.abs(self.chroma[qy, qx] - self.chroma[py, px])
            step[idx] = np.maximum(step[idx], s)
            change[idx] = np.maximum(change[idx], np.maximum(np.maximum(diff[:, 0], diff[:, 1]), diff[:, 2]))
            cross[idx] = True
        step[~cross] = 0.0
        return cross, step, change


def _edges(shadow: np.ndarray, lum: np.ndarray, chroma: np.ndarray, mpp: float) -> _Edges:
    reach = int(np.ceil(max(max(PROBE_M) / mpp, 1.0)))
    near_lit = cv2.dilate((~shadow).astype(np.uint8), np.ones((2 * reach + 1,) * 2, np.uint8)) > 0
    # the edge pixels are taken inside the penumbra's width, so the shadowed side is the full shadow
    inner = int(round(PENUMBRA_M / mpp))
    core = cv2.erode(shadow.astype(np.uint8), np.ones((2 * inner + 1,) * 2, np.uint8)) > 0 if inner else shadow
    ys, xs = np.nonzero(core & near_lit)
    soft = cv2.GaussianBlur(shadow.astype(np.float32), (0, 0), max(max(PROBE_M) / mpp, 1.0))
    gx = cv2.Sobel(soft, cv2.CV_32F, 1, 0, ksize=3)[ys, xs]
    gy = cv2.Sobel(soft, cv2.CV_32F, 0, 1, ksize=3)[ys, xs]
    norm = np.hypot(gx, gy) + 1e-9
    return _Edges(ys, xs, np.stack([-gx / norm, -gy / norm], axis=1), shadow, lum, chroma, mpp)


def sun_direction(edges: _Edges) -> tuple[tuple[float, float] | None, float, np.ndarray]:
    """(unit vector towards the sun or None, confidence in [0, 1], per-direction score) from the shadows'
    edges. The edge a shadow shares with its caster is another surface; its far edge is the same ground lit.
    So, per direction, the median luminance step and the median chromaticity change across the edges facing
    it are larger on the sun side than on the opposite side. Each margin (a direction's median less the
    opposite direction's) is scaled by its largest magnitude and the two are averaged: the sun is where that
    score peaks, and the peak is the confidence (1: both cues peak there at full strength)."""
    dirs = _directions()
    step = np.full(len(dirs), np.nan)
    change = np.full(len(dirs), np.nan)
    counts = np.zeros(len(dirs))
    for k, u in enumerate(dirs):
        cross, s, c = edges.crossings(u)
        counts[k] = cross.sum()
        if counts[k]:
            step[k], change[k] = float(np.median(s[cross])), float(np.median(c[cross]))
    if np.isnan(step).any() or counts.min() < MIN_CROSSINGS:
        return None, 0.0, np.zeros(len(dirs))
    half = len(dirs) // 2
    score = np.zeros(len(dirs))
    for cue in (step, change):
        margin = cue - np.roll(cue, half)
        margin = (np.roll(margin, 1) + 2 * margin + np.roll(margin, -1)) / 4  # smoothed over neighbours
        score += margin / (2 * max(float(np.abs(margin).max()), 1e-6))
    k = int(np.argmax(score))
    confidence = float(score[k])
    if confidence < MIN_CONFIDENCE:
        return None, confidence, score
    # refine between the neighbouring directions (parabola through the three scores)
    a, b, c = score[k - 1], score[k], score[(k + 1) % len(dirs)]
    den = a - 2 * b + c
    frac = 0.5 * (a - c) / den if abs(den) > 1e-9 else 0.0
    angle = (k + float(np.clip(frac, -0.5, 0.5))) * 2 * math.pi / len(dirs)
    return (math.cos(angle), math.sin(angle)), confidence, score


def cast_shadows(image_rgb: np.ndarray, meters_per_pixel: float) -> Shadows:
    """The cue of an RGB image at ``meters_per_pixel``: shadows, the sun direction, ground shadows and casters
    (on the work grid; :meth:`Shadows.at` resamples)."""
    work, mpp = _working(image_rgb, meters_per_pixel)
    if mpp > MAX_MPP:  # a house's shadow is a pixel or two: no edge to read
        empty = np.zeros(work.shape[:2], bool)
        return Shadows(mpp, empty, empty.copy(), empty.copy())
    shadow, lum = shadow_mask(work, mpp)
    empty = np.zeros(shadow.shape, bool)
    if not shadow.any():
        return Shadows(mpp, shadow, empty, empty.copy())
    chroma = work / (work[..., 0] + work[..., 1] + work[..., 2] + 1e-3)[..., None]
    edges = _edges(shadow, lum, chroma, mpp)
    sun, confidence, step = sun_direction(edges)
    if sun is None:
        return Shadows(mpp, shadow, empty, empty.copy(), None, confidence, step)
    u = np.array(sun)
    sun_cross, sun_step, sun_change = edges.crossings(u)
    far_cross, far_step, far_change = edges.crossings(-u)
    count, comp = cv2.connectedComponents(shadow.astype(np.uint8), connectivity=8)
    lab = comp[edges.ys, edges.xs]
    n_sun = np.bincount(lab[sun_cross], minlength=count)
    n_far = np.bincount(lab[far_cross], minlength=count)
    mean_sun = np.bincount(lab[sun_cross], weights=sun_step[sun_cross], minlength=count) / np.maximum(n_sun, 1)
    mean_far = np.bincount(lab[far_cross], weights=far_step[far_cross], minlength=count) / np.maximum(n_far, 1)
    # a cast shadow: it has both a sun edge and a far edge, and its sun edge is the stronger step
    cast = (n_sun >= MIN_EDGE_PX) & (n_far >= MIN_EDGE_PX) & (mean_sun >= mean_far + CAST_MARGIN)
    cast[0] = False
    both = (n_sun >= MIN_EDGE_PX) & (n_far >= MIN_EDGE_PX)
    both[0] = False
    sized = n_sun + n_far
    agreement = float(sized[cast].sum() / sized[both].sum()) if both.any() else 0.0
    ground = cast[comp]
    # the caster's edge: a sun-side crossing onto another surface than the far side's lit ground (a larger
    # step or another colour than the image's typical far edge), not the shadow's side running along grass
    far_s, far_c = float(np.median(far_step[far_cross])), float(np.median(far_change[far_cross]))
    other = (sun_step >= far_s + CONTACT_STEP) | (sun_change >= far_c + CONTACT_CHROMA)
    contact = sun_cross & cast[lab] & other
    caster = np.zeros(shadow.shape, bool)
    rows, cols = shadow.shape
    steps = max(int(round(CASTER_M / mpp)), 1)
    cy, cx = edges.ys[contact], edges.xs[contact]
    for d in range(1, steps + 1):
        qy, qx = cy + int(round(u[1] * d)), cx + int(round(u[0] * d))
        ok = (qy >= 0) & (qy < rows) & (qx >= 0) & (qx < cols)
        caster[qy[ok], qx[ok]] = True
    caster &= ~shadow
    # open ground: the cast shadow away from its caster (next to it lie overhangs, a crown's own dark gaps)
    if caster.any():
        clear = cv2.distanceTransform((~caster).astype(np.uint8), cv2.DIST_L2, 3) * mpp >= GROUND_CLEAR_M
        ground &= clear
    return Shadows(mpp, shadow, ground, caster, sun, confidence, step, agreement)


def adjust_obstacle_probability(p_obstacle: np.ndarray, shadows: Shadows, occupied_at: float,
                                uncertain_at: float | None, *, lower: bool = True) -> tuple[np.ndarray, dict]:
    """(the learned cue's P(obstacle) with the shadow cue applied in its unsure band, the pixels moved).

    Only pixels with ``uncertain_at <= P < occupied_at`` move: a caster pixel to ``occupied_at`` (occupied),
    and with ``lower`` a ground-shadow pixel just below ``uncertain_at`` (free). Without an uncertain band
    (``uncertain_at`` None: the render route's occupied-only bars) nothing moves."""
    moved = {"raised": 0, "lowered": 0}
    if uncertain_at is None or shadows.sun is None:
        return p_obstacle, moved
    shape = p_obstacle.shape
    unsure = (p_obstacle >= uncertain_at) & (p_obstacle < occupied_at)
    if not unsure.any():
        return p_obstacle, moved
    raise_ = unsure & shadows.at(shape, "caster")
    down = unsure & shadows.at(shape, "ground") & ~raise_ if lower else np.zeros(shape, bool)
    out = p_obstacle.copy()
    out[raise_] = occupied_at
    out[down] = np.nextafter(np.float32(uncertain_at), np.float32(0.0))
    moved["raised"], moved["lowered"] = int(raise_.sum()), int(down.sum())
    return out, moved


#: route objects whose ground-shadow pixels may be cut (:func:`clear_ground_shadows`): the classes a dark patch
#: is mistaken for by a land-cover model (a crown spilling into its own shadow, a class-less dark obstacle);
#: never a mission-critical class (a person or a vehicle in the shade stays what it was)
CLEARABLE = frozenset({"tree", "vegetation", "obstacle"})
#: a cleared piece smaller than this is left as it was [m^2]
MIN_CLEAR_M2 = 1.0


def clear_ground_shadows(semantic_map, shadows: Shadows, p_obstacle: np.ndarray, uncertain_at: float, *,
                         shape: tuple[int, int], meters_per_pixel: float):
    """(the map with cast shadows lying on open ground cut out of its :data:`CLEARABLE` objects, pixels cut).

    A pixel is cut only where the shadow cue calls it ground (a cast shadow, at least :data:`GROUND_CLEAR_M`
    from its caster) *and* the learned cue's P(obstacle) is below its uncertain bar: the learned cue does not
    take it for an obstacle either, and only the route's object made it occupied for being dark. Connected
    pieces under :data:`MIN_CLEAR_M2` stay; an object cut to nothing is dropped; targeted finds, no-fly and
    uncertain objects and mission-critical classes are never touched. The cut objects are marked
    ``attributes["shadow_cleared"]``."""
    from app.domain.masks import encode_rle, object_mask
    from app.domain.ontology import normalise_label

    if shadows.sun is None or not shadows.ground.any():
        return semantic_map, 0
    clear = shadows.at(shape, "ground") & (p_obstacle < uncertain_at)
    if not clear.any():
        return semantic_map, 0
    _count, comp, stats, _ = cv2.connectedComponentsWithStats(clear.astype(np.uint8), connectivity=8)
    keep = stats[:, cv2.CC_STAT_AREA] * meters_per_pixel**2 >= MIN_CLEAR_M2
    keep[0] = False
    clear = keep[comp]
    objects, cut_px = [], 0
    for obj in semantic_map.objects:
        if (obj.attributes.get("targeted") is True or obj.planning is not None
                or normalise_label(obj.label) not in CLEARABLE):
            objects.append(obj)
            continue
        mask = object_mask(obj, shape)
        cut = mask & clear
        if not cut.any():
            objects.append(obj)
            continue
        cut_px += int(cut.sum())
        mask &= ~cut
        if mask.any():
            objects.append(obj.model_copy(update={"mask_rle": encode_rle(mask), "polygon": None,
                                                  "attributes": {**obj.attributes, "shadow_cleared": True}}))
    return semantic_map.model_copy(update={"objects": objects}), cut_px
