"""The object-level roof cue (issue 13, other renderers): a flat rectilinear region that casts a shadow
is a roof, whatever its colour; the same region without a shadow, a road strip or a lawn is not."""

from __future__ import annotations

import cv2
import numpy as np

from app.perception import roofs

MPP = 0.25


def concrete(rows: int = 400, cols: int = 400, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = np.full((rows, cols, 3), (150, 150, 146), np.float32)
    img += rng.normal(0, 3, (rows, cols, 1))
    return img


def draw_roof(img: np.ndarray, x0: int, y0: int, x1: int, y1: int, *, shadow_px: int = 0,
              colour=(156, 155, 152)) -> None:
    if shadow_px:  # cast to the lower right: two adjacent sides
        img[y0 + shadow_px : y1 + shadow_px, x0 + shadow_px : x1 + shadow_px] *= 0.5
    img[y0:y1, x0:x1] = colour
    # a parapet rim (1 m), as flat roofs have: the only outline on the lit sides
    cv2.rectangle(img, (x0, y0), (x1 - 1, y1 - 1), (185, 185, 182), 4)


def as_u8(img: np.ndarray) -> np.ndarray:
    return np.clip(img, 0, 255).astype(np.uint8)


def test_grey_roof_on_grey_concrete_with_a_shadow_is_found():
    img = concrete()
    draw_roof(img, 100, 120, 260, 240, shadow_px=12)  # 40 m x 30 m
    found = roofs.roof_rectangles(as_u8(img), MPP)
    assert len(found) == 1
    truth = np.zeros(img.shape[:2], bool)
    truth[120:240, 100:260] = True
    inter, union = (found[0] & truth).sum(), (found[0] | truth).sum()
    assert inter / union > 0.8


def test_the_same_region_without_a_shadow_is_not_a_roof():
    img = concrete()
    draw_roof(img, 100, 120, 260, 240, shadow_px=0, colour=(120, 120, 118))  # a flat painted yard
    assert roofs.roof_rectangles(as_u8(img), MPP) == []


def test_a_road_strip_and_a_lawn_are_not_roofs():
    img = concrete()
    img[180:220, :] = (70, 70, 72)  # a 10 m road across the image
    lawn = np.array([60, 140, 50], np.float32)
    img[40:140, 40:160] = lawn
    img[140:152, 52:172] *= 0.5  # even with a shadow-like band beside it
    assert roofs.roof_rectangles(as_u8(img), MPP) == []


def test_a_region_the_pixel_path_holds_is_left_to_it():
    img = concrete()
    draw_roof(img, 100, 120, 260, 240, shadow_px=12)
    held = np.zeros(img.shape[:2], bool)
    held[110:250, 90:270] = True
    assert roofs.roof_rectangles(as_u8(img), MPP, held) == []
