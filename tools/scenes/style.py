"""How a scene looks: palette, lighting, texture scale and sensor model. ``random_style`` draws a
held-out variation (another season, sun, camera) so perception can be tested off the committed look."""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field, replace

import numpy as np

RGB = tuple[float, float, float]

#: material / class -> base colour (RGB in [0, 1])
DEFAULT_PALETTE: dict[str, RGB] = {
    "grass": (0.33, 0.47, 0.22), "soil": (0.45, 0.35, 0.24), "asphalt": (0.23, 0.23, 0.24),
    "concrete": (0.62, 0.61, 0.58), "floor": (0.66, 0.64, 0.60), "water": (0.13, 0.27, 0.33),
    "crop": (0.36, 0.55, 0.18), "vegetation": (0.17, 0.32, 0.13), "tree": (0.16, 0.33, 0.13),
    "sand": (0.72, 0.65, 0.50), "wall": (0.80, 0.79, 0.76), "pillar": (0.70, 0.70, 0.68),
    "rack": (0.85, 0.45, 0.10), "wood": (0.55, 0.38, 0.22), "solar": (0.10, 0.14, 0.27),
    "debris": (0.52, 0.49, 0.45), "smoke": (0.55, 0.55, 0.56), "fire": (1.00, 0.55, 0.10),
    "marking": (0.92, 0.92, 0.88), "hazard": (0.90, 0.75, 0.10), "box": (0.66, 0.50, 0.32),
}

ROOF_COLOURS: list[RGB] = [(0.62, 0.30, 0.22), (0.45, 0.45, 0.47), (0.30, 0.31, 0.34), (0.55, 0.42, 0.32),
                           (0.70, 0.68, 0.64), (0.38, 0.24, 0.20)]
CAR_COLOURS: list[RGB] = [(0.85, 0.85, 0.86), (0.10, 0.10, 0.11), (0.55, 0.56, 0.58), (0.62, 0.08, 0.08),
                          (0.12, 0.22, 0.48), (0.80, 0.80, 0.78), (0.25, 0.30, 0.26), (0.85, 0.70, 0.20)]
CLOTHES_COLOURS: list[RGB] = [(0.85, 0.20, 0.15), (0.15, 0.30, 0.70), (0.95, 0.80, 0.15), (0.20, 0.55, 0.25),
                              (0.92, 0.92, 0.90), (0.95, 0.45, 0.10), (0.35, 0.20, 0.45)]


@dataclass(frozen=True)
class Style:
    """Rendering parameters. Angles in degrees, ``texture_scale`` multiplies feature sizes [m],
    ``noise_sigma`` is sensor noise in 8-bit grey levels, ``blur_sigma`` optical blur [px]."""

    palette: dict[str, RGB] = field(default_factory=lambda: dict(DEFAULT_PALETTE))
    roof_colours: tuple[RGB, ...] = tuple(ROOF_COLOURS)
    car_colours: tuple[RGB, ...] = tuple(CAR_COLOURS)
    clothes_colours: tuple[RGB, ...] = tuple(CLOTHES_COLOURS)
    sun_azimuth_deg: float = 135.0  # direction the light comes from, image frame (0 = +x, 90 = +y)
    sun_elevation_deg: float = 50.0
    shadow_strength: float = 0.45
    ambient: float = 1.0  # global exposure
    tint: RGB = (1.0, 1.0, 1.0)  # colour temperature multiplier
    colour_jitter: float = 0.06  # per-instance colour variation (fraction)
    texture_scale: float = 1.0
    texture_contrast: float = 1.0
    noise_sigma: float = 2.5
    blur_sigma: float = 0.6
    vignette: float = 0.12
    meters_per_pixel: float | None = None  # overrides the layout's resolution (scale variation)


def default_style(indoor: bool = False) -> Style:
    """The committed scenes' look: afternoon sun outdoors, soft overhead light indoors."""
    if indoor:
        return Style(sun_azimuth_deg=110.0, sun_elevation_deg=70.0, shadow_strength=0.25, vignette=0.18,
                     tint=(1.0, 0.98, 0.94))
    return Style()


def _shift(colour: RGB, hue: float, sat: float, val: float) -> RGB:
    h, s, v = colorsys.rgb_to_hsv(*colour)
    r, g, b = colorsys.hsv_to_rgb((h + hue) % 1.0, min(max(s * sat, 0.0), 1.0), min(max(v * val, 0.0), 1.0))
    return (r, g, b)


def random_style(rng: np.random.Generator, *, indoor: bool = False, meters_per_pixel: float | None = None) -> Style:
    """A plausible held-out look: season-shifted vegetation, other sun, exposure, camera noise and blur."""
    base = default_style(indoor)
    season = rng.uniform(-0.06, 0.03)  # negative hue shift on greens: drier, yellower
    palette = {}
    for name, colour in base.palette.items():
        green = name in ("grass", "crop", "vegetation", "tree")
        palette[name] = _shift(colour, season if green else rng.uniform(-0.02, 0.02),
                               rng.uniform(0.75, 1.25), rng.uniform(0.85, 1.15))
    roofs = tuple(_shift(c, rng.uniform(-0.03, 0.03), rng.uniform(0.8, 1.2), rng.uniform(0.85, 1.15))
                  for c in base.roof_colours)
    return replace(
        base,
        palette=palette,
        roof_colours=roofs,
        sun_azimuth_deg=float(rng.uniform(0, 360)),
        sun_elevation_deg=float(rng.uniform(35, 80) if not indoor else rng.uniform(60, 85)),
        shadow_strength=float(rng.uniform(0.2, 0.6)),
        ambient=float(rng.uniform(0.8, 1.2)),
        tint=tuple(float(v) for v in rng.uniform(0.92, 1.08, size=3)),  # type: ignore[arg-type]
        colour_jitter=float(rng.uniform(0.03, 0.12)),
        texture_scale=float(rng.uniform(0.6, 1.6)),
        texture_contrast=float(rng.uniform(0.6, 1.5)),
        noise_sigma=float(rng.uniform(0.5, 6.0)),
        blur_sigma=float(rng.uniform(0.0, 1.4)),
        vignette=float(rng.uniform(0.0, 0.3)),
        meters_per_pixel=meters_per_pixel,
    )
