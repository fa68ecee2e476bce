"""Per-kind painters. Each takes (renderer, item); item.p holds kind parameters (pixels)."""
import math

import cv2
import numpy as np

from .core import local_frame


def dispatch(R, it):
    fn = globals().get("d_" + it.kind)
    if fn is None:
        raise KeyError("no painter for kind %r" % it.kind)
    fn(R, it)


def cast_shadow(R, it):
    h = it.height
    if h <= 0:
        return
    if it.kind == "tree":
        R.cast(it.poly, 0.45 * h, h)
        trunk = it.p["centre"]
        R.cast(np.array([trunk + [-0.6, 0], trunk + [0.6, 0], trunk + [0.6, 0.6], trunk + [-0.6, 0.6]]),
               0, 0.5 * h)
    elif it.kind in ("smoke", "fire", "fence"):
        return
    elif it.kind == "debris":
        for dp in it.p.get("dust_polys") or [it.poly]:
            R.cast(dp, 0.0, h)
    elif it.kind == "table":
        R.cast(it.p["top"], 0.0, h)
        for ch in it.p["chairs"]:
            R.cast(ch, 0.0, 0.5)
    else:
        R.cast(it.poly, 0, h)
        for sub in it.p.get("sub_shadows", []):
            R.cast(*sub)


def jitter(R, c, amt=0.04):
    return np.clip(np.asarray(c, np.float32) * (1 + R.rng.normal(0, amt, 3)), 0, 1)


# ====================================================================== ground
def d_tex(R, it):
    R.paint(it.poly, R.tex.get(it.p["tex"], **it.p.get("kw", {})), it.p.get("alpha", 1.0))
    if it.p.get("edge"):
        R.line(np.vstack([it.poly, it.poly[:1]]), it.p["edge"], max(1.0, 0.25 / R.mpp), 0.6)


def _cracks(R, poly, n, colour=(0.12, 0.12, 0.12)):
    """Random-walk cracks, kept inside the polygon."""
    b = R.box(poly)
    if b is None or n <= 0:
        return
    x0, y0, x1, y1 = b
    inside = R.mask(poly, b)
    ys, xs = np.nonzero(inside > 0.5)
    if len(xs) == 0:
        return
    layer = np.zeros(inside.shape, np.uint8)
    t = max(1, int(round(0.04 / R.mpp)))
    for _ in range(n):
        k = R.rng.integers(len(xs))
        p = np.array([xs[k], ys[k]], np.float64)
        a = R.rng.uniform(0, 2 * math.pi)
        pts = [p.copy()]
        for _ in range(R.rng.integers(6, 20)):
            a += R.rng.normal(0, 0.6)
            p = p + np.array([math.cos(a), math.sin(a)]) * R.rng.uniform(0.3, 1.2) / R.mpp
            pts.append(p.copy())
        cv2.polylines(layer, [np.round(np.array(pts) * 16).astype(np.int32)], False, 255, t,
                      cv2.LINE_AA, shift=4)
    a = layer.astype(np.float32) / 255 * inside * (0.55 if R.mpp < 0.2 else 0.35)
    R.blend(b, a, colour)


def _dashes(R, p0, p1, off, dash, gap, colour, width_m, alpha=0.9):
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    L = np.linalg.norm(d)
    u = d / L
    n = np.array([-u[1], u[0]])
    base0, base1 = p0 + n * off, p1 + n * off
    w = max(0.5, width_m / R.mpp)
    if dash is None:
        R.line([base0, base1], colour, w, alpha)
        return
    t = R.rng.uniform(0, dash + gap)
    while t < L:
        a, e = base0 + u * t, base0 + u * min(L, t + dash)
        R.line([a, e], colour, w, alpha * R.rng.uniform(0.75, 1.0))
        t += dash + gap


