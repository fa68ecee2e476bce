"""The places: seeded layouts drawn in metres, so that a car is 4.5 x 1.8 m at any ground resolution.

Each layout first reserves its landing-pad sites (open ground with clearance), then draws ground, roads,
buildings, vegetation, vehicles and people around them; obstacles that would touch a site are skipped by the
canvas. A layout returns what its instruction sentence may talk about.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import cv2
import numpy as np

from tools.devrender.canvas import MAT, Canvas, Frame, Obj, blob, mask_polygons, rect, ribbon
from tools.devrender.render import Look

CAR_COLOURS = [((0.85, 0.86, 0.87), 0.24), ((0.08, 0.08, 0.09), 0.2), ((0.55, 0.56, 0.58), 0.16),
               ((0.72, 0.73, 0.75), 0.14), ((0.55, 0.08, 0.07), 0.08), ((0.10, 0.18, 0.42), 0.08),
               ((0.20, 0.30, 0.22), 0.03), ((0.80, 0.70, 0.20), 0.03), ((0.40, 0.30, 0.22), 0.04)]
GROUND = ("lawn", "grass", "grass_dry", "soil", "soil_dry", "gravel", "paving", "scrub", "desert", "snow")
PAINT_BASE = np.array([0.55, 0.55, 0.57])
CLOTHES = [(0.85, 0.15, 0.10), (0.95, 0.55, 0.05), (0.10, 0.20, 0.60), (0.92, 0.92, 0.90), (0.10, 0.10, 0.10),
           (0.20, 0.45, 0.20), (0.95, 0.85, 0.10), (0.50, 0.35, 0.25)]


def _tint(rgb) -> np.ndarray:
    return np.asarray(rgb, np.float64) - PAINT_BASE


def car_tint(rng) -> np.ndarray:
    cols, p = zip(*CAR_COLOURS)
    c = np.asarray(cols[int(rng.choice(len(cols), p=np.array(p) / sum(p)))]) * rng.uniform(0.9, 1.08)
    return _tint(c)


VEHICLES = {  # kind -> (length, width, height, bonnet fraction: windscreen starts this far behind the front)
    "car": (4.5, 1.8, 1.5, 0.22), "van": (5.4, 2.1, 2.2, 0.08), "pickup": (5.3, 1.95, 1.8, 0.2),
    "truck": (10.5, 2.5, 3.6, 0.02), "bus": (12.0, 2.55, 3.1, 0.0), "tractor": (4.0, 2.2, 2.8, 0.3),
}


def vehicle(cv: Canvas, x: float, y: float, ang: float, kind: str = "car", tint=None) -> bool:
    length, width, height, cab = VEHICLES[kind]
    rng = cv.rng
    length *= rng.uniform(0.93, 1.07)
    if tint is None:
        tint = car_tint(rng) if kind in ("car", "van", "pickup") else _tint(
            [(0.85, 0.85, 0.85), (0.7, 0.15, 0.1), (0.15, 0.3, 0.6), (0.9, 0.75, 0.1), (0.25, 0.45, 0.2)][
                int(rng.integers(0, 5))])
    return cv.box_thing(rect(x, y, length, width, ang), height, "paint", "vehicle", tint, cabin=cab or None,
                        rounded=0.3 if kind == "car" else 0.12)


def boat_hull(x: float, y: float, length: float, beam: float, ang: float) -> np.ndarray:
    """A hull outline: square stern, pointed bow along ``ang``."""
    loc = np.array([[-0.5, -0.5], [0.2, -0.5], [0.5, 0.0], [0.2, 0.5], [-0.5, 0.5]]) * [length, beam]
    c, s = math.cos(ang), math.sin(ang)
    return np.stack([x + c * loc[:, 0] - s * loc[:, 1], y + s * loc[:, 0] + c * loc[:, 1]], axis=1)


def boat(cv: Canvas, x: float, y: float, length: float, ang: float) -> bool:
    """A boat: a hull (mostly white, sometimes navy or wood) with a lighter cabin or a dark cockpit on deck."""
    rng = cv.rng
    beam = length * rng.uniform(0.3, 0.4)
    hull_rgb = [(0.93, 0.93, 0.92), (0.93, 0.93, 0.92), (0.90, 0.91, 0.93), (0.12, 0.16, 0.30), (0.55, 0.40, 0.25)][
        int(rng.integers(0, 5))]
    if not cv.box_thing(boat_hull(x, y, length, beam, ang), rng.uniform(1.0, 2.5), "paint", "boat", _tint(hull_rgb),
                        None, 0.3, axes=(x, y, length, beam, ang)):
        return False
    d = np.array([math.cos(ang), math.sin(ang)])
    c = np.array([x, y]) - d * length * rng.uniform(0.0, 0.15)
    deck = rect(c[0], c[1], length * rng.uniform(0.3, 0.45), beam * 0.6, ang)
    cv.fill(deck, "paint" if rng.random() < 0.6 else "glass", None, 2.6, _tint((0.97, 0.97, 0.96)), blocking=False)
    return True


def spill(rng, footprint: np.ndarray, reach: float) -> np.ndarray:
    """A collapsed building's rubble outline: its footprint's edges pushed out irregularly by up to ``reach``."""
    pts = []
    c = footprint.mean(axis=0)
    for a, b in zip(footprint, np.roll(footprint, -1, axis=0)):
        for t in np.linspace(0, 1, 5, endpoint=False):
            p = a + (b - a) * t
            d = p - c
            pts.append(p + d / max(float(np.linalg.norm(d)), 1e-6) * reach * rng.uniform(0.0, 1.0))
    return np.array(pts)


def fire(cv: Canvas, x: float, y: float, r: float) -> bool:
    """A fire: a cluster of flame tongues on charred ground; one truth object (their hull) for the burning area."""
    rng = cv.rng
    tongues = [blob(rng, x + rng.normal(0, r * 0.45), y + rng.normal(0, r * 0.45), rng.uniform(0.3, 0.6) * r, 0.7, 12,
                    rng.uniform(1.0, 2.2), rng.uniform(0, math.pi)) for _ in range(int(rng.integers(3, 9)))]
    hull = cv2.convexHull(np.concatenate(tongues).astype(np.float32)).reshape(-1, 2).astype(np.float64)
    if not cv.visible(hull) or cv.hits_reserved(hull):
        return False
    cv.fill(blob(rng, x, y, r * 1.3, 0.4), "ash", None, None, blocking=False, only=GROUND)
    for t in tongues:
        cv.fill(t, "fire", None, 0.3, blocking=False)
    cv.record("fire", hull, 0.3)
    return True


def park_row(cv: Canvas, start, ang: float, n: int, gap: float, car_ang: float, fill: float = 0.75,
             kinds=("car",)) -> int:
    """A row of ``n`` stalls ``gap`` m apart from ``start`` along ``ang``; each taken with probability fill."""
    d = np.array([math.cos(ang), math.sin(ang)])
    k = 0
    for i in range(n):
        if cv.rng.random() < fill:
            p = np.asarray(start) + d * gap * i + cv.rng.normal(0, 0.12, 2)
            kind = str(cv.rng.choice(kinds))
            k += vehicle(cv, p[0], p[1], car_ang + cv.rng.normal(0, 0.03) + (math.pi if cv.rng.random() < 0.3
                                                                               else 0.0), kind)
    return k


def tree_tint(rng, look: Look) -> np.ndarray:
    if look.season == "autumn" and rng.random() < 0.6:
        return np.array([rng.uniform(0.1, 0.4), rng.uniform(0.0, 0.15), -0.05])
    return np.array([rng.normal(0, 0.025), rng.normal(0, 0.035), rng.normal(0, 0.02)])


def tree(cv: Canvas, look: Look, x: float, y: float, r: float | None = None, conifer: bool = False) -> bool:
    """Queue a tree (drawn with all the others by Canvas.flush_trees, where its trunk has open ground)."""
    rng = cv.rng
    r = r or float(rng.uniform(1.8, 4.5))
    if conifer:
        cv.pending_trees.append((x, y, r * 0.7, r * rng.uniform(3.5, 5.0), 1.0))
        cv.pending_tints.append(tree_tint(rng, look) * 0.5)
    else:
        cv.pending_trees.append((x, y, r, r * rng.uniform(1.8, 3.0), 0.0))
        cv.pending_tints.append(tree_tint(rng, look))
    return True


def tree_cluster(cv: Canvas, look: Look, cx: float, cy: float, n: int, spread: float, conifer: float = 0.0) -> None:
    for _ in range(n):
        p = cv.rng.normal(0, spread, 2)
        tree(cv, look, cx + p[0], cy + p[1], conifer=cv.rng.random() < conifer)


def tree_row(cv: Canvas, look: Look, p0, p1, spacing: float, r: float, jitter: float = 0.3,
             conifer: bool = False) -> None:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = int(np.linalg.norm(p1 - p0) // spacing)
    for i in range(n + 1):
        if cv.rng.random() < 0.9:
            p = p0 + (p1 - p0) * (i / max(n, 1)) + cv.rng.normal(0, jitter, 2)
            tree(cv, look, p[0], p[1], r * cv.rng.uniform(0.8, 1.2), conifer)


def people(cv: Canvas, cx: float, cy: float, n: int, spread: float) -> None:
    """``n`` people around (cx, cy); none coarser than 0.6 m/px, where a person is under a pixel and not in the
    truth either."""
    if cv.mpp > 0.6:
        return
    for _ in range(n):
        p = cv.rng.normal(0, spread, 2)
        cv.person(cx + p[0], cy + p[1], _tint(CLOTHES[int(cv.rng.integers(0, len(CLOTHES)))]))


def road(cv: Canvas, pts, width: float, material: str = "asphalt", marked: bool = True, label: str = "road",
         kerb: str | None = None) -> None:
    pts = np.asarray(pts, dtype=np.float64)
    if kerb:
        cv.fill(ribbon(pts, width + 3.0), kerb, "road", 0.0)
    cv.fill(ribbon(pts, width), material, label, 0.0)
    if marked and width >= 5:
        cv.line_paint(pts, 0.15, dash_m=3.0)
        if width >= 9:
            for side in (-1, 1):
                d = np.gradient(pts, axis=0)
                d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
                cv.line_paint(pts + side * np.stack([-d[:, 1], d[:, 0]], 1) * (width / 2 - 0.4), 0.12)


def wiggle(rng, p0, p1, n: int, amp: float) -> np.ndarray:
    """A gently curving polyline from p0 to p1 (a river, a track)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    t = np.linspace(0, 1, n)[:, None]
    d = p1 - p0
    nrm = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-9)
    off = np.zeros(n)
    for k in (1, 2, 3):
        off += amp / k * rng.normal() * np.sin(k * math.pi * t[:, 0] + rng.uniform(0, math.pi))
    return p0 + d * t + nrm * off[:, None]


