"""The renderer: deterministic from a seed, style variations change the look but not the truth,
random layouts render for held-out tests."""

from __future__ import annotations

import numpy as np

from app.domain.semantic import SemanticMap
from tools.scenes.layout import Item, Layout, box, rect
from tools.scenes.random_layout import random_layout
from tools.scenes.renderer import render, semantic_from_truth
from tools.scenes.style import random_style


def tiny() -> Layout:
    """A 20 x 15 m yard at 10 cm/px: a road, a roof, a car, a person."""
    layout = Layout("tiny", (20.0, 15.0), 0.1)
    layout.add(Item("road_1", "road", box(0, 6, 20, 10)))
    layout.add(Item("roof_1", "building", rect(5, 3, 6, 4, 10), 5.0, "gable"))
    layout.add(Item("car_1", "car", rect(12, 8, 4.5, 1.9, 5), 1.5))
    layout.add(Item("p_1", "person", rect(15, 12, 1.7, 0.5, 40), 0.0, "lying"))
    return layout


def test_same_seed_same_pixels() -> None:
    a, ta = render(tiny(), None, 7)
    b, tb = render(tiny(), None, 7)
    assert a.dtype == np.uint8 and a.shape == (150, 200, 3)
    assert np.array_equal(a, b) and ta == tb
    c, _ = render(tiny(), None, 8)
    assert not np.array_equal(a, c)


def test_truth_normalises_labels_and_is_a_valid_semantic_map() -> None:
    _, truth = render(tiny(), None, 1)
    labels = {o["id"]: o["label"] for o in truth["objects"]}
    assert labels["car_1"] == "vehicle" and truth["objects"][0]["planning"] == "free"
    SemanticMap.model_validate(semantic_from_truth(truth))


def test_style_variation_changes_pixels_not_truth() -> None:
    rng = np.random.default_rng(0)
    base, truth = render(tiny(), None, 1)
    varied, truth2 = render(tiny(), random_style(rng), 1)
    assert truth == truth2 and not np.array_equal(base, varied)
    scaled, truth3 = render(tiny(), random_style(rng, meters_per_pixel=0.2), 1)
    assert scaled.shape == (75, 100, 3) and truth3["meters_per_pixel"] == 0.2


def test_random_layouts_render() -> None:
    rng = np.random.default_rng(3)
    for indoor in (False, True):
        layout = random_layout(rng, indoor=indoor, objects=15, meters_per_pixel=0.25 if not indoor else 0.05)
        image, truth = render(layout, random_style(rng, indoor=indoor), 2)
        assert image.shape[:2] == (layout.image_size()[1], layout.image_size()[0])
        assert len(truth["objects"]) == 15
