"""Heavy style shift of the project's own renderer, for training the render-path model and for a
development check (issue 13, session 4). Never the independent renderer (tools/altrender).

The committed ``random_style`` varies the look mildly around the committed palette. Images from
another renderer differ far more: other ground colours under similar roofs, warehouse roofs many times
the size of a house, painted pads in other colours, camera casts, haze and JPEG. ``shifted_variant``
draws a random outdoor layout from the project's renderer under

* a palette shifted per material (hue, saturation, value; greens by season), roofs in greys as close to
  the ground as concrete can be, pads and markings in random colours;
* grounds of grass, soil, sand, concrete or asphalt and more hard-ground patches; buildings scaled up
  to 4x (warehouses), a road network of several roads;
* ground resolutions 0.05-2 m/px (log-uniform, most between 0.05 and 0.6; the extent grows with it);
* a camera model after rendering: gamma, contrast, white-balance cast, haze, blur, noise and a JPEG
  round trip.

Seeds: :data:`TRAIN_SHIFT_SEEDS` (pixel model), :data:`REGION_SHIFT_SEEDS` (region and leftover
classifiers), :data:`DEV_SHIFT_SEEDS` (the development check, never trained on).
``python -m tools.perception.style_shift --out DIR`` writes the development scenes as scenario
directories (``image.png``, ``truth.json``, ``scenario.json``) for ``benchmarks/bench_perception_real.py
--altrender DIR``-style scoring.
"""

from __future__ import annotations

import argparse
import colorsys
import json
import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

TRAIN_SHIFT_SEEDS = range(5000, 5090)
REGION_SHIFT_SEEDS = range(6000, 6040)
DEV_SHIFT_SEEDS = range(7000, 7016)
#: session 6: "another renderer" looks on top of the shift (:func:`other_renderer`): the synthetic gate's
#: training renders, and a second development set (never trained on)
GATE_BROAD_SEEDS = range(5100, 5160)
DEV_BROAD_SEEDS = range(7100, 7116)

GROUNDS = ("grass", "grass", "soil", "sand", "concrete", "asphalt")


def _shift(colour, hue: float, sat: float, val: float):
    h, s, v = colorsys.rgb_to_hsv(*colour)
    r, g, b = colorsys.hsv_to_rgb((h + hue) % 1.0, min(max(s * sat, 0.0), 1.0), min(max(v * val, 0.0), 1.0))
    return (r, g, b)


def heavy_style(rng: np.random.Generator, meters_per_pixel: float):
    """A style far from the committed look (see the module docstring)."""
    from tools.scenes.style import default_style

    base = default_style(False)
    season = float(rng.uniform(-0.10, 0.06))
    palette = {}
    for name, colour in base.palette.items():
        green = name in ("grass", "crop", "vegetation", "tree")
        palette[name] = _shift(colour, season + rng.uniform(-0.02, 0.02) if green else rng.uniform(-0.06, 0.06),
                               rng.uniform(0.5, 1.6), rng.uniform(0.65, 1.4))
    for name in ("marking", "hazard"):  # pad and road paint: white, yellow, red, blue ...
        palette[name] = colorsys.hsv_to_rgb(float(rng.uniform()), float(rng.uniform(0, 0.9)), float(rng.uniform(0.6, 1)))
    ground_grey = float(rng.uniform(0.35, 0.75))
    roofs = [_shift(c, rng.uniform(-0.05, 0.05), rng.uniform(0.5, 1.5), rng.uniform(0.7, 1.3))
             for c in base.roof_colours]
    roofs += [tuple(np.clip(ground_grey * rng.uniform(0.85, 1.15) + rng.uniform(-0.02, 0.02, 3), 0, 1))
              for _ in range(3)]
    return replace(
        base,
        palette=palette,
        roof_colours=tuple(tuple(float(v) for v in c) for c in roofs),
        car_colours=tuple(colorsys.hsv_to_rgb(float(rng.uniform()), float(rng.uniform(0, 1)), float(rng.uniform(0.1, 1)))
                          for _ in range(8)),
        sun_azimuth_deg=float(rng.uniform(0, 360)),
        sun_elevation_deg=float(rng.uniform(35, 80)),
        shadow_strength=float(rng.uniform(0.15, 0.7)),
        ambient=float(rng.uniform(0.75, 1.25)),
        tint=tuple(float(v) for v in rng.uniform(0.88, 1.12, size=3)),
        colour_jitter=float(rng.uniform(0.03, 0.15)),
        texture_scale=float(rng.uniform(0.4, 2.5)),
        texture_contrast=float(rng.uniform(0.4, 2.0)),
        noise_sigma=float(rng.uniform(0.0, 5.0)),
        blur_sigma=float(rng.uniform(0.0, 1.2)),
        vignette=float(rng.uniform(0.0, 0.3)),
        meters_per_pixel=meters_per_pixel,
    )