def d_road(R, it):
    p = it.p
    R.paint(it.poly, R.tex.get("asphalt", tone=p.get("tone", 0.0)))
    _cracks(R, it.poly, int(p.get("cracks", 6)))
    # repaired strips
    p0, p1, wpx = np.asarray(p["p0"]), np.asarray(p["p1"]), p["width"]
    lanes = p.get("lanes", 2)
    lw = wpx / lanes
    white = np.array([0.86, 0.86, 0.82], np.float32)
    yellow = np.array([0.85, 0.70, 0.20], np.float32)
    mm = 1.0 / R.mpp
    if p.get("edges", True):
        for s in (-1, 1):
            _dashes(R, p0, p1, s * (wpx / 2 - 0.35 * mm), None, 0, white, 0.15)
    style = p.get("centre", "dashed")
    for k in range(1, lanes):
        off = -wpx / 2 + k * lw
        if style == "double_yellow" and k == lanes // 2:
            _dashes(R, p0, p1, off - 0.12 * mm, None, 0, yellow, 0.12)
            _dashes(R, p0, p1, off + 0.12 * mm, None, 0, yellow, 0.12)
        elif style != "none":
            _dashes(R, p0, p1, off, 3.0 * mm, 6.0 * mm, white, 0.14)
    for st in p.get("skids", []):
        R.line(st, (0.08, 0.08, 0.08), max(0.7, 0.22 / R.mpp), 0.5)


def d_parking(R, it):
    p = it.p
    R.paint(it.poly, R.tex.get("asphalt", tone=p.get("tone", 0.03)))
    _cracks(R, it.poly, 3)
    white = (0.85, 0.85, 0.80)
    for seg in p.get("lines", []):
        R.line(seg, white, max(0.6, 0.12 / R.mpp), 0.85)


def d_marking(R, it):
    R.paint(it.poly, it.p["colour"], it.p.get("alpha", 0.85))


def d_pad(R, it):
    p = it.p
    cx, cy, ang, L, W = local_frame(it.poly)
    b = R.box(it.poly)
    U, V = R.uv(b, cx, cy, ang)
    s = L * R.mpp / 2                                 # half-size in metres
    bg = np.array(p["bg"], np.float32)
    fg = np.array(p["fg"], np.float32)
    col = np.empty(U.shape + (3,), np.float32)
    col[:] = bg
    au, av = np.abs(U), np.abs(V)
    border = (np.maximum(au, av) > s * 0.86)
    ring = np.abs(np.hypot(U, V) - s * 0.72) < s * 0.06
    hbar = ((au < s * 0.42) & (au > s * 0.26) & (av < s * 0.45)) | ((au < s * 0.30) & (av < s * 0.07))
    m = border | hbar | (ring if p.get("ring") else False)
    col[m] = fg
    col *= (1 + 0.05 * R.noise(b, 0.5))[..., None]
    R.paint(it.poly, col, b=b)


def d_wake(R, it):
    # foamy V behind a moving boat, fading with distance (no truth)
    p = it.p
    n = 24
    for side in (-1, 1):
        for k in range(n):
            t0, t1 = k / n, (k + 1) / n
            a = p["stern"] - p["dir"] * t0 * p["length"] + p["perp"] * side * t0 * p["length"] * 0.3
            b = p["stern"] - p["dir"] * t1 * p["length"] + p["perp"] * side * t1 * p["length"] * 0.3
            R.line([a, b], (0.82, 0.88, 0.9), max(0.7, (0.3 + 1.2 * t0) / R.mpp), 0.5 * (1 - t0) ** 1.5)
    for k in range(n):
        t0, t1 = k / n, (k + 1) / n
        a, b = p["stern"] - p["dir"] * t0 * p["length"] * 0.7, p["stern"] - p["dir"] * t1 * p["length"] * 0.7
        R.line([a, b], (0.78, 0.86, 0.88), max(1.0, (0.8 + 1.5 * t0) / R.mpp), 0.45 * (1 - t0) ** 2)


def d_stain(R, it):
    R.paint(it.poly, it.p["colour"], it.p.get("alpha", 0.35))


# ====================================================================== roofs / buildings
def _roof_base(R, b, colour, noise_m=4.0, grad=0.12):
    x0, y0, x1, y1 = b
    yy, xx = np.mgrid[0:y1 - y0, 0:x1 - x0].astype(np.float32)
    a = R.rng.uniform(0, 2 * math.pi)
    g = (xx * math.cos(a) + yy * math.sin(a))
    g = (g - g.min()) / (np.ptp(g) + 1e-6) - 0.5
    sh = 1 + grad * g + 0.05 * R.noise(b, noise_m) + 0.02 * R.rng.standard_normal(g.shape)
    stains = np.clip(R.noise(b, 2.0) - 1.2, 0, 1)
    sh *= 1 - 0.15 * stains
    return np.asarray(colour, np.float32)[None, None] * sh[..., None]


