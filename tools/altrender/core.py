"""Geometry, noise and the scene container (layout lives in metres, rendering in pixels)."""
import math

import cv2
import numpy as np

from .ontology import BLOCKING, planning_of

# ground zones: 0 soft land, 1 road, 2 water, 3 paved hardstanding
ZONE_OF = {"grass": 0, "soil": 0, "crop_field": 0, "vegetation": 0, "road": 1, "bridge": 1,
           "water": 2, "parking_lot": 3, "floor": 3, "pier": 3}
_BUILT = (0, 3)
ALLOWED_ZONES = {"building": _BUILT, "shed": _BUILT, "tank": _BUILT, "container": _BUILT,
                 "rack": _BUILT, "solar_panel": (0,), "tree": (0,), "damaged_structure": _BUILT,
                 "vehicle": (0, 1, 3), "boat": (2,), "person": (0, 1, 3), "box": (0, 1, 3),
                 "animal": (0,), "debris": (0, 1, 3), "table": (0, 1, 3), "landing_pad": (0, 3)}


# ---------------------------------------------------------------- noise
def value_noise(rng, h, w, cell):
    """Smooth random field with feature size ~cell pixels, values roughly in [0,1]."""
    if cell <= 1.0:
        return rng.random((h, w), dtype=np.float32)
    gh, gw = int(h / cell) + 3, int(w / cell) + 3
    g = rng.random((gh, gw), dtype=np.float32)
    up = cv2.resize(g, (int(math.ceil(gw * cell)), int(math.ceil(gh * cell))),
                    interpolation=cv2.INTER_CUBIC)
    oy, ox = rng.integers(0, max(1, up.shape[0] - h)), rng.integers(0, max(1, up.shape[1] - w))
    return up[oy:oy + h, ox:ox + w]


def fbm(rng, h, w, cell, octaves=4, persistence=0.5):
    """Zero-mean, unit-std fractal noise."""
    out = np.zeros((h, w), np.float32)
    amp, c = 1.0, float(cell)
    for _ in range(octaves):
        out += amp * (value_noise(rng, h, w, max(c, 0.8)) - 0.5)
        amp *= persistence
        c /= 2.0
    out -= out.mean()
    return out / (out.std() + 1e-6)


# ---------------------------------------------------------------- geometry (metres)
def rect(cx, cy, length, width, angle=0.0):
    """Rectangle centred at (cx,cy); `length` along the direction `angle` (radians)."""
    c, s = math.cos(angle), math.sin(angle)
    hl, hw = length / 2, width / 2
    pts = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
    return np.array([(cx + x * c - y * s, cy + x * s + y * c) for x, y in pts], np.float64)


def rounded_rect(cx, cy, length, width, angle=0.0, r=None, n=4):
    r = min(length, width) * 0.28 if r is None else r
    hl, hw = length / 2 - r, width / 2 - r
    pts = []
    for (sx, sy, a0) in [(1, 1, 0), (-1, 1, 90), (-1, -1, 180), (1, -1, 270)]:
        for k in range(n + 1):
            a = math.radians(a0 + 90 * k / n)
            pts.append((sx * hl + r * math.cos(a), sy * hw + r * math.sin(a)))
    c, s = math.cos(angle), math.sin(angle)
    return np.array([(cx + x * c - y * s, cy + x * s + y * c) for x, y in pts])


def circle(cx, cy, r, n=20):
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1)


def segment_rect(p0, p1, width):
    (x0, y0), (x1, y1) = p0, p1
    L = math.hypot(x1 - x0, y1 - y0)
    return rect((x0 + x1) / 2, (y0 + y1) / 2, L, width, math.atan2(y1 - y0, x1 - x0))


def local_frame(poly):
    """Centre, long-axis angle, length, width of a (roughly rectangular) polygon."""
    (cx, cy), (w, h), ang = cv2.minAreaRect(poly.astype(np.float32))
    a = math.radians(ang)
    if h > w:
        w, h, a = h, w, a + math.pi / 2
    return cx, cy, a, w, h


def clip_poly(poly, x0, y0, x1, y1):
    """Sutherland-Hodgman clip of a polygon to an axis-aligned box."""
    pts = [tuple(p) for p in poly]
    for axis, bound, keep_ge in [(0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)]:
        if not pts:
            break
        out = []
        for i in range(len(pts)):
            a, b = pts[i - 1], pts[i]
            ina = (a[axis] >= bound) if keep_ge else (a[axis] <= bound)
            inb = (b[axis] >= bound) if keep_ge else (b[axis] <= bound)
            if inb:
                if not ina:
                    out.append(_isect(a, b, axis, bound))
                out.append(b)
            elif ina:
                out.append(_isect(a, b, axis, bound))
        pts = out
    return np.array(pts, np.float64).reshape(-1, 2)


def _isect(a, b, axis, bound):
    t = (bound - a[axis]) / ((b[axis] - a[axis]) or 1e-12)
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))


def poly_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def poly_centroid(p):
    x, y = p[:, 0], p[:, 1]
    xr, yr = np.roll(x, -1), np.roll(y, -1)
    cr = x * yr - xr * y
    a = cr.sum() / 2
    if abs(a) < 1e-9:
        return float(x.mean()), float(y.mean())
    return float(((x + xr) * cr).sum() / (6 * a)), float(((y + yr) * cr).sum() / (6 * a))


