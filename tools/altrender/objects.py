"""Layout helpers: each adds one object (metres in, pixel polygons stored) to a Scene."""
import math

import cv2
import numpy as np

from .core import circle, fbm, mask_to_poly, rect, rounded_rect, segment_rect

CAR_COLOURS = [(0.85, 0.85, 0.83), (0.08, 0.08, 0.09), (0.55, 0.56, 0.58), (0.72, 0.73, 0.75),
               (0.60, 0.10, 0.09), (0.12, 0.20, 0.45), (0.20, 0.32, 0.22), (0.80, 0.75, 0.62),
               (0.85, 0.55, 0.12), (0.35, 0.22, 0.15), (0.92, 0.92, 0.95), (0.25, 0.45, 0.70),
               (0.90, 0.80, 0.15)]
CONTAINER_COLOURS = [(0.62, 0.17, 0.12), (0.15, 0.30, 0.55), (0.20, 0.42, 0.28), (0.80, 0.45, 0.12),
                     (0.82, 0.82, 0.80), (0.55, 0.50, 0.45), (0.70, 0.60, 0.15), (0.45, 0.15, 0.30)]
CLOTHES = [(0.9, 0.3, 0.1), (0.95, 0.85, 0.1), (0.1, 0.3, 0.8), (0.85, 0.1, 0.15), (0.15, 0.6, 0.2),
           (0.92, 0.92, 0.9), (0.2, 0.2, 0.22), (1.0, 0.5, 0.0)]


def pick(rng, seq):
    return seq[rng.integers(len(seq))]


# ------------------------------------------------------------------ ground
def ground(S, label, poly_m, tex, truth=True, edge=None, alpha=1.0, **kw):
    return S.add(label, poly_m, "tex", truth=truth, tex=tex, kw=kw, layer=S.GROUND, edge=edge, alpha=alpha)


def road(S, p0, p1, width, lanes=2, centre="dashed", label="road", cracks=None, tone=0.0,
         edges=True, truth=True):
    poly = segment_rect(p0, p1, width)
    L = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    return S.add(label, poly, "road", layer=S.GROUND, truth=truth,
                 p0=S.px([p0])[0], p1=S.px([p1])[0], width=width / S.mpp, lanes=lanes,
                 centre=centre, tone=tone, edges=edges,
                 cracks=cracks if cracks is not None else max(2, int(L * width / 120)))


def parking(S, cx, cy, rows, cols, angle=0.0, bay_w=2.6, bay_l=5.0, aisle=6.5, fill=0.7):
    """Parking lot with `rows` double-sided bay rows; returns the item and adds cars."""
    rng = S.rng
    L = cols * bay_w + 2.0
    D = rows * (2 * bay_l + aisle) + aisle
    lot = rect(cx, cy, L, D, angle)
    c, s = math.cos(angle), math.sin(angle)

    def to_w(u, v):
        return (cx + u * c - v * s, cy + u * s + v * c)

    lines = []
    bays = []
    for r in range(rows):
        v0 = -D / 2 + aisle + r * (2 * bay_l + aisle)
        for side in (0, 1):
            va, vb = v0 + side * bay_l, v0 + (side + 1) * bay_l
            for k in range(cols + 1):
                u = -L / 2 + 1.0 + k * bay_w
                lines.append(S.px([to_w(u, va), to_w(u, vb)]))
                if k < cols:
                    bays.append((to_w(u + bay_w / 2, (va + vb) / 2), side))
        lines.append(S.px([to_w(-L / 2 + 1.0, v0 + bay_l), to_w(L / 2 - 1.0, v0 + bay_l)]))
    it = S.add("parking_lot", lot, "parking", layer=S.GROUND, lines=lines)
    for (x, y), side in bays:
        if rng.random() < fill:
            car(S, x, y, angle + math.pi / 2 + rng.normal(0, 0.04) + (math.pi if side else 0),
                jitter_m=0.15)
    return it