def reserve_pads(cv: Canvas, avoid: Callable[[float, float, float], bool] | None = None) -> None:
    """Pick the canvas's ``n_pads`` pad sites away from the border and from each other (and, if given, where
    avoid() is False). Layouts call it before drawing obstacles; a second call (a mixer's second place) keeps
    the sites already chosen."""
    if cv.pads_reserved:
        return  # sites are chosen once, before anything is drawn around them
    cv.pads_reserved = True
    w, h = cv.ext
    n = cv.n_pads
    rr = pad_size(cv.mpp, min(w, h)) * 0.75 + clearance(cv.mpp, min(w, h))
    for attempt in range(1000):
        if len(cv.reserved) >= n or (attempt >= 600 and len(cv.reserved) >= 2):
            break
        x, y = cv.rng.uniform(rr, w - rr), cv.rng.uniform(rr, h - rr)
        if any(math.hypot(x - a, y - b) < 2 * rr + 0.5 for a, b, _ in cv.reserved):
            continue
        if avoid is not None and avoid(x, y, rr) and attempt < 700:
            continue  # late on, a site anywhere: the water that would cover it is then left out
        cv.reserved.append((x, y, rr))


def pad_size(mpp: float, extent_m: float) -> float:
    """Pad side [m]: a few metres at drone resolution, a helipad's 20-30 m at satellite resolution; never more
    than a tenth of a small scene."""
    return float(min(max(3.0, 14 * mpp), 30.0, max(1.2, extent_m / 10)))


def clearance(mpp: float, extent_m: float) -> float:
    """Open ground kept around a pad [m]."""
    return float(min(max(2.0, 5 * mpp), max(0.8, extent_m / 14)))


