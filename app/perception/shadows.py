"""Cast-shadow detection for top-down scenes: smooth pixels darker than the local floor with the floor's
chromaticity (a shadow dims the floor, it does not change its colour or add texture)."""

from __future__ import annotations

import cv2
import numpy as np

from app.perception.instances import Instance

#: the local floor is the median over this window [m]; wider than a wall or pillar shadow band
FLOOR_WINDOW_M = 2.0
#: the floor is estimated at about this resolution [m/px] (median filtering at full size is slow)
FLOOR_RESOLUTION_M = 0.04
#: a shadow keeps this range of the floor's lightness
SHADOW_RATIO = (0.45, 0.9)
#: ... its chromaticity within this CIELAB distance of the dimmed floor's
SHADOW_CHROMA = 5.0
#: ... and is smooth: lightness standard deviation below this over TEXTURE_M [m]
SHADOW_TEXTURE = 3.0
TEXTURE_M = 0.06
#: a shadow region is closed over this radius [m] (sensor noise leaves pinholes)
SHADOW_CLOSE_M = 0.04
#: ... and grown by this margin [m]: its penumbra is textured by the edge and fails the smoothness test
SHADOW_MARGIN_M = 0.12
#: a penumbra pixel is below this share of the floor's lightness, within this chromaticity distance
PENUMBRA_RATIO = 0.95
PENUMBRA_CHROMA = 8.0
#: bare floor this close to a shadow [m] is no leftover obstacle either
SHADOW_REACH_M = 0.3
#: bare floor is within this share of the local floor's lightness
FLOOR_RATIO = 0.1
#: width of an irregular object's outer ring whose bare-floor pixels are trimmed [m]
HALO_M = 0.15


def shadow_side(shadow: np.ndarray, core: np.ndarray, floor: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """The ``shadow`` (with penumbra) and the bare ``floor`` within :data:`SHADOW_REACH_M` of the shadow
    ``core`` (where smoothed obstacle probabilities spill past a shadow's edge)."""
    radius = int(round(SHADOW_REACH_M / meters_per_pixel))
    if not radius:
        return shadow
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
    return shadow | (floor & (cv2.dilate(core.astype(np.uint8), kernel) > 0))


def _median(channel: np.ndarray, ksize: int) -> np.ndarray:
    """Median filter of a float channel in [0, 255] (uint8 supports any odd kernel)."""
    return cv2.medianBlur(np.clip(channel, 0, 255).astype(np.uint8), ksize).astype(np.float32)


def shadow_mask(lab: np.ndarray, meters_per_pixel: float, *, margin_m: float = SHADOW_MARGIN_M) -> np.ndarray:
    """Boolean (rows, cols) cast-shadow mask of a CIELAB float image (L in [0, 100]), grown by ``margin_m`` [m]."""
    return background_masks(lab, meters_per_pixel, margin_m=margin_m)[0]


def background_masks(lab: np.ndarray, meters_per_pixel: float, *,
                     margin_m: float = SHADOW_MARGIN_M) -> tuple[np.ndarray, np.ndarray]:
    """(cast shadow grown by ``margin_m`` [m], bare floor) boolean masks of a CIELAB float image: bare floor
    is smooth and of the local floor's lightness and colour."""
    rows, cols = lab.shape[:2]
    factor = max(1, int(round(FLOOR_RESOLUTION_M / meters_per_pixel)))
    small = cv2.resize(lab, (max(cols // factor, 1), max(rows // factor, 1)), interpolation=cv2.INTER_AREA)
    ksize = min(int(round(FLOOR_WINDOW_M / (meters_per_pixel * factor))) | 1, 255)
    if ksize < 3:
        return np.zeros((rows, cols), bool), np.zeros((rows, cols), bool)
    floor = np.stack([_median(small[..., 0] * 2.55, ksize) / 2.55,
                      _median(small[..., 1] + 128, ksize) - 128,
                      _median(small[..., 2] + 128, ksize) - 128], axis=-1)
    floor = cv2.resize(floor, (cols, rows), interpolation=cv2.INTER_LINEAR)
    lightness = lab[..., 0]
    sigma = max(1.0, TEXTURE_M / meters_per_pixel)
    mean = cv2.GaussianBlur(lightness, (0, 0), sigma)
    spread = np.sqrt(np.maximum(cv2.GaussianBlur(lightness * lightness, (0, 0), sigma) - mean * mean, 0))
    ratio = lightness / (floor[..., 0] + 1e-3)
    chroma = np.hypot(lab[..., 1] - floor[..., 1] * ratio, lab[..., 2] - floor[..., 2] * ratio)
    mask = ((ratio > SHADOW_RATIO[0]) & (ratio < SHADOW_RATIO[1]) & (chroma < SHADOW_CHROMA)
            & (spread < SHADOW_TEXTURE)).astype(np.uint8)
    radius = int(round(SHADOW_CLOSE_M / meters_per_pixel))
    if radius:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    radius = int(round(margin_m / meters_per_pixel))
    if radius:
        # the margin only takes penumbra pixels: dimmer than the floor, of its colour (texture aside),
        # so a lit obstacle edge beside its shadow stays
        penumbra = (ratio < PENUMBRA_RATIO) & (chroma < PENUMBRA_CHROMA)
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
        mask = np.where(penumbra, cv2.dilate(mask, kernel), mask)
    floor_like = (np.abs(ratio - 1) < FLOOR_RATIO) & (chroma < SHADOW_CHROMA) & (spread < SHADOW_TEXTURE)
    return mask > 0, floor_like


def trim_halo(inst: Instance, floor: np.ndarray, meters_per_pixel: float, *, halo_m: float = HALO_M,
              round_down: bool = False) -> Instance:
    """``inst`` without the bare-``floor`` pixels of its outer ``halo_m`` [m] ring (where smoothed
    probabilities spill past an irregular object's edge); unchanged when that would leave it empty."""
    x0, y0, x1, y1 = inst.bbox
    # ``round_down``: a coarse image keeps its one-pixel rims
    radius = int(halo_m / meters_per_pixel) if round_down else int(round(halo_m / meters_per_pixel))
    if not radius:
        return inst
    mask = np.pad(inst.mask.astype(np.uint8), 1)
    ring = (mask > 0) & (cv2.erode(mask, _disk(radius)) == 0)
    part = ((mask > 0) & ~(np.pad(floor[y0:y1, x0:x1], 1) & ring)).astype(np.uint8)
    part = cv2.morphologyEx(part, cv2.MORPH_OPEN, _disk(max(int(round(SHADOW_CLOSE_M / meters_per_pixel)), 1)))
    part = part[1:-1, 1:-1] > 0
    if not part.any():
        return inst
    ys, xs = np.nonzero(part)
    crop = part[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1]
    return Instance(inst.label, crop, x0 + int(xs.min()), y0 + int(ys.min()), inst.score, inst.source,
                    {**inst.attributes, "halo_trimmed": True})


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