def pads(S, n, zones_m=None, size=(3.0, 4.0), min_sep=10.0, margin=2.5, tries=4000):
    """Landing pads on open free ground; zones are axis boxes in metres."""
    rng = S.rng
    zones = zones_m or [(0, 0, S.wm, S.hm)]
    got = []
    margin_try = margin
    for k in range(tries):
        if len(got) >= n:
            break
        if k and k % 800 == 0:
            margin_try = max(1.0, margin_try * 0.6)
            min_sep *= 0.7
        z = zones[rng.integers(len(zones))]
        sz = rng.uniform(*size)
        x, y = S.rand_point(z, border=sz)
        if any(math.hypot(x - a, y - b) < min_sep for a, b in got):
            continue
        poly = rect(x, y, sz, sz, 0.0)
        if not S.fits(poly, margin_try + sz * 0.1, label="landing_pad"):
            continue
        style = pick(rng, [dict(bg=(0.22, 0.24, 0.25), fg=(0.95, 0.85, 0.15), ring=True),
                           dict(bg=(0.30, 0.45, 0.30), fg=(0.95, 0.95, 0.93), ring=False),
                           dict(bg=(0.55, 0.56, 0.57), fg=(0.95, 0.95, 0.95), ring=True),
                           dict(bg=(0.62, 0.15, 0.12), fg=(0.97, 0.97, 0.95), ring=False)])
        S.add("landing_pad", poly, "pad", layer=S.FLAT, block=False, **style)
        S._mark(S.px(poly), grow=2)
        got.append((x, y))
    if len(got) < 2:
        raise RuntimeError("%s: could not place landing pads" % S.name)
    return got


# ------------------------------------------------------------------ buildings
def building(S, cx, cy, L, W, angle=0.0, height=None, style=None, colour=None, label="building",
             margin=0.0, check=True):
    rng = S.rng
    poly = rect(cx, cy, L, W, angle)
    if check and not S.fits(poly, margin, label="building"):
        return None
    height = height if height is not None else rng.uniform(6, 18)
    style = style or ("gable" if rng.random() < 0.35 and W < 16 else "flat")
    if style == "gable":
        colour = colour or pick(rng, [(0.62, 0.30, 0.22), (0.35, 0.33, 0.34), (0.50, 0.22, 0.18),
                                      (0.25, 0.35, 0.32), (0.55, 0.50, 0.45)])
        return S.add(label, poly, "gable_roof", height=height, colour=colour,
                     pitch=rng.uniform(22, 38))
    colour = colour or pick(rng, [(0.60, 0.60, 0.58), (0.48, 0.48, 0.50), (0.72, 0.70, 0.65),
                                  (0.30, 0.30, 0.32), (0.66, 0.62, 0.55), (0.80, 0.80, 0.78)])
    units, sky, seams = [], [], []
    c, s = math.cos(angle), math.sin(angle)
    nunits = int(L * W / 120 * rng.uniform(0.4, 1.2))
    for _ in range(nunits):
        ul, uw = rng.uniform(1.2, 3.5), rng.uniform(1.0, 2.2)
        u, v = rng.uniform(-L / 2 + ul, L / 2 - ul), rng.uniform(-W / 2 + uw, W / 2 - uw)
        if L / 2 - ul < -L / 2 + ul or W / 2 - uw < -W / 2 + uw:
            continue
        kind = pick(rng, ["box", "fan", "fan", "dark"])
        units.append((S.px(rect(cx + u * c - v * s, cy + u * s + v * c, ul, uw, angle)),
                      rng.uniform(0.6, 1.8), kind))
    if rng.random() < 0.5 and L > 20:
        n = int(L / 8)
        for k in range(n):
            u = -L / 2 + (k + 0.5) * L / n
            sky.append(S.px(rect(cx + u * c, cy + u * s, 1.6, W * 0.35, angle)))
    if rng.random() < 0.5:
        for k in range(1, int(L / 6)):
            u = -L / 2 + k * 6
            seams.append(S.px([(cx + u * c - (-W / 2) * s, cy + u * s + (-W / 2) * c),
                               (cx + u * c - (W / 2) * s, cy + u * s + (W / 2) * c)]))
    return S.add(label, poly, "flat_roof", height=height, colour=colour, units=units,
                 skylights=sky, seams=seams)


