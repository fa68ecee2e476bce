"""The embedded classical segmenter on a committed scene, and the eval-perception command.

Quality floors here are loose guards against regressions (the measured figures are in the
benchmark and the README); the scene is the committed warehouse (800x600, 0.05 m/px).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from app.cli import main as cli_main
from app.config import Settings
from app.domain.scenario import Scenario
from app.perception.evaluation import score_scene, truth_map
from app.perception.factory import build_perception
from app.perception.protocol import PerceptionBackend
from app.perception.scene import perceive_scene

SCENE = Path(__file__).resolve().parents[2] / "scenarios" / "warehouse"
needs_scene = pytest.mark.skipif(not (SCENE / "truth.json").is_file(), reason="warehouse scenario not built")


@pytest.fixture(scope="module")
def backend():
    return build_perception(Settings())


@pytest.fixture(scope="module")
def warehouse(backend):
    scenario = Scenario.model_validate_json((SCENE / "scenario.json").read_text())
    image = cv2.cvtColor(cv2.imread(str(SCENE / "image.png")), cv2.COLOR_BGR2RGB)
    smap = perceive_scene(backend, image, meters_per_pixel=scenario.meters_per_pixel,
                          scene_profile=scenario.scene_profile, instruction=scenario.instruction)
    return scenario, image, smap


def test_classical_backend_satisfies_the_protocol(backend):
    assert isinstance(backend, PerceptionBackend) and backend.name == "classical"


def test_blank_image_gives_an_empty_or_small_map(backend):
    image = np.full((120, 160, 3), 160, np.uint8)
    smap = backend.perceive(image, meters_per_pixel=0.05, classes=["rack", "box", "wall"])
    assert smap.image_size == (160, 120) and len(smap.objects) <= 2


@needs_scene
def test_warehouse_racks_are_found_and_obstacles_are_not_left_free(warehouse):
    scenario, image, smap = warehouse
    shape = image.shape[:2]
    truth = truth_map(json.loads((SCENE / "truth.json").read_text()), image_size=(shape[1], shape[0]),
                      meters_per_pixel=scenario.meters_per_pixel)
    scores = score_scene(smap, truth, shape=shape, meters_per_pixel=scenario.meters_per_pixel)
    assert scores.per_class["rack"]["tp"] >= 10
    assert scores.false_free < 0.15 and scores.recall > 0.5
    for obj in smap.objects:
        assert obj.source == "classical" and obj.mask_rle is not None and obj.centroid is not None
        x0, y0, x1, y1 = obj.bbox
        cx, cy = obj.centroid
        assert x0 * 0.05 <= cx <= x1 * 0.05 and y0 * 0.05 <= cy <= y1 * 0.05


@needs_scene
def test_targeted_find_returns_only_the_label(backend, warehouse):
    scenario, image, _ = warehouse
    found = backend.find(image, "boxes", meters_per_pixel=scenario.meters_per_pixel)
    assert found and all(o.label == "box" for o in found)


@needs_scene
def test_eval_perception_prints_table_one(capfd):
    """The command runs the offline report (tools/) in a child process: read the process's own output."""
    assert cli_main(["eval-perception", str(SCENE)]) == 0
    out = capfd.readouterr().out
    assert "Table I" in out and "Critical recall (%)" in out and "warehouse" in out
