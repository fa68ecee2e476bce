"""Object-level roof cue for the render path (issue 13, imagery from other renderers).

The pixel classifier sees a few metres around a pixel. Inside a 50 m flat grey roof on grey concrete
nothing local says "roof", so such roofs are read as ground and left free. An elevated flat object is
told by its outline and its shadow instead, both of which survive a change of palette and texture:

* **flat, bounded region**: edges of the lightly smoothed CIELAB image (windows in metres) cut the
  image into regions; a roof is one large region without inner edges (holes - vents, skylights - filled);
* **rectilinear**: it fills most of its minimum-area rectangle, is not a thin strip (roads) and is
  neither tiny (pads, vehicles) nor most of the image (the ground);
* **height from its cast shadow**: just outside one or two *adjacent* sides of that rectangle the
  image is much darker than the roof itself (a cast shadow), while the opposite side is not (the lit
  side: a dark frame all round is a lit patch in a dark area, not an elevated object);
* **not vegetation or water** by colour (a lawn or a pond is flat and may be rectangular).

A region that passes is returned as its rectangle (the roof prior); the caller marks it as a building
unless the pixel path already holds it. The rule only adds occupied cells: it never frees one.
Thresholds were set on the development renders of :mod:`tools.perception.style_shift` (seeds
7000-7015) and the built-in scenes, never on the independent renderer.
"""

from __future__ import annotations

import cv2
import numpy as np

from app.perception.instances import zero_padded
from app.perception.kernels import disc, radius_px

#: the cue works at this ground resolution (or the image's own when coarser) [m/px]
ROOF_MPP = 0.4
#: smoothing before the edges [m]
SMOOTH_M = 0.5
#: an edge: CIELAB gradient above this (units of L* per working pixel, after smoothing)
EDGE_GRAD = 3.0
#: regions are cut apart at necks narrower than twice this [m]
NECK_M = 2.5
#: a roof's area [m^2]: at least (pads, vehicles, sheds are smaller) and at most this share of the image
MIN_AREA_M2 = 60.0
MAX_IMAGE_SHARE = 0.25
#: rectilinear: the region fills at least this share of its minimum-area rectangle
MIN_FILL = 0.8
#: short side at least [m]; long / short side at most (a road is a long strip)
MIN_SIDE_M = 5.0
MAX_ASPECT = 5.0
#: the bands beside each side where a cast shadow is looked for [m] (from, to) outside the rectangle
BAND_M = (0.5, 2.5)
#: a shadow side: the band's median L* below this share of the roof's; the lit side above LIT_RATIO
SHADOW_RATIO = 0.7
LIT_RATIO = 0.85
#: vegetation / water by colour: ExG (2g - r - b on chromaticity) above, or blue dominance above
MAX_EXG = 0.06
MAX_BLUE = 0.06
#: the pixel path already holds the region when this share of it is occupied
HELD_SHARE = 0.5


def _working(image_rgb: np.ndarray, meters_per_pixel: float) -> tuple[np.ndarray, float]:
    if meters_per_pixel >= ROOF_MPP:
        return image_rgb, meters_per_pixel
    f = meters_per_pixel / ROOF_MPP
    rows, cols = image_rgb.shape[:2]
    size = (max(int(round(cols * f)), 1), max(int(round(rows * f)), 1))
    return cv2.resize(image_rgb, size, interpolation=cv2.INTER_AREA), meters_per_pixel * cols / size[0]


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    padded = zero_padded(mask, 1)
    flood = padded.copy()
    cv2.floodFill(flood, None, (0, 0), 1)
    return (padded | (1 - flood))[1:-1, 1:-1].astype(bool)


def _band(rect, side: int, d0: float, d1: float) -> np.ndarray:
    """Polygon (4, 2) of the band from d0 to d1 px outside side ``side`` (0..3) of a rotated rect."""
    pts = cv2.boxPoints(rect).astype(np.float64)
    a, b = pts[side], pts[(side + 1) % 4]
    centre = pts.mean(axis=0)
    mid = (a + b) / 2
    normal = mid - centre
    normal /= np.linalg.norm(normal) + 1e-9
    return np.array([a + d0 * normal, b + d0 * normal, b + d1 * normal, a + d1 * normal])


