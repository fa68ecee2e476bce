"""The drawing surface: per-pixel material, height, tint and paint layers, and the truth objects drawn on it.

Everything a layout draws is given in metres (x east, y south, origin at the image's top-left corner); the
canvas turns metres into pixels so that pixel (c, r)'s centre is at ((c + 0.5) * mpp, (r + 0.5) * mpp). A
drawing writes the material index of every pixel it covers, the surface height above ground (roof shapes,
tree crowns, car bodies), and optionally an additive colour tint; shading and cast shadows are computed later
from the height field (render.py), so that a shadow's length follows the object's height by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from app.domain.ontology import CLASS_PLANNING, Planning

SHIFT = 4  # cv2 fixed-point bits: sub-pixel polygon vertices
_ONE = 1 << SHIFT

#: materials: name -> (base sRGB colour, texture weights per noise scale (0.15, 0.6, 2.5, 10, 40 m), chroma)
MATERIALS: dict[str, tuple[tuple[float, float, float], tuple[float, ...], float]] = {
    "asphalt": ((0.30, 0.30, 0.31), (0.05, 0.03, 0.03, 0.04, 0.03), 0.0),
    "asphalt_old": ((0.44, 0.43, 0.41), (0.06, 0.05, 0.05, 0.05, 0.03), 0.01),
    "concrete": ((0.64, 0.63, 0.60), (0.04, 0.03, 0.04, 0.04, 0.02), 0.0),
    "paving": ((0.60, 0.55, 0.50), (0.07, 0.04, 0.03, 0.03, 0.02), 0.01),
    "gravel": ((0.56, 0.53, 0.48), (0.12, 0.06, 0.05, 0.04, 0.03), 0.01),
    "soil": ((0.46, 0.37, 0.28), (0.08, 0.07, 0.08, 0.08, 0.05), 0.02),
    "soil_dry": ((0.66, 0.57, 0.45), (0.06, 0.05, 0.07, 0.07, 0.05), 0.02),
    "ploughed": ((0.40, 0.31, 0.23), (0.10, 0.08, 0.05, 0.06, 0.04), 0.02),
    "grass": ((0.31, 0.43, 0.20), (0.12, 0.09, 0.07, 0.06, 0.05), 0.045),
    "grass_dry": ((0.55, 0.54, 0.34), (0.07, 0.07, 0.09, 0.08, 0.06), 0.05),
    "lawn": ((0.30, 0.47, 0.20), (0.10, 0.05, 0.035, 0.025, 0.02), 0.025),
    "crop": ((0.38, 0.50, 0.22), (0.05, 0.06, 0.06, 0.06, 0.05), 0.04),
    "crop_ripe": ((0.74, 0.64, 0.38), (0.05, 0.05, 0.05, 0.05, 0.05), 0.03),
    "forest_floor": ((0.22, 0.26, 0.15), (0.10, 0.08, 0.08, 0.06, 0.04), 0.03),
    "scrub": ((0.45, 0.44, 0.30), (0.12, 0.10, 0.08, 0.06, 0.04), 0.05),
    "sand": ((0.82, 0.75, 0.60), (0.04, 0.04, 0.05, 0.05, 0.04), 0.02),
    "sand_wet": ((0.60, 0.55, 0.45), (0.03, 0.03, 0.04, 0.05, 0.04), 0.01),
    "desert": ((0.80, 0.66, 0.49), (0.04, 0.04, 0.06, 0.07, 0.06), 0.02),
    "snow": ((0.90, 0.92, 0.95), (0.02, 0.02, 0.03, 0.03, 0.02), 0.0),
    "snow_trodden": ((0.78, 0.80, 0.83), (0.05, 0.04, 0.04, 0.03, 0.02), 0.0),
    "water": ((0.09, 0.17, 0.21), (0.02, 0.03, 0.03, 0.05, 0.05), 0.01),
    "water_shallow": ((0.17, 0.36, 0.38), (0.02, 0.03, 0.04, 0.06, 0.05), 0.02),
    "water_murky": ((0.25, 0.28, 0.20), (0.02, 0.03, 0.04, 0.05, 0.05), 0.02),
    "pool": ((0.32, 0.72, 0.82), (0.02, 0.02, 0.01, 0.0, 0.0), 0.0),
    "ice": ((0.70, 0.78, 0.84), (0.03, 0.03, 0.04, 0.04, 0.02), 0.0),
    "roof_tile": ((0.62, 0.31, 0.22), (0.06, 0.04, 0.03, 0.02, 0.0), 0.02),
    "roof_slate": ((0.30, 0.31, 0.34), (0.05, 0.03, 0.02, 0.02, 0.0), 0.0),
    "roof_metal": ((0.66, 0.68, 0.70), (0.02, 0.02, 0.02, 0.01, 0.0), 0.0),
    "roof_flat": ((0.68, 0.67, 0.64), (0.08, 0.05, 0.03, 0.02, 0.0), 0.0),
    "roof_bitumen": ((0.24, 0.24, 0.25), (0.05, 0.03, 0.02, 0.02, 0.0), 0.0),
    "roof_mud": ((0.72, 0.60, 0.46), (0.06, 0.05, 0.03, 0.02, 0.0), 0.01),
    "roof_snow": ((0.88, 0.90, 0.93), (0.02, 0.02, 0.02, 0.01, 0.0), 0.0),
    "paint": ((0.55, 0.55, 0.57), (0.01, 0.01, 0.0, 0.0, 0.0), 0.0),  # vehicles, containers, boats: tinted
    "glass": ((0.12, 0.14, 0.17), (0.01, 0.01, 0.0, 0.0, 0.0), 0.0),
    "crown": ((0.17, 0.29, 0.11), (0.14, 0.12, 0.06, 0.04, 0.03), 0.05),
    "conifer": ((0.10, 0.20, 0.11), (0.14, 0.12, 0.05, 0.04, 0.03), 0.03),
    "bare_tree": ((0.36, 0.31, 0.26), (0.18, 0.10, 0.04, 0.02, 0.0), 0.01),
    "hedge": ((0.16, 0.27, 0.11), (0.10, 0.08, 0.04, 0.02, 0.0), 0.03),
    "solar": ((0.09, 0.12, 0.24), (0.01, 0.01, 0.01, 0.01, 0.0), 0.0),
    "wood": ((0.52, 0.40, 0.28), (0.05, 0.04, 0.03, 0.02, 0.0), 0.01),
    "rubble": ((0.56, 0.52, 0.47), (0.22, 0.12, 0.06, 0.04, 0.02), 0.02),
    "ash": ((0.19, 0.18, 0.17), (0.12, 0.08, 0.06, 0.04, 0.02), 0.0),
    "mud": ((0.36, 0.31, 0.24), (0.05, 0.05, 0.06, 0.06, 0.04), 0.01),
    "cloth": ((0.50, 0.50, 0.50), (0.02, 0.0, 0.0, 0.0, 0.0), 0.0),  # people: tinted
    "court": ((0.30, 0.45, 0.55), (0.01, 0.01, 0.01, 0.0, 0.0), 0.0),
    "fire": ((1.0, 0.55, 0.12), (0.20, 0.10, 0.05, 0.0, 0.0), 0.0),  # emissive, not shaded
}
MAT = {name: i for i, name in enumerate(MATERIALS)}
NOISE_SCALES_M = (0.15, 0.6, 2.5, 10.0, 40.0)


def planning_of(label: str) -> str:
    return CLASS_PLANNING[label].value


@dataclass
class Obj:
    label: str
    polygon: np.ndarray  # (n, 2) metres
    height_m: float = 0.0
    stand: bool = False  # a forest stand: one polygon for many crowns and the gaps between them


@dataclass
class Frame:
    """A rotated local frame: layouts draw street grids in (u, v) and the frame turns them into map metres."""

    cx: float
    cy: float
    theta: float = 0.0

    def __call__(self, pts) -> np.ndarray:
        p = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        c, s = math.cos(self.theta), math.sin(self.theta)
        return p @ np.array([[c, s], [-s, c]]) + np.array([self.cx, self.cy])


def rect(cx: float, cy: float, length: float, width: float, angle: float = 0.0) -> np.ndarray:
    """Corners of a rectangle centred at (cx, cy), ``length`` along ``angle`` (radians), ``width`` across."""
    c, s = math.cos(angle), math.sin(angle)
    hl, hw = length / 2, width / 2
    return np.array([[cx - c * hl + s * hw, cy - s * hl - c * hw], [cx + c * hl + s * hw, cy + s * hl - c * hw],
                     [cx + c * hl - s * hw, cy + s * hl + c * hw], [cx - c * hl - s * hw, cy - s * hl + c * hw]])


_HARMONICS = np.array([2.0, 3.0, 5.0])


def blob(rng: np.random.Generator, cx: float, cy: float, r: float, rough: float = 0.3, n: int = 18,
         aspect: float = 1.0, angle: float = 0.0) -> np.ndarray:
    """A star-shaped irregular outline (smooth random radius); aspect stretches it along ``angle``."""
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)
    k = _HARMONICS
    amp, phase = rng.normal(size=3), rng.uniform(0, 2 * math.pi, 3)
    rad = 1.0 + (rough * amp / k) @ np.cos(k[:, None] * t[None, :] + phase[:, None])
    rad = np.clip(rad, 0.35, 1.8) * r
    x, y = rad * np.cos(t) * aspect, rad * np.sin(t)
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([cx + c * x - s * y, cy + s * x + c * y], axis=1)


def ribbon(points, width: float) -> np.ndarray:
    """A polyline widened to a polygon (left side forward, right side back), for roads, rivers and hedges."""
    p = np.asarray(points, dtype=np.float64)
    d = np.gradient(p, axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    nrm = np.stack([-d[:, 1], d[:, 0]], axis=1) * (width / 2)
    return np.concatenate([p + nrm, (p - nrm)[::-1]])


def clip_polygon(poly: np.ndarray, w: float, h: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a polygon (pixels) to the rectangle [0, w] x [0, h]."""
    out = [tuple(p) for p in poly]
    for axis, bound, keep_less in ((0, 0.0, False), (0, w, True), (1, 0.0, False), (1, h, True)):
        if not out:
            break
        src, out = out, []
        for i, cur in enumerate(src):
            prev = src[i - 1]
            cin = cur[axis] <= bound if keep_less else cur[axis] >= bound
            pin = prev[axis] <= bound if keep_less else prev[axis] >= bound
            if cin != pin:
                t = (bound - prev[axis]) / (cur[axis] - prev[axis])
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            if cin:
                out.append(cur)
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def mask_polygons(mask: np.ndarray, mpp: float, min_area_px: float = 20.0) -> list[np.ndarray]:
    """Outlines (metres) of a mask's regions; a region's holes are joined to its outline by a zero-width cut,
    so one polygon per region rasterises to the region without its holes."""
    m = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    contours, hier = cv2.findContours(m, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hier is None:
        return []
    hier = hier[0]
    out = []
    for i, cnt in enumerate(contours):
        if hier[i][3] != -1 or cv2.contourArea(cnt) < min_area_px:
            continue
        outer = cv2.approxPolyDP(cnt, 1.0, True).reshape(-1, 2).astype(np.float64)
        j = hier[i][2]
        while j != -1:
            if cv2.contourArea(contours[j]) >= min_area_px:
                hole = cv2.approxPolyDP(contours[j], 1.0, True).reshape(-1, 2).astype(np.float64)
                d = ((outer[:, None, :] - hole[None, :, :]) ** 2).sum(-1)
                a, b = np.unravel_index(int(np.argmin(d)), d.shape)
                outer = np.concatenate([outer[:a + 1], hole[b:], hole[:b + 1], outer[a:]])
            j = hier[j][0]
        if len(outer) >= 3:
            out.append((outer + 0.5) * mpp)
    return out


def polygon_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(x[:-1] @ y[1:] - y[:-1] @ x[1:] + x[-1] * y[0] - y[-1] * x[0]))