def shed(S, cx, cy, L, W, angle=0.0, check=True):
    poly = rect(cx, cy, L, W, angle)
    if check and not S.fits(poly, 0.5, label="shed"):
        return None
    rng = S.rng
    colour = pick(rng, [(0.55, 0.57, 0.58), (0.45, 0.28, 0.20), (0.30, 0.40, 0.35), (0.70, 0.70, 0.68)])
    return S.add("shed", poly, "shed", height=rng.uniform(2.2, 3.5), colour=colour,
                 style=pick(rng, ["gable", "flat"]), pitch=25)


def damaged(S, cx, cy, L, W, angle=0.0, height=7.0, colour=(0.55, 0.54, 0.52)):
    """A building whose roof has partly fallen in: intact remnants, slabs, rubble, beams."""
    rng = S.rng
    poly = rect(cx, cy, L, W, angle)
    c, s = math.cos(angle), math.sin(angle)

    def w(u, v):
        return (cx + u * c - v * s, cy + u * s + v * c)

    intact, slabs, rubble, beams = [], [], [], []
    cut = rng.uniform(-0.2, 0.25) * L
    # intact part: one end, ragged edge
    ragged = [w(-L / 2, -W / 2)]
    for k in range(7):
        v = -W / 2 + W * k / 6
        ragged.append(w(cut + rng.uniform(-0.12, 0.12) * L, v))
    ragged += [w(-L / 2, W / 2)]
    intact.append(S.px([ragged[0]] + ragged[1:]))
    for _ in range(rng.integers(3, 7)):
        u, v = rng.uniform(cut, L / 2 - 1), rng.uniform(-W / 2 + 1, W / 2 - 1)
        a = angle + rng.normal(0, 0.5)
        slabs.append((S.px(rect(*w(u, v), rng.uniform(2, 0.4 * L), rng.uniform(1.5, 0.35 * W), a)),
                      rng.uniform(-0.4, 0.5)))
    for _ in range(int(L * W / 3)):
        u, v = rng.uniform(cut - 2, L / 2 - 0.3), rng.uniform(-W / 2 + 0.3, W / 2 - 0.3)
        rubble.append((S.px(_frag(rng, *w(u, v), rng.uniform(0.2, 0.9))), _rubble_colour(rng)))
    for _ in range(rng.integers(2, 6)):
        u = rng.uniform(cut, L / 2)
        beams.append(S.px([w(u, -W / 2), w(u + rng.normal(0, 2), rng.uniform(-W / 2, W / 2))]))
    return S.add("damaged_structure", poly, "damaged", height=height, colour=colour,
                 intact=intact, slabs=slabs, rubble=rubble, beams=beams)


def _frag(rng, x, y, size):
    n = rng.integers(3, 7)
    a = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = size * rng.uniform(0.4, 1.0, n)
    return np.stack([x + r * np.cos(a), y + r * np.sin(a)], 1)


def _rubble_colour(rng):
    base = pick(rng, [(0.62, 0.60, 0.56), (0.50, 0.48, 0.45), (0.58, 0.32, 0.24), (0.42, 0.32, 0.22),
                      (0.75, 0.73, 0.70), (0.30, 0.29, 0.28), (0.66, 0.56, 0.42)])
    return np.clip(np.array(base) * rng.uniform(0.8, 1.15), 0, 1)


# ------------------------------------------------------------------ vegetation
def tree(S, cx, cy, radius=None, height=None, colour=None, margin=0.0, check=True, lobes=None):
    rng = S.rng
    r = radius or rng.uniform(2.0, 4.5)
    h = height or r * rng.uniform(1.8, 3.0)
    nl = lobes or rng.integers(3, 8)
    lob = []
    for _ in range(nl):
        a, d = rng.uniform(0, 2 * math.pi), rng.uniform(0, 0.45) * r
        lr = r * rng.uniform(0.45, 0.7)
        lob.append((cx + d * math.cos(a), cy + d * math.sin(a), lr, lr * rng.uniform(0.7, 1.0)))
    lob.append((cx, cy, r * 0.6, r * 0.6))
    # rasterise the union, roughen its edge, take the outline
    pad = r * 1.3
    x0, y0 = (cx - pad) / S.mpp - 0.5, (cy - pad) / S.mpp - 0.5
    n = max(4, int(math.ceil(2 * pad / S.mpp)) + 1)
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32)
    xm, ym = (xx + x0 + 0.5) * S.mpp, (yy + y0 + 0.5) * S.mpp
    f = np.full((n, n), -1e9, np.float32)
    for (lx, ly, lr, _) in lob:
        f = np.maximum(f, 1 - np.hypot(xm - lx, ym - ly) / lr)
    f += 0.12 * fbm(rng, n, n, max(1.0, 0.6 / S.mpp), 2)
    m = (f > 0).astype(np.uint8)
    poly = mask_to_poly(m, x0, y0, eps=0.5)
    if poly is None:
        c = circle(cx, cy, max(r, 0.8 * S.mpp), 10)
        poly = S.px(c)
    if check and not S.fits((poly + 0.5) * S.mpp, margin, inside=False, label="tree"):
        return None
    colour = colour or S.look.get("tree_colour") or (0.20, 0.36, 0.14)
    colour = np.clip(np.array(colour) * rng.uniform(0.8, 1.2, 3) ** 0.5, 0, 1)
    lobes_px = [((lx / S.mpp - 0.5), (ly / S.mpp - 0.5), lr / S.mpp, lh) for lx, ly, lr, lh in lob]
    return S.add("tree", None, "tree", height=h, poly_px=poly, colour=colour, lobes=lobes_px,
                 centre=S.px([(cx, cy)])[0], radius_m=r)