def shifted_layout(rng: np.random.Generator, meters_per_pixel: float):
    """A random outdoor layout of the project's vocabulary on another ground, with warehouse-size
    buildings and a road network; about 400-900 px a side at ``meters_per_pixel``."""
    from tools.scenes.layout import Item, blob, rect
    from tools.scenes.random_layout import random_layout

    side_px = rng.uniform(400, 900, 2)
    size = (float(side_px[0] * meters_per_pixel), float(side_px[1] * meters_per_pixel))
    area = size[0] * size[1]
    objects = int(np.clip(area / 150, 12, 70))
    layout = random_layout(rng, indoor=False, size_m=size, meters_per_pixel=meters_per_pixel, objects=objects)
    layout.ground = str(rng.choice(GROUNDS))
    w, h = size
    for _ in range(int(rng.integers(0, 4))):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        r = float(rng.uniform(0.08, 0.3) * min(w, h))
        layout.patches.append((str(rng.choice(["concrete", "asphalt", "soil", "sand"])),
                               blob(x, y, r, int(rng.integers(1_000_000)), 0.15)))
    for item in layout.items:
        scale = 1.0
        if item.label in ("building", "damaged_structure") and rng.random() < 0.6:
            extent = np.ptp(np.asarray(item.polygon), axis=0).max()
            scale = float(min(rng.uniform(1.3, 4.0), max(0.4 * min(w, h) / max(extent, 1e-6), 1.0)))
        elif item.label == "vegetation" or item.label == "water":
            scale = float(rng.uniform(0.7, 2.5))
        elif item.label == "road":
            width = float(rng.uniform(0.6, 2.5))
            cx, cy = np.mean(np.asarray(item.polygon), axis=0)
            pts = np.asarray(item.polygon) - (cx, cy)
            # widen across the road only: the road's long axis is its first edge or second
            e = pts[1] - pts[0]
            axis = e / (np.linalg.norm(e) + 1e-9) if np.linalg.norm(e) > np.linalg.norm(pts[2] - pts[1]) else \
                (pts[2] - pts[1]) / (np.linalg.norm(pts[2] - pts[1]) + 1e-9)
            along = pts @ axis
            across = pts - along[:, None] * axis
            item.polygon = [tuple(p) for p in (along[:, None] * axis + width * across + (cx, cy))]
            continue
        if scale != 1.0:
            pts = np.asarray(item.polygon)
            c = pts.mean(axis=0)
            item.polygon = [tuple(p) for p in (pts - c) * scale + c]
            if item.parts:
                item.parts = [[tuple(p) for p in (np.asarray(part) - c) * scale + c] for part in item.parts]
    # a road network: roads across the scene, horizontal and vertical
    for k in range(int(rng.integers(0, 3))):
        horizontal = bool(rng.random() < 0.5)
        width = float(rng.uniform(4, 18))
        pos = float(rng.uniform(0.1, 0.9)) * (h if horizontal else w)
        poly = rect(w / 2, pos, w * 1.2, width, 0.0) if horizontal else rect(pos, h / 2, width, h * 1.2, 0.0)
        layout.items.insert(0, Item(f"road_net_{k}", "road", poly))
    # pads on open ground, clear of every object's box (a pad under a roof would contradict its truth)
    boxes = [(*np.min(np.asarray(i.polygon), axis=0), *np.max(np.asarray(i.polygon), axis=0))
             for i in layout.items if i.label != "road"]
    for k in range(int(rng.integers(1, 4))):
        s = float(rng.uniform(2.5, 5.0))
        for _ in range(30):
            x, y = float(rng.uniform(0.1, 0.9) * w), float(rng.uniform(0.1, 0.9) * h)
            if all(x + s < b[0] - 1 or x - s > b[2] + 1 or y + s < b[1] - 1 or y - s > b[3] + 1 for b in boxes):
                layout.add(Item(f"landing_pad_net_{k}", "landing_pad", rect(x, y, s, s, 0.0)))
                boxes.append((x - s, y - s, x + s, y + s))
                break
    return layout