def draw_pads(cv: Canvas, apron: str, apron_label: str) -> list[tuple[float, float]]:
    """The pads on their aprons, drawn last; returns their centres (the UAVs' homes)."""
    out = []
    size = pad_size(cv.mpp, min(cv.ext))
    for x, y, rr in cv.reserved:
        if cv.rng.random() < 0.3:  # sometimes a gravel or concrete apron; mostly the pad sits on the ground
            cv.fill(blob(cv.rng, x, y, size * 0.95, 0.05, 20), apron, apron_label, 0.0, blocking=False, force=True)
        sq = rect(x, y, size, size, cv.rng.uniform(0, math.pi / 2) * (cv.rng.random() < 0.5))
        cv.fill(sq, "concrete", "landing_pad", 0.0, blocking=False, force=True)
        t = np.linspace(0, 2 * math.pi, 25)
        cv.line_paint(np.stack([x + size * 0.36 * np.cos(t), y + size * 0.36 * np.sin(t)], 1), size * 0.05,
                      (0.95, 0.85, 0.15), 0.95)
        hw = size * 0.16
        for xs in (-hw, hw):
            cv.line_paint(np.array([[x + xs, y - hw * 1.4], [x + xs, y + hw * 1.4]]), size * 0.06)
        cv.line_paint(np.array([[x - hw, y], [x + hw, y]]), size * 0.06)
        out.append((x, y))
    return out


# ---------------------------------------------------------------------------------------------- layouts
def _grid(cv: Canvas, block_u: tuple[float, float], block_v: tuple[float, float], street: float):
    """A rotated street grid covering the image: (frame, list of block rectangles in frame coordinates)."""
    rng = cv.rng
    w, h = cv.ext
    theta = float(rng.uniform(-math.pi / 4, math.pi / 4)) if rng.random() < 0.7 else 0.0
    fr = Frame(w / 2 + rng.uniform(-20, 20), h / 2 + rng.uniform(-20, 20), theta)
    half = math.hypot(w, h) / 2 + 40
    us, u = [], -half
    while u < half:
        bu = rng.uniform(*block_u)
        us.append((u, u + bu))
        u += bu + street
    vs, v = [], -half
    while v < half:
        bv = rng.uniform(*block_v)
        vs.append((v, v + bv))
        v += bv + street
    blocks = [(a, c, b, d) for a, b in us for c, d in vs]  # (u0, v0, u1, v1)
    return fr, blocks, us, vs, half


def _streets(cv: Canvas, fr: Frame, us, vs, half: float, width: float, material="asphalt", kerb="concrete",
             marked=True):
    for _, b in us:
        u = b + width / 2
        road(cv, fr([[u, -half], [u, half]]), width, material, marked, kerb=kerb)
    for _, d in vs:
        v = d + width / 2
        road(cv, fr([[-half, v], [half, v]]), width, material, marked, kerb=kerb)


def _inside(cv: Canvas, pts) -> bool:
    return cv.visible(np.asarray(pts), margin_m=5.0)


def roof_tone(rng) -> np.ndarray:
    """A flat roof's own tone: membranes from white to near black, some beige or green-grey."""
    kind = rng.random()
    if kind < 0.2:
        return np.full(3, rng.uniform(0.12, 0.25))  # white membrane
    if kind < 0.35:
        return np.full(3, -rng.uniform(0.1, 0.3))  # dark
    if kind < 0.5:
        return np.array([0.06, 0.03, -0.04]) * rng.uniform(0.5, 1.5)  # beige
    return np.array([rng.normal(0, 0.04)] * 3) + rng.normal(0, 0.015, 3)


def house(cv: Canvas, fr: Frame, cu: float, cv_: float, length: float, width: float, ang: float, snow: bool = False,
          mats=("roof_tile", "roof_slate", "roof_metal", "roof_tile")) -> bool:
    rng = cv.rng
    roof = str(rng.choice(["gable", "gable", "hip", "flat"], p=[0.45, 0.0, 0.4, 0.15]))
    mat = "roof_snow" if snow and roof != "flat" else str(rng.choice(mats))
    if roof == "flat":
        mat = "roof_snow" if snow else str(rng.choice(["roof_flat", "roof_bitumen"]))
    tint = np.array([rng.normal(0, 0.03), rng.normal(0, 0.025), rng.normal(0, 0.025)])
    c = fr(rect(cu, cv_, length, width, ang))
    return cv.building(c, float(rng.uniform(2.8, 6.5)), roof, mat, "building", tint, float(rng.uniform(22, 40)))