def hedge(S, p0, p1, width=1.2, height=1.5):
    poly = segment_rect(p0, p1, width)
    return S.add("vegetation", poly, "hedge", height=0.0, layer=S.FLAT, colour=(0.18, 0.32, 0.13))


# ------------------------------------------------------------------ vehicles & co
def car(S, x, y, angle, style=None, colour=None, jitter_m=0.0, check=True, margin=0.2, **extra):
    rng = S.rng
    style = style or ("car" if rng.random() < 0.9 else pick(rng, ["truck", "van"]))
    if style == "car":
        L, W, h = rng.uniform(4.1, 4.9), rng.uniform(1.75, 1.95), 1.5
    elif style == "van":
        L, W, h, style = rng.uniform(5.0, 6.0), 2.0, 2.3, "car"
    elif style == "bus":
        L, W, h = 12.0, 2.55, 3.2
    else:
        L, W, h = rng.uniform(9.0, 16.5), 2.5, 3.6
    x += rng.normal(0, jitter_m)
    y += rng.normal(0, jitter_m)
    poly = rounded_rect(x, y, L, W, angle, r=0.35 if style == "car" else 0.2)
    if check and not S.fits(poly, margin, label="vehicle"):
        return None
    colour = colour or pick(rng, CAR_COLOURS)
    it = S.add("vehicle", poly, "vehicle", height=h, colour=colour, style=style, **extra)
    # minAreaRect picks its own axis; remember which way the nose points
    from .core import local_frame
    _, _, a, _, _ = local_frame(it.poly)
    it.p["reverse"] = math.cos(a - angle) < 0
    return it


def container(S, x, y, angle, length=12.2, stack=1, colour=None, check=True, margin=0.15):
    rng = S.rng
    poly = rect(x, y, length, 2.44, angle)
    if check and not S.fits(poly, margin, label="container"):
        return None
    colour = colour or pick(rng, CONTAINER_COLOURS)
    return S.add("container", poly, "container", height=2.6 * stack, colour=colour)


def tank(S, x, y, r, height=None, colour=None, check=True, margin=1.0):
    rng = S.rng
    poly = circle(x, y, r, max(16, int(2 * math.pi * r / S.mpp / 3)))
    if check and not S.fits(poly, margin, label="tank"):
        return None
    colour = colour or pick(rng, [(0.85, 0.85, 0.83), (0.75, 0.76, 0.72), (0.62, 0.66, 0.60), (0.78, 0.74, 0.64)])
    return S.add("tank", poly, "tank", height=height or rng.uniform(0.8, 1.6) * r * 2,
                 colour=colour, centre=S.px([(x, y)])[0], r=r / S.mpp,
                 walk=rng.uniform(0, 2 * math.pi), dome=rng.uniform(0.08, 0.3))


def solar_row(S, x, y, length, depth, angle, height=1.8, check=True, phase=0.0):
    poly = rect(x, y, length, depth, angle)
    if check and not S.fits(poly, 0.3, label="solar_panel"):
        return None
    return S.add("solar_panel", poly, "solar", height=height, phase=phase,
                 modules_across=2 if depth > 2.5 else 1,
                 colour=S.look.get("panel", (0.07, 0.11, 0.22)))


