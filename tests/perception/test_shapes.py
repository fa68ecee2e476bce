"""Shape completion: a gable roof's shaded half joins its lit half; a building next to grass does not grow."""

from __future__ import annotations

import cv2
import numpy as np

from app.perception.instances import Instance
from app.perception.shapes import complete_rectangle


def _lab(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)


def test_shaded_roof_half_joins_the_building():
    """Grass around a 30x40 px grey roof, its top half shaded; only the lit half was detected."""
    image = np.zeros((100, 100, 3), np.uint8)
    image[:] = (60, 120, 40)
    image[30:45, 30:70] = (110, 110, 112)
    image[45:60, 30:70] = (200, 200, 204)
    lit = Instance("building", np.ones((15, 40), bool), 30, 45, 0.9)
    grown = complete_rectangle(lit, _lab(image))
    assert grown.bbox == (30, 30, 70, 60) and grown.attributes["completed"] is True


def test_building_on_grass_stays_as_it_is():
    image = np.zeros((100, 100, 3), np.uint8)
    image[:] = (60, 120, 40)
    image[45:60, 30:70] = (200, 200, 204)
    lit = Instance("building", np.ones((15, 40), bool), 30, 45, 0.9)
    assert complete_rectangle(lit, _lab(image)) is lit
