"""From a drawn canvas to a photograph-like image, and the scenario directory around it.

Order of work: materials and their multi-scale textures -> per-object tints and fine patterns -> painted
markings -> lighting from the height field (Lambert on surface normals, sky light with ambient occlusion,
cast shadows by a max-plus sweep towards the sun, so a shadow's length is height / tan(sun elevation)) ->
emissive fire and glow -> smoke -> the camera (haze, white balance, exposure and tone, vignetting, optical
blur or satellite sharpening, band misregistration, shot and read noise, JPEG).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from app.domain.ontology import CLASS_PLANNING, Planning
from tools.devrender.canvas import MAT, MATERIALS, NOISE_SCALES_M, Canvas, clip_polygon, planning_of, polygon_area

VEGETATION = ("grass", "lawn", "crop", "forest_floor", "crown", "hedge", "scrub", "conifer")


@dataclass
class Look:
    """Scene-wide appearance: season, sun, sky and the camera that took the picture."""

    season: str  # spring | summer | autumn | winter
    sun_az: float  # radians clockwise from north (image up)
    sun_el: float  # radians above the horizon
    overcast: bool
    platform: str  # satellite | drone

    @staticmethod
    def draw(rng: np.random.Generator, mpp: float, season: str | None = None) -> Look:
        season = season or str(rng.choice(["spring", "summer", "summer", "autumn", "winter"]))
        el = math.radians(float(rng.uniform(18, 70)))
        return Look(season, float(rng.uniform(0, 2 * math.pi)), el, bool(rng.random() < 0.12),
                    "satellite" if mpp >= 0.3 else "drone")


def noise_field(rng: np.random.Generator, h: int, w: int, scale_px: float) -> np.ndarray:
    """Smooth value noise with features ``scale_px`` wide and unit spread; finer than a pixel it averages out
    (its spread shrinks with the scale), as a sensor integrates it."""
    if scale_px <= 1.0:
        return (rng.standard_normal((h, w), dtype=np.float32) * max(scale_px, 0.05)).astype(np.float32)
    gh, gw = int(h / scale_px) + 3, int(w / scale_px) + 3
    grid = rng.standard_normal((gh, gw), dtype=np.float32)
    big = cv2.resize(grid, (int(gw * scale_px), int(gh * scale_px)), interpolation=cv2.INTER_CUBIC)
    return big[:h, :w] * 1.15


def _palette(rng: np.random.Generator, look: Look) -> np.ndarray:
    pal = np.array([m[0] for m in MATERIALS.values()], np.float32)
    pal *= rng.uniform(0.92, 1.08, (len(pal), 1)).astype(np.float32)  # this town's asphalt, this year's grass
    pal *= rng.uniform(0.96, 1.04, (len(pal), 3)).astype(np.float32)
    veg = [MAT[n] for n in VEGETATION]
    if look.season == "spring":
        pal[veg] *= np.array([0.95, 1.08, 0.85], np.float32)
    elif look.season == "autumn":
        pal[veg] = pal[veg] * 0.6 + np.array([0.42, 0.38, 0.18], np.float32) * 0.4
    elif look.season == "winter":
        pal[veg] = pal[veg] * 0.5 + np.array([0.36, 0.35, 0.26], np.float32) * 0.5
        pal[MAT["crown"]] = pal[MAT["bare_tree"]]
    return pal


def _shift(a: np.ndarray, dx: float, dy: float, border: float = 0.0) -> np.ndarray:
    """out(p) = a(p + (dx, dy)), bilinear."""
    m = np.array([[1, 0, dx], [0, 1, dy]], np.float32)
    return cv2.warpAffine(a, m, (a.shape[1], a.shape[0]), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=border)


def cast_shadows(h: np.ndarray, mpp: float, az: float, el: float) -> np.ndarray:
    """Shadow amount in [0, 1]: a pixel is shadowed when some point towards the sun, d metres away, stands
    higher than d * tan(el) above it. max over d of h(p + d s) - d tan(el) by doubling steps (log2 of the
    longest shadow in pixels), exact along the sun ray up to bilinear resampling."""
    sx, sy = math.sin(az), -math.cos(az)
    drop = mpp * math.tan(el)  # metres the ray rises per pixel
    hmax = float(h.max())
    if hmax <= 0.2:
        return np.zeros_like(h)
    reach = hmax / drop
    s = h.copy()
    step = 1.0
    while step <= reach * 1.01:
        s = np.maximum(s, _shift(s, sx * step, sy * step) - np.float32(step * drop))
        step *= 2
    return np.clip((s - h - 0.15) / 0.35, 0.0, 1.0)


def compose(cv: Canvas, look: Look, rng: np.random.Generator) -> np.ndarray:
    """The canvas as a float RGB photograph in [0, 1] (before the camera)."""
    hh, ww, mpp = cv.height, cv.width, cv.mpp
    pal = _palette(rng, look)
    weights = np.array([m[1] for m in MATERIALS.values()], np.float32)
    chroma = np.array([m[2] for m in MATERIALS.values()], np.float32)
    mat = cv.mat
    tex = np.zeros((hh, ww), np.float32)
    for k, scale in enumerate(NOISE_SCALES_M):
        tex += weights[mat, k] * noise_field(rng, hh, ww, scale / mpp)
    hue = noise_field(rng, hh, ww, 3.0 / mpp) * 0.6 + noise_field(rng, hh, ww, 25.0 / mpp) * 0.4
    img = pal[mat] * (1.0 + tex)[..., None]
    img += (chroma[mat] * hue)[..., None] * np.array([1.0, 0.7, -0.6], np.float32)
    img += cv.tint
    img *= cv.detail[..., None]
    a = cv.paint[..., None]
    img = img * (1 - a) + cv.paint_rgb * a * (1.0 + 0.05 * tex[..., None])

    # lighting
    sx, sy = math.sin(look.sun_az), -math.cos(look.sun_az)
    lx, ly, lz = sx * math.cos(look.sun_el), sy * math.cos(look.sun_el), math.sin(look.sun_el)
    hs = cv2.GaussianBlur(cv.h, (0, 0), 0.6) if mpp < 0.5 else cv.h
    gy, gx = np.gradient(hs, mpp)
    wall = (gx * gx + gy * gy) > 6.0
    gx[wall] = 0.0
    gy[wall] = 0.0
    ndotl = np.maximum((-gx * lx - gy * ly + lz) / np.sqrt(gx * gx + gy * gy + 1.0), 0.0)
    amb, dif = (0.75, 0.25) if look.overcast else (0.38, 0.62)
    shadow = cast_shadows(cv.h, mpp, look.sun_az, look.sun_el)
    blur_px = max(0.5, 0.25 / mpp)
    shadow = cv2.GaussianBlur(shadow, (0, 0), min(blur_px, 3.0))
    if look.overcast:
        shadow = cv2.GaussianBlur(shadow, (0, 0), max(1.0, 1.0 / mpp)) * 0.5
    ao_sigma = max(0.8, 1.5 / mpp)
    ao = np.clip((cv2.GaussianBlur(cv.h, (0, 0), ao_sigma) - cv.h) / 6.0, 0.0, 0.45)
    warm = max(0.0, 1.0 - (math.degrees(look.sun_el) - 15) / 35)  # low sun: warmer light, bluer shadows
    sun_rgb = np.array([1.0 + 0.10 * warm, 1.0, 1.0 - 0.16 * warm], np.float32)
    sky_rgb = np.array([0.86, 0.95, 1.16], np.float32)
    norm = amb * sky_rgb * 0.92 + dif * lz * sun_rgb  # flat sunlit ground keeps its colour: shadows turn blue
    direct = (dif * ndotl * (1.0 - shadow))[..., None] * sun_rgb
    sky = (amb * (1.0 - ao))[..., None] * sky_rgb
    img = img * (direct + sky) / norm

    water = np.isin(mat, [MAT["water"], MAT["water_shallow"], MAT["water_murky"], MAT["pool"]])
    if water.any():  # depth from the shore (shallow, lighter water near it), waves, sky reflection, glitter
        natural = water & (mat != MAT["pool"])
        if natural.any():
            depth = cv2.distanceTransform(natural.astype(np.uint8), cv2.DIST_L2, 5) * mpp
            deep = np.exp(-depth / rng.uniform(3.0, 15.0))[..., None]
            bed = pal[MAT[str(rng.choice(["sand_wet", "water_shallow", "mud"]))]]
            shallow = (pal[MAT["water"]] * 0.45 + bed * 0.55) + 0.04 * tex[..., None]
            img = np.where(natural[..., None], img * (1 - 0.8 * deep) + shallow * 0.8 * deep, img)
        wave_dir = rng.uniform(0, math.pi)
        yy, xx = np.mgrid[0:hh, 0:ww].astype(np.float32) * np.float32(mpp)
        waves = np.sin((xx * math.cos(wave_dir) + yy * math.sin(wave_dir)) * (2 * math.pi / rng.uniform(2.0, 6.0))
                       + 2.0 * noise_field(rng, hh, ww, 8.0 / mpp))
        ripple = 0.03 * waves * min(1.0, 1.5 / mpp) * (0.3 if look.overcast else 1.0)
        glint = np.clip(noise_field(rng, hh, ww, 0.3 / mpp) + 0.6 * waves - 2.0, 0, None) * 0.12
        img[water] += (0.03 + ripple[water] + glint[water])[:, None]

    fire = mat == MAT["fire"]
    if fire.any():
        heat = np.clip(0.55 + 0.3 * noise_field(rng, hh, ww, 1.2 / mpp) + 0.15 * noise_field(rng, hh, ww, 0.3 / mpp),
                       0, 1)
        heat = cv2.GaussianBlur(heat * fire, (0, 0), max(0.6, 0.3 / mpp))
        core = np.stack([0.55 + 0.5 * heat, 0.12 + 0.75 * heat ** 1.5, 0.02 + 0.45 * heat ** 3], -1)
        img[fire] = core[fire]
        glow = cv2.GaussianBlur(fire.astype(np.float32), (0, 0), max(1.5, 3.0 / mpp))
        img += glow[..., None] * np.array([0.45, 0.20, 0.03], np.float32)

    if cv.smoke.any():
        puffs = np.clip(0.8 + 0.3 * noise_field(rng, hh, ww, 4.0 / mpp) + 0.12 * noise_field(rng, hh, ww, 1.0 / mpp),
                        0, 1.3)
        alpha = np.clip(cv2.GaussianBlur(cv.smoke, (0, 0), max(1.0, 1.5 / mpp)) * puffs * 1.25, 0, 0.95)
        grey = rng.uniform(0.3, 0.8) + 0.1 * noise_field(rng, hh, ww, 6.0 / mpp)
        smoke_rgb = grey[..., None] * np.array([0.95, 0.93, 0.90], np.float32)
        img = img * (1 - alpha[..., None]) + smoke_rgb * alpha[..., None]
    return img


def camera(img: np.ndarray, look: Look, mpp: float, rng: np.random.Generator) -> np.ndarray:
    """The sensor and its processing: returns uint8 RGB."""
    hh, ww = img.shape[:2]
    if look.platform == "satellite":  # path radiance: a bluish veil, stronger over a long slant path
        haze = rng.uniform(0.03, 0.14)
        img = img * (1 - haze) + haze * np.array([0.62, 0.70, 0.82], np.float32)
    if rng.random() < (0.12 if look.platform == "satellite" else 0.04) and not look.overcast:
        # broken cumulus somewhere up-sun: their shadows (soft, 30-50% darker), sometimes a thin veil as well
        scale = rng.uniform(150, 600) / mpp
        cloud = noise_field(rng, hh, ww, scale) + 0.4 * noise_field(rng, hh, ww, scale / 4)
        cover = np.clip((cloud - rng.uniform(0.6, 1.4)) * 2.0, 0, 1)
        img = img * (1.0 - rng.uniform(0.3, 0.5) * cover)[..., None]
        if rng.random() < 0.5:
            veil = np.clip((_shift(cloud, float(rng.uniform(-40, 40)), float(rng.uniform(-40, 40))) - 1.2), 0, 1)
            veil *= rng.uniform(0.15, 0.35)
            img = img * (1 - veil[..., None]) + veil[..., None] * 0.9
    wb = rng.uniform(0.92, 1.08, 3).astype(np.float32)
    wb /= wb.mean()
    if look.season == "winter":
        wb *= np.array([0.97, 1.0, 1.04], np.float32)
    exposure = rng.uniform(0.85, 1.2)
    img = img * wb * exposure
    if look.platform == "drone":
        yy, xx = np.mgrid[0:hh, 0:ww].astype(np.float32)
        r2 = ((xx - ww / 2) ** 2 + (yy - hh / 2) ** 2) / ((ww / 2) ** 2 + (hh / 2) ** 2)
        img *= (1.0 - rng.uniform(0.08, 0.35) * r2 ** 1.5)[..., None]
        sigma = rng.uniform(0.35, 0.9)
        img = cv2.GaussianBlur(img, (0, 0), sigma)
        if rng.random() < 0.15:  # motion blur along the flight direction
            k = int(rng.integers(3, 6))
            kern = np.zeros((k, k), np.float32)
            kern[k // 2, :] = 1.0 / k
            rot = cv2.getRotationMatrix2D(((k - 1) / 2, (k - 1) / 2), float(rng.uniform(0, 180)), 1.0)
            kern = cv2.warpAffine(kern, rot, (k, k))
            img = cv2.filter2D(img, -1, kern / max(kern.sum(), 1e-6))
    else:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.55, 1.0))
        soft = cv2.GaussianBlur(img, (0, 0), 1.6)
        img = img + rng.uniform(0.3, 0.9) * (img - soft)  # pan-sharpening overshoot
        for ch, (dx, dy) in ((0, rng.uniform(-0.4, 0.4, 2)), (2, rng.uniform(-0.4, 0.4, 2))):
            img[..., ch] = _shift(np.ascontiguousarray(img[..., ch]), float(dx), float(dy), 0.3)
    grey = img.mean(axis=2, keepdims=True)
    sat = rng.uniform(0.6, 0.9) if look.platform == "satellite" else rng.uniform(0.8, 1.05)
    img = grey + (img - grey) * sat
    img = np.clip(img, 0, None)
    img = img / (1.0 + 0.18 * img)  # soft highlight roll-off
    img = np.clip(img * 1.12, 0, 1) ** rng.uniform(0.9, 1.08)
    shot = rng.uniform(0.0001, 0.0008) if look.platform == "drone" else rng.uniform(0.00005, 0.0003)
    read = rng.uniform(0.002, 0.008)
    sigma = np.sqrt(shot * img + read * read)
    img = img + sigma * rng.standard_normal(img.shape, dtype=np.float32)
    out = np.clip(img * 255.0 + 0.5, 0, 255).astype(np.uint8)
    quality = int(rng.integers(62, 94))
    ok, enc = cv2.imencode(".jpg", cv2.cvtColor(out, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    assert ok
    return cv2.cvtColor(cv2.imdecode(enc, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def truth_objects(cv: Canvas) -> list[dict]:
    """The drawn objects in pixels, clipped to the image, layered: later ones lie on top."""
    out, counts = [], {}
    # free regions first, then what stands on them: a ground-level free fill never paints over something
    # standing (Canvas.fill), so this order reads the same as the drawing order, pixel for pixel
    ordered = [o for o in cv.objects if CLASS_PLANNING[o.label] == Planning.free] + \
        [o for o in cv.objects if CLASS_PLANNING[o.label] != Planning.free]
    for ob in ordered:
        poly = cv.to_px(ob.polygon)
        if poly.min() < 0 or poly[:, 0].max() > cv.width or poly[:, 1].max() > cv.height:
            poly = clip_polygon(poly, cv.width, cv.height)
        if len(poly) < 3 or polygon_area(poly) < 0.5:
            continue
        n = counts.get(ob.label, 0) + 1
        counts[ob.label] = n
        poly = np.round(poly, 2)
        lo, hi = poly.min(axis=0).tolist(), poly.max(axis=0).tolist()
        out.append({
            "id": f"{ob.label}_{n}", "label": ob.label, "bbox": lo + hi, "polygon": poly.tolist(),
            "planning": planning_of(ob.label), "height_m": round(ob.height_m, 2),
            **({"stand": True} if ob.stand else {}),
        })
    return out


def write_scene(out_dir: Path, name: str, image: np.ndarray, scenario: dict, truth: dict) -> Path:
    d = Path(out_dir) / name
    d.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(d / "image.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 3])
    (d / "scenario.json").write_text(json.dumps(scenario, indent=1) + "\n")
    (d / "truth.json").write_text(json.dumps(truth, separators=(",", ":")) + "\n")
    return d
