"""Cast-shadow mask: a smooth dimmed band of the floor's colour is shadow; a textured or coloured patch is not."""

import cv2
import numpy as np

from app.perception.shadows import shadow_mask

MPP = 0.02


def _lab(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(rgb.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)


def test_dimmed_floor_band_is_shadow_textured_and_coloured_patches_are_not():
    rng = np.random.default_rng(0)
    image = np.full((200, 200, 3), (190, 180, 160), np.float32)
    image[40:60, 20:180] *= 0.7  # cast shadow: same colour, dimmer, smooth
    image[120:150, 30:60] = rng.uniform(40, 200, (30, 30, 1))  # textured grey debris
    image[120:150, 120:150] = (60, 70, 160)  # dark blue obstacle
    mask = shadow_mask(_lab(np.clip(image, 0, 255)), MPP)
    assert mask[45:55, 30:170].mean() > 0.95
    assert mask[125:145, 35:55].mean() < 0.2
    assert mask[125:145, 125:145].mean() < 0.05


def test_uniform_floor_has_no_shadow():
    image = np.full((120, 120, 3), (150, 150, 150), np.float32)
    assert not shadow_mask(_lab(image), MPP).any()


def test_debris_candidate_mostly_in_shadow_is_dropped():
    from app.perception.classical import ClassicalSegmenter
    from app.perception.instances import Instance

    shadow = np.zeros((50, 50), bool)
    shadow[10:30, 10:30] = True
    in_shadow = Instance("debris", np.ones((20, 20), bool), 10, 10, 0.9)
    beside = Instance("debris", np.ones((20, 20), bool), 25, 25, 0.9)
    pillar = Instance("pillar", np.ones((20, 20), bool), 10, 10, 0.9)
    assert ClassicalSegmenter.is_shadow(in_shadow, shadow)
    assert not ClassicalSegmenter.is_shadow(beside, shadow)
    assert not ClassicalSegmenter.is_shadow(pillar, shadow)