def d_flat_roof(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    col = _roof_base(R, b, p["colour"])
    R.paint(it.poly, col, b=b)
    # parapet: lighter rim with a thin inner shadow line
    cx, cy, ang, L, W = local_frame(it.poly)
    rim = max(1.0, 0.35 / R.mpp)
    R.line(np.vstack([it.poly, it.poly[:1]]), np.asarray(p["colour"]) * 1.25, rim, 0.9)
    for sk in p.get("skylights", []):
        R.paint(sk, (0.55, 0.65, 0.72), 0.9)
        R.line(np.vstack([sk, sk[:1]]), (0.3, 0.32, 0.35), 0.8, 0.6)
    for (poly, h, kind) in p.get("units", []):
        R.cast(poly, 0, h)
    R.apply_shadow()
    for (poly, h, kind) in p.get("units", []):
        ub = R.box(poly)
        if ub is None:
            continue
        base = np.array([0.72, 0.73, 0.74]) if kind != "dark" else np.array([0.35, 0.36, 0.38])
        ucol = _roof_base(R, ub, base, 1.0, 0.2)
        R.paint(poly, ucol, b=ub)
        ucx, ucy, ua, uL, uW = local_frame(poly)
        if kind == "fan" and uW * R.mpp > 0.6:
            r = 0.3 * uW
            for k in ((-0.25, 0), (0.25, 0)):
                c = np.array([ucx + k[0] * uL * math.cos(ua), ucy + k[0] * uL * math.sin(ua)])
                a = np.linspace(0, 2 * math.pi, 16)
                R.paint(np.stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)], 1), (0.2, 0.2, 0.22), 0.8)
    for seg in p.get("seams", []):
        R.line(seg, np.asarray(p["colour"]) * 0.8, max(0.5, 0.06 / R.mpp), 0.5)