def repaint_pads(image: np.ndarray, truth: dict, rng: np.random.Generator) -> np.ndarray:
    """Landing pads in other looks: a random base colour, a ring or a square outline, an H."""
    out = image.copy()
    for obj in truth["objects"]:
        if obj["label"] != "landing_pad" or rng.random() < 0.3:
            continue
        poly = np.asarray(obj["polygon"], np.float32)
        x0, y0, x1, y1 = (int(v) for v in (poly[:, 0].min(), poly[:, 1].min(), poly[:, 0].max() + 1,
                                           poly[:, 1].max() + 1))
        x0, y0 = max(x0, 0), max(y0, 0)
        x1, y1 = min(x1, out.shape[1]), min(y1, out.shape[0])
        if x1 - x0 < 3 or y1 - y0 < 3:
            continue
        size = min(x1 - x0, y1 - y0)
        base = np.array(colorsys.hsv_to_rgb(float(rng.uniform()), float(rng.uniform(0, 0.9)),
                                            float(rng.uniform(0.2, 0.9)))) * 255
        paint = np.array(colorsys.hsv_to_rgb(float(rng.uniform()), float(rng.uniform(0, 0.4)),
                                             float(rng.uniform(0.85, 1.0)))) * 255
        patch = out[y0:y1, x0:x1].astype(np.float32)
        if rng.random() < 0.7:
            patch[:] = base
        t = max(int(round(size * 0.08)), 1)
        if rng.random() < 0.5:
            cv2.rectangle(patch, (t // 2, t // 2), (patch.shape[1] - 1 - t // 2, patch.shape[0] - 1 - t // 2),
                          paint.tolist(), t)
        cx, cy, hw, hh = patch.shape[1] / 2, patch.shape[0] / 2, size * 0.2, size * 0.25
        for a, b in (((cx - hw, cy - hh), (cx - hw, cy + hh)), ((cx + hw, cy - hh), (cx + hw, cy + hh)),
                     ((cx - hw, cy), (cx + hw, cy))):
            cv2.line(patch, tuple(int(round(v)) for v in a), tuple(int(round(v)) for v in b), paint.tolist(), t)
        out[y0:y1, x0:x1] = np.clip(patch, 0, 255).astype(np.uint8)
    return out


def camera(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Gamma, contrast, white-balance cast, haze, blur, noise and a JPEG round trip."""
    img = image.astype(np.float32) / 255.0
    img = img ** float(rng.uniform(0.7, 1.4))
    mean = img.mean()
    img = (img - mean) * float(rng.uniform(0.7, 1.35)) + mean
    img = img * rng.uniform(0.88, 1.12, 3).astype(np.float32)
    haze = float(rng.uniform(0, 0.25)) if rng.random() < 0.5 else 0.0
    img = img * (1 - haze) + haze * float(rng.uniform(0.6, 0.9))
    if rng.random() < 0.4:
        img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.4, 1.5)))
    img = img + rng.normal(0, float(rng.uniform(0, 0.02)), img.shape).astype(np.float32)
    out = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)
    if rng.random() < 0.7:
        _ok, buf = cv2.imencode(".jpg", cv2.cvtColor(out, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(50, 95))])
        out = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return out


def shifted_meters_per_pixel(rng: np.random.Generator) -> float:
    """Ground resolution: log-uniform 0.05-0.6 m/px, one draw in eight log-uniform 0.6-2 m/px."""
    lo, hi = (0.6, 2.0) if rng.random() < 0.125 else (0.05, 0.6)
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def shifted_variant(seed: int) -> tuple[np.ndarray, dict]:
    """(image, truth) of a heavily style-shifted outdoor render of the project's renderer."""
    from tools.scenes import render

    rng = np.random.default_rng(seed)
    mpp = shifted_meters_per_pixel(rng)
    layout = shifted_layout(rng, mpp)
    image, truth = render(layout, heavy_style(rng, mpp), seed)
    image = repaint_pads(image, truth, rng)
    return camera(image, rng), truth


def fractal_noise(shape: tuple[int, int], rng: np.random.Generator, octaves: int = 4) -> np.ndarray:
    """Multi-octave value noise in [-1, 1] of ``shape`` (rows, cols), from a coarse random grid upwards."""
    rows, cols = shape
    out = np.zeros(shape, np.float32)
    amp, total = 1.0, 0.0
    for k in range(octaves):
        cells = 2 ** (k + 2)
        grid = rng.uniform(-1, 1, (cells + 1, cells + 1)).astype(np.float32)
        out += amp * cv2.resize(grid, (cols, rows), interpolation=cv2.INTER_CUBIC)
        total += amp
        amp *= 0.55
    return np.clip(out / total, -1, 1)


def other_renderer(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A render as another renderer might have drawn it: a global hue rotation or a channel permutation
    (another palette), multi-octave texture multiplied over the fills (procedural textures instead of
    flat ones), vignetting, gamma, optical blur, luminance and chroma noise, a resolution change and a
    JPEG round trip. Applied after :func:`shifted_variant`'s camera; the truth is unchanged (geometry is
    kept: a resolution change is undone before returning)."""
    rows, cols = image.shape[:2]
    img = image.astype(np.float32) / 255.0
    if rng.random() < 0.5:
        hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
        hsv[..., 0] = (hsv[..., 0] + float(rng.uniform(-60, 60))) % 360.0
        hsv[..., 1] = np.clip(hsv[..., 1] * float(rng.uniform(0.6, 1.3)), 0, 1)
        img = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    elif rng.random() < 0.3:
        img = img[..., rng.permutation(3)]
    if rng.random() < 0.8:
        texture = fractal_noise((rows, cols), rng, int(rng.integers(3, 6)))
        fine = cv2.GaussianBlur(rng.normal(0, 1, (rows, cols)).astype(np.float32), (0, 0), float(rng.uniform(0.5, 1.5)))
        fine /= fine.std() + 1e-6
        img = img * (1 + float(rng.uniform(0.03, 0.2)) * texture[..., None]
                     + float(rng.uniform(0.0, 0.12)) * fine[..., None])
    if rng.random() < 0.6:
        yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
        r2 = ((yy - rows / 2) / (rows / 2)) ** 2 + ((xx - cols / 2) / (cols / 2)) ** 2
        img = img * (1 - float(rng.uniform(0.05, 0.35)) * r2 / 2)[..., None]
    img = np.clip(img, 0, 1) ** float(rng.uniform(0.75, 1.35))
    if rng.random() < 0.3:
        img = cv2.GaussianBlur(img, (0, 0), float(rng.uniform(0.5, 1.5)))
    img = img + rng.normal(0, float(rng.uniform(0.0, 0.03)), (rows, cols, 1)).astype(np.float32)
    img = img + rng.normal(0, float(rng.uniform(0.0, 0.015)), img.shape).astype(np.float32)
    out = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)
    if rng.random() < 0.4:
        f = float(rng.uniform(0.4, 0.8))
        small = cv2.resize(out, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
        out = cv2.resize(small, (cols, rows), interpolation=cv2.INTER_LINEAR)
    if rng.random() < 0.85:
        _ok, buf = cv2.imencode(".jpg", cv2.cvtColor(out, cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(40, 93))])
        out = cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return out


def broad_variant(seed: int) -> tuple[np.ndarray, dict]:
    """(image, truth): :func:`shifted_variant` of ``seed`` seen through :func:`other_renderer`."""
    image, truth = shifted_variant(seed)
    return other_renderer(image, np.random.default_rng(seed + 1_000_003)), truth


def pad_homes(truth: dict) -> list[dict]:
    """One UAV homed at the centre of each landing pad of ``truth`` (metres), as a scenario's fleet would
    stand on them; the development scenes' ``scenario.json`` carries them (session 6)."""
    mpp = float(truth["meters_per_pixel"])  # polygon vertices are pixel centres: (c + 0.5) * mpp metres
    uavs = []
    for obj in truth["objects"]:
        if obj["label"] == "landing_pad":
            x, y = obj.get("centroid") or (np.asarray(obj["polygon"], float).mean(axis=0) + 0.5) * mpp
            home = [round(float(x), 3), round(float(y), 3)]
            uavs.append({"id": f"uav{len(uavs) + 1}", "home": home, "position": home})
    return uavs


def write_dev(out: Path, seeds=DEV_SHIFT_SEEDS, broad: bool = False) -> list[Path]:
    """The development scenes as scenario directories (image.png, truth.json, scenario.json); ``broad``:
    :func:`broad_variant` (seeds :data:`DEV_BROAD_SEEDS`)."""
    dirs = []
    for seed in seeds:
        image, truth = broad_variant(seed) if broad else shifted_variant(seed)
        d = out / f"{'broad' if broad else 'shift'}_{seed}"
        d.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(d / "image.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        (d / "truth.json").write_text(json.dumps(truth))
        (d / "scenario.json").write_text(json.dumps({"meters_per_pixel": truth["meters_per_pixel"],
                                                     "scene_profile": "outdoor aerial image",
                                                     "fleet": {"uavs": pad_homes(truth)}}))
        dirs.append(d)
    return dirs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--broad", action="store_true", help="the broad development set (DEV_BROAD_SEEDS)")
    args = parser.parse_args(argv)
    for d in (write_dev(args.out, DEV_BROAD_SEEDS, broad=True) if args.broad else write_dev(args.out)):
        print(d)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