def roof_rectangles(image_rgb: np.ndarray, meters_per_pixel: float, held: np.ndarray | None = None) -> list[np.ndarray]:
    """Full-resolution boolean masks of the elevated flat rectilinear regions (see the module docstring);
    ``held`` (rows, cols bool): cells the pixel path already marks occupied."""
    rows, cols = image_rgb.shape[:2]
    work, wmpp = _working(image_rgb, meters_per_pixel)
    scale = cols / work.shape[1]
    rgb = work.astype(np.float32) / 255.0
    sigma = max(SMOOTH_M / wmpp, 0.7)
    lab = cv2.GaussianBlur(cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB), (0, 0), sigma)
    grad = np.zeros(lab.shape[:2], np.float32)
    for k in range(3):
        gx = cv2.Sobel(lab[..., k], cv2.CV_32F, 1, 0, ksize=3) / 8
        gy = cv2.Sobel(lab[..., k], cv2.CV_32F, 0, 1, ksize=3) / 8
        grad += gx * gx + gy * gy
    edges = np.sqrt(grad) > EDGE_GRAD
    # opened: a region joined to another through a gap in a faint outline, or with a road running off
    # it, comes apart at the neck (components of the eroded interior, each dilated back)
    neck = radius_px(NECK_M, wmpp)
    neck_disc = disc(neck)
    free = (~edges).astype(np.uint8)
    interior = cv2.erode(free, neck_disc)
    count, comp, stats, _ = cv2.connectedComponentsWithStats(interior, connectivity=4)
    L = lab[..., 0]
    total = rgb.sum(axis=2) + 1e-3
    chroma = rgb / total[..., None]
    exg = 2 * chroma[..., 1] - chroma[..., 0] - chroma[..., 2]
    blue = chroma[..., 2] - np.maximum(chroma[..., 0], chroma[..., 1])
    px_m2 = wmpp**2
    max_px = MAX_IMAGE_SHARE * comp.size
    held_w = None
    if held is not None:
        held_w = cv2.resize(held.astype(np.uint8), (work.shape[1], work.shape[0]), interpolation=cv2.INTER_NEAREST) > 0
    out = []
    for c in range(1, count):
        x, y, w, h, area = stats[c]
        if area * px_m2 < MIN_AREA_M2 or area > max_px:
            continue
        x0, y0 = max(x - neck, 0), max(y - neck, 0)
        x1, y1 = min(x + w + neck, comp.shape[1]), min(y + h + neck, comp.shape[0])
        local = cv2.dilate((comp[y0:y1, x0:x1] == c).astype(np.uint8), neck_disc) & free[y0:y1, x0:x1]
        local = _fill_holes(local)
        x, y, h, w = x0, y0, y1 - y0, x1 - x0
        ys, xs = np.nonzero(local)
        rect = cv2.minAreaRect(np.stack([xs + x, ys + y], axis=1).astype(np.float32))
        (rw, rh) = rect[1]
        short, long = min(rw, rh), max(rw, rh)
        if short * wmpp < MIN_SIDE_M or long > MAX_ASPECT * short:
            continue
        if local.sum() < MIN_FILL * rw * rh:
            continue
        region = np.zeros(comp.shape, bool)
        region[y : y + h, x : x + w] = local
        if np.median(exg[region]) > MAX_EXG or np.median(blue[region]) > MAX_BLUE:
            continue
        if held_w is not None and held_w[region].mean() >= HELD_SHARE:
            continue
        roof_L = float(np.median(L[region])) + 1e-3
        ratios = []
        for side in range(4):
            poly = _band(rect, side, BAND_M[0] / wmpp, BAND_M[1] / wmpp)
            band = np.zeros(comp.shape, np.uint8)
            cv2.fillPoly(band, [np.round(poly).astype(np.int32)], 1)
            band = band.astype(bool) & ~region
            ratios.append(float(np.median(L[band])) / roof_L if band.sum() >= 4 else np.nan)
        r = np.array(ratios)
        if np.isnan(r).any():
            continue  # at the image's border: no side to judge
        dark = r < SHADOW_RATIO
        lit = r > LIT_RATIO
        # one dark side or two adjacent ones, the opposite side(s) lit
        if not dark.any():
            continue
        if dark.sum() > 2:
            continue
        sides = np.flatnonzero(dark)
        if len(sides) == 2 and (sides[1] - sides[0]) % 2 == 0:
            continue  # two opposite dark sides: a strip between shadows, not a lit roof
        if not all(lit[(s + 2) % 4] for s in sides):
            continue
        box = cv2.boxPoints(((rect[0][0] * scale + (scale - 1) / 2, rect[0][1] * scale + (scale - 1) / 2),
                             ((rw + 2) * scale, (rh + 2) * scale), rect[2]))
        mask = np.zeros((rows, cols), np.uint8)
        cv2.fillPoly(mask, [np.round(box).astype(np.int32)], 1)
        out.append(mask.astype(bool))
    return out
