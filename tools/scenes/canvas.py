"""The float RGB canvas painters draw on: polygon masks over small crops, blending, shadows."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from tools.scenes.style import Style


@dataclass
class Crop:
    """A window of the canvas: rows r0:r1, cols c0:c1, and the polygon's mask inside it."""

    r0: int
    r1: int
    c0: int
    c1: int
    mask: np.ndarray  # float32 (r1-r0, c1-c0) in [0, 1]

    @property
    def shape(self) -> tuple[int, int]:
        return self.mask.shape  # type: ignore[return-value]


@dataclass
class Canvas:
    image: np.ndarray  # float32 (rows, cols, 3), linear-ish RGB in [0, 1]
    mpp: float
    style: Style
    rng: np.random.Generator

    @property
    def shape(self) -> tuple[int, int]:
        return self.image.shape[:2]  # type: ignore[return-value]

    @property
    def sun(self) -> tuple[float, float]:
        """Unit vector towards the light in the image frame (x = cols, y = rows)."""
        a = math.radians(self.style.sun_azimuth_deg)
        return math.cos(a), math.sin(a)

    def px(self, metres: float) -> float:
        return metres / self.mpp

    def crop(self, polys: list[np.ndarray], pad_px: float = 2.0) -> Crop | None:
        """Mask of the union of ``polys`` (pixel vertices) over their bounding window, anti-aliased."""
        pts = np.concatenate(polys)
        rows, cols = self.shape
        c0 = max(int(math.floor(pts[:, 0].min() - pad_px)), 0)
        r0 = max(int(math.floor(pts[:, 1].min() - pad_px)), 0)
        c1 = min(int(math.ceil(pts[:, 0].max() + pad_px)) + 1, cols)
        r1 = min(int(math.ceil(pts[:, 1].max() + pad_px)) + 1, rows)
        if c1 <= c0 or r1 <= r0:
            return None
        mask = np.zeros((r1 - r0, c1 - c0), np.uint8)
        shifted = [np.round((p - [c0, r0]) * 8).astype(np.int32) for p in polys]
        cv2.fillPoly(mask, shifted, 255, lineType=cv2.LINE_AA, shift=3)
        return Crop(r0, r1, c0, c1, mask.astype(np.float32) / 255.0)

    def blend(self, crop: Crop, colour: np.ndarray, alpha: np.ndarray | float = 1.0) -> None:
        """Paint ``colour`` ((h, w, 3) or RGB triple) through the crop's mask times ``alpha``."""
        region = self.image[crop.r0 : crop.r1, crop.c0 : crop.c1]
        weight = (crop.mask * alpha)[..., None]
        colour = np.broadcast_to(np.asarray(colour, np.float32), region.shape)
        region[...] = region * (1 - weight) + colour * weight

    def shade(self, crop: Crop, gain: np.ndarray | float) -> None:
        """Multiply the canvas by ``gain`` inside the crop's mask (shadows, highlights)."""
        region = self.image[crop.r0 : crop.r1, crop.c0 : crop.c1]
        weight = crop.mask[..., None]
        factor = np.asarray(gain, np.float32)
        if factor.ndim == 2:
            factor = factor[..., None]
        region[...] = region * (1 - weight + weight * factor)

    def cast_shadow(self, polys: list[np.ndarray], height_m: float, softness_px: float = 1.5) -> None:
        """Darken the ground where an object of ``height_m`` [m] shades it (swept footprint)."""
        if height_m <= 0 or self.style.shadow_strength <= 0:
            return
        length = self.px(height_m) / math.tan(math.radians(max(self.style.sun_elevation_deg, 5.0)))
        sx, sy = self.sun
        offset = np.array([-sx * length, -sy * length])
        steps = max(int(length / 2) + 1, 2)
        swept = [p + offset * k / steps for p in polys for k in range(1, steps + 1)]
        crop = self.crop(swept + polys, pad_px=softness_px * 3 + 2)
        if crop is None:
            return
        mask = crop.mask
        if softness_px > 0:
            mask = cv2.GaussianBlur(mask, (0, 0), softness_px)
        crop.mask = mask
        self.shade(crop, 1.0 - self.style.shadow_strength)


def to_px(poly: list[tuple[float, float]], mpp: float) -> np.ndarray:
    """Metres -> pixel vertices (corner convention: x / mpp)."""
    return np.asarray(poly, np.float64) / mpp


def local_axes(poly_px: np.ndarray) -> tuple[tuple[float, float], float, float, float]:
    """(centre, length, width, angle_deg) of the polygon's minimum-area rectangle, length >= width."""
    (cx, cy), (w, h), angle = cv2.minAreaRect(poly_px.astype(np.float32))
    if w < h:
        w, h, angle = h, w, angle + 90.0
    return (cx, cy), w, h, angle


def axis_coords(crop: Crop, centre: tuple[float, float], angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel (along, across) coordinates [px] in the object's rotated frame."""
    rr, cc = np.mgrid[crop.r0 : crop.r1, crop.c0 : crop.c1].astype(np.float32)
    x, y = cc + 0.5 - centre[0], rr + 0.5 - centre[1]
    a = math.radians(angle_deg)
    return x * math.cos(a) + y * math.sin(a), -x * math.sin(a) + y * math.cos(a)