def d_gable_roof(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    cx, cy, ang, L, W = local_frame(it.poly)
    U, V = R.uv(b, cx, cy, ang)
    half = W * R.mpp / 2
    pitch = math.radians(p.get("pitch", 30))
    # surface normals of the two planes
    sgn = np.where(V > 0, 1.0, -1.0)
    nx = sgn * math.sin(pitch) * (-math.sin(ang))
    ny = sgn * math.sin(pitch) * math.cos(ang)
    nz = math.cos(pitch)
    lam = np.clip(nx * R.light[0] + ny * R.light[1] + nz * R.light[2], 0, 1)
    sh = 0.55 + 0.6 * lam
    tiles = 1 + 0.06 * np.sin(np.abs(V) * 2 * math.pi / 0.33) * (R.mpp < 0.12)
    tiles *= 1 + 0.05 * R.noise(b, 3.0) + 0.03 * R.rng.standard_normal(U.shape)
    col = np.asarray(p["colour"], np.float32)[None, None] * (sh * tiles)[..., None]
    ridge = np.abs(V) < max(0.12, 0.6 * R.mpp)
    col[ridge] = np.asarray(p["colour"], np.float32) * 1.2
    R.paint(it.poly, col, b=b)
    R.line(np.vstack([it.poly, it.poly[:1]]), np.asarray(p["colour"]) * 0.6, max(0.6, 0.12 / R.mpp), 0.6)


def d_shed(R, it):
    if it.p.get("style") == "gable":
        d_gable_roof(R, it)
    else:
        p = it.p
        b = R.box(it.poly)
        cx, cy, ang, L, W = local_frame(it.poly)
        U, V = R.uv(b, cx, cy, ang)
        corr = 1 + 0.07 * np.sin(V * 2 * math.pi / 0.25) * (R.mpp < 0.2)
        col = _roof_base(R, b, p["colour"], 2.0, 0.25) * corr[..., None]
        R.paint(it.poly, col, b=b)
        R.line(np.vstack([it.poly, it.poly[:1]]), np.asarray(p["colour"]) * 0.6, 0.8, 0.6)


def d_roof(R, it):
    d_flat_roof(R, it)


def d_damaged(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    dark = _roof_base(R, b, (0.20, 0.19, 0.18), 1.0, 0.1)
    R.paint(it.poly, dark, b=b)
    for frag, c in p.get("rubble", []):
        R.paint(frag, c, 0.95)
    for poly in p.get("intact", []):
        bb = R.box(poly)
        if bb is None:
            continue
        R.paint(poly, _roof_base(R, bb, p["colour"], 3.0, 0.1), b=bb)
        _cracks(R, poly, 3, (0.15, 0.14, 0.13))
        R.line(np.vstack([poly, poly[:1]]), np.asarray(p["colour"]) * 0.6, 1.0, 0.8)
    for slab, tilt in p.get("slabs", []):
        c = np.asarray(p["colour"], np.float32) * (0.7 + 0.5 * tilt)
        R.paint(slab, jitter(R, c, 0.05), 0.97)
        R.line(np.vstack([slab, slab[:1]]), c * 0.5, 0.8, 0.7)
    for seg in p.get("beams", []):
        R.line(seg, (0.35, 0.25, 0.2), max(0.8, 0.2 / R.mpp), 0.9)


# ====================================================================== vegetation
def d_tree(R, it):
    p = it.p
    b = R.box(it.poly, pad=1)
    if b is None:
        return
    x0, y0, x1, y1 = b
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    hf = np.zeros(xx.shape, np.float32)
    for (lx, ly, lr, lh) in p["lobes"]:
        d2 = ((xx - lx) ** 2 + (yy - ly) ** 2) / (lr * lr)
        hf = np.maximum(hf, lh * np.sqrt(np.clip(1 - d2, 0, 1)))
    hf += 0.25 * R.noise(b, 0.5, 2) * (hf > 0) * (p["radius_m"] / 4)
    lam = R.shade_height(cv2.GaussianBlur(hf, (0, 0), 0.6))
    cx, cy = p["centre"]
    rr = np.hypot(xx - cx, yy - cy) / (p["radius_m"] / R.mpp)
    core = 0.75 + 0.25 * np.clip(rr, 0, 1)
    leaf = 1 + 0.12 * R.noise(b, 0.35, 2)
    sh = (0.35 + 0.85 * lam) * core * leaf
    col = np.asarray(p["colour"], np.float32)[None, None] * sh[..., None]
    R.paint(it.poly, col, b=b)


def d_hedge(R, it):
    b = R.box(it.poly)
    col = np.asarray(it.p["colour"], np.float32)[None, None] * (0.9 + 0.12 * R.noise(b, 0.4, 2))[..., None]
    R.paint(it.poly, col, b=b)


# ====================================================================== industrial
def d_container(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    cx, cy, ang, L, W = local_frame(it.poly)
    U, V = R.uv(b, cx, cy, ang)
    hl = L * R.mpp / 2
    corr = 1 + 0.08 * np.sin(U * 2 * math.pi / 0.3) * (R.mpp < 0.25)
    end = np.clip((np.abs(U) - (hl - 0.25)) / 0.25, 0, 1)
    sh = corr * (1 - 0.25 * end) * (1 + 0.04 * R.noise(b, 1.5)) + 0.02 * R.rng.standard_normal(U.shape)
    col = jitter(R, p["colour"], 0.03)[None, None] * sh[..., None]
    R.paint(it.poly, col, b=b)
    R.line(np.vstack([it.poly, it.poly[:1]]), np.asarray(p["colour"]) * 0.55, 0.7, 0.7)
    for seg in p.get("seams", []):
        R.line(seg, np.asarray(p["colour"]) * 0.6, 0.8, 0.8)


def d_tank(R, it):
    p = it.p
    b = R.box(it.poly, pad=1)
    if b is None:
        return
    x0, y0, x1, y1 = b
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    cx, cy = p["centre"]
    r = p["r"]
    d = np.hypot(xx - cx, yy - cy) / r
    dome = p.get("dome", 0.15) * r * R.mpp * np.sqrt(np.clip(1 - d * d, 0, 1))
    lam = R.shade_height(dome)
    sh = 0.55 + 0.55 * lam
    rings = 1 - 0.06 * (np.abs(np.sin(d * math.pi * 4)) < 0.15)
    col = np.asarray(p["colour"], np.float32)[None, None] * (sh * rings)[..., None]
    R.paint(it.poly, col, b=b)
    R.line(np.vstack([it.poly, it.poly[:1]]), np.asarray(p["colour"]) * 0.55, 1.0, 0.7)
    a = p.get("walk", 0.7)
    R.line([[cx, cy], [cx + r * math.cos(a), cy + r * math.sin(a)]], (0.3, 0.3, 0.3), max(0.7, 0.5 / R.mpp), 0.6)


def d_solar(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    cx, cy, ang, L, W = local_frame(it.poly)
    U, V = R.uv(b, cx, cy, ang)
    base = np.array(p.get("colour", (0.07, 0.11, 0.22)), np.float32)
    # specular sheen varying along the row + tiny cell texture
    sheen = 0.9 + 0.25 * (0.5 + 0.5 * np.sin(U * 0.15 + p.get("phase", 0)))
    col = base[None, None] * sheen[..., None]
    mod_u, mod_v = 1.0, W * R.mpp / p.get("modules_across", 2)
    if R.mpp < 0.2:
        fw = max(0.03, 0.45 * R.mpp)
        frame = ((U % mod_u) < fw) | (((V + W * R.mpp / 2) % mod_v) < fw)
        col[frame] = (0.62, 0.64, 0.68)
    else:
        # modules below the pixel pitch: only a faint periodic sheen survives
        frame = np.zeros(U.shape, bool)
        col *= (1 + 0.08 * np.sin(U * 2 * math.pi / 4.0))[..., None]
        mid = np.abs(V) < 0.6 * R.mpp
        if p.get("modules_across", 2) > 1:
            col[mid] = col[mid] * 0.6 + 0.4 * np.array([0.5, 0.52, 0.56], np.float32)
    if R.mpp < 0.08:
        cells = ((U % 0.166) < 0.012) | (((V + 5) % 0.166) < 0.012)
        col[cells & ~frame] *= 1.35
    R.paint(it.poly, col, b=b)
    R.line(np.vstack([it.poly, it.poly[:1]]), (0.55, 0.57, 0.6), max(0.6, 0.05 / R.mpp), 0.8)


def d_rack(R, it):
    """Shelving seen from above: grey steel frame, bays of stored goods."""
    p = it.p
    b = R.box(it.poly)
    cx, cy, ang, L, W = local_frame(it.poly)
    U, V = R.uv(b, cx, cy, ang)
    bay = 1.8
    k = np.floor(U / bay).astype(np.int64) + 1000
    j = (V > 0).astype(np.int64)
    hsh = (((k * 2654435761 + j * 40503 + int(p.get("seed", 0)) * 97) % 1021) / 1021.0).astype(np.float32)
    palette = np.array([[0.62, 0.48, 0.32], [0.78, 0.76, 0.72], [0.35, 0.45, 0.62], [0.55, 0.28, 0.22],
                        [0.30, 0.32, 0.34], [0.70, 0.62, 0.40]], np.float32)
    col = palette[(hsh * 5.99).astype(int)]
    empty = hsh > 0.85
    col[empty] = (0.38, 0.38, 0.40)
    col *= (0.85 + 0.2 * R.noise(b, 0.3, 2))[..., None]
    fw = max(0.06, 0.6 * R.mpp)
    beam = ((U % bay) < fw) | (np.abs(np.abs(V) - W * R.mpp / 2) < fw) | (np.abs(V) < fw * 0.6)
    col[beam] = p.get("frame", (0.55, 0.57, 0.6))
    R.paint(it.poly, col, b=b)


def d_wall(R, it):
    b = R.box(it.poly)
    c = np.asarray(it.p.get("colour", (0.70, 0.68, 0.64)), np.float32)
    col = c[None, None] * (1 + 0.06 * R.noise(b, 0.6, 2))[..., None]
    R.paint(it.poly, col, b=b)
    R.line(np.vstack([it.poly, it.poly[:1]]), c * 0.7, 0.6, 0.5)


def d_pillar(R, it):
    d_wall(R, it)


def d_fence(R, it):
    p = it.p
    d = R.s.shadow_vec() * it.height
    R.line([np.asarray(p["a"]) + d * 0.5, np.asarray(p["b"]) + d * 0.5], (0.0, 0.0, 0.0),
           max(0.6, 0.05 / R.mpp), 0.25)
    R.line([p["a"], p["b"]], p.get("colour", (0.55, 0.56, 0.55)), max(0.7, 0.08 / R.mpp), 0.9)
    a, bb = np.asarray(p["a"]), np.asarray(p["b"])
    L = np.linalg.norm(bb - a) * R.mpp
    for t in np.arange(0, L, 2.5) / max(L, 1e-6):
        q = a + (bb - a) * t
        s = max(0.6, 0.1 / R.mpp)
        R.paint(np.array([q + [-s, -s], q + [s, -s], q + [s, s], q + [-s, s]]), (0.28, 0.28, 0.28), 0.9)


def d_table(R, it):
    p = it.p
    for ch in p.get("chairs", []):
        R.paint(ch, p.get("chair_colour", (0.3, 0.3, 0.32)), 0.95)
    top = p.get("top", it.poly)
    b = R.box(top)
    c = np.asarray(p.get("colour", (0.75, 0.62, 0.45)), np.float32)
    R.paint(top, c[None, None] * (1 + 0.05 * R.noise(b, 0.3, 2))[..., None], b=b)
    R.line(np.vstack([top, top[:1]]), c * 0.6, 0.7, 0.6)


def d_box(R, it):
    b = R.box(it.poly)
    c = jitter(R, it.p.get("colour", (0.66, 0.50, 0.32)), 0.06)
    R.paint(it.poly, c[None, None] * (1 + 0.05 * R.noise(b, 0.2, 1))[..., None], b=b)
    cx, cy, ang, L, W = local_frame(it.poly)
    u = np.array([math.cos(ang), math.sin(ang)]) * L / 2
    R.line([[cx - u[0], cy - u[1]], [cx + u[0], cy + u[1]]], (0.82, 0.75, 0.55), max(0.5, 0.05 / R.mpp), 0.7)


# ====================================================================== vehicles, boats, living things
def d_vehicle(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    cx, cy, ang, L, W = local_frame(it.poly)
    if p.get("reverse"):
        ang += math.pi
    U, V = R.uv(b, cx, cy, ang)
    Lm, Wm = L * R.mpp, W * R.mpp
    body = np.asarray(p["colour"], np.float32)
    style = p.get("style", "car")
    col = np.empty(U.shape + (3,), np.float32)
    col[:] = body
    edge = np.clip(1 - (Wm / 2 - np.abs(V)) / (0.25 * Wm), 0, 1)
    shade = 1 - 0.3 * edge
    if style == "car":
        roof = (np.abs(U + 0.05 * Lm) < 0.2 * Lm) & (np.abs(V) < 0.36 * Wm)
        wind = (U > 0.15 * Lm) & (U < 0.31 * Lm) & (np.abs(V) < 0.40 * Wm - (U - 0.15 * Lm) * 0.5)
        rear = (U < -0.25 * Lm) & (U > -0.36 * Lm) & (np.abs(V) < 0.36 * Wm)
        col[roof] = body * 1.08
        glass = np.array([0.10, 0.12, 0.15], np.float32)
        col[wind] = glass + 0.12 * np.clip(V[wind] / Wm + 0.5, 0, 1)[:, None]
        col[rear] = glass * 1.2
        if p.get("lightbar"):
            lb = (np.abs(U + 0.05 * Lm) < 0.04 * Lm) & (np.abs(V) < 0.35 * Wm)
            col[lb & (V > 0)] = (0.9, 0.1, 0.1)
            col[lb & (V <= 0)] = (0.1, 0.2, 0.95)
    elif style == "truck":
        cab = U > 0.5 * Lm - 2.2
        trailer = U < 0.5 * Lm - 2.5
        col[trailer] = np.asarray(p.get("trailer", (0.85, 0.85, 0.83)), np.float32)
        col[~cab & ~trailer] = (0.15, 0.15, 0.15)
        wind = cab & (U > 0.5 * Lm - 0.8) & (U < 0.5 * Lm - 0.3)
        col[wind] = (0.1, 0.12, 0.15)
        ribs = trailer & ((U % 1.2) < max(0.05, 0.5 * R.mpp))
        col[ribs] *= 0.85
        if p.get("stripe"):
            col[trailer & (np.abs(V) < 0.12 * Wm)] = p["stripe"]
    elif style == "bus":
        win = (np.abs(V) > 0.3 * Wm) & (np.abs(U) < 0.45 * Lm)
        col[win] = body * 0.7
        col[(U > 0.44 * Lm)] = (0.1, 0.12, 0.15)
        col[(np.abs(U) < 0.4 * Lm) & (np.abs(V) < 0.2 * Wm) & ((U % 3) < 1.2)] = (0.65, 0.66, 0.68)
    if p.get("burnt"):
        col = col * 0.25 + 0.05
    col *= (shade * (1 + 0.03 * R.noise(b, 0.5, 1)))[..., None]
    R.paint(it.poly, col, b=b)


def d_boat(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    cx, cy, ang, L, W = p["frame"]
    U, V = R.uv(b, cx, cy, ang)
    Wm = W * R.mpp
    hull = np.asarray(p["hull"], np.float32)
    shade = 0.75 + 0.3 * np.clip(1 - np.abs(V) / (Wm / 2), 0, 1)
    col = hull[None, None] * shade[..., None]
    R.paint(it.poly, col, b=b)
    if p.get("deck") is not None:
        R.paint(p["deck"], p.get("deck_colour", (0.62, 0.5, 0.35)), 0.95)
    for poly in p.get("cabins", []):
        R.paint(poly, (0.92, 0.92, 0.9), 0.98)
        R.line(np.vstack([poly, poly[:1]]), (0.3, 0.35, 0.4), max(0.6, 0.1 / R.mpp), 0.8)
    R.line(np.vstack([it.poly, it.poly[:1]]), hull * 0.55, max(0.6, 0.1 / R.mpp), 0.7)


def d_person(R, it):
    p = it.p
    R.paint(it.poly, p["colour"], 0.95)
    cx, cy = p["centre"]
    r = max(0.5, 0.11 / R.mpp)
    a = np.linspace(0, 2 * math.pi, 10)
    R.paint(np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1), p.get("head", (0.22, 0.16, 0.12)), 0.9)


def d_animal(R, it):
    p = it.p
    b = R.box(it.poly)
    c = np.asarray(p["colour"], np.float32)
    R.paint(it.poly, c[None, None] * (1 + 0.08 * R.noise(b, 0.3, 1))[..., None], b=b)
    R.paint(p["head"], c * 0.8, 0.95)


# ====================================================================== debris, fire, smoke
def d_debris(R, it):
    p = it.p
    b = R.box(it.poly)
    if b is None:
        return
    dust = np.asarray(p.get("dust", (0.55, 0.52, 0.47)), np.float32)
    for dp in p.get("dust_polys") or [it.poly]:
        db = R.box(dp)
        if db is not None:
            R.paint(dp, dust[None, None] * (1 + 0.1 * R.noise(db, 0.5, 2))[..., None], 0.7, b=db)
    for frag, c in p["frags"]:
        R.paint(frag, c, 0.97)
    for seg in p.get("rods", []):
        R.line(seg, (0.25, 0.2, 0.17), max(0.5, 0.04 / R.mpp), 0.8)


def d_fire(R, it):
    p = it.p
    cx, cy = p["centre"]
    rpx = p["r"]
    # glow (additive, around the flames)
    gb = R.box(np.array([[cx - 3 * rpx, cy - 3 * rpx], [cx + 3 * rpx, cy + 3 * rpx]]))
    if gb is not None:
        x0, y0, x1, y1 = gb
        yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
        d = np.hypot(xx - cx, yy - cy) / rpx
        g = np.exp(-d * d / 3.0) * 0.35
        R.img[y0:y1, x0:x1] += g[..., None] * np.array([1.0, 0.45, 0.1], np.float32)
    b = R.box(it.poly)
    if b is None:
        return
    x0, y0, x1, y1 = b
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    d = np.hypot(xx - cx, yy - cy) / rpx + 0.35 * R.noise(b, 0.5 + 0.1 * rpx * R.mpp, 3)
    t = np.clip(d, 0, 1.2)[..., None]
    hot = np.array([1.0, 0.97, 0.75], np.float32)
    mid = np.array([1.0, 0.62, 0.12], np.float32)
    edge = np.array([0.75, 0.18, 0.04], np.float32)
    col = np.where(t < 0.5, hot + (mid - hot) * (t / 0.5), mid + (edge - mid) * np.clip((t - 0.5) / 0.6, 0, 1))
    R.paint(it.poly, col, b=b)


def d_smoke(R, it):
    p = it.p
    x0, y0, x1, y1 = p["box"]
    a = p["alpha"]
    grey = p["grey"][..., None] if np.ndim(p["grey"]) == 2 else p["grey"]
    reg = R.img[y0:y1, x0:x1]
    reg[:] = reg * (1 - a[..., None]) + grey * a[..., None]
