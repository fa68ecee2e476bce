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


def test_wall_runs_join_across_a_junction_gap_but_not_a_doorway():
    from app.perception.shapes import join_collinear

    left = Instance("wall", np.ones((6, 100), bool), 0, 10, 0.8)
    right = Instance("wall", np.ones((6, 100), bool), 104, 10, 0.8)  # 4 px = 0.16 m apart
    far = Instance("wall", np.ones((6, 100), bool), 230, 10, 0.8)  # 26 px = 1 m: a doorway
    out = join_collinear([left, right, far], 0.04)
    assert sorted(i.bbox for i in out) == [(0, 10, 204, 16), (230, 10, 330, 16)]


def test_wall_trimmed_to_the_band_that_stands_out():
    """A 6 px bright wall on a floor; the candidate also holds 4 px of the floor below it."""
    from app.perception.shapes import trim_thin

    image = np.full((40, 120, 3), 120, np.uint8)
    image[10:16, 10:110] = 200
    inst = Instance("wall", np.ones((10, 100), bool), 10, 10, 0.8)
    assert trim_thin(inst, _lab(image)).bbox == (10, 10, 110, 16)


def test_pillar_trimmed_to_its_lit_top_without_its_shadow():
    """A 10x10 px light pillar top and a 10x20 px shadow beside it, one candidate."""
    from app.perception.shapes import trim_compact

    image = np.full((60, 60, 3), 130, np.uint8)
    image[20:30, 20:30] = 210
    image[20:30, 30:50] = 70
    inst = Instance("pillar", np.ones((10, 30), bool), 20, 20, 0.8)
    assert trim_compact(inst, _lab(image)).bbox == (20, 20, 30, 30)