def suburb(cv: Canvas, rng, look: Look, snow: bool = False) -> dict:
    reserve_pads(cv)
    ground = "snow" if snow else ("grass_dry" if look.season == "summer" and rng.random() < 0.3 else "lawn")
    cv.ground("grass", ground)
    fr, blocks, us, vs, half = _grid(cv, (70, 130), (45, 65), 11)
    road_mat = "asphalt" if not snow else "snow_trodden"
    _streets(cv, fr, us, vs, half, 7.5, road_mat, "concrete" if not snow else "snow", marked=not snow)
    n_pool = 0
    for u0, v0, u1, v1 in blocks:
        if not _inside(cv, fr([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])):
            continue
        if rng.random() < 0.06:  # a park: lawn, trees in clusters, a path
            cv.fill(fr(rect((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0, v1 - v0)), ground, "grass")
            for _ in range(int(rng.integers(2, 6))):
                c = fr([[rng.uniform(u0, u1), rng.uniform(v0, v1)]])[0]
                tree_cluster(cv, look, c[0], c[1], int(rng.integers(3, 10)), 6.0, 0.3 if snow else 0.1)
            people(cv, *fr([[(u0 + u1) / 2, (v0 + v1) / 2]])[0], int(rng.integers(0, 6)), 10)
            continue
        lot_w = rng.uniform(14, 24)
        vm = (v0 + v1) / 2
        for row, (va, vb) in enumerate(((v0, vm), (vm, v1))):
            u = u0
            while u + lot_w <= u1:
                lw = lot_w * rng.uniform(0.85, 1.15)
                street_side = va if row == 0 else vb
                depth = vb - va
                hl, hw = rng.uniform(8, 14), rng.uniform(8, 11)
                setback = rng.uniform(4, 8)
                hc = street_side + (setback + hw / 2) * (1 if row == 0 else -1)
                house(cv, fr, u + lw / 2, hc, hl, hw, 0.0, snow)
                dx = u + lw / 2 + (hl / 2 + 1.8) * (1 if rng.random() < 0.5 else -1)
                if abs(dx - (u + lw / 2)) < lw / 2 - 1.0:
                    drive_end = street_side + (setback + 5.0) * (1 if row == 0 else -1)
                    cv.fill(fr(rect(dx, (street_side + drive_end) / 2, 3.0, setback + 5.0)),
                            "snow_trodden" if snow else str(rng.choice(["concrete", "paving", "asphalt_old"])),
                            "road")
                    if rng.random() < 0.6:
                        vehicle(cv, *fr([[dx, (street_side + drive_end) / 2]])[0], fr.theta + math.pi / 2,
                                str(rng.choice(["car", "car", "van", "pickup"])))
                back = street_side + (setback + hw + rng.uniform(3, 6)) * (1 if row == 0 else -1)
                if not snow and rng.random() < 0.3 and depth > 24:
                    pl, pw = rng.uniform(6, 10), rng.uniform(3.5, 5)
                    cc = back + (pw / 2 + 1) * (1 if row == 0 else -1)
                    cv.fill(fr(rect(u + lw / 2 + rng.uniform(-2, 2), cc, pl + 2.0, pw + 2.0)), "paving", None, 0.0,
                            blocking=False)
                    n_pool += cv.fill(fr(rect(u + lw / 2 + rng.uniform(-1, 1), cc, pl, pw)), "pool", "water", 0.0)
                for _ in range(int(rng.integers(0, 4))):
                    p = fr([[rng.uniform(u + 1, u + lw - 1), rng.uniform(min(back, street_side), max(back, vb if row
                                                                                                   == 0 else va))]])[0]
                    tree(cv, look, p[0], p[1], conifer=snow and rng.random() < 0.6)
                hedge = fr(ribbon([[u, va + setback], [u, vb - 1]], 0.9))
                if rng.random() < (0.12 if snow else 0.4) and cv.ground_clear(hedge):  # a hedge on the lot line
                    cv.fill(hedge, "hedge", "vegetation", 1.3)
                if rng.random() < 0.1:
                    sc = fr(rect(u + lw - 2.5, (vb if row == 0 else va) - 2.5 * (1 if row == 0 else -1), 3.0, 2.4))
                    cv.building(sc, 2.2, "gable", "roof_metal" if not snow else "roof_snow", "shed")
                if rng.random() < 0.08:
                    people(cv, *fr([[u + lw / 2, back]])[0], int(rng.integers(1, 4)), 2.5)
                u += lw
        # street trees and kerbside cars
        if rng.random() < 0.5:
            tree_row(cv, look, fr([[u0 + 4, v0 - 1.5]])[0], fr([[u1 - 4, v0 - 1.5]])[0], 12, 2.5, conifer=snow)
        for vside in (v0 - 2.6, v1 + 2.6):
            if rng.random() < 0.4:
                park_row(cv, fr([[u0 + 3, vside]])[0], fr.theta, int((u1 - u0 - 6) // 6.5), 6.5,
                         fr.theta, 0.3)
    return {"targets": ["building", "water" if n_pool else "vehicle", "person"], "profile": "suburb"}


def city(cv: Canvas, rng, look: Look) -> dict:
    reserve_pads(cv)
    cv.ground("road", "asphalt")
    fr, blocks, us, vs, half = _grid(cv, (60, 130), (50, 110), 16)
    _streets(cv, fr, us, vs, half, 12.0, "asphalt", "concrete")
    for u0, v0, u1, v1 in blocks:
        if not _inside(cv, fr([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])):
            continue
        kind = rng.random()
        cv.fill(fr(rect((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0 + 4, v1 - v0 + 4)), "concrete", "road", 0.0)
        if kind < 0.1:  # park
            cv.fill(fr(rect((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0, v1 - v0)), "lawn", "grass")
            for _ in range(int(rng.integers(3, 8))):
                c = fr([[rng.uniform(u0, u1), rng.uniform(v0, v1)]])[0]
                tree_cluster(cv, look, c[0], c[1], int(rng.integers(3, 9)), 5.0)
            people(cv, *fr([[(u0 + u1) / 2, (v0 + v1) / 2]])[0], int(rng.integers(2, 12)), 12)
            continue
        if kind < 0.22:  # surface car park
            cv.fill(fr(rect((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0, v1 - v0)), "asphalt_old", "parking_lot")
            v = v0 + 3
            while v + 5 < v1:
                for u in np.arange(u0 + 1.5, u1 - 1.5, 2.6):
                    cv.line_paint(fr([[u, v - 2.5], [u, v + 2.5]]), 0.12)
                park_row(cv, fr([[u0 + 2.8, v]])[0], fr.theta, int((u1 - u0 - 3) // 2.6), 2.6,
                         fr.theta + math.pi / 2, 0.7)
                v += 13
            continue
        # perimeter block: buildings along the edge, a courtyard inside
        depth = rng.uniform(12, 20)
        for side in range(4):
            if side in (0, 1):  # along u
                vv = v0 + depth / 2 if side == 0 else v1 - depth / 2
                u = u0
                while u < u1 - 6:
                    seg = min(rng.uniform(12, 35), u1 - u)
                    c = fr(rect(u + seg / 2, vv, seg, depth))
                    cv.building(c, float(rng.uniform(9, 40)), "flat", str(rng.choice(
                        ["roof_flat", "roof_bitumen", "roof_metal", "roof_flat", "roof_tile", "gravel"])), "building",
                        roof_tone(rng))
                    if rng.random() < 0.12:
                        cv.fill(fr(rect(u + seg / 2, vv, seg * 0.6, depth * 0.5)), "solar", "solar_panel", None)
                    u += seg
            else:
                uu = u0 + depth / 2 if side == 2 else u1 - depth / 2
                c = fr(rect(uu, (v0 + v1) / 2, depth, v1 - v0 - 2 * depth))
                cv.building(c, float(rng.uniform(9, 30)), "flat", str(rng.choice(["roof_flat", "roof_bitumen"])),
                            "building", roof_tone(rng))
        inner = fr(rect((u0 + u1) / 2, (v0 + v1) / 2, max(u1 - u0 - 2 * depth, 1), max(v1 - v0 - 2 * depth, 1)))
        court = str(rng.choice(["lawn", "paving", "concrete", "paving", "gravel"]))
        cv.fill(inner, court, "grass" if court == "lawn" else "road", 0.0)  # a paved court is walkway
        c = inner.mean(axis=0)
        tree_cluster(cv, look, c[0], c[1], int(rng.integers(0, 4)), 4.0)
        for vside in (v0 - 3.5, v1 + 3.5):
            park_row(cv, fr([[u0 + 2, vside]])[0], fr.theta, int((u1 - u0 - 4) // 6.2), 6.2, fr.theta, 0.55)
        people(cv, *fr([[(u0 + u1) / 2, v0 - 1.2]])[0], int(rng.integers(0, 5)), 8)
    # traffic on the carriageways
    for a, b in us[:: max(1, len(us) // 6)]:
        for _ in range(int(rng.integers(1, 5))):
            p = fr([[b + 6 + rng.choice([-2.0, 2.0]), rng.uniform(-half, half)]])[0]
            vehicle(cv, p[0], p[1], fr.theta + math.pi / 2, str(rng.choice(["car", "car", "car", "bus", "van"])))
    return {"targets": ["vehicle", "person", "building"], "profile": "city"}


def industrial(cv: Canvas, rng, look: Look) -> dict:
    reserve_pads(cv)
    cv.ground("soil", str(rng.choice(["gravel", "soil_dry", "concrete"])))
    fr, blocks, us, vs, half = _grid(cv, (110, 220), (90, 170), 18)
    _streets(cv, fr, us, vs, half, 10.0, "asphalt", None)
    for u0, v0, u1, v1 in blocks:
        if not _inside(cv, fr([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])):
            continue
        cv.fill(fr(rect((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0, v1 - v0)), "concrete", "parking_lot")
        kind = rng.random()
        wl, ww = (u1 - u0) * rng.uniform(0.45, 0.7), (v1 - v0) * rng.uniform(0.35, 0.55)
        wc = (u0 + wl / 2 + 5, v0 + ww / 2 + 5)
        cv.building(fr(rect(wc[0], wc[1], wl, ww)), float(rng.uniform(7, 14)), str(rng.choice(["flat", "gable"])),
                    str(rng.choice(["roof_metal", "roof_metal", "roof_flat"])), "building",
                    np.array([rng.normal(0, 0.04), rng.normal(0, 0.04), rng.normal(0.0, 0.06)]), 6.0)
        dock_v = v0 + ww + 5
        cv.fill(fr(rect(wc[0], dock_v + 4, wl, 8)), "concrete", "loading_dock")
        for i in range(int(wl // 4.5)):
            if rng.random() < 0.45:
                p = fr([[u0 + 5 + 2.2 + i * 4.5, dock_v + 7.5]])[0]
                vehicle(cv, p[0], p[1], fr.theta + math.pi / 2, "truck")
        if kind < 0.5:  # container yard
            cu, cvv = wc[0] + wl / 2 + 6, v0 + 6
            for row in range(int((v1 - v0 - 12) // 6)):
                for col in range(int((u1 - cu - 4) // 13)):
                    if rng.random() < 0.8:
                        colr = [(0.7, 0.15, 0.1), (0.15, 0.3, 0.55), (0.2, 0.45, 0.25), (0.85, 0.55, 0.1),
                                (0.75, 0.75, 0.72), (0.45, 0.25, 0.15)][int(rng.integers(0, 6))]
                        c = fr(rect(cu + col * 13 + 6.1, cvv + row * 6 + 1.22, 12.2, 2.44))
                        if cv.box_thing(c, 2.6 * int(rng.integers(1, 4)), "paint", "container", _tint(colr), None,
                                        0.02):
                            cv.stripes(c, fr.theta + math.pi / 2, 0.3, 0.08)
        elif kind < 0.8:  # tank farm
            for i in range(int(rng.integers(2, 7))):
                p = fr([[rng.uniform(wc[0] + wl / 2 + 12, u1 - 10), rng.uniform(v0 + 10, v1 - 10)]])[0]
                cv.disk_thing(p[0], p[1], float(rng.uniform(4, 11)), float(rng.uniform(6, 14)), "roof_metal", "tank")
        else:  # staff car park and a solar field
            for k in range(3):
                park_row(cv, fr([[wc[0] + wl / 2 + 8, v0 + 6 + k * 7]])[0], fr.theta, int((u1 - wc[0] - wl / 2 - 12)
                                                                                         // 2.6), 2.6,
                         fr.theta + math.pi / 2, 0.6)
            for k in range(4):
                c = fr(rect((wc[0] + wl / 2 + u1) / 2, v1 - 10 - k * 6, (u1 - wc[0] - wl / 2) * 0.7, 3.2))
                if cv.fill(c, "solar", "solar_panel", 1.2):
                    cv.stripes(c, fr.theta, 1.0, 0.12, 0.92)
        people(cv, *fr([[wc[0], dock_v + 2]])[0], int(rng.integers(0, 5)), 6)
    return {"targets": ["container", "vehicle", "tank", "building"], "profile": "industrial estate"}


def farmland(cv: Canvas, rng, look: Look) -> dict:
    reserve_pads(cv)
    cv.ground("grass", "grass" if look.season != "winter" else "grass_dry")
    w, h = cv.ext
    fr, blocks, us, vs, half = _grid(cv, (120, 400), (90, 300), 6)
    _streets(cv, fr, us[::2], vs[::2], half, 3.5, "soil", None, False)
    for u0, v0, u1, v1 in blocks:
        if not _inside(cv, fr([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])):
            continue
        c = fr(rect((u0 + u1) / 2, (v0 + v1) / 2, u1 - u0 - 2, v1 - v0 - 2))
        kind = rng.random()
        if kind < 0.7:
            mat = str(rng.choice(["crop", "crop_ripe", "ploughed", "crop"] if look.season != "winter" else
                                 ["ploughed", "soil", "crop"]))
            if cv.fill(c, mat, "crop_field"):
                cv.stripes(c, fr.theta + (math.pi / 2 if rng.random() < 0.5 else 0.0), rng.uniform(0.6, 0.9),
                           0.14 if mat != "crop_ripe" else 0.06)
                if rng.random() < 0.5:  # tramlines
                    cv.stripes(c, fr.theta, 18.0, 0.05, 0.04)
        elif kind < 0.85:  # pasture with animals
            cv.fill(c, "grass", "grass")
            for _ in range(int(rng.integers(0, 12))):
                p = fr([[rng.uniform(u0 + 5, u1 - 5), rng.uniform(v0 + 5, v1 - 5)]])[0]
                cv.disk_thing(p[0], p[1], 0.8, 1.4, "cloth", "animal", _tint((0.75, 0.70, 0.62)))
        else:
            cv.fill(c, "scrub", "vegetation")
            tree_cluster(cv, look, *c.mean(axis=0), int(rng.integers(5, 20)), 12)
        if rng.random() < 0.45:  # hedgerow with trees along the field edge
            edge = fr([[u0, v0 - 1], [u1, v0 - 1]])
            cv.fill(ribbon(edge, 2.0), "hedge", "vegetation", 2.0)
            if rng.random() < 0.5:
                tree_row(cv, look, edge[0], edge[1], rng.uniform(15, 40), 4.0, 2.0)
    # farmstead
    for _ in range(max(1, int(w * h / 250000))):
        cx, cy = rng.uniform(0.1, 0.9) * w, rng.uniform(0.1, 0.9) * h
        cv.fill(blob(rng, cx, cy, 28, 0.2), "gravel", "soil")
        cv.building(rect(cx - 8, cy - 5, 14, 10, fr.theta), 4.5, "gable", "roof_tile", "building")
        cv.building(rect(cx + 12, cy + 6, 28, 14, fr.theta), 5.0, "gable", "roof_metal", "shed")
        cv.disk_thing(cx - 12, cy + 12, 3.0, 12.0, "roof_metal", "tank")
        vehicle(cv, cx + 2, cy - 10, fr.theta, "tractor")
        tree_cluster(cv, look, cx - 20, cy - 15, 5, 5)
    if rng.random() < 0.5:
        px, py = rng.uniform(0.2, 0.8) * w, rng.uniform(0.2, 0.8) * h
        cv.fill(blob(rng, px, py, rng.uniform(10, 30), 0.3), "water_murky", "water")
    return {"targets": ["crop_field", "animal", "vehicle"], "profile": "farmland"}


def forest(cv: Canvas, rng, look: Look) -> dict:
    w, h = cv.ext
    cv.ground("vegetation", "forest_floor")
    river = wiggle(rng, (rng.uniform(0, w), -20), (rng.uniform(0, w), h + 20), 60, 0.25 * w)
    rw = rng.uniform(6, 25)
    slack = rw / 2 + 8 + float(np.linalg.norm(river[1] - river[0]))
    reserve_pads(cv, lambda x, y, rr: float(np.min(np.hypot(river[:, 0] - x, river[:, 1] - y))) < slack + rr)
    n_clear = int(rng.integers(1, 4) * max(1.0, w * h / 250000))
    clearings = [(rng.uniform(0, w), rng.uniform(0, h), rng.uniform(10, 40)) for _ in range(n_clear)]
    for x, y, rr in cv.reserved:
        clearings.append((x, y, rr + rng.uniform(3, 15)))
    mean_r = 3.0
    n = int(w * h / (math.pi * mean_r ** 2) * 0.9)
    conif = rng.uniform(0.1, 0.9)
    xs, ys = rng.uniform(0, w, n), rng.uniform(0, h, n)
    keep = np.ones(n, bool)
    for cx, cy, r in clearings:
        keep &= (xs - cx) ** 2 + (ys - cy) ** 2 > r * r
    xs, ys = xs[keep], ys[keep]
    con = rng.random(len(xs)) < conif
    rs = rng.uniform(2.0, 4.0, len(xs)) * np.where(con, 0.7, 1.0)
    hs = rs * np.where(con, rng.uniform(5.0, 7.0, len(xs)), rng.uniform(1.8, 3.0, len(xs)))
    tints = np.array([tree_tint(rng, look) * (0.5 if c else 1.0) for c in con]).reshape(-1, 3)
    cv.canopy(xs, ys, rs, hs, con, tints)
    cv.fill(ribbon(river, rw + 8), "sand_wet", "soil", 0.0, blocking=False, force=True)
    cv.fill(ribbon(river, rw), "water", "water", 0.0, force=True)
    track = wiggle(rng, (-20, rng.uniform(0, h)), (w + 20, rng.uniform(0, h)), 40, 0.2 * h)
    road(cv, track, 4.0, "gravel", False)
    clearing_mat = str(rng.choice(["grass_dry", "scrub", "grass"])) if look.season != "winter" else "snow_trodden"
    for cx, cy, r in clearings:
        c = blob(rng, cx, cy, r, 0.25)
        cv.fill(c, clearing_mat, "vegetation" if clearing_mat == "scrub" else "grass", 0.0, blocking=False, force=True)
        if rng.random() < 0.4 and r > 20:
            cv.building(rect(cx + r * 0.3, cy, 8, 6, rng.uniform(0, math.pi)), 3.0, "gable", "roof_metal", "shed")
        people(cv, cx, cy, int(rng.integers(0, 4)), r * 0.3)
    stand = np.isin(cv.mat, [MAT["forest_floor"], MAT["crown"], MAT["conifer"], MAT["bare_tree"]])
    for poly in mask_polygons(stand, cv.mpp, min_area_px=30):
        cv.record("tree", poly, 20.0, stand=True)  # the stand: crowns and the gaps between them; clearings, river cut out
    return {"targets": ["person", "water", "tree"], "profile": "forest"}


def coast(cv: Canvas, rng, look: Look) -> dict:
    w, h = cv.ext
    cv.ground("soil", "sand")
    shore_x = rng.uniform(0.4, 0.6) * w if w > 120 else rng.uniform(0.55, 0.7) * w
    shore = wiggle(rng, (shore_x, -50), (shore_x, h + 50), 40, 0.08 * w)
    wet = min(12.0, 0.1 * w)  # the wet-sand band; narrower in a small (drone) scene
    reserve_pads(cv, lambda x, y, rr: x > float(np.interp(y, shore[:, 1], shore[:, 0])) - wet - 2 - rr - 0.05 * w)
    sea = np.concatenate([shore, [[w + 50, h + 50], [w + 50, -50]]])
    cv.fill(np.concatenate([shore + [-wet, 0], [[w + 50, h + 50], [w + 50, -50]]]), "sand_wet", "soil", 0.0,
            blocking=True)
    cv.fill(sea, "water", "water", 0.0)
    # promenade, hotels and the town behind the beach
    prom = shore + [-rng.uniform(40, 70), 0]
    road(cv, prom, 9.0, "asphalt", True, kerb="paving")
    y = -10.0
    while y < h + 10:
        seg = rng.uniform(18, 45)
        x = float(np.interp(y, prom[:, 1], prom[:, 0])) - 16 - rng.uniform(0, 10)
        cv.building(rect(x - 10, y + seg / 2, 20, seg * 0.8, math.pi / 2), float(rng.uniform(8, 30)),
                    "flat", str(rng.choice(["roof_flat", "roof_tile", "roof_flat"])), "building")
        y += seg
    back = np.concatenate([prom + [-60, 0], [[-50, h + 50], [-50, -50]]])
    cv.fill(back, "lawn", "grass", 0.0, blocking=False)
    for _ in range(int(w * h / 4000) if shore_x > 110 else 0):
        x, y = rng.uniform(-20, shore_x - 100), rng.uniform(0, h)
        house(cv, Frame(0, 0), x, y, rng.uniform(8, 14), rng.uniform(7, 10), rng.uniform(-0.2, 0.2))
    tree_row(cv, look, prom[0] + [6, 0], prom[-1] + [6, 0], 10, 2.2)
    # beach life
    for _ in range(int(h / 8)):
        y = rng.uniform(0, h)
        x = float(np.interp(y, shore[:, 1], shore[:, 0])) - rng.uniform(4, 35)
        people(cv, x, y, int(rng.integers(1, 4)), 1.5)
    # marina: piers with boats
    my = rng.uniform(0.2, 0.8) * h
    mx = float(np.interp(my, shore[:, 1], shore[:, 0]))
    cv.fill(rect(mx + 40, my - 60, 90, 6), "concrete", "pier", 0.0, blocking=True)  # breakwater
    for k in range(int(rng.integers(2, 6))):
        py = my + k * 26
        length = rng.uniform(30, 70)
        if not cv.fill(rect(mx + length / 2, py, length, 2.5), "wood", "pier", 0.3, blocking=True):
            continue  # no pier across a pad, and no boats moored to a pier that is not there
        for side in (-1, 1):
            for j in range(int(length // 5)):
                if rng.random() < 0.6:
                    bl = rng.uniform(5, 10)
                    bx, by = mx + 4 + j * 5, py + side * (bl / 2 + 1.5)
                    ang = math.pi / 2 + (math.pi if side < 0 else 0.0)
                    boat(cv, bx, by, bl, ang)
    for _ in range(int(rng.integers(1, 6))):
        y = rng.uniform(0, h)
        x = float(np.interp(y, shore[:, 1], shore[:, 0])) + rng.uniform(60, 300)
        bl = rng.uniform(5, 12)
        boat(cv, x, y, bl, rng.uniform(0, 2 * math.pi))
    return {"targets": ["person", "boat", "water"], "profile": "coast"}


def desert(cv: Canvas, rng, look: Look) -> dict:
    reserve_pads(cv)
    w, h = cv.ext
    cv.ground("soil", "desert")
    cv.stripes(np.array([[0, 0], [w, 0], [w, h], [0, h]]), rng.uniform(0, math.pi), rng.uniform(3, 8), 0.04)
    fr, blocks, us, vs, half = _grid(cv, (40, 90), (40, 90), 8)
    _streets(cv, fr, us, vs, half, 6.0, "soil_dry", None, False)
    for u0, v0, u1, v1 in blocks:
        if not _inside(cv, fr([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])) or rng.random() < 0.15:
            continue
        nu, nv = int(rng.integers(1, 4)), int(rng.integers(1, 3))
        cu, cvv = (u1 - u0) / nu, (v1 - v0) / nv
        for i in range(nu):
            for j in range(nv):
                a, b = u0 + i * cu, v0 + j * cvv
                wall = fr([[a + 1, b + 1], [a + cu - 1, b + 1], [a + cu - 1, b + cvv - 1], [a + 1, b + cvv - 1],
                           [a + 1, b + 1]])
                for p0, p1 in zip(wall[:-1], wall[1:]):
                    cv.fill(ribbon([p0, p1], 0.5), "roof_mud", "wall", 2.4)
                cv.fill(fr(rect(a + cu / 2, b + cvv / 2, cu - 3, cvv - 3)), "soil_dry", "soil", 0.0)
                hl, hw = (cu - 4) * rng.uniform(0.4, 0.8), (cvv - 4) * rng.uniform(0.4, 0.8)
                cv.building(fr(rect(a + 2 + hl / 2, b + 2 + hw / 2, hl, hw)), float(rng.uniform(3, 8)), "flat",
                            str(rng.choice(["roof_mud", "roof_flat", "roof_mud"])), "building")
                if rng.random() < 0.3:
                    p = fr([[a + 2 + hl * 0.7, b + 2 + hw * 0.3]])[0]
                    cv.disk_thing(p[0], p[1], 0.7, rng.uniform(3, 8) + 1.0, "roof_metal", "tank")
                if rng.random() < 0.4:
                    p = fr([[a + cu - 4, b + cvv - 4]])[0]
                    cv.crown(p[0], p[1], rng.uniform(2.5, 4), rng.uniform(6, 10), "crown", np.array([0.05, 0.04, 0]),
                             "tree", 0.5)
                if rng.random() < 0.3:
                    p = fr([[a + cu / 2, b - 2.5]])[0]
                    vehicle(cv, p[0], p[1], fr.theta, str(rng.choice(["pickup", "car", "truck"])))
                if rng.random() < 0.15:
                    people(cv, *fr([[a + cu / 2, b + cvv - 3]])[0], int(rng.integers(1, 4)), 2)
    return {"targets": ["building", "vehicle", "person"], "profile": "desert"}


def winter(cv: Canvas, rng, look: Look) -> dict:
    look.season = "winter"
    info = suburb(cv, rng, look, snow=True)
    w, h = cv.ext
    for _ in range(max(1, int(w * h / 200000))):
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        r = rng.uniform(12, 40)
        ring = blob(rng, cx, cy, r + 6, 0.2)
        if not cv.ground_clear(ring):
            continue  # a pond only where nothing stands
        cv.fill(ring, "snow_trodden", "grass", 0.0, blocking=False)
        if cv.fill(blob(rng, cx, cy, r, 0.2), "ice", "water", 0.0):
            people(cv, cx, cy, int(rng.integers(2, 12)), r * 0.4)
    info["targets"] = ["person", "building", "vehicle"]
    info["profile"] = "winter village"
    return info


def disaster(cv: Canvas, rng, look: Look) -> dict:
    base = suburb if rng.random() < 0.6 else city
    base(cv, rng, look)
    cv.flush_trees()
    w, h = cv.ext
    wind = rng.uniform(0, 2 * math.pi)
    # damage: turn buildings into collapsed structures, strew debris, light fires
    n_dmg = 0
    for ob in list(cv.objects):
        if ob.label != "building" or rng.random() > 0.45:
            continue
        c = ob.polygon.mean(axis=0)
        size = float(min(np.linalg.norm(ob.polygon[1] - ob.polygon[0]), np.linalg.norm(ob.polygon[3] - ob.polygon[0])))
        outline = spill(rng, ob.polygon, size * rng.uniform(0.1, 0.35))
        if cv.fill(outline, "rubble", "damaged_structure", float(rng.uniform(0.8, 3.0))):
            n_dmg += 1
            for _ in range(int(rng.integers(1, 4))):  # a surviving roof slab, tilted
                p = c + rng.normal(0, size * 0.2, 2)
                cv.fill(rect(p[0], p[1], size * rng.uniform(0.2, 0.5), size * rng.uniform(0.15, 0.4),
                             rng.uniform(0, math.pi)), str(rng.choice(["roof_tile", "roof_flat", "roof_slate"])),
                        None, float(rng.uniform(1.5, 3.5)), blocking=False)
            for _ in range(int(rng.integers(2, 8))):
                p = c + rng.normal(0, size * 0.7, 2)
                cv.fill(blob(rng, p[0], p[1], rng.uniform(0.8, 3.5), 0.6, 10), str(rng.choice(["rubble", "wood",
                                                                                               "ash"])),
                        "debris", float(rng.uniform(0.4, 1.5)))
            ob.label = "damaged_structure"  # the old footprint is recorded as damaged too
    for _ in range(int(rng.integers(2, 6) * max(1.0, w * h / 120000))):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        scorch = blob(rng, x, y, rng.uniform(4, 18), 0.5)
        if cv.fill(scorch, "ash", None, None, blocking=False, only=GROUND):
            cv.objects.insert(1, Obj("soil", scorch))  # burnt ground lies under everything standing on it
        fx, fy = x + rng.normal(0, 2), y + rng.normal(0, 2)
        if fire(cv, fx, fy, rng.uniform(1.0, 5.0)):
            length = min(rng.uniform(30, 120), 0.7 * max(w, h))
            for _try in range(4):  # a shorter plume when a long one would drift over a pad
                if cv.smoke_plume(fx, fy, wind + rng.normal(0, 0.15), length, max(4.0, length * rng.uniform(
                        0.2, 0.4)), rng.uniform(0.55, 0.9)):
                    break
                length *= 0.6
    for _ in range(int(rng.integers(3, 12))):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        people(cv, x, y, int(rng.integers(1, 5)), 3)
    for _ in range(int(rng.integers(1, 4))):  # fire engines where there is room on the ground
        for _try in range(20):
            x, y, a = rng.uniform(0, w), rng.uniform(0, h), rng.uniform(0, math.pi)
            if cv.ground_clear(rect(x, y, 11.5, 3.5, a)):
                vehicle(cv, x, y, a, "truck", _tint((0.8, 0.1, 0.08)))
                break
    return {"targets": ["person", "damaged_structure", "fire", "debris"], "profile": "disaster area",
            "avoid": ["smoke", "fire"]}


def mixer(cv: Canvas, rng, look: Look) -> dict:
    """A random mix: a second place drawn over a random part of a first."""
    names = [n for n in PLACES if n not in ("mixer", "disaster")]
    first, second = rng.choice(names, 2, replace=False)
    info = PLACES[str(first)](cv, rng, look)
    cv.flush_trees()
    w, h = cv.ext
    keep_mat, keep_h, keep_t = cv.mat.copy(), cv.h.copy(), cv.tint.copy()
    keep_d, keep_p, keep_s = cv.detail.copy(), cv.paint.copy(), cv.smoke.copy()
    n_before = len(cv.objects)
    info2 = PLACES[str(second)](cv, rng, look)
    cv.flush_trees()
    # the second place only inside a half-plane through the image: the first stays on the other side
    ang = rng.uniform(0, 2 * math.pi)
    nx, ny = math.cos(ang), math.sin(ang)
    off = rng.uniform(-0.2, 0.2) * math.hypot(w, h)
    yy, xx = np.mgrid[0:cv.height, 0:cv.width].astype(np.float32)
    side = ((xx + 0.5) * cv.mpp - w / 2) * nx + ((yy + 0.5) * cv.mpp - h / 2) * ny < off
    for now, old in ((cv.mat, keep_mat), (cv.h, keep_h), (cv.tint, keep_t), (cv.detail, keep_d),
                     (cv.paint, keep_p), (cv.smoke, keep_s)):
        now[side] = old[side]
    # truth: objects of the second place clipped to its half-plane (first place's objects to theirs)
    half_far = math.hypot(w, h) * 2
    cxy = np.array([w / 2, h / 2]) + np.array([nx, ny]) * off
    t = np.array([-ny, nx])
    second_side = np.array([cxy + t * half_far, cxy + t * half_far + np.array([nx, ny]) * half_far,
                            cxy - t * half_far + np.array([nx, ny]) * half_far, cxy - t * half_far])
    first_side = second_side - np.array([nx, ny]) * half_far
    out = []
    for k, ob in enumerate(cv.objects):
        keep_poly = first_side if k < n_before else second_side
        ob.polygon = _clip_convex(ob.polygon, keep_poly)
        if len(ob.polygon) >= 3:
            out.append(ob)
    cv.objects[:] = out
    info["targets"] = list(dict.fromkeys(info["targets"][:2] + info2["targets"][:2]))
    info["profile"] = f"{info['profile']} next to a {info2['profile']}"
    return info


def _clip_convex(poly: np.ndarray, clipper: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman clip of a polygon by a convex (counter-clockwise or clockwise) polygon."""
    out = [tuple(p) for p in poly]
    cl = np.asarray(clipper)
    area = np.sum(cl[:, 0] * np.roll(cl[:, 1], -1) - np.roll(cl[:, 0], -1) * cl[:, 1])
    sgn = 1.0 if area > 0 else -1.0
    for i in range(len(cl)):
        a, b = cl[i], cl[(i + 1) % len(cl)]
        if not out:
            break
        src, out = out, []

        def inside(p, a=a, b=b):
            return sgn * ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) >= 0

        for j, cur in enumerate(src):
            prev = src[j - 1]
            ci, pi = inside(cur), inside(prev)
            if ci != pi:
                dx, dy = cur[0] - prev[0], cur[1] - prev[1]
                ex, ey = b[0] - a[0], b[1] - a[1]
                den = ex * dy - ey * dx
                t = (ex * (a[1] - prev[1]) - ey * (a[0] - prev[0])) / den if den else 0.0
                out.append((prev[0] + t * dx, prev[1] + t * dy))
            if ci:
                out.append(cur)
    return np.array(out, dtype=np.float64).reshape(-1, 2)


PLACES: dict[str, Callable[..., dict]] = {
    "suburb": suburb, "city": city, "industrial": industrial, "farmland": farmland, "forest": forest,
    "coast": coast, "desert": desert, "winter": winter, "disaster": disaster, "mixer": mixer,
}
APRON = {"suburb": ("paving", "parking_lot"), "city": ("concrete", "parking_lot"),
         "industrial": ("concrete", "parking_lot"), "farmland": ("gravel", "soil"), "forest": ("gravel", "soil"),
         "coast": ("concrete", "parking_lot"), "desert": ("soil_dry", "soil"), "winter": ("snow_trodden", "grass"),
         "disaster": ("gravel", "soil"), "mixer": ("gravel", "soil")}
