"""Painters for flat, flyable regions: fields, vegetation, water, roads, bridges, pads, lots, docks."""

from __future__ import annotations

import math

import cv2
import numpy as np

from tools.scenes.canvas import Canvas, axis_coords, local_axes
from tools.scenes.layout import Item
from tools.scenes.textures import colour_field, fractal_noise, jitter, material, speckle


def paint_material(canvas: Canvas, polys: list[np.ndarray], name: str, angle_deg: float = 0.0,
                   feather_px: float = 0.0) -> None:
    crop = canvas.crop(polys, pad_px=feather_px * 2 + 2)
    if crop is None:
        return
    if feather_px > 0:
        crop.mask = cv2.GaussianBlur(crop.mask, (0, 0), feather_px)
    canvas.blend(crop, material(name, crop.shape, canvas.rng, canvas.style, canvas.mpp, angle_deg))


def paint_crop_field(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    _, _, _, angle = local_axes(polys[0])
    paint_material(canvas, polys, "crop", angle_deg=angle + float(item.attributes.get("row_angle", 0.0)))


def paint_vegetation(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    paint_material(canvas, polys, "vegetation", feather_px=canvas.px(0.6))


def paint_water(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Pond or river: a sandy bank, then water darkening with distance from the shore."""
    crop = canvas.crop(polys, pad_px=canvas.px(1.5) + 3)
    if crop is None:
        return
    bank = (cv2.dilate((crop.mask > 0.5).astype(np.uint8), np.ones((3, 3), np.uint8),
                       iterations=max(int(canvas.px(0.8)), 1)) > 0).astype(np.float32)
    saved = crop.mask
    crop.mask = cv2.GaussianBlur(bank, (0, 0), 1.0)
    canvas.blend(crop, material("sand", crop.shape, canvas.rng, canvas.style, canvas.mpp) * 0.85)
    crop.mask = saved
    dist = cv2.distanceTransform((saved > 0.5).astype(np.uint8), cv2.DIST_L2, 5)
    depth = np.clip(dist / max(canvas.px(6.0), 1.0), 0, 1)
    water = material("water", crop.shape, canvas.rng, canvas.style, canvas.mpp)
    water = water * (1.15 - 0.35 * depth)[..., None]
    canvas.blend(crop, np.clip(water, 0, 1))


def paint_road(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Asphalt with a dashed centre line and solid edge lines along the road's long axis."""
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, _length, width, angle = local_axes(polys[0])
    canvas.blend(crop, material("asphalt", crop.shape, canvas.rng, canvas.style, canvas.mpp))
    along, across = axis_coords(crop, centre, angle)
    line = canvas.px(0.15) + 0.6
    dash = canvas.px(3.0)
    centre_line = (np.abs(across) < line / 2) & ((along % (2 * dash)) < dash)
    edge = np.abs(np.abs(across) - (width / 2 - canvas.px(0.5))) < line / 2
    paint = (centre_line | edge).astype(np.float32) * (0.75 + 0.2 * speckle(canvas.rng, crop.shape).clip(-1, 1))
    saved = crop.mask
    crop.mask = saved * np.clip(paint, 0, 1)
    canvas.blend(crop, canvas.style.palette["marking"])
    crop.mask = saved


def paint_bridge(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Concrete deck with railings; it casts a shadow on the water below."""
    canvas.cast_shadow(polys, item.height_m or 3.0, softness_px=1.0)
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, _length, width, angle = local_axes(polys[0])
    canvas.blend(crop, material("concrete", crop.shape, canvas.rng, canvas.style, canvas.mpp) * 0.95)
    along, across = axis_coords(crop, centre, angle)
    rail = np.abs(np.abs(across) - (width / 2 - canvas.px(0.25))) < max(canvas.px(0.2), 0.8)
    posts = rail & ((along % max(canvas.px(2.0), 3)) < max(canvas.px(0.3), 1))
    saved = crop.mask
    crop.mask = saved * rail
    canvas.blend(crop, (0.78, 0.78, 0.76))
    crop.mask = saved * posts
    canvas.blend(crop, (0.35, 0.35, 0.35))
    crop.mask = saved


def paint_landing_pad(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A pad with a yellow ring and an H."""
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, _length, width, angle = local_axes(polys[0])
    canvas.blend(crop, colour_field((0.30, 0.31, 0.33), 0.05 * speckle(canvas.rng, crop.shape), 1.0))
    along, across = axis_coords(crop, centre, angle)
    r = np.hypot(along, across)
    ring = np.abs(r - width * 0.36) < max(width * 0.04, 0.8)
    hw = width * 0.18
    letter = ((np.abs(np.abs(along) - hw) < width * 0.045) & (np.abs(across) < width * 0.22)) | (
        (np.abs(along) < hw) & (np.abs(across) < width * 0.04))
    saved = crop.mask
    crop.mask = saved * ring
    canvas.blend(crop, canvas.style.palette["hazard"])
    crop.mask = saved * letter
    canvas.blend(crop, canvas.style.palette["marking"])
    crop.mask = saved


def paint_parking_lot(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, _length, width, angle = local_axes(polys[0])
    canvas.blend(crop, material("asphalt", crop.shape, canvas.rng, canvas.style, canvas.mpp) * 1.08)
    along, across = axis_coords(crop, centre, angle)
    stall = (np.abs(along) % max(canvas.px(2.6), 3) < max(canvas.px(0.12), 0.7)) & (np.abs(np.abs(across) - width / 4)
                                                                              < width / 4 - canvas.px(0.5))
    saved = crop.mask
    crop.mask = saved * stall
    canvas.blend(crop, canvas.style.palette["marking"])
    crop.mask = saved


def paint_loading_dock(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    crop = canvas.crop(polys)
    if crop is None:
        return
    centre, length, width, angle = local_axes(polys[0])
    canvas.blend(crop, material("concrete", crop.shape, canvas.rng, canvas.style, canvas.mpp))
    along, across = axis_coords(crop, centre, angle)
    border = (np.abs(np.abs(across) - width / 2) < canvas.px(0.4)) | (np.abs(np.abs(along) - length / 2) < canvas.px(0.4))
    hatch = border & (((along + across) % max(canvas.px(0.8), 2)) < max(canvas.px(0.4), 1))
    saved = crop.mask
    crop.mask = saved * hatch
    canvas.blend(crop, canvas.style.palette["hazard"])
    crop.mask = saved


def paint_ground_patch(canvas: Canvas, name: str, polys: list[np.ndarray]) -> None:
    """A soft-edged ground variation (soil patch, worn grass, concrete apron); not an object."""
    paint_material(canvas, polys, name, feather_px=canvas.px(0.8) if name in ("soil", "grass", "sand") else 0.0)


def paint_floor_marks(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Painted floor lines (warehouse aisles): yellow stripes, free to fly over."""
    crop = canvas.crop(polys)
    if crop is None:
        return
    canvas.blend(crop, jitter(canvas.rng, canvas.style.palette["hazard"], 0.05), alpha=0.85)


def noise_gain(canvas: Canvas, shape: tuple[int, int], scale_m: float, amount: float) -> np.ndarray:
    """A smooth multiplicative gain field (weathering, dirt) of ~``scale_m`` features."""
    return 1.0 + amount * fractal_noise(canvas.rng, shape, max(canvas.px(scale_m), 1.0), octaves=3)


def gable_gain(canvas: Canvas, along: np.ndarray, across: np.ndarray, angle_deg: float) -> np.ndarray:
    """Brightness of a two-sided pitched roof: the side facing the sun is lit, the other shaded."""
    a = math.radians(angle_deg)
    normal = (-math.sin(a), math.cos(a))  # +across direction in the image frame
    sx, sy = canvas.sun
    facing = normal[0] * sx + normal[1] * sy
    side = np.sign(across)
    return 1.0 + 0.22 * facing * side
