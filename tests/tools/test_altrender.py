"""The independent evaluation renderer (tools/altrender) writes valid scenario directories: truth in the
ontology, polygons inside the image, every landing pad free of obstacles, UAV homes on pads."""

from __future__ import annotations

from app.domain.ontology import CLASS_PLANNING
from app.services.scenarios import load_scenario
from tools.altrender import generate
from tools.altrender.check import check_dir


def test_a_random_scene_is_a_valid_scenario(tmp_path):
    out = tmp_path / "random"
    generate("random", str(out), 5, None)
    errors, _ = check_dir(str(out))
    assert errors == []
    loaded = load_scenario(out)  # the project's own loader accepts it
    assert loaded.truth is not None and loaded.scenario.fleet.uavs
    assert {o["label"] for o in loaded.truth["objects"]} <= set(CLASS_PLANNING)