def fence(S, p0, p1, height=2.0, colour=(0.55, 0.56, 0.55)):
    w = max(0.15, 1.6 * S.mpp)
    poly = segment_rect(p0, p1, w)
    return S.add("fence", poly, "fence", height=height, a=S.px([p0])[0], b=S.px([p1])[0],
                 colour=colour)


def fence_loop(S, pts, gap=None, height=2.0):
    out = []
    n = len(pts)
    for i in range(n):
        a, b = np.array(pts[i], float), np.array(pts[(i + 1) % n], float)
        if gap is not None and gap[0] == i:
            m = (a + b) / 2
            d = (b - a) / np.linalg.norm(b - a) * gap[1] / 2
            out += [fence(S, a, m - d, height), fence(S, m + d, b, height)]
        else:
            out.append(fence(S, a, b, height))
    return out


def wall(S, p0, p1, thick=0.3, height=3.0, colour=(0.70, 0.68, 0.64), label="wall"):
    poly = segment_rect(p0, p1, max(thick, 1.2 * S.mpp))
    return S.add(label, poly, "wall", height=height, colour=colour)


def pillar(S, x, y, size=0.6, height=5.0):
    return S.add("pillar", rect(x, y, size, size, 0), "pillar", height=height, colour=(0.74, 0.73, 0.70))


def rack(S, x, y, length, depth, angle, height=4.0, check=True):
    poly = rect(x, y, length, depth, angle)
    if check and not S.fits(poly, 0.3, label="rack"):
        return None
    return S.add("rack", poly, "rack", height=height, seed=int(S.rng.integers(1000)))


def table(S, x, y, round_=False, size=None, check=True):
    rng = S.rng
    size = size or rng.uniform(0.8, 1.6)
    poly = circle(x, y, size / 2, 14) if round_ else rect(x, y, size * 1.4, size, rng.uniform(0, math.pi))
    if check and not S.fits(poly, 0.6, label="table"):
        return None
    chairs = []
    for k in range(4):
        a = k * math.pi / 2 + rng.normal(0, 0.3)
        d = size / 2 + 0.45
        chairs.append(S.px(rect(x + d * math.cos(a), y + d * math.sin(a), 0.42, 0.42, a)))
    # the object (and obstacle) is the table with its chairs
    hull = cv2.convexHull(np.vstack([S.px(poly)] + chairs).astype(np.float32)).reshape(-1, 2).astype(np.float64)
    if check and not S.fits((hull + 0.5) * S.mpp, 0.3, label="table"):
        return None
    return S.add("table", None, "table", height=0.8, chairs=chairs, top=S.px(poly), poly_px=hull,
                 colour=pick(rng, [(0.75, 0.62, 0.45), (0.9, 0.9, 0.88), (0.5, 0.36, 0.25)]))


def box(S, x, y, size=None, check=True):
    rng = S.rng
    size = size or rng.uniform(0.4, 1.2)
    poly = rect(x, y, size, size * rng.uniform(0.7, 1.0), rng.uniform(0, math.pi))
    if check and not S.fits(poly, 0.1, label="box"):
        return None
    return S.add("box", poly, "box", height=min(0.8, size * 0.7),
                 colour=pick(rng, [(0.66, 0.50, 0.32), (0.72, 0.58, 0.38), (0.55, 0.42, 0.30), (0.40, 0.45, 0.55)]))


def person(S, x, y, colour=None, check=True):
    rng = S.rng
    a = rng.uniform(0, math.pi)
    e = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    poly = (circle(0, 0, 1, 10) * [0.3, 0.19]) @ e + [x, y]
    if check and not S.fits(poly, 0.2, label="person"):
        return None
    return S.add("person", poly, "person", height=1.7, colour=colour or pick(rng, CLOTHES),
                 centre=S.px([(x, y)])[0])


