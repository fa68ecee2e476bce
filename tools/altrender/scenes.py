"""Scene builders. Everything is laid out in metres as fractions of the scene extent plus
absolute object sizes, so a scene still works when --mpp changes its extent."""
import math

import numpy as np

from . import objects as O
from .core import circle, rect, segment_rect

# name: (default metres per pixel, width px, height px)
DEFAULTS = {
    "campus": (0.25, 1100, 850),
    "collapsed_mall": (0.05, 1000, 900),
    "depot": (0.2, 1100, 900),
    "harbour": (0.3, 1200, 900),
    "highway_crash": (0.1, 1200, 700),
    "orchard_solar": (0.45, 1200, 1000),
}
LOOKS = {
    "campus": dict(shadow=0.55, tree_colour=(0.19, 0.36, 0.13)),
    "collapsed_mall": dict(shadow=0.45, shadow_tint=[0.95, 0.97, 1.05]),
    "depot": dict(shadow=0.52),
    "harbour": dict(shadow=0.5, tree_colour=(0.17, 0.30, 0.14)),
    "highway_crash": dict(shadow=0.55, tree_colour=(0.24, 0.34, 0.12)),
    "orchard_solar": dict(shadow=0.52, tree_colour=(0.22, 0.38, 0.12), panel=(0.06, 0.09, 0.20)),
    "random": dict(shadow=0.55),
}


def blob(rng, cx, cy, r, rough=0.25, n=36, aspect=1.0, angle=0.0):
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    rr = np.ones(n)
    for k in range(2, 6):
        rr += rough / k * np.sin(k * a + rng.uniform(0, 6.3))
    x, y = r * rr * np.cos(a) * aspect, r * rr * np.sin(a)
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([cx + x * c - y * s, cy + x * s + y * c], 1)


def scatter(S, n, make, region=None, tries=None):
    got = 0
    for _ in range(tries or n * 12):
        if got >= n:
            break
        x, y = S.rand_point(region)
        if make(x, y) is not None:
            got += 1
    return got


def full(S):
    return rect(S.wm / 2, S.hm / 2, S.wm + 2, S.hm + 2)


def box_poly(x0, y0, x1, y1):
    return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], float)


def path(S, p0, p1, width, tex="concrete", label="road", **kw):
    return O.ground(S, label, segment_rect(p0, p1, width), tex, **kw)


