"""Open inventory and label normalisation."""

from __future__ import annotations

import numpy as np
import pytest

from app.domain.ontology import CLASS_PLANNING, normalise_label
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.inventory import mission_nouns, open_inventory
from app.perception.occupancy import semantic_to_grid
from app.perception.scene import perceive_scene


@pytest.mark.parametrize(
    "label, expected",
    [("car", "vehicle"), ("Burning cars", "vehicle"), ("pedestrians", "person"), ("rubble", "debris"),
     ("tree_3", "tree"), ("solar panels", "solar_panel"), ("Damaged building", "damaged_structure"),
     ("boxes", "box"), ("smoke plume", "smoke"), ("small white building", "building"), ("the lake", "water")],
)
def test_free_form_labels_normalise_to_the_ontology(label, expected):
    assert normalise_label(label) == expected


def test_every_class_is_its_own_normal_form():
    assert all(normalise_label(c) == c for c in CLASS_PLANNING)


def test_inventory_is_profile_prior_plus_mission_nouns_plus_safety():
    classes = open_inventory(scene_profile="agricultural site", instruction="Count the solar panels near the barn")
    assert classes[0] == "crop_field"
    assert {"solar_panel", "shed", "fire", "person"} <= set(classes)
    assert "rack" not in classes  # a prior, not every class
    assert set(open_inventory()) >= set(CLASS_PLANNING) - {"uav"}  # no profile: look for everything


def test_mission_nouns_finds_two_word_names():
    assert mission_nouns("inspect each storage rack, then the loading dock") == ["rack", "loading_dock"]


class FakeBackend:
    """Finds nothing generically; targeted grounding finds one vehicle."""

    name = "fake"

    def perceive(self, image_rgb, *, meters_per_pixel, classes):
        self.classes = list(classes)
        return SemanticMap(image_size=(20, 20), meters_per_pixel=meters_per_pixel, objects=[
            SemanticObject(id="tree_1", label="tree", bbox=(0, 0, 5, 5), source="fake")])

    def find(self, image_rgb, label, *, meters_per_pixel):
        return [SemanticObject(id=f"{label}_1", label=label, bbox=(10, 10, 15, 15), source="fake")]


def test_targeted_grounding_adds_objects_without_changing_the_grid():
    backend = FakeBackend()
    image = np.zeros((20, 20, 3), np.uint8)
    smap = perceive_scene(backend, image, meters_per_pixel=1.0, instruction="inspect the car and the tree")
    assert "vehicle" in backend.classes
    found = smap.get("found_vehicle_1")
    assert found is not None and found.attributes["targeted"] is True
    assert smap.get("found_tree_1") is None  # the generic pass kept a tree already
    grid = semantic_to_grid(smap, shape=(20, 20), meters_per_pixel=1.0)
    assert grid.cells[12, 12] == 0 and grid.cells[2, 2] > 0