def animal(S, x, y, kind="sheep", check=True):
    rng = S.rng
    a = rng.uniform(0, 2 * math.pi)
    L, W, col = {"sheep": (1.2, 0.6, (0.88, 0.86, 0.80)), "cow": (2.2, 0.9, pick(rng, [(0.15, 0.12, 0.1), (0.55, 0.35, 0.2), (0.9, 0.9, 0.88)])),
                 "horse": (2.2, 0.7, (0.45, 0.28, 0.15))}[kind]
    e = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    body = (circle(0, 0, 1, 14) * [L / 2, W / 2]) @ e + [x, y]
    hx, hy = x + (L / 2 + 0.15) * math.cos(a), y + (L / 2 + 0.15) * math.sin(a)
    head = circle(hx, hy, W * 0.3, 8)
    poly = body
    if check and not S.fits(poly, 0.3, label="animal"):
        return None
    return S.add("animal", poly, "animal", height=W * 1.3, colour=col, head=S.px(head))


def boat(S, x, y, angle, L=None, W=None, moving=False, check=True, kind=None):
    rng = S.rng
    L = L or rng.uniform(6, 18)
    W = W or L * rng.uniform(0.28, 0.38)
    c, s = math.cos(angle), math.sin(angle)

    def w(u, v):
        return (x + u * c - v * s, y + u * s + v * c)

    hull = [w(-L / 2, -W * 0.42), w(L * 0.15, -W / 2), w(L * 0.36, -W * 0.38), w(L / 2, 0),
            w(L * 0.36, W * 0.38), w(L * 0.15, W / 2), w(-L / 2, W * 0.42)]
    hull = np.array(hull)
    if check and not S.fits(hull, 0.6, label="boat"):
        return None
    kind = kind or pick(rng, ["motor", "motor", "sail", "work"])
    hc = {"motor": (0.92, 0.92, 0.90), "sail": (0.90, 0.90, 0.88), "work": pick(rng, [(0.7, 0.15, 0.1), (0.15, 0.25, 0.45), (0.2, 0.35, 0.3)])}[kind]
    deck = S.px([w(-L * 0.45, -W * 0.32), w(L * 0.2, -W * 0.36), w(L * 0.32, 0), w(L * 0.2, W * 0.36), w(-L * 0.45, W * 0.32)])
    cabins = [S.px(rect(*w(-L * 0.05, 0), L * 0.3, W * 0.55, angle))] if kind != "sail" else \
             [S.px(rect(*w(-L * 0.12, 0), L * 0.22, W * 0.45, angle))]
    dcol = (0.62, 0.5, 0.35) if kind != "work" else (0.45, 0.45, 0.45)
    it = S.add("boat", hull, "boat", height=1.5 + 0.1 * L,
               frame=tuple(list(S.px([(x, y)])[0]) + [angle, L / S.mpp, W / S.mpp]),
               hull=hc, deck=deck, deck_colour=dcol, cabins=cabins)
    if moving:
        st = np.array(S.px([w(-L / 2, 0)])[0])
        d = np.array([c, s])
        S.add(None, hull, "wake", layer=S.FLAT, truth=False, block=False, stern=st, dir=d,
              perp=np.array([-s, c]), length=L * rng.uniform(1.5, 3.0) / S.mpp)
    return it


# ------------------------------------------------------------------ hazards
def debris(S, x, y, radius, density=1.0, check=True, dust=(0.55, 0.52, 0.47), burnt=False):
    rng = S.rng
    frags, rods = [], []
    pts = []
    n = int(max(8, radius * radius * 6 * density))
    for _ in range(n):
        d = abs(rng.normal(0, radius * 0.45))
        a = rng.uniform(0, 2 * math.pi)
        fx, fy = x + d * math.cos(a) * rng.uniform(0.6, 1.4), y + d * math.sin(a)
        size = rng.uniform(0.12, 0.7) * (1.3 - min(1, d / radius))
        f = _frag(rng, fx, fy, size)
        pts.append(f)
        col = _rubble_colour(rng) * (0.4 if burnt else 1.0)
        frags.append((S.px(f), col))
    for _ in range(int(n / 10)):
        a = rng.uniform(0, 2 * math.pi)
        p0 = np.array([x, y]) + rng.normal(0, radius * 0.3, 2)
        rods.append(S.px([p0, p0 + rng.uniform(0.5, 2) * np.array([math.cos(a), math.sin(a)])]))
    # outline: closed union of fragments
    allp = S.px(np.vstack(pts))
    x0, y0 = allp.min(0) - 3
    x1, y1 = allp.max(0) + 3
    m = np.zeros((int(y1 - y0) + 1, int(x1 - x0) + 1), np.uint8)
    for f, _ in frags:
        cv2.fillPoly(m, [np.round(f - [x0, y0]).astype(np.int32)], 1)
    k = max(3, int(0.8 / S.mpp) | 1)
    m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    dust_polys = [c.reshape(-1, 2).astype(np.float64) + [x0, y0] for c in cs if len(c) >= 3]
    if len(cs) > 1:
        # scattered fragments: the object is the hull of the whole scatter
        poly = cv2.convexHull(np.vstack(cs)).reshape(-1, 2).astype(np.float64) + [x0, y0]
    else:
        poly = mask_to_poly(m, x0, y0, eps=0.8)
    if poly is None or len(poly) < 3:
        return None
    if check and not S.fits((poly + 0.5) * S.mpp, 0.3, inside=False, label="debris"):
        return None
    return S.add("debris", None, "debris", height=0.8, poly_px=poly, frags=frags, rods=rods, dust=dust,
                 dust_polys=dust_polys)