def mask_to_poly(mask, x0=0, y0=0, eps=0.6):
    """Largest external contour of a binary mask, as an (N,2) pixel polygon."""
    cs, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not cs:
        return None
    c = max(cs, key=cv2.contourArea)
    c = cv2.approxPolyDP(c, eps, True).reshape(-1, 2).astype(np.float64)
    if len(c) < 3:
        return None
    return c + [x0, y0]


# ---------------------------------------------------------------- scene container
class Item:
    __slots__ = ("height", "id", "kind", "label", "layer", "p", "poly", "truth")

    def __init__(self, label, poly, kind, height, layer, params, truth):
        self.label, self.poly, self.kind = label, poly, kind
        self.height, self.layer, self.p, self.truth = height, layer, params, truth
        self.id = None


class Scene:
    """Holds the layout. Coordinates given to `add` are metres; stored polygons are pixels
    (a vertex (c, r) is the centre of pixel (c, r), i.e. metres = (c + 0.5) * mpp)."""

    GROUND, FLAT, SOLID, FIRE, SMOKE = 0, 1, 2, 3, 4

    def __init__(self, name, width_px, height_px, mpp, rng, look=None):
        self.name, self.W, self.H, self.mpp, self.rng = name, width_px, height_px, mpp, rng
        self.wm, self.hm = width_px * mpp, height_px * mpp
        self.items = []
        self.block = np.zeros((height_px, width_px), np.uint8)   # placement raster
        self.zone = np.zeros((height_px, width_px), np.uint8)    # ground type under each pixel
        self.look = look or {}
        self.pad_zones = []      # polygons (px) where landing pads may go
        self.profile, self.instruction = "", ""
        # sun: shadows point along `shadow_dir`; elevation in degrees
        self.shadow_az = rng.uniform(0, 2 * math.pi)
        self.sun_elev = rng.uniform(40, 68)

    # metres <-> pixels
    def px(self, poly_m):
        return np.asarray(poly_m, np.float64) / self.mpp - 0.5

    def shadow_vec(self):
        """Pixel offset of the shadow of a point 1 m high."""
        k = 1.0 / math.tan(math.radians(self.sun_elev)) / self.mpp
        return np.array([math.cos(self.shadow_az) * k, math.sin(self.shadow_az) * k])

    def sun_dir(self):
        """Unit vector in the image plane pointing towards the sun."""
        return -np.array([math.cos(self.shadow_az), math.sin(self.shadow_az)])

    def add(self, label, poly_m, kind, height=0.0, layer=None, truth=True, block=True,
            poly_px=None, **params):
        poly = poly_px if poly_px is not None else self.px(poly_m)
        if layer is None:
            layer = self.GROUND if planning_of(label) == "free" and height == 0 else self.SOLID
        it = Item(label, poly, kind, height, layer, params, truth)
        self.items.append(it)
        if layer == self.GROUND and label in ZONE_OF:
            cv2.fillPoly(self.zone, [np.round(poly).astype(np.int32)], ZONE_OF[label])
        if block and label and planning_of(label) in BLOCKING:
            self._mark(poly)
        return it

    def _mark(self, poly, grow=0):
        pts = np.round(poly).astype(np.int32)
        cv2.fillPoly(self.block, [pts], 255)
        if grow:
            cv2.polylines(self.block, [pts], True, 255, int(grow))

    def fits(self, poly_m, margin_m=0.0, inside=True, label=None):
        """True when the polygon (metres), grown by margin, hits nothing blocking and
        (given a label) stands only on ground types that class may stand on."""
        poly = self.px(poly_m)
        if inside:
            if poly[:, 0].min() < 1 or poly[:, 1].min() < 1 or \
               poly[:, 0].max() > self.W - 2 or poly[:, 1].max() > self.H - 2:
                return False
        m = np.zeros_like(self.block)
        pts = np.round(poly).astype(np.int32)
        cv2.fillPoly(m, [pts], 1)
        g = int(math.ceil(margin_m / self.mpp))
        if g > 0:
            cv2.polylines(m, [pts], True, 1, 2 * g + 1)
        if np.any(self.block[m > 0]):
            return False
        if label in ALLOWED_ZONES:
            core = np.zeros_like(self.block)
            cv2.fillPoly(core, [pts], 1)
            z = self.zone[core > 0]
            if z.size and not np.all(np.isin(z, ALLOWED_ZONES[label])):
                return False
        return True

    def try_add(self, label, poly_m, kind, margin_m=0.0, **kw):
        if self.fits(poly_m, margin_m):
            return self.add(label, poly_m, kind, **kw)
        return None

    def rand_point(self, region_m=None, border=0.0):
        """Uniform point (metres) inside an axis-aligned box (x0,y0,x1,y1) or the scene."""
        x0, y0, x1, y1 = region_m or (0, 0, self.wm, self.hm)
        r = self.rng
        xa, xb = x0 + border, x1 - border
        ya, yb = y0 + border, y1 - border
        if xb < xa:
            xa = xb = (x0 + x1) / 2
        if yb < ya:
            ya = yb = (y0 + y1) / 2
        return (r.uniform(xa, xb), r.uniform(ya, yb))