# ============================================================================ campus
def campus(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "university campus with lawns, paths and flat-roofed halls"
    S.instruction = ("Survey the campus: photograph every person on the lawns and paths, inspect the "
                     "roofs of all buildings and return home.")
    O.ground(S, "grass", full(S), "lawn", stripe=round(r.uniform(2, 3.5), 1), angle=round(r.uniform(0, 3.1), 2))
    yr = H * 0.80
    O.road(S, (-5, yr), (W + 5, yr), 9.0, lanes=2, centre="double_yellow")
    xr = W * 0.12
    O.road(S, (xr, -5), (xr, yr), 7.0, lanes=2, centre="dashed")
    # parking south of the road
    pl = O.parking(S, W * 0.62, min(H - 9, yr + 16), rows=1, cols=max(4, int(W * 0.3 / 2.6)), fill=0.75)
    # footpaths and a plaza
    plaza = (W * 0.45, H * 0.42)
    path(S, (xr, H * 0.42), (W + 5, H * 0.42), 4.0, slab=1.5)
    path(S, (W * 0.45, -5), (W * 0.45, yr), 4.0, slab=1.5)
    path(S, (xr, H * 0.1), plaza, 3.0, slab=1.2)
    O.ground(S, "road", rect(*plaza, 34, 26, 0), "concrete", slab=2.0, tone=0.04)
    O.ground(S, "water", blob(r, plaza[0] + 4, plaza[1] + 2, 5.5, 0.2), "water",
             wind=1.0, deep=(0.10, 0.25, 0.30))
    # sports field with line markings
    fx0, fy0, fx1, fy1 = W * 0.66, H * 0.05, W * 0.96, H * 0.36
    O.ground(S, "grass", box_poly(fx0, fy0, fx1, fy1), "lawn", stripe=4.0, angle=0.0, hue=-0.04)
    wl = 0.15
    for seg in [((fx0 + 3, fy0 + 3), (fx1 - 3, fy0 + 3)), ((fx0 + 3, fy1 - 3), (fx1 - 3, fy1 - 3)),
                ((fx0 + 3, fy0 + 3), (fx0 + 3, fy1 - 3)), ((fx1 - 3, fy0 + 3), (fx1 - 3, fy1 - 3)),
                (((fx0 + fx1) / 2, fy0 + 3), ((fx0 + fx1) / 2, fy1 - 3))]:
        S.add(None, segment_rect(*seg, wl), "marking", layer=S.FLAT, truth=False, block=False,
              colour=(0.92, 0.93, 0.9))
    S.add(None, circle((fx0 + fx1) / 2, (fy0 + fy1) / 2, 0.15) , "marking", layer=S.FLAT, truth=False,
          block=False, colour=(0.92, 0.93, 0.9))
    # halls
    blocks = [(W * 0.28, H * 0.2), (W * 0.28, H * 0.62), (W * 0.62, H * 0.62), (W * 0.85, H * 0.62),
              (W * 0.55, H * 0.18), (W * 0.88, H * 0.88)]
    for (x, y) in blocks:
        for _ in range(6):
            L, Wd = r.uniform(25, 55), r.uniform(14, 24)
            b = O.building(S, x + r.normal(0, 3), y + r.normal(0, 3), L, Wd, r.choice([0, math.pi / 2]) + r.normal(0, 0.03),
                           height=r.uniform(8, 22), margin=3.0)
            if b is not None:
                break
    halls = sum(1 for it in S.items if it.label == "building")
    scatter(S, max(0, 7 - halls), lambda x, y: None if (fx0 - 25 < x < fx1 + 25 and fy0 - 25 < y < fy1 + 25) else
            O.building(S, x, y, r.uniform(22, 45), r.uniform(12, 20), r.choice([0, math.pi / 2]),
                       height=r.uniform(8, 20), margin=4.0), (0, 0, W, yr - 6), tries=200)
    scatter(S, 3, lambda x, y: None if (fx0 - 8 < x < fx1 + 8 and fy0 - 8 < y < fy1 + 8) else
            O.building(S, x, y, r.uniform(10, 16), r.uniform(8, 11), r.uniform(0, 3.14),
                       style="gable", height=r.uniform(5, 8), margin=4.0), (0, 0, W, yr - 6))
    # trees: avenues along the road and path, and groves
    for x in np.arange(6, W, r.uniform(9, 13)):
        O.tree(S, x, yr - 8.5, r.uniform(2.5, 4), margin=0.5)
    for y in np.arange(6, yr - 8, r.uniform(9, 12)):
        O.tree(S, xr - 7, y, r.uniform(2.2, 3.5), margin=0.5)
    for _ in range(6):
        gx, gy = S.rand_point((0, 0, W, yr - 10))
        scatter(S, r.integers(4, 10), lambda x, y: None if (fx0 - 4 < x < fx1 + 4 and fy0 - 4 < y < fy1 + 4)
                else O.tree(S, x, y, margin=0.3), (gx - 15, gy - 15, gx + 15, gy + 15), tries=40)
    zones = [(xr + 6, 3, W * 0.44, H * 0.40), (W * 0.47, H * 0.44, W, yr - 7), (fx0, fy0, fx1, fy1),
             (0, yr + 6, W, H)]
    homes = O.pads(S, int(r.integers(2, 5)), zones)
    # people on paths, lawns and the plaza
    scatter(S, int(r.integers(12, 30)), lambda x, y: O.person(S, x, y), (0, 0, W, yr))
    scatter(S, 6, lambda x, y: O.person(S, x, y), (plaza[0] - 16, plaza[1] - 12, plaza[0] + 16, plaza[1] + 12))
    scatter(S, 3, lambda x, y: O.car(S, x, yr + r.choice([-2.2, 2.2]), 0.0 + r.choice([0, math.pi])),
            (0, 0, W, H))
    return homes


# ============================================================================ collapsed mall
def collapsed_mall(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "partly collapsed shopping mall, roof open to the sky, fire inside"
    S.instruction = ("Search the collapsed mall for people, inspect every damaged structure and debris pile, "
                     "keep clear of the fire and smoke, and return home.")
    mx1, my1 = W * 0.84, H * 0.74
    O.ground(S, "parking_lot", full(S), "concrete", slab=3.0, tone=-0.02)
    O.ground(S, "parking_lot", box_poly(-1, my1 + 1.5, W + 1, H + 1), "asphalt")
    for x in np.arange(1.0, W, 2.6):
        S.add(None, segment_rect((x, my1 + 3), (x, H + 1), 0.12), "marking", layer=S.FLAT,
              truth=False, block=False, colour=(0.88, 0.88, 0.84))
    O.ground(S, "floor", box_poly(0, 0, mx1, my1), "floor", tile=0.6)
    # roof remnants (occupied) over parts of the mall
    O.building(S, mx1 * 0.22, my1 * 0.2, mx1 * 0.44, my1 * 0.40, 0, height=7.0, style="flat",
               colour=(0.58, 0.58, 0.56), label="roof", check=False)
    O.building(S, mx1 * 0.86, my1 * 0.72, mx1 * 0.28, my1 * 0.56, 0, height=7.0, style="flat",
               colour=(0.62, 0.61, 0.58), label="roof", check=False)
    # outer walls with breaches
    t = 0.4
    for a, b in [((0, 0), (mx1 * 0.6, 0)), ((mx1 * 0.72, 0), (mx1, 0)), ((mx1, 0), (mx1, my1 * 0.3)),
                 ((mx1, my1 * 0.42), (mx1, my1)), ((0, my1), (mx1 * 0.35, my1)), ((mx1 * 0.47, my1), (mx1, my1)),
                 ((0, 0), (0, my1))]:
        O.wall(S, a, b, thick=t, height=6.5, colour=(0.66, 0.64, 0.6))
    # collapsed roof sections
    O.damaged(S, mx1 * 0.55, my1 * 0.25, 9, 7, r.normal(0, 0.05), height=5.0)
    O.damaged(S, mx1 * 0.30, my1 * 0.66, 8, 6.5, r.normal(0, 0.05), height=4.0)
    if W > 30:
        O.damaged(S, mx1 * 0.58, my1 * 0.72, 7, 5, 0.3, height=4.5)
    # column grid where the roof is gone
    for x in np.arange(4, mx1 - 2, 8):
        for y in np.arange(4, my1 - 2, 8):
            if S.fits(rect(x, y, 0.6, 0.6), 0.2):
                O.pillar(S, x, y, 0.6, 6.5)
    # interior partitions (shop fronts)
    for _ in range(5):
        x, y = S.rand_point((2, 2, mx1 - 2, my1 - 2))
        L = r.uniform(3, 9)
        a = r.choice([0, math.pi / 2])
        p0, p1 = (x, y), (x + L * math.cos(a), y + L * math.sin(a))
        if S.fits(segment_rect(p0, p1, 0.3), 0.4):
            O.wall(S, p0, p1, 0.2, 3.0, (0.78, 0.76, 0.72))
    # fire before the pads, so pads keep clear of the smoke
    fx, fy = mx1 * 0.70, my1 * 0.45
    O.fire_and_smoke(S, fx, fy, r.uniform(0.8, 1.4), wind_angle=r.uniform(-2.6, -1.9), plume_m=r.uniform(14, 22))
    zones = [(1, my1 + 3, W - 1, H - 1), (mx1 + 1.5, 1, W - 1, H - 1), (3, my1 * 0.45, mx1 * 0.5, my1 * 0.95)]
    homes = O.pads(S, int(r.integers(2, 4)), zones, size=(3.0, 3.6), min_sep=6.0, margin=1.5)
    # shop shelving and food court
    rx0, ry0 = mx1 * 0.04 + 3.5, my1 * 0.42
    for k in range(5):
        for j in range(2):
            O.rack(S, rx0 + j * 7.0, ry0 + k * 2.2, 5.5, 0.9, 0, height=2.2)
    scatter(S, 7, lambda x, y: O.table(S, x, y, round_=r.random() < 0.5),
            (mx1 * 0.4, my1 * 0.45, mx1 * 0.66, my1 * 0.95))
    # debris, people, boxes
    scatter(S, int(r.integers(6, 11)), lambda x, y: O.debris(S, x, y, r.uniform(1.0, 3.0)),
            (1, 1, mx1 - 1, my1 - 1))
    scatter(S, 4, lambda x, y: O.debris(S, x, y, r.uniform(0.6, 1.4), 0.6), (0, my1 - 2, W, H))
    scatter(S, int(r.integers(6, 13)), lambda x, y: O.person(S, x, y), (1, 1, W - 1, H - 1))
    scatter(S, int(r.integers(8, 16)), lambda x, y: O.box(S, x, y), (1, 1, mx1, my1))
    scatter(S, 2, lambda x, y: O.car(S, x, y, math.pi / 2 + r.normal(0, 0.05), style="car"),
            (1, my1 + 4, W - 1, H - 1))
    return homes


# ============================================================================ depot
def depot(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "logistics depot with warehouses, container stacks and a tank farm"
    S.instruction = ("Inventory the depot: photograph every container stack and storage tank, check the "
                     "trucks at the loading docks, deliver a spare part to the workshop and return home.")
    O.ground(S, "grass", full(S), "grass")
    xr = W * 0.05
    O.road(S, (xr, -5), (xr, H + 5), 8.0, lanes=2, centre="double_yellow")
    yx0, yy0, yx1, yy1 = W * 0.12, H * 0.06, W * 0.97, H * 0.95
    O.ground(S, "parking_lot", box_poly(yx0, yy0, yx1, yy1), "concrete", slab=6.0)
    gate_y = H * 0.5
    O.road(S, (xr, gate_y), (yx0 + 2, gate_y), 8.0, lanes=2, centre="none")
    gx0 = W * 0.55
    O.ground(S, "soil", box_poly(gx0, yy0 + 4, yx1 - 4, H * 0.55), "gravel")
    # warehouses with dock trucks
    for (cx, cy, L, D) in [(W * 0.32, H * 0.22, W * 0.30, H * 0.2), (W * 0.32, H * 0.75, W * 0.28, H * 0.18)]:
        b = O.building(S, cx, cy, L, D, 0, height=r.uniform(10, 14), style="flat",
                       colour=O.pick(r, [(0.70, 0.70, 0.68), (0.55, 0.57, 0.58)]), check=False)
        side = 1 if cy < H / 2 else -1
        for k in range(int(L / 8)):
            x = cx - L / 2 + 5 + k * 8
            if r.random() < 0.6:
                O.car(S, x, cy + side * (D / 2 + 8.5), side * math.pi / 2, style="truck",
                      colour=O.pick(r, O.CAR_COLOURS), margin=0.1)
    # container stacks on gravel
    for y in np.arange(yy0 + 10, H * 0.53, 6.5):
        for x in np.arange(gx0 + 9, yx1 - 10, 13.5):
            if r.random() < 0.8:
                O.container(S, x, y, 0, stack=int(r.integers(1, 4)))
    # tank farm with bund wall
    tx0, ty0 = W * 0.6, H * 0.62
    tx1, ty1 = min(yx1 - 4, tx0 + 55), min(yy1 - 4, ty0 + 32)
    for a, b in [((tx0, ty0), (tx1, ty0)), ((tx1, ty0), (tx1, ty1)), ((tx1, ty1), (tx0, ty1)), ((tx0, ty1), (tx0, ty0))]:
        O.wall(S, a, b, 0.4, 1.2, (0.66, 0.65, 0.62))
    for k, x in enumerate(np.arange(tx0 + 9, tx1 - 6, 15)):
        O.tank(S, x, (ty0 + ty1) / 2 + r.normal(0, 2), r.uniform(4.5, 6.5))
    # fence round the yard with a gate
    O.fence_loop(S, [(yx0, yy0), (yx1, yy0), (yx1, yy1), (yx0, yy1)], gap=(3, 12))
    homes = O.pads(S, int(r.integers(2, 5)), [(yx0 + 4, H * 0.36, gx0, H * 0.62), (gx0, H * 0.55, tx0 - 3, yy1 - 3),
                                               (yx0 + 2, yy0 + 2, yx1, yy1)])
    # outdoor racks, pallets, car park, workers
    for k in range(3):
        O.rack(S, W * 0.52 + k * 0, H * 0.60 + k * 4, 14, 1.2, 0, height=4.0)
    scatter(S, int(r.integers(15, 30)), lambda x, y: O.box(S, x, y, r.uniform(1.0, 1.3)),
            (yx0, H * 0.35, gx0, H * 0.65))
    O.parking(S, W * 0.22, H * 0.5, rows=1, cols=5, angle=math.pi / 2, fill=0.8)
    scatter(S, int(r.integers(5, 12)), lambda x, y: O.person(S, x, y), (yx0, yy0, yx1, yy1))
    # trucks and vans waiting in the yard
    scatter(S, int(r.integers(3, 7)), lambda x, y: O.car(S, x, y, r.choice([0, math.pi]) + r.normal(0, 0.05),
                                                         style=O.pick(r, ["truck", "truck", "van"]), margin=1.5),
            (yx0 + 5, yy0 + 5, yx1 - 5, yy1 - 5), tries=300)
    scatter(S, 2, lambda x, y: O.shed(S, x, y, 6, 4, 0), (yx0, yy0, yx1, yy1))
    scatter(S, 12, lambda x, y: O.tree(S, x, y, margin=0.5), (0, 0, W, H), tries=400)
    scatter(S, 2, lambda x, y: O.car(S, x, y, r.choice([-1, 1]) * math.pi / 2, margin=0.3),
            (xr - 2.5, 0, xr + 2.5, H))
    return homes


# ============================================================================ harbour
def harbour(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "small harbour with wooden piers, moored boats and a container quay"
    S.instruction = ("Patrol the harbour: photograph every boat at the piers and on the water, inspect the "
                     "fuel tanks on the quay, look for people on the piers and return home.")
    O.ground(S, "water", full(S), "water", wind=round(r.uniform(0, 3), 2),
             glint_x=round(r.uniform(0.3, 0.8), 2), glint_y=round(r.uniform(0.5, 0.9), 2))
    qy = H * 0.40
    land = [(-1, -1), (W + 1, -1), (W + 1, qy + 2)]
    for k in range(8, -1, -1):
        land.append((W * k / 8, qy + (0 if 1 <= k <= 7 else r.uniform(-5, 10))))
    O.ground(S, "grass", np.array(land), "grass", hue=0.02)
    O.ground(S, "pier", box_poly(-1, qy - 18, W + 1, qy), "concrete", slab=4.0)
    O.road(S, (-5, qy - 34), (W + 5, qy - 34), 8.0, lanes=2)
    # canal and bridge on the left
    cx = W * 0.1
    O.ground(S, "water", box_poly(cx - 6, -1, cx + 6, qy + 1), "water", wind=0.3)
    O.ground(S, "bridge", box_poly(cx - 9, qy - 38.5, cx + 9, qy - 29.5), "concrete", slab=1.5, tone=0.03,
             edge=(0.3, 0.3, 0.3))
    # piers and moored boats
    npier = max(2, int(W / 70))
    for k in range(npier):
        x = W * (0.25 + 0.7 * k / max(1, npier - 1)) * 0.98
        L, pw = r.uniform(0.25, 0.45) * H, r.uniform(3, 4.5)
        O.ground(S, "pier", box_poly(x - pw / 2, qy - 1, x + pw / 2, qy + L), "wood", angle=math.pi / 2)
        for y in np.arange(qy + 8, qy + L - 3, r.uniform(7, 11)):
            side = r.choice([-1, 1])
            bl = r.uniform(6, 12)
            if r.random() < 0.75:
                O.boat(S, x + side * (pw / 2 + bl * 0.18 + 0.6), y, math.pi / 2 * r.choice([1, -1]),
                       L=bl, W=bl * 0.33)
    # breakwater
    bwy = H * 0.92
    if bwy - qy > 60:
        O.wall(S, (W * 0.55, bwy), (W + 2, bwy - 10), thick=6, height=2.5, colour=(0.55, 0.53, 0.5))
    # boats under way
    scatter(S, int(r.integers(3, 7)), lambda x, y: O.boat(S, x, y, r.uniform(0, 2 * math.pi), moving=True),
            (0, qy + 15, W, H))
    # quay: containers, tanks, warehouses
    for y in (qy - 13, qy - 8):
        for x in np.arange(W * 0.3, W * 0.65, 13):
            if r.random() < 0.7:
                O.container(S, x, y, 0, stack=int(r.integers(1, 3)))
    for k in range(int(r.integers(2, 4))):
        O.tank(S, W * 0.78 + k * 14, qy - 9, r.uniform(4.5, 6))
    bx = W * 0.25
    while bx < W - 20:
        Lb = r.uniform(25, 45)
        O.building(S, bx + Lb / 2, qy - 52 - r.uniform(0, 6), Lb, r.uniform(14, 22), 0, margin=2.0)
        bx += Lb + r.uniform(8, 25)
    scatter(S, 20, lambda x, y: O.tree(S, x, y, margin=0.5), (0, 0, W, qy - 40), tries=300)
    homes = O.pads(S, int(r.integers(2, 5)), [(cx + 10, qy - 17, W, qy - 2), (0, 0, W, qy - 40)])
    scatter(S, int(r.integers(6, 14)), lambda x, y: O.car(S, x, qy - 34 + r.choice([-2.0, 2.0]), r.choice([0, math.pi]), margin=0.5),
            (0, 0, W, H))
    scatter(S, int(r.integers(4, 10)), lambda x, y: O.car(S, x, y, r.uniform(0, 3.14)), (0, qy - 18, W, qy))
    scatter(S, int(r.integers(8, 18)), lambda x, y: O.person(S, x, y), (0, qy - 18, W, H * 0.9), tries=2000)
    return homes


# ============================================================================ highway crash
def highway_crash(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "motorway pile-up with a burning car, debris and responders"
    S.instruction = ("Photograph every vehicle on the highway, find all people at the crash site, inspect "
                     "the damaged structures, keep out of the smoke and return home.")
    O.ground(S, "grass", full(S), "grass", hue=0.03)
    yc = H * 0.5
    lane, nl, sh = 3.6, 3, 3.0
    cw = lane * nl + sh
    med = 4.0
    yn, ys = yc - med / 2 - cw / 2, yc + med / 2 + cw / 2
    cx, cy = W * 0.55, yn + lane * 0.5
    skids = []
    for k in range(4):
        y0 = yn + r.uniform(-4, 4)
        pts = [(cx - 25 - k * 3, y0)]
        for t in range(1, 8):
            pts.append((pts[-1][0] + 3, pts[-1][1] + r.normal(0, 0.4) + (t > 4) * 0.6))
        skids.append(S.px(pts))
    O.road(S, (-5, yn), (W + 5, yn), cw, lanes=nl, cracks=int(W / 6))
    S.items[-1].p["skids"] = skids
    O.road(S, (-5, ys), (W + 5, ys), cw, lanes=nl, cracks=int(W / 6))
    O.ground(S, "grass", box_poly(-1, yc - med / 2 + 0.3, W + 1, yc + med / 2 - 0.3), "grass", hue=0.05)
    O.wall(S, (-1, yc), (W + 1, yc), 0.6, 0.9, (0.72, 0.71, 0.68))
    # guard rails on the outer shoulders, boundary fences
    for y in (yn - cw / 2 - 0.6, ys + cw / 2 + 0.6):
        O.fence(S, (-1, y), (W + 1, y), 0.8, (0.70, 0.71, 0.72))
    for y in (H * 0.07, H * 0.93):
        O.fence(S, (-1, y), (W + 1, y), 1.8)
    # the pile-up
    ang = lambda: r.uniform(-1.2, 1.2)
    burning = O.car(S, cx, cy, ang(), style="car", burnt=True, check=False)
    O.fire_and_smoke(S, cx, cy, r.uniform(1.5, 2.5), wind_angle=r.choice([-1, 1]) * r.uniform(1.2, 1.9) + r.choice([0, math.pi]) * 0,
                     plume_m=r.uniform(25, 45))
    O.car(S, cx - 10, yn - 3, 0.9 * r.choice([-1, 1]), style="truck", colour=(0.2, 0.3, 0.6), check=False)
    scatter(S, 4, lambda x, y: O.car(S, x, y, ang(), style="car", margin=0.3), (cx - 16, yn - cw / 2, cx + 14, yn + cw / 2))
    O.damaged(S, cx + 6, yn - cw / 2 - 6, 7, 4.5, r.normal(0, 0.1), height=3.0, colour=(0.6, 0.58, 0.55))
    homes = O.pads(S, int(r.integers(2, 5)), [(2, H * 0.09, W - 2, yn - cw / 2 - 3), (2, ys + cw / 2 + 3, W - 2, H * 0.91)],
                   min_sep=15, margin=2.0)
    # debris field
    scatter(S, int(r.integers(6, 12)), lambda x, y: O.debris(S, x, y, r.uniform(0.4, 1.6), 0.8),
            (cx - 18, yn - cw / 2, cx + 12, yn + cw / 2))
    # queue behind, emergency vehicles, southbound traffic
    for k in range(nl):
        y = yn - cw / 2 + sh + lane * (k + 0.5) - sh
        x = cx - 22 - r.uniform(0, 6)
        while x > -5:
            O.car(S, x, y, 0.0, margin=0.2)
            x -= r.uniform(6.5, 9)
    O.car(S, cx + 18, yn + cw / 2 - 1.6, math.pi, style="truck", colour=(0.8, 0.1, 0.08), check=True, margin=0.1)
    O.car(S, cx + 26, yn + 2, math.pi, style="car", colour=(0.95, 0.95, 0.95), lightbar=True)
    O.car(S, cx + 32, yn - 2, math.pi, style="car", colour=(0.1, 0.15, 0.35), lightbar=True)
    for k in range(int(r.integers(5, 12))):
        O.car(S, r.uniform(0, W), ys - cw / 2 + sh / 2 + lane * (r.integers(nl) + 0.5), math.pi, margin=2)
    scatter(S, int(r.integers(6, 12)), lambda x, y: O.person(S, x, y, colour=O.pick(r, [(1.0, 0.55, 0.0), (0.95, 0.9, 0.1), (0.9, 0.1, 0.1), (0.15, 0.2, 0.5)])),
            (cx - 20, yn - cw / 2 - 5, cx + 35, yc - 1))
    scatter(S, int(r.integers(10, 24)), lambda x, y: O.tree(S, x, y, margin=0.3), (0, 0, W, H * 0.07 - 2), tries=300)
    scatter(S, int(r.integers(10, 24)), lambda x, y: O.tree(S, x, y, margin=0.3), (0, H * 0.93 + 2, W, H), tries=300)
    return homes


# ============================================================================ orchard + solar
def orchard_solar(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "farm with an orchard, a fenced solar array, crop fields and a paddock"
    S.instruction = ("Inspect every solar-panel row for damage, survey the orchard trees, check the animals "
                     "in the paddock and return home.")
    O.ground(S, "grass", full(S), "grass", hue=0.04)
    ry, rx = H * 0.55, W * 0.45
    # fields first (ground)
    ox0, oy0, ox1, oy1 = W * 0.03, H * 0.04, rx - 6, ry - 6
    O.ground(S, "vegetation", box_poly(ox0, oy0, ox1, oy1), "lawn", stripe=6.0, angle=0.0, hue=0.03)
    sx0, sy0, sx1, sy1 = rx + 8, H * 0.05, W * 0.97, ry - 8
    O.ground(S, "soil", box_poly(sx0, sy0, sx1, sy1), "gravel", tone=0.02)
    fields = [(W * 0.03, ry + 6, W * 0.33, H * 0.97), (W * 0.36, ry + 6, W * 0.62, H * 0.97),
              (W * 0.65, ry + 6, W * 0.97, H * 0.72)]
    for i, (a, b, c, d) in enumerate(fields):
        if i == 2:
            O.ground(S, "soil", box_poly(a, b, c, d), "gravel", tone=-0.03)
        elif i == 1:
            O.ground(S, "soil", box_poly(a, b, c, d), "soil", furrow=2.5, angle=round(r.uniform(0, 3), 2))
        else:
            O.ground(S, "crop_field", box_poly(a, b, c, d), "crop", row=round(r.uniform(0.7, 1.6), 2),
                     angle=round(r.uniform(0, 3.1), 2), green=round(r.uniform(0.2, 1.0), 2))
    path(S, (-5, ry), (W + 5, ry), 5.0, "gravel", tone=-0.04)
    path(S, (rx, -5), (rx, ry), 4.5, "gravel", tone=-0.04)
    O.ground(S, "water", blob(r, W * 0.80, H * 0.86, min(18, H * 0.05), 0.3, aspect=1.6), "water", wind=0.5,
             deep=(0.14, 0.24, 0.22))
    # hedgerows between crop fields
    for (a, b, c, d) in fields[:2]:
        O.hedge(S, (c + 1.5, b), (c + 1.5, d))
    # orchard: rows of round canopies
    sp, rs = r.uniform(5, 6.5), r.uniform(6.5, 8)
    for y in np.arange(oy0 + 4, oy1 - 3, rs):
        for x in np.arange(ox0 + 4, ox1 - 3, sp):
            if r.random() < 0.94:
                O.tree(S, x + r.normal(0, 0.3), y + r.normal(0, 0.3), r.uniform(1.6, 2.5),
                       height=r.uniform(3, 5), lobes=int(r.integers(2, 5)), margin=0.1)
    # solar array: east-west rows
    depth, pitch = 4.0, r.uniform(8, 10)
    for y in np.arange(sy0 + 6, sy1 - 5, pitch):
        x = sx0 + 5
        while x < sx1 - 12:
            L = min(r.uniform(30, 60), sx1 - 5 - x)
            O.solar_row(S, x + L / 2, y, L, depth, 0.0, phase=float(r.uniform(0, 6)))
            x += L + 4
    O.fence_loop(S, [(sx0 - 2, sy0 - 2), (sx1 + 2, sy0 - 2), (sx1 + 2, sy1 + 2), (sx0 - 2, sy1 + 2)], gap=(3, 6))
    # farmyard, paddock
    fy0 = H * 0.74
    px0, py0, px1, py1 = W * 0.66, H * 0.75, W * 0.97, H * 0.97
    O.building(S, W * 0.74, ry + 14, 32, 14, 0, style="gable", height=9, colour=(0.55, 0.22, 0.16), check=True)
    O.shed(S, W * 0.86, ry + 13, 10, 7, 0)
    O.shed(S, W * 0.92, ry + 14, 8, 6, 0.0)
    O.tank(S, W * 0.95, ry + 26, 3.0, height=6)
    O.fence_loop(S, [(px0, py0), (px1, py0), (px1, py1), (px0, py1)], gap=(0, 5), height=1.3)
    homes = O.pads(S, int(r.integers(2, 5)), [(W * 0.66, ry + 4, W * 0.97, H * 0.74), (ox0, oy0, ox1, oy1),
                                               (sx0, sy1 - 6, sx1, ry - 3)], min_sep=20)
    scatter(S, int(r.integers(8, 20)), lambda x, y: O.animal(S, x, y, O.pick(r, ["sheep", "sheep", "cow"])),
            (px0 + 2, py0 + 2, px1 - 2, py1 - 2))
    scatter(S, 3, lambda x, y: O.car(S, x, y, r.uniform(0, 3.14), margin=0.5), (W * 0.66, ry + 4, W * 0.97, H * 0.74))
    scatter(S, int(r.integers(3, 8)), lambda x, y: O.person(S, x, y), (0, 0, W, H))
    for x in np.arange(W * 0.03, W * 0.97, r.uniform(7, 12)):
        rad = r.uniform(2.2, 3.2)
        O.tree(S, x, ry - 2.5 - rad * 1.35, rad, margin=0.2)
    return homes


# ============================================================================ random
def random_scene(S):
    r, W, H = S.rng, S.wm, S.hm
    S.profile = "procedurally random mixed-use layout"
    base = O.pick(r, [("grass", "grass"), ("soil", "sand"), ("grass", "lawn"), ("soil", "gravel")])
    O.ground(S, base[0], full(S), base[1])
    roads = []
    for _ in range(int(r.integers(1, 4))):
        if r.random() < 0.5:
            y = r.uniform(0.1, 0.9) * H
            p0, p1 = (-5, y), (W + 5, y + r.normal(0, 0.05) * H)
        else:
            x = r.uniform(0.1, 0.9) * W
            p0, p1 = (x, -5), (x + r.normal(0, 0.05) * W, H + 5)
        O.road(S, p0, p1, r.uniform(6, 12), lanes=int(r.integers(1, 4)), centre=O.pick(r, ["dashed", "double_yellow"]))
        roads.append((p0, p1))
    area = W * H
    if r.random() < 0.6:
        wx, wy = S.rand_point()
        rad = r.uniform(0.05, 0.2) * min(W, H)
        O.ground(S, "water", blob(r, wx, wy, rad, 0.3), "water", wind=float(r.uniform(0, 3)))
        scatter(S, int(r.integers(0, 4)), lambda x, y: O.boat(S, x, y, r.uniform(0, 6.28), L=r.uniform(4, 0.8 * rad + 4),
                                                              moving=r.random() < 0.5), (wx - rad / 2, wy - rad / 2, wx + rad / 2, wy + rad / 2))
    for _ in range(int(r.integers(0, 3))):
        fx, fy = S.rand_point()
        s = r.uniform(0.1, 0.3) * min(W, H)
        O.ground(S, "crop_field", rect(fx, fy, s * 1.5, s, r.uniform(0, 3)), "crop",
                 row=float(r.uniform(0.7, 1.5)), angle=float(r.uniform(0, 3)), green=float(r.uniform(0.2, 1)))
    if r.random() < 0.5:
        O.parking(S, *S.rand_point(border=20), rows=int(r.integers(1, 3)), cols=int(r.integers(4, 12)),
                  angle=float(r.choice([0, math.pi / 2])))
    unit = area / 2600.0
    scatter(S, int(unit * r.uniform(0.2, 1)) + 1, lambda x, y: O.building(S, x, y, r.uniform(8, 40), r.uniform(6, 20),
                                                                        r.uniform(0, 3.14), margin=2))
    if r.random() < 0.6:
        O.fire_and_smoke(S, *S.rand_point(border=10), r.uniform(0.8, 3), wind_angle=float(r.uniform(0, 6.28)))
    homes = O.pads(S, int(r.integers(2, 5)))
    scatter(S, int(unit * r.uniform(0.03, 0.15)) + 1, lambda x, y: O.damaged(S, x, y, r.uniform(6, 14), r.uniform(5, 10), r.uniform(0, 3))
            if S.fits(rect(x, y, 14, 10), 1, label="damaged_structure") else None)
    scatter(S, int(unit * r.uniform(1, 4)) + 2, lambda x, y: O.tree(S, x, y, margin=0.3))
    scatter(S, int(unit * r.uniform(0.5, 3)), lambda x, y: O.car(S, x, y, r.uniform(0, 6.28)))
    scatter(S, int(unit * r.uniform(0, 1)), lambda x, y: O.container(S, x, y, r.uniform(0, 3.14), stack=int(r.integers(1, 3))))
    scatter(S, int(unit * r.uniform(0, 0.3)), lambda x, y: O.tank(S, x, y, r.uniform(2, 6)))
    scatter(S, int(unit * r.uniform(0, 1)), lambda x, y: O.debris(S, x, y, r.uniform(0.5, 3)))
    if r.random() < 0.4:
        sx, sy = S.rand_point(border=30)
        for k in range(int(r.integers(2, 6))):
            O.solar_row(S, sx, sy + k * 7, r.uniform(15, 40), 3.5, 0.0)
    scatter(S, int(unit * r.uniform(0.5, 3)) + 1, lambda x, y: O.person(S, x, y))
    scatter(S, int(unit * r.uniform(0, 1)), lambda x, y: O.box(S, x, y))
    scatter(S, int(unit * r.uniform(0, 0.3)), lambda x, y: O.animal(S, x, y, O.pick(r, ["sheep", "cow", "horse"])))
    scatter(S, int(unit * r.uniform(0, 0.5)), lambda x, y: O.shed(S, x, y, r.uniform(3, 7), r.uniform(2.5, 5), r.uniform(0, 3)))
    labels = sorted({it.label for it in S.items if it.label})
    targets = [l for l in ("vehicle", "person", "damaged_structure", "debris", "tank", "boat", "container") if l in labels]
    what = ", ".join(targets[:3]) if targets else "building"
    S.instruction = "Survey the area, photograph every %s, avoid any fire or smoke and return home." % what
    return homes


BUILDERS = {"campus": campus, "collapsed_mall": collapsed_mall, "depot": depot, "harbour": harbour,
            "highway_crash": highway_crash, "orchard_solar": orchard_solar, "random": random_scene}
