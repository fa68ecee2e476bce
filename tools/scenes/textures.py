"""Procedural textures: fractal value noise and the ground materials built on it.

Every function takes the generator it draws from, so a scene is a pure function of its seed.
Sizes are in pixels; callers convert metres with the scene's resolution.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from tools.scenes.style import RGB, Style


def fractal_noise(rng: np.random.Generator, shape: tuple[int, int], scale_px: float, octaves: int = 4,
                  persistence: float = 0.5) -> np.ndarray:
    """Zero-mean, unit-std smooth noise of ``shape`` (rows, cols) with largest features ~``scale_px``."""
    rows, cols = shape
    out = np.zeros(shape, np.float32)
    amp = 1.0
    for octave in range(octaves):
        cell = max(scale_px / (2 ** octave), 1.0)
        gr, gc = int(rows / cell) + 3, int(cols / cell) + 3
        grid = rng.standard_normal((gr, gc)).astype(np.float32)
        up = cv2.resize(grid, (int(math.ceil(gc * cell)), int(math.ceil(gr * cell))), interpolation=cv2.INTER_CUBIC)
        out += amp * up[:rows, :cols]
        amp *= persistence
    std = float(out.std())
    return (out - float(out.mean())) / (std if std > 1e-6 else 1.0)


def speckle(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """Per-pixel noise, unit std."""
    return rng.standard_normal(shape).astype(np.float32)


def colour_field(base: RGB, variation: np.ndarray, amount: float) -> np.ndarray:
    """An (rows, cols, 3) image of ``base`` modulated in brightness by ``variation``·``amount``."""
    gain = 1.0 + amount * variation
    return np.clip(np.asarray(base, np.float32)[None, None, :] * gain[..., None], 0, 1)


def mix(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    return a * (1 - t[..., None]) + b * t[..., None]


def jitter(rng: np.random.Generator, colour: RGB, amount: float) -> RGB:
    """Per-instance colour variation: brightness and per-channel drift of about ``amount``."""
    gain = 1 + rng.normal(0, amount)
    drift = rng.normal(0, amount / 2, size=3)
    return tuple(float(np.clip(c * gain + d * 0.3, 0, 1)) for c, d in zip(colour, drift))  # type: ignore[return-value]


def material(name: str, shape: tuple[int, int], rng: np.random.Generator, style: Style, mpp: float,
             angle_deg: float = 0.0) -> np.ndarray:
    """Texture of a ground material over ``shape`` (rows, cols); feature sizes are physical [m]."""
    pal = style.palette
    k = style.texture_contrast
    px = lambda metres: max(metres * style.texture_scale / mpp, 1.0)
    if name == "grass":
        low = fractal_noise(rng, shape, px(12.0))
        mid = fractal_noise(rng, shape, px(2.5), octaves=3)
        img = colour_field(pal["grass"], 0.10 * k * low + 0.06 * k * mid + 0.05 * k * speckle(rng, shape), 1.0)
        dry = np.clip(0.5 + 0.35 * fractal_noise(rng, shape, px(20.0), octaves=2), 0, 1) * 0.35
        return mix(img, colour_field(pal["soil"], 0.05 * speckle(rng, shape), 1.0) * 1.1, dry * (low > 0.9))
    if name == "soil":
        img = colour_field(pal["soil"], 0.08 * k * fractal_noise(rng, shape, px(6.0)) + 0.07 * k * speckle(rng, shape),
                           1.0)
        return img
    if name == "sand":
        return colour_field(pal["sand"], 0.05 * k * fractal_noise(rng, shape, px(5.0)) + 0.04 * speckle(rng, shape), 1)
    if name == "asphalt":
        stains = fractal_noise(rng, shape, px(8.0), octaves=3)
        return colour_field(pal["asphalt"], 0.06 * k * stains + 0.09 * k * speckle(rng, shape), 1.0)
    if name in ("concrete", "floor"):
        base = pal[name]
        img = colour_field(base, 0.04 * k * fractal_noise(rng, shape, px(6.0)) + 0.035 * k * speckle(rng, shape), 1.0)
        joint = px(4.0 if name == "concrete" else 1.2)
        rr, cc = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
        lines = ((rr % joint) < 1.0) | ((cc % joint) < 1.0)
        img[lines] *= 0.90 if name == "concrete" else 0.94
        return img
    if name == "water":
        depth = fractal_noise(rng, shape, px(15.0), octaves=2)
        ripple = np.sin(fractal_noise(rng, shape, px(3.0), octaves=2) * 6.0)
        return colour_field(pal["water"], 0.08 * k * depth + 0.05 * k * ripple + 0.02 * speckle(rng, shape), 1.0)
    if name == "crop":
        soil = material("soil", shape, rng, style, mpp)
        rr, cc = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
        a = math.radians(angle_deg)
        across = rr * math.cos(a) - cc * math.sin(a)
        spacing = px(0.9)
        row_profile = 0.5 + 0.5 * np.cos(2 * math.pi * across / spacing)
        vigour = np.clip(0.75 + 0.25 * fractal_noise(rng, shape, px(10.0), octaves=3), 0.2, 1.0)
        plants = colour_field(pal["crop"], 0.10 * k * fractal_noise(rng, shape, px(1.0), octaves=2)
                              + 0.08 * speckle(rng, shape), 1.0)
        return mix(soil, plants, np.clip(row_profile * 1.4 - 0.2, 0, 1) * vigour)
    if name == "vegetation":
        grass = material("grass", shape, rng, style, mpp) * 0.9
        clumps = fractal_noise(rng, shape, px(2.0), octaves=3)
        shrub = colour_field(pal["vegetation"], 0.18 * k * fractal_noise(rng, shape, px(0.6), octaves=2)
                             + 0.08 * speckle(rng, shape), 1.0)
        return mix(grass, shrub, np.clip(clumps * 1.5 + 0.6, 0, 1))
    raise ValueError(f"unknown material {name!r}")