@dataclass
class Canvas:
    width: int
    height: int
    mpp: float
    rng: np.random.Generator
    objects: list[Obj] = field(default_factory=list)
    reserved: list[tuple[float, float, float]] = field(default_factory=list)  # (x, y, radius) metres: pad sites
    n_pads: int = 3
    pads_reserved: bool = False
    pending_trees: list = field(default_factory=list)  # (x, y, r, h, conifer): drawn by flush_trees
    pending_tints: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.mat = np.zeros((self.height, self.width), np.uint8)
        self.h = np.zeros((self.height, self.width), np.float32)
        self.tint = np.zeros((self.height, self.width, 3), np.float32)
        self.detail = np.ones((self.height, self.width), np.float32)  # multiplicative fine pattern (rows, tiles)
        self.paint = np.zeros((self.height, self.width), np.float32)  # road/pad marking alpha
        self.paint_rgb = np.ones((self.height, self.width, 3), np.float32)
        self.smoke = np.zeros((self.height, self.width), np.float32)  # smoke opacity, composited after shading
        self.ext = (self.width * self.mpp, self.height * self.mpp)

    # ------------------------------------------------------------------ geometry
    def to_px(self, pts_m: np.ndarray) -> np.ndarray:
        """Metres -> continuous pixel coordinates (pixel c spans [c, c + 1])."""
        return np.asarray(pts_m, dtype=np.float64) / self.mpp

    def _cv(self, pts_m: np.ndarray, origin=(0, 0)) -> np.ndarray:
        p = self.to_px(pts_m) - 0.5 - np.asarray(origin, dtype=np.float64)  # cv2: integer = pixel centre
        return np.round(p * _ONE).astype(np.int32).reshape(-1, 1, 2)

    def visible(self, pts_m: np.ndarray, margin_m: float = 0.0) -> bool:
        p = np.asarray(pts_m)
        (x0, y0), (x1, y1) = p.min(axis=0), p.max(axis=0)
        return bool(x1 >= -margin_m and y1 >= -margin_m and x0 <= self.ext[0] + margin_m
                    and y0 <= self.ext[1] + margin_m)

    def hits_reserved(self, pts_m: np.ndarray) -> bool:
        if not self.reserved:
            return False
        p = np.asarray(pts_m)
        (x0, y0), (x1, y1) = p.min(axis=0), p.max(axis=0)
        contour = None
        for rx, ry, rr in self.reserved:
            dx = max(x0 - rx, 0, rx - x1)
            dy = max(y0 - ry, 0, ry - y1)
            if dx * dx + dy * dy < rr * rr:
                if len(p) <= 4:
                    return True
                if contour is None:
                    contour = p.astype(np.float32).reshape(-1, 1, 2)
                if cv2.pointPolygonTest(contour, (float(rx), float(ry)), True) > -rr:
                    return True
        return False

    def roi(self, pts_m: np.ndarray, pad_px: int = 1) -> tuple[int, int, int, int] | None:
        p = self.to_px(pts_m)
        (x0, y0), (x1, y1) = p.min(axis=0), p.max(axis=0)
        c0 = max(int(math.floor(x0)) - pad_px, 0)
        r0 = max(int(math.floor(y0)) - pad_px, 0)
        c1 = min(int(math.ceil(x1)) + pad_px, self.width)
        r1 = min(int(math.ceil(y1)) + pad_px, self.height)
        if c1 <= c0 or r1 <= r0:
            return None
        return r0, r1, c0, c1

    def mask(self, pts_m: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
        r0, r1, c0, c1 = box
        m = np.zeros((r1 - r0, c1 - c0), np.uint8)
        cv2.fillPoly(m, [self._cv(pts_m, (c0, r0))], 1, lineType=cv2.LINE_8, shift=SHIFT)
        return m.astype(bool)

    def local_coords(self, box, origin_m, axis_angle: float) -> tuple[np.ndarray, np.ndarray]:
        """Metric (u, v) of every pixel centre in ``box``: u along ``axis_angle`` from ``origin_m``."""
        r0, r1, c0, c1 = box
        xs = (np.arange(c0, c1, dtype=np.float32) + 0.5) * self.mpp - origin_m[0]
        ys = (np.arange(r0, r1, dtype=np.float32) + 0.5) * self.mpp - origin_m[1]
        c, s = math.cos(axis_angle), math.sin(axis_angle)
        u = xs[None, :] * c + ys[:, None] * s
        v = -xs[None, :] * s + ys[:, None] * c
        return u, v

    def ground_clear(self, pts_m: np.ndarray, below: float = 0.3) -> bool:
        """True when nothing taller than ``below`` metres stands inside the polygon (where a trunk, a person
        or a parked truck may go)."""
        box = self.roi(pts_m, 0)
        if box is None:
            return False
        r0, r1, c0, c1 = box
        m = self.mask(pts_m, box)
        return not bool((self.h[r0:r1, c0:c1][m] >= below).any())

    # ------------------------------------------------------------------ drawing
    def record(self, label: str, pts_m: np.ndarray, height_m: float = 0.0, stand: bool = False) -> None:
        assert label in CLASS_PLANNING, label
        self.objects.append(Obj(label, np.asarray(pts_m, dtype=np.float64), height_m, stand))

    def ground(self, label: str, material: str) -> None:
        """The whole image as one free region (later drawings lie on top of it)."""
        self.mat[:] = MAT[material]
        self.h[:] = 0.0
        self.tint[:] = 0.0
        self.detail[:] = 1.0
        self.paint[:] = 0.0
        self.smoke[:] = 0.0
        w, h = self.ext
        self.record(label, np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=np.float64))

    def fill(self, pts_m, material: str, label: str | None = None, height: float | None = 0.0,
             tint=None, blocking: bool | None = None, record: bool = True, only: tuple[str, ...] | None = None,
             force: bool = False) -> bool:
        """Fill a polygon with a material (and a constant height); record it as a truth object when labelled.
        Obstacles (and water) that would touch a reserved pad site are skipped: False. A ground-level free
        region (a drive, a lawn, a pool's paving) paints around what already stands there, never over it,
        unless ``force`` (a clearing cut through canopy that no truth object describes)."""
        pts_m = np.asarray(pts_m, dtype=np.float64)
        if not self.visible(pts_m):
            return False
        if blocking is None:
            blocking = label is not None and (CLASS_PLANNING[label] != Planning.free or label == "water")
        if blocking and self.hits_reserved(pts_m):
            return False
        box = self.roi(pts_m)
        if box is None:
            return False
        m = self.mask(pts_m, box)
        r0, r1, c0, c1 = box
        if only is not None:  # paint only over these materials, on the ground
            m &= np.isin(self.mat[r0:r1, c0:c1], [MAT[n] for n in only]) & (self.h[r0:r1, c0:c1] < 0.05)
        elif not force and height is not None and height < 0.25 and (
                label is None or CLASS_PLANNING[label] == Planning.free):
            m &= self.h[r0:r1, c0:c1] < 0.25
        if not m.any() and label is None:
            return False
        self.mat[r0:r1, c0:c1][m] = MAT[material]
        if height is not None:
            self.h[r0:r1, c0:c1][m] = height
        if tint is not None:
            self.tint[r0:r1, c0:c1][m] = np.asarray(tint, np.float32)
        else:
            self.tint[r0:r1, c0:c1][m] = 0.0
        self.detail[r0:r1, c0:c1][m] = 1.0
        self.paint[r0:r1, c0:c1][m] = 0.0
        if label is not None and record:
            self.record(label, pts_m, height or 0.0)
        return True

    def stripes(self, pts_m, angle: float, period_m: float, amp: float, duty: float = 0.5) -> None:
        """A fine periodic pattern (crop rows, roof tiles, corrugation, panel cells) inside a polygon, drawn
        only as far as the pixel grid resolves it (fading out towards two pixels a period)."""
        res = period_m / self.mpp
        if res < 1.2:
            return
        amp *= min(1.0, (res - 1.2) / 1.8)
        box = self.roi(pts_m)
        if box is None:
            return
        m = self.mask(pts_m, box)
        u, _ = self.local_coords(box, (0.0, 0.0), angle + math.pi / 2)
        phase = (u / period_m) % 1.0
        wave = np.where(phase < duty, 1.0 + amp, 1.0 - amp * duty / max(1 - duty, 1e-3)).astype(np.float32)
        if res < 4:
            wave = (1.0 + amp * np.cos(2 * math.pi * u / period_m)).astype(np.float32)
        r0, r1, c0, c1 = box
        self.detail[r0:r1, c0:c1][m] *= wave[m]

    def radial(self, cx: float, cy: float, r: float, spokes: int, amp: float) -> None:
        """Radial light and dark spokes inside a disk (a conifer's branches from above)."""
        outline = blob(self.rng, cx, cy, r, 0.0, 12)
        box = self.roi(outline)
        if box is None:
            return
        m = self.mask(outline, box) & (self.mat[box[0]:box[1], box[2]:box[3]] == MAT["conifer"])
        u, v = self.local_coords(box, (cx, cy), 0.0)
        ang = np.arctan2(v, u) + float(self.rng.uniform(0, math.pi))
        rad = np.sqrt(u * u + v * v) / r
        wave = (1.0 + amp * np.cos(spokes * ang + 4.0 * rad) * np.clip(rad * 2.0, 0, 1)).astype(np.float32)
        r0, r1, c0, c1 = box
        self.detail[r0:r1, c0:c1][m] *= wave[m]

    def line_paint(self, pts_m, width_m: float, rgb=(0.92, 0.92, 0.90), alpha: float = 0.9,
                   dash_m: float | None = None) -> None:
        """Road or pad marking: a painted (optionally dashed) line; thinner than a pixel it fades, as it would."""
        p = np.asarray(pts_m, dtype=np.float64)
        wpx = width_m / self.mpp
        if wpx < 0.15:
            return
        a = alpha * min(1.0, wpx)
        th = max(1, int(round(wpx)))
        segs = []
        if dash_m:
            for a0, b0 in zip(p[:-1], p[1:]):
                seg = float(np.linalg.norm(b0 - a0))
                n = int(seg // (2 * dash_m))
                for k in range(n):
                    t0, t1 = 2 * k * dash_m / seg, (2 * k + 1) * dash_m / seg
                    segs.append((a0 + t0 * (b0 - a0), a0 + t1 * (b0 - a0)))
        else:
            segs = list(zip(p[:-1], p[1:]))
        if not segs:
            return
        box = self.roi(p, th + 2)
        if box is None:
            return
        r0, r1, c0, c1 = box
        layer = np.zeros((r1 - r0, c1 - c0), np.uint8)
        lines = [self._cv(np.array([s0, s1]), (c0, r0)) for s0, s1 in segs]
        cv2.polylines(layer, lines, False, 255, thickness=th, lineType=cv2.LINE_AA, shift=SHIFT)
        m = layer > 0
        if not m.any():
            return
        val = layer[m].astype(np.float32) / 255.0 * a
        sub = self.paint[r0:r1, c0:c1]
        sub[m] = np.maximum(sub[m], val)
        self.paint_rgb[r0:r1, c0:c1][m] = np.asarray(rgb, np.float32)

    # ------------------------------------------------------------------ things with a shape
    def _footprint(self, c: np.ndarray):
        """Where a drawn thing with outline ``c`` [m] goes: its pixel box and mask there, or None when it is out of
        view, over a reserved area (a pad's clearance) or has no pixels."""
        if not self.visible(c) or self.hits_reserved(c):
            return None
        box = self.roi(c)
        if box is None:
            return None
        return box, self.mask(c, box)

    def building(self, corners_m: np.ndarray, height: float, roof: str, material: str, label: str = "building",
                 tint=None, pitch_deg: float = 30.0) -> bool:
        """A building: footprint rectangle (4 corners, first edge along the ridge), walls ``height`` high,
        roof flat (with parapet and rooftop units), gable (ridge along the first edge) or hip."""
        c = np.asarray(corners_m, dtype=np.float64)
        placed = self._footprint(c)
        if placed is None:
            return False
        box, m = placed
        centre = c.mean(axis=0)
        e1, e2 = c[1] - c[0], c[3] - c[0]
        length, width = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
        ang = math.atan2(e1[1], e1[0])
        u, v = self.local_coords(box, centre, ang)
        tanp = math.tan(math.radians(pitch_deg))
        if roof == "gable":
            z = height + np.clip(width / 2 - np.abs(v), 0, None) * tanp
        elif roof == "hip":
            z = height + np.clip(np.minimum(width / 2 - np.abs(v), length / 2 - np.abs(u)), 0, None) * tanp
        else:
            edge = np.minimum(width / 2 - np.abs(v), length / 2 - np.abs(u))
            z = np.full_like(u, height) + np.where(edge < 0.35, 0.5, 0.0)  # parapet
        r0, r1, c0, c1 = box
        self.mat[r0:r1, c0:c1][m] = MAT[material]
        self.h[r0:r1, c0:c1][m] = z[m].astype(np.float32)
        self.tint[r0:r1, c0:c1][m] = np.asarray(tint if tint is not None else (0, 0, 0), np.float32)
        self.detail[r0:r1, c0:c1][m] = 1.0
        if material == "roof_tile" and roof != "flat":
            self.stripes(c, ang, 0.33, 0.10, 0.75)
        elif material == "roof_metal":
            self.stripes(c, ang + (0 if roof == "flat" else math.pi / 2), 0.25, 0.05)
        self.record(label, c, height)
        if roof == "flat" and length > 8 and width > 6:  # rooftop units, skylights
            for _ in range(int(self.rng.integers(0, 4))):
                uw, ul = self.rng.uniform(1.0, 3.0), self.rng.uniform(1.0, 4.0)
                ou = self.rng.uniform(-length / 2 + ul, length / 2 - ul)
                ov = self.rng.uniform(-width / 2 + uw, width / 2 - uw)
                cu = centre + ou * np.array([math.cos(ang), math.sin(ang)]) + ov * np.array([-math.sin(ang),
                                                                                          math.cos(ang)])
                unit = rect(cu[0], cu[1], ul, uw, ang)
                self.fill(unit, "roof_metal", None, height + self.rng.uniform(0.8, 2.0), blocking=False)
        return True

    def crown(self, cx: float, cy: float, r: float, height: float, material: str = "crown", tint=None,
              label: str | None = "tree", rough: float = 0.25) -> bool:
        """A tree crown: an irregular spheroid whose top is ``height`` above ground (overlapping crowns merge
        by height, as a canopy does)."""
        outline = blob(self.rng, cx, cy, r, rough, 14 if r > 4 * self.mpp else 8)
        placed = self._footprint(outline)
        if placed is None:
            return False
        box, m = placed
        u, v = self.local_coords(box, (cx, cy), 0.0)
        d2 = np.clip(1.0 - (u * u + v * v) / (r * r * 1.3), 0.0, 1.0)
        depth = min(r, height * 0.6)
        z = (height - depth + depth * np.sqrt(d2)).astype(np.float32)
        r0, r1, c0, c1 = box
        sub_h = self.h[r0:r1, c0:c1]
        upd = m & (z > sub_h)
        sub_h[upd] = z[upd]
        self.mat[r0:r1, c0:c1][upd] = MAT[material]
        self.tint[r0:r1, c0:c1][upd] = np.asarray(tint if tint is not None else (0, 0, 0), np.float32)
        self.detail[r0:r1, c0:c1][upd] = 1.0
        if label is not None:
            self.record(label, outline, height)
        return True

    def flush_trees(self) -> None:
        """Draw the trees queued by places.tree() at once (Canvas.canopy) and record each: a trunk needs open
        ground under it (nothing standing at its centre) and room from every pad site."""
        if not self.pending_trees:
            return
        a = np.array(self.pending_trees, dtype=np.float64).reshape(-1, 5)
        tints = np.array(self.pending_tints, dtype=np.float64).reshape(-1, 3)
        self.pending_trees, self.pending_tints = [], []
        xs, ys, rs, hs, con = a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4] > 0.5
        ok = (xs + rs >= 0) & (ys + rs >= 0) & (xs - rs <= self.ext[0]) & (ys - rs <= self.ext[1])
        ci = np.clip((xs / self.mpp).astype(np.int64), 0, self.width - 1)
        ri = np.clip((ys / self.mpp).astype(np.int64), 0, self.height - 1)
        inside = (xs >= 0) & (ys >= 0) & (xs < self.ext[0]) & (ys < self.ext[1])
        ok &= ~inside | (self.h[ri, ci] < 0.25)
        for rx, ry, rr in self.reserved:
            ok &= np.hypot(xs - rx, ys - ry) > rr + rs * 1.25
        xs, ys, rs, hs, con, tints = xs[ok], ys[ok], rs[ok], hs[ok], con[ok], tints[ok]
        phases = self.rng.uniform(0, 2 * math.pi, len(xs))
        self.canopy(xs, ys, rs, hs, con, tints, phases)
        t = np.linspace(0, 2 * math.pi, 12, endpoint=False)
        for x, y, r, h, ph in zip(xs, ys, rs, hs, phases):
            rad = r * (1.0 + 0.14 * np.cos(3 * t + ph) + 0.07 * np.cos(5 * t + 2 * ph))
            self.record("tree", np.stack([x + rad * np.cos(t), y + rad * np.sin(t)], 1), float(h))

    def canopy(self, xs: np.ndarray, ys: np.ndarray, rs: np.ndarray, hs: np.ndarray, conifer: np.ndarray,
               tints: np.ndarray, phases: np.ndarray | None = None) -> None:
        """Many crowns at once (a forest): each pixel belongs to its nearest crown centre (a distance transform
        with labels), so packed crowns meet along natural seams and gaps open where centres are sparse; the
        crown surface is a spheroid cap with a lobed outline, conifers with branch whorls. Not recorded: the
        caller records the stand."""
        if len(xs) == 0:
            return
        pad = int(math.ceil(float(rs.max()) / self.mpp)) + 2
        hh, ww = self.height + 2 * pad, self.width + 2 * pad
        cols = np.clip((xs / self.mpp).astype(np.int64) + pad, 0, ww - 1)
        rows = np.clip((ys / self.mpp).astype(np.int64) + pad, 0, hh - 1)
        seeds = np.ones((hh, ww), np.uint8)
        seeds[rows, cols] = 0
        dist, lab = cv2.distanceTransformWithLabels(seeds, cv2.DIST_L2, cv2.DIST_MASK_PRECISE,
                                                    labelType=cv2.DIST_LABEL_PIXEL)
        lut = np.zeros(int(lab.max()) + 1, np.int64)
        lut[lab[rows, cols]] = np.arange(len(xs))
        inner = (slice(pad, pad + self.height), slice(pad, pad + self.width))
        idx = lut[lab[inner]]
        d = dist[inner] * self.mpp
        yy, xx = np.mgrid[0:self.height, 0:self.width].astype(np.float32)
        ang = np.arctan2((yy + 0.5) * self.mpp - ys[idx], (xx + 0.5) * self.mpp - xs[idx])
        phase = phases if phases is not None else (np.arange(len(xs)) * 2.399) % (2 * math.pi)
        r = rs[idx] * (1.0 + 0.14 * np.cos(3 * ang + phase[idx]) + 0.07 * np.cos(5 * ang + 2 * phase[idx]))
        inside = d < r
        q = np.clip(1.0 - (d / r) ** 2, 0, 1)
        depth = np.minimum(rs[idx], hs[idx] * 0.6)
        z = (hs[idx] - depth + depth * np.sqrt(q)).astype(np.float32)
        upd = inside & (z > self.h)
        self.h[upd] = z[upd]
        con = conifer[idx]
        self.mat[upd] = np.where(con[upd], MAT["conifer"], MAT["crown"]).astype(np.uint8)
        self.tint[upd] = tints[idx[upd]].astype(np.float32)
        whorl = 1.0 + 0.12 * np.cos(9 * ang + 4.0 * d / np.maximum(r, 1e-3)) * np.clip(d / np.maximum(r, 1e-3) * 2, 0,
                                                                                     1)
        self.detail[upd] = np.where(con[upd] & (r[upd] / self.mpp > 6), whorl[upd], 1.0).astype(np.float32)

    def box_thing(self, corners_m: np.ndarray, height: float, material: str, label: str, tint=None,
                  cabin: float | None = None, rounded: float = 0.25,
                  axes: tuple[float, float, float, float, float] | None = None) -> bool:
        """A vehicle, container, boat hull or tank: a low box with rounded top edges; ``cabin`` (fraction of
        the length) draws a darker windscreen band and a roof, as cars look from above."""
        c = np.asarray(corners_m, dtype=np.float64)
        placed = self._footprint(c)
        if placed is None:
            return False
        box, m = placed
        if axes is None:
            centre = c.mean(axis=0)
            e1, e2 = c[1] - c[0], c[3] - c[0]
            length, width = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
            ang = math.atan2(e1[1], e1[0])
        else:
            centre, (length, width, ang) = np.array(axes[:2]), axes[2:]
        u, v = self.local_coords(box, centre, ang)
        edge = np.clip(np.minimum(width / 2 - np.abs(v), length / 2 - np.abs(u)) / max(rounded * width, 1e-3), 0, 1)
        z = (height * (0.75 + 0.25 * np.sqrt(edge))).astype(np.float32)
        r0, r1, c0, c1 = box
        sub_t = self.tint[r0:r1, c0:c1]
        self.mat[r0:r1, c0:c1][m] = MAT[material]
        self.h[r0:r1, c0:c1][m] = z[m]
        sub_t[m] = np.asarray(tint if tint is not None else (0, 0, 0), np.float32)
        self.detail[r0:r1, c0:c1][m] = 1.0
        if cabin:  # windscreen ahead of the roof, rear window behind it (front is +u)
            front = (u > length * (0.5 - cabin - 0.12)) & (u < length * (0.5 - cabin))
            rear = (u > -length * 0.36) & (u < -length * 0.26) if cabin > 0.15 else np.zeros_like(front)
            win = m & (front | rear) & (np.abs(v) < width * 0.40)
            self.mat[r0:r1, c0:c1][win] = MAT["glass"]
            sub_t[win] = 0.0
        self.record(label, c, height)
        return True

    def disk_thing(self, cx: float, cy: float, r: float, height: float, material: str, label: str,
                   tint=None, dome: bool = True) -> bool:
        outline = blob(self.rng, cx, cy, r, 0.0, 16)
        placed = self._footprint(outline)
        if placed is None:
            return False
        box, m = placed
        u, v = self.local_coords(box, (cx, cy), 0.0)
        d2 = np.clip(1 - (u * u + v * v) / (r * r), 0, 1)
        z = (height * (0.85 + 0.15 * np.sqrt(d2)) if dome else np.full_like(u, height)).astype(np.float32)
        r0, r1, c0, c1 = box
        self.mat[r0:r1, c0:c1][m] = MAT[material]
        self.h[r0:r1, c0:c1][m] = z[m]
        self.tint[r0:r1, c0:c1][m] = np.asarray(tint if tint is not None else (0, 0, 0), np.float32)
        self.detail[r0:r1, c0:c1][m] = 1.0
        self.record(label, outline, height)
        return True

    def person(self, cx: float, cy: float, tint) -> bool:
        """A person seen from above: a ~0.5 m blob 1.7 m tall (its long thin shadow is what shows at drone GSD),
        standing on open ground only."""
        if not self.ground_clear(rect(cx, cy, 0.7, 0.7)):
            return False
        return self.disk_thing(cx, cy, 0.28, 1.7, "cloth", "person", tint)

    def smoke_plume(self, cx: float, cy: float, wind: float, length: float, width: float, density: float) -> bool:
        """A smoke plume drifting downwind from (cx, cy): opacity falls off along and across it."""
        d = np.array([math.cos(wind), math.sin(wind)])
        n = np.array([-d[1], d[0]])
        ts = np.linspace(0, 1, 12)
        spine = np.array([cx, cy]) + np.outer(ts * length, d)
        widths = width * (0.3 + 0.7 * ts)
        poly = np.concatenate([spine + n * widths[:, None] / 2, (spine - n * widths[:, None] / 2)[::-1]])
        placed = self._footprint(poly)
        if placed is None:
            return False
        box, m = placed
        u, v = self.local_coords(box, (cx, cy), wind)
        t = np.clip(u / length, 0, 1)
        half = width * (0.3 + 0.7 * t) / 2
        across = np.clip(1 - (v / np.maximum(half, 1e-3)) ** 2, 0, 1)
        op = density * np.sqrt(across) * (1 - 0.6 * t) * np.minimum(1.0, u / max(width * 0.15, 1e-3) + 0.3) * m
        r0, r1, c0, c1 = box
        self.smoke[r0:r1, c0:c1] = np.maximum(self.smoke[r0:r1, c0:c1], op.astype(np.float32))
        self.record("smoke", poly)
        return True
