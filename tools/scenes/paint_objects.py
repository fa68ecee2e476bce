"""Painters for solid objects seen from above: roofs, trees, panels, vehicles, people, walls, racks,
boxes, pillars, tables, UAVs. Each casts its own shadow from its height, then draws its top."""

from __future__ import annotations

import math

import cv2
import numpy as np

from tools.scenes.canvas import Canvas, axis_coords, local_axes
from tools.scenes.layout import Item
from tools.scenes.paint_regions import gable_gain, noise_gain
from tools.scenes.textures import colour_field, fractal_noise, jitter, speckle


def _pick(canvas: Canvas, item: Item, choices) -> tuple[float, float, float]:
    base = item.color or choices[int(canvas.rng.integers(len(choices)))]
    return jitter(canvas.rng, base, canvas.style.colour_jitter)


def _edge_ring(mask: np.ndarray, width_px: float) -> np.ndarray:
    inner = cv2.erode((mask > 0.5).astype(np.uint8), np.ones((3, 3), np.uint8), iterations=max(int(width_px), 1))
    return (mask > 0.5) & (inner == 0)


def paint_building(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Pitched (``look='gable'``) or flat roof with parapet and rooftop units."""
    canvas.cast_shadow(polys, item.height_m or 6.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    colour = _pick(canvas, item, canvas.style.roof_colours)
    along, across = axis_coords(crop, centre, angle)
    texture = colour_field(colour, 0.05 * fractal_noise(canvas.rng, crop.shape, canvas.px(3.0), 3)
                           + 0.04 * speckle(canvas.rng, crop.shape), 1.0)
    if item.look == "gable":
        tiles = 1 + 0.05 * np.cos(2 * math.pi * across / max(canvas.px(0.35), 2.0))
        gain = gable_gain(canvas, along, across, angle) * tiles
        gain = np.where(np.abs(across) < max(canvas.px(0.15), 0.7), 1.18, gain)
        canvas.blend(crop, np.clip(texture * gain[..., None], 0, 1))
    else:
        canvas.blend(crop, texture)
        saved = crop.mask
        crop.mask = saved * _edge_ring(saved, max(canvas.px(0.35), 1.0))
        canvas.shade(crop, 1.25)
        crop.mask = saved
        for _ in range(int(canvas.rng.integers(0, 4))):
            u = float(canvas.rng.uniform(-0.3, 0.3)) * length
            v = float(canvas.rng.uniform(-0.25, 0.25)) * width
            a = math.radians(angle)
            cx, cy = centre[0] + u * math.cos(a) - v * math.sin(a), centre[1] + u * math.sin(a) + v * math.cos(a)
            s = canvas.px(float(canvas.rng.uniform(0.8, 1.6)))
            unit = cv2.boxPoints(((cx, cy), (s, s * 0.8), angle)).astype(np.float64)
            canvas.cast_shadow([unit], 1.0, softness_px=0.8)
            sub = canvas.crop([unit])
            if sub is not None:
                canvas.blend(sub, jitter(canvas.rng, (0.72, 0.72, 0.70), 0.05))


def paint_tree(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A canopy: leafy noise, lit on the sun side, dark towards the rim, with its shadow."""
    canvas.cast_shadow(polys, item.height_m or 7.0, softness_px=2.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    (cx, cy), length, _width, _ = local_axes(polys[0])
    colour = _pick(canvas, item, [canvas.style.palette["tree"]])
    rr, cc = np.mgrid[crop.r0 : crop.r1, crop.c0 : crop.c1].astype(np.float32)
    dx, dy = (cc - cx) / max(length / 2, 1), (rr - cy) / max(length / 2, 1)
    sx, sy = canvas.sun
    light = 1.0 + 0.30 * (dx * sx + dy * sy) - 0.25 * np.clip(dx * dx + dy * dy, 0, 1)
    leaves = fractal_noise(canvas.rng, crop.shape, max(canvas.px(0.8), 1.5), 3)
    img = colour_field(colour, 0.14 * leaves + 0.05 * speckle(canvas.rng, crop.shape), 1.0) * light[..., None]
    canvas.blend(crop, np.clip(img, 0, 1))


def paint_solar_panel(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A row of PV modules: dark cells, light grid lines, aluminium frame, a little dust."""
    canvas.cast_shadow(polys, item.height_m or 1.2, softness_px=1.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    colour = _pick(canvas, item, [canvas.style.palette["solar"]])
    along, across = axis_coords(crop, centre, angle)
    sheen = 1.0 + 0.25 * (along / max(length, 1)) + 0.15 * (across / max(width, 1))
    img = colour_field(colour, 0.03 * speckle(canvas.rng, crop.shape), 1.0) * sheen[..., None]
    cell = max(canvas.px(0.5), 2.5)
    grid = ((along % cell) < 0.7) | ((across % cell) < 0.7)
    img[grid] = img[grid] * 0.6 + 0.4 * np.array([0.55, 0.58, 0.65], np.float32)
    dust = np.clip(fractal_noise(canvas.rng, crop.shape, canvas.px(2.0), 3) - 0.6, 0, 1)[..., None] * 0.5
    img = img * (1 - dust) + dust * np.array(canvas.style.palette["soil"], np.float32)
    frame = (np.abs(np.abs(across) - width / 2) < 1.0) | (np.abs(np.abs(along) - length / 2) < 1.0)
    img[frame] = (0.75, 0.76, 0.78)
    canvas.blend(crop, np.clip(img, 0, 1))


def paint_vehicle(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A car or truck: body colour, dark windscreen and rear window, lit roof panel."""
    canvas.cast_shadow(polys, item.height_m or 1.5, softness_px=1.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    colour = _pick(canvas, item, canvas.style.car_colours)
    along, across = axis_coords(crop, centre, angle)
    u, v = along / max(length / 2, 1), across / max(width / 2, 1)
    body = colour_field(colour, 0.03 * speckle(canvas.rng, crop.shape), 1.0)
    rounded = 1.0 - 0.25 * np.clip(v * v, 0, 1) - 0.15 * np.clip(u * u * u * u, 0, 1)
    img = body * rounded[..., None]
    glass = np.array([0.08, 0.10, 0.13], np.float32)
    if item.look == "truck":
        cab = u > 0.55
        img[cab] *= 0.9
        img[(u > 0.62) & (u < 0.78) & (np.abs(v) < 0.8)] = glass
    else:
        img[(u > 0.18) & (u < 0.45) & (np.abs(v) < 0.78)] = glass
        img[(u < -0.50) & (u > -0.70) & (np.abs(v) < 0.72)] = glass * 1.3
        img[(u >= -0.5) & (u <= 0.18) & (np.abs(v) < 0.7)] *= 1.12
    canvas.blend(crop, np.clip(img, 0, 1))


def paint_person(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A person from above: clothes-coloured body (standing: shoulders; lying: full figure), head."""
    canvas.cast_shadow(polys, item.height_m or (0.3 if item.look == "lying" else 1.7), softness_px=1.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    shirt = _pick(canvas, item, canvas.style.clothes_colours)
    along, across = axis_coords(crop, centre, angle)
    img = colour_field(shirt, 0.06 * speckle(canvas.rng, crop.shape), 1.0)
    if item.look == "lying":
        legs = along < -length * 0.05
        img[legs] = np.array(jitter(canvas.rng, (0.2, 0.22, 0.3), 0.1), np.float32)
    head_at = length * 0.36 if item.look == "lying" else 0.0
    head = np.hypot(along - head_at, across) < max(width * 0.42, 1.2)
    img[head] = np.array(jitter(canvas.rng, (0.35, 0.25, 0.18), 0.2), np.float32)
    canvas.blend(crop, np.clip(img, 0, 1))


def paint_wall(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    canvas.cast_shadow(polys, item.height_m or 2.5, softness_px=1.5)
    crop = canvas.crop(polys)
    if crop is None:
        return
    colour = _pick(canvas, item, [canvas.style.palette["wall"]])
    canvas.blend(crop, colour_field(colour, 0.03 * speckle(canvas.rng, crop.shape), 1.0) * noise_gain(canvas, crop.shape, 2.0,
                                                                                              0.03)[..., None])


def paint_rack(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Pallet rack: orange beams at the long edges, a row of assorted loads between them."""
    canvas.cast_shadow(polys, item.height_m or 4.0, softness_px=2.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    along, across = axis_coords(crop, centre, angle)
    img = colour_field((0.25, 0.25, 0.27), 0.05 * speckle(canvas.rng, crop.shape), 1.0)
    bay = max(canvas.px(1.2), 4.0)
    index = np.floor((along + length / 2) / bay).astype(int)
    loads = [(0.66, 0.50, 0.32), (0.70, 0.55, 0.36), (0.85, 0.85, 0.83), (0.20, 0.35, 0.65), (0.60, 0.46, 0.30)]
    colours = np.array([jitter(canvas.rng, loads[int(canvas.rng.integers(len(loads)))], 0.08)
                        for _ in range(int(length / bay) + 2)], np.float32)
    filled = canvas.rng.random(len(colours)) > 0.15
    inside = (np.abs(across) < width / 2 - max(canvas.px(0.15), 1)) & ((along + length / 2) % bay > 1.0)
    idx = np.clip(index, 0, len(colours) - 1)
    mask = inside & filled[idx]
    img[mask] = colours[idx[mask]] * (1 + 0.05 * speckle(canvas.rng, crop.shape)[mask][:, None])
    beams = np.abs(np.abs(across) - width / 2) < max(canvas.px(0.12), 1.0)
    img[beams] = canvas.style.palette["rack"]
    canvas.blend(crop, np.clip(img, 0, 1))


def paint_box(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Cardboard (or coloured) box with a tape strip and a bevel."""
    canvas.cast_shadow(polys, item.height_m or 0.4, softness_px=0.8)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, _length, width, angle = local_axes(polys[0])
    colour = _pick(canvas, item, [canvas.style.palette["box"]])
    _along, across = axis_coords(crop, centre, angle)
    img = colour_field(colour, 0.04 * speckle(canvas.rng, crop.shape), 1.0)
    img[np.abs(across) < max(width * 0.08, 0.6)] *= 0.8
    canvas.blend(crop, np.clip(img, 0, 1))
    saved = crop.mask
    crop.mask = saved * _edge_ring(saved, 1)
    canvas.shade(crop, 0.8)
    crop.mask = saved


def paint_pillar(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    canvas.cast_shadow(polys, item.height_m or 3.0, softness_px=1.5)
    crop = canvas.crop(polys)
    if crop is None:
        return
    colour = _pick(canvas, item, [canvas.style.palette["pillar"]])
    canvas.blend(crop, colour_field(colour, 0.03 * speckle(canvas.rng, crop.shape), 1.0))
    saved = crop.mask
    crop.mask = saved * _edge_ring(saved, 1)
    canvas.shade(crop, 0.85)
    crop.mask = saved


def paint_table(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Wooden table top with grain along its length and a few things on it."""
    canvas.cast_shadow(polys, item.height_m or 0.8, softness_px=2.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    along, across = axis_coords(crop, centre, angle)
    colour = _pick(canvas, item, [canvas.style.palette["wood"]])
    grain = np.sin(across / max(canvas.px(0.02), 0.5) + 3 * fractal_noise(canvas.rng, crop.shape, canvas.px(0.4), 2))
    img = colour_field(colour, 0.06 * grain + 0.03 * speckle(canvas.rng, crop.shape), 1.0)
    for _ in range(int(canvas.rng.integers(2, 5))):
        u, v = canvas.rng.uniform(-0.35, 0.35) * length, canvas.rng.uniform(-0.3, 0.3) * width
        s = canvas.px(float(canvas.rng.uniform(0.08, 0.25)))
        thing = (np.abs(along - u) < s) & (np.abs(across - v) < s * 0.7)
        img[thing] = jitter(canvas.rng, (0.15, 0.15, 0.17) if canvas.rng.random() < 0.5 else (0.9, 0.9, 0.88), 0.1)
    canvas.blend(crop, np.clip(img, 0, 1))


def paint_uav(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A quadrotor: X frame, four rotor discs, a body."""
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, _width, angle = local_axes(polys[0])
    along, across = axis_coords(crop, centre, angle + 45)
    img = np.broadcast_to(np.asarray(canvas.image[crop.r0 : crop.r1, crop.c0 : crop.c1]), (*crop.shape, 3)).copy()
    arm = ((np.abs(along) < max(length * 0.06, 1.0)) | (np.abs(across) < max(length * 0.06, 1.0))) & (
        np.hypot(along, across) < length * 0.42)
    img[arm] = (0.12, 0.12, 0.13)
    for sx in (-1, 1):
        for sy in (-1, 1):
            rotor = np.hypot(along - sx * length * 0.3, across - sy * length * 0.3) < max(length * 0.18, 1.2)
            img[rotor] = img[rotor] * 0.35 + 0.65 * np.array((0.25, 0.25, 0.27), np.float32)
    img[np.hypot(along, across) < length * 0.12] = item.color or (0.85, 0.3, 0.1)
    canvas.blend(crop, img)


def paint_container(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Shipping container or shed: corrugated top in an instance colour."""
    canvas.cast_shadow(polys, item.height_m or 2.6, softness_px=1.2)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, _length, _width, angle = local_axes(polys[0])
    along, _ = axis_coords(crop, centre, angle)
    colour = _pick(canvas, item, [(0.65, 0.2, 0.15), (0.15, 0.35, 0.55), (0.25, 0.45, 0.25), (0.75, 0.55, 0.2)])
    ridges = 1 + 0.08 * np.sin(2 * math.pi * along / max(canvas.px(0.3), 2.0))
    canvas.blend(crop, np.clip(colour_field(colour, 0.03 * speckle(canvas.rng, crop.shape), 1.0) * ridges[..., None], 0, 1))
