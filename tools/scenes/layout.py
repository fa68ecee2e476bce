"""What a scene contains, in map metres: ground, objects and their looks (no pixels, no I/O).

Coordinates follow DESIGN.md: origin top-left, +x along columns, +y along rows, metres.
Shape helpers return polygons as lists of (x, y) vertices [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Point = tuple[float, float]
Polygon = list[Point]


@dataclass
class Item:
    """One object of the scene. ``polygon`` is its footprint [m]; ``parts`` (optional) are
    the fragments actually drawn (a debris pile), the footprint then being their outline."""

    id: str
    label: str
    polygon: Polygon
    height_m: float = 0.0
    look: str = ""
    color: tuple[float, float, float] | None = None
    planning: str | None = None
    in_truth: bool = True
    parts: list[Polygon] | None = None
    attributes: dict[str, str | float | bool] = field(default_factory=dict)


@dataclass
class Layout:
    """A scene before rendering: extent [m], resolution [m/px], base ground and items."""

    name: str
    size_m: tuple[float, float]
    meters_per_pixel: float
    ground: str = "grass"
    patches: list[tuple[str, Polygon]] = field(default_factory=list)
    items: list[Item] = field(default_factory=list)
    indoor: bool = False

    def image_size(self, meters_per_pixel: float | None = None) -> tuple[int, int]:
        """(width, height) in pixels."""
        mpp = meters_per_pixel or self.meters_per_pixel
        return int(round(self.size_m[0] / mpp)), int(round(self.size_m[1] / mpp))

    def add(self, item: Item) -> Item:
        self.items.append(item)
        return item


def rect(cx: float, cy: float, w: float, h: float, angle_deg: float = 0.0) -> Polygon:
    """Rectangle of width ``w`` (along the rotated x axis) and height ``h`` centred at (cx, cy) [m]."""
    a = math.radians(angle_deg)
    ca, sa = math.cos(a), math.sin(a)
    out = []
    for dx, dy in ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)):
        out.append((cx + dx * ca - dy * sa, cy + dx * sa + dy * ca))
    return out


def box(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    """Axis-aligned rectangle from its corners [m]."""
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def ellipse(cx: float, cy: float, rx: float, ry: float, angle_deg: float = 0.0, n: int = 24) -> Polygon:
    a = math.radians(angle_deg)
    ca, sa = math.cos(a), math.sin(a)
    pts = []
    for k in range(n):
        t = 2 * math.pi * k / n
        dx, dy = rx * math.cos(t), ry * math.sin(t)
        pts.append((cx + dx * ca - dy * sa, cy + dx * sa + dy * ca))
    return pts


def circle(cx: float, cy: float, r: float, n: int = 24) -> Polygon:
    return ellipse(cx, cy, r, r, 0.0, n)


def blob(cx: float, cy: float, r: float, seed: int, roughness: float = 0.25, n: int = 20, stretch: float = 1.0,
         angle_deg: float = 0.0) -> Polygon:
    """Irregular closed outline around (cx, cy): a circle of radius ``r`` [m] with smooth radial noise."""
    import numpy as np

    rng = np.random.default_rng(seed)
    harmonics = rng.normal(0, roughness / 2, size=(4, 2))
    a = math.radians(angle_deg)
    ca, sa = math.cos(a), math.sin(a)
    pts = []
    for k in range(n):
        t = 2 * math.pi * k / n
        rad = r * (1 + sum(harmonics[j, 0] * math.cos((j + 2) * t) + harmonics[j, 1] * math.sin((j + 2) * t)
                           for j in range(4)))
        dx, dy = rad * math.cos(t) * stretch, rad * math.sin(t)
        pts.append((cx + dx * ca - dy * sa, cy + dx * sa + dy * ca))
    return pts


def wall_segment(a: Point, b: Point, thickness: float) -> Polygon:
    """A wall of ``thickness`` [m] from a to b (the ends extended by half the thickness so corners close)."""
    length = math.hypot(b[0] - a[0], b[1] - a[1]) + thickness
    angle = math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))
    return rect((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, length, thickness, angle)


def centroid(poly: Polygon) -> Point:
    """Area centroid of a simple polygon [same units]."""
    area = cx = cy = 0.0
    n = len(poly)
    for i in range(n):
        x0, y0 = poly[i]
        x1, y1 = poly[(i + 1) % n]
        cross = x0 * y1 - x1 * y0
        area += cross
        cx += (x0 + x1) * cross
        cy += (y0 + y1) * cross
    if abs(area) < 1e-12:
        return (sum(p[0] for p in poly) / n, sum(p[1] for p in poly) / n)
    return (cx / (3 * area), cy / (3 * area))


def hull(points: list[Point]) -> Polygon:
    """Convex hull (monotone chain), counter-clockwise in the image frame."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts

    def cross(o: Point, a: Point, b: Point) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: Polygon = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: Polygon = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]
