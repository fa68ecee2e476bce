"""Painters for hazards and damage: debris piles, damaged structures, fire (with glow and char), smoke."""

from __future__ import annotations

import cv2
import numpy as np

from tools.scenes.canvas import Canvas
from tools.scenes.layout import Item
from tools.scenes.paint_objects import paint_building
from tools.scenes.textures import colour_field, fractal_noise, jitter, speckle


def paint_debris(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Rubble: each fragment a differently coloured, shaded slab with its own little shadow."""
    choices = [canvas.style.palette["debris"], (0.62, 0.58, 0.52), (0.42, 0.36, 0.30), (0.70, 0.70, 0.68)]
    for frag in polys:
        canvas.cast_shadow([frag], item.height_m or 0.6, softness_px=0.8)
    for frag in polys:
        crop = canvas.crop([frag])
        if crop is None:
            continue
        colour = jitter(canvas.rng, item.color or choices[int(canvas.rng.integers(len(choices)))], 0.1)
        grad = np.linspace(0.85, 1.15, crop.shape[1], dtype=np.float32)[None, :] * np.ones(crop.shape, np.float32)
        if canvas.rng.random() < 0.5:
            grad = grad[:, ::-1]
        img = colour_field(colour, 0.08 * speckle(canvas.rng, crop.shape), 1.0) * grad[..., None]
        canvas.blend(crop, np.clip(img, 0, 1))


def paint_damaged_structure(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A building whose roof has partly collapsed: roof, a rubble-filled breach, scorch marks."""
    paint_building(canvas, Item(item.id, "building", item.polygon, item.height_m or 5.0, "flat", item.color), polys)
    crop = canvas.crop(polys)
    if crop is None:
        return
    breach = (fractal_noise(canvas.rng, crop.shape, max(canvas.px(3.0), 4.0), 3) > 0.1).astype(np.float32)
    rubble = colour_field(canvas.style.palette["debris"], 0.15 * fractal_noise(canvas.rng, crop.shape, max(canvas.px(0.4), 1), 2)
                          + 0.1 * speckle(canvas.rng, crop.shape), 1.0)
    saved = crop.mask
    crop.mask = saved * cv2.GaussianBlur(breach, (0, 0), 0.8)
    canvas.blend(crop, np.clip(rubble, 0, 1))
    scorch = np.clip(fractal_noise(canvas.rng, crop.shape, max(canvas.px(4.0), 4.0), 2), 0, 1)
    crop.mask = saved
    canvas.shade(crop, 1.0 - 0.45 * scorch)


def paint_fire(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """Flames: charred ground, a white-yellow core fading to red, and a glow around them."""
    glow_px = max(canvas.px(2.5), 4.0)
    crop = canvas.crop(polys, pad_px=glow_px * 3)
    if crop is None:
        return
    solid = crop.mask.copy()
    char = cv2.GaussianBlur((cv2.dilate((solid > 0.5).astype(np.uint8), np.ones((3, 3), np.uint8),
                                        iterations=int(glow_px)) > 0).astype(np.float32), (0, 0), glow_px / 2)
    crop.mask = char
    canvas.shade(crop, 0.45)
    dist = cv2.distanceTransform((solid > 0.5).astype(np.uint8), cv2.DIST_L2, 5)
    heat = np.clip(dist / max(float(dist.max()), 1.0), 0, 1)
    flicker = fractal_noise(canvas.rng, crop.shape, max(canvas.px(0.8), 2.0), 3)
    t = np.clip(heat * 1.3 + 0.25 * flicker, 0, 1)[..., None]
    outer = np.array((0.75, 0.15, 0.03), np.float32)
    mid = np.array(canvas.style.palette["fire"], np.float32)
    core = np.array((1.0, 0.95, 0.7), np.float32)
    img = np.where(t < 0.5, outer + (mid - outer) * (t / 0.5), mid + (core - mid) * ((t - 0.5) / 0.5))
    crop.mask = solid * np.clip(0.75 + 0.4 * flicker, 0, 1)
    canvas.blend(crop, img)
    glow = cv2.GaussianBlur(solid, (0, 0), glow_px)
    region = canvas.image[crop.r0 : crop.r1, crop.c0 : crop.c1]
    region += glow[..., None] * np.array((0.35, 0.15, 0.02), np.float32)
    np.clip(region, 0, 1, out=region)


def paint_smoke(canvas: Canvas, item: Item, polys: list[np.ndarray]) -> None:
    """A drifting plume: semi-transparent, denser near its source, soft and lumpy."""
    soft = max(canvas.px(2.0), 3.0)
    crop = canvas.crop(polys, pad_px=soft * 3)
    if crop is None:
        return
    density = np.clip(0.8 + 0.3 * fractal_noise(canvas.rng, crop.shape, max(canvas.px(4.0), 4.0), 4), 0, 1)
    crop.mask = cv2.GaussianBlur(crop.mask, (0, 0), soft) * density * float(item.attributes.get("opacity", 0.75))
    colour = jitter(canvas.rng, item.color or canvas.style.palette["smoke"], 0.05)
    canvas.blend(crop, colour_field(colour, 0.08 * fractal_noise(canvas.rng, crop.shape, max(canvas.px(1.5), 2.0), 3), 1.0))