def fire_and_smoke(S, x, y, r, wind_angle, plume_m=None):
    """Flames (no_fly) and a drifting, widening semi-transparent smoke plume (no_fly)."""
    rng = S.rng
    # flames
    n = max(10, int(2 * math.pi * r / S.mpp / 2))
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    rr = r * (1 + 0.25 * np.sin(a * 3 + rng.uniform(0, 6)) + rng.uniform(-0.15, 0.15, n))
    flame = np.stack([x + rr * np.cos(a), y + rr * np.sin(a)], 1)
    fire = S.add("fire", flame, "fire", layer=S.FIRE, centre=S.px([(x, y)])[0], r=r / S.mpp)
    # smoke: puffs along a curving drift path
    plume = plume_m or rng.uniform(10, 22) * r
    steps = 28
    pts, wid = [], []
    p = np.array([x, y], float)
    ang = wind_angle
    for k in range(steps):
        t = k / (steps - 1)
        pts.append(p.copy())
        wid.append(r * (0.8 + 3.5 * t))
        ang += rng.normal(0, 0.05)
        p = p + plume / steps * np.array([math.cos(ang), math.sin(ang)])
    pts, wid = np.array(pts), np.array(wid)
    lo, hi = (pts - wid[:, None] * 1.6).min(0), (pts + wid[:, None] * 1.6).max(0)
    x0, y0 = max(0, int(lo[0] / S.mpp)), max(0, int(lo[1] / S.mpp))
    x1, y1 = min(S.W, int(hi[0] / S.mpp) + 1), min(S.H, int(hi[1] / S.mpp) + 1)
    if x1 <= x0 + 2 or y1 <= y0 + 2:
        return fire, None
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    xm, ym = (xx + 0.5) * S.mpp, (yy + 0.5) * S.mpp
    dens = np.zeros(xx.shape, np.float32)
    for k, (q, w) in enumerate(zip(pts, wid)):
        t = k / (steps - 1)
        dens = np.maximum(dens, (1 - 0.7 * t) * np.exp(-((xm - q[0]) ** 2 + (ym - q[1]) ** 2) / (2 * w * w)))
    h, wpx = dens.shape
    turb = fbm(rng, h, wpx, max(1.5, 2.0 * r / S.mpp), 4)
    alpha = np.clip(dens * (1.05 + 0.45 * turb) - 0.04, 0, 0.9).astype(np.float32)
    alpha = cv2.GaussianBlur(alpha, (0, 0), max(0.8, 0.3 / S.mpp))
    tone = rng.uniform(0.0, 0.12)
    grey = np.clip(0.22 + tone + 0.38 * (1 - dens) + 0.07 * turb, 0, 1).astype(np.float32)
    grey = np.stack([grey * 1.02, grey, grey * 0.96], -1)
    m = (alpha > 0.18).astype(np.uint8)
    poly = mask_to_poly(m, x0, y0, eps=1.0)
    smoke = None
    if poly is not None:
        smoke = S.add("smoke", None, "smoke", layer=S.SMOKE, poly_px=poly,
                      box=(x0, y0, x1, y1), alpha=alpha, grey=grey)
    return fire, smoke
