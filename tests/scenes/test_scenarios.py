"""The committed scenario suite: reproducible, loadable, self-consistent, and its expected.json
agrees with grounding and with a flood fill of the inflated grid."""

from __future__ import annotations

import json
from functools import cache

import cv2
import numpy as np
import pytest

from app.domain.mission import MissionSpec
from app.domain.ontology import CLASS_PLANNING
from app.mission.grounding import ground_mission
from app.perception.occupancy import planning_semantics
from app.services.scenarios import load_scenario
from tools.scenes.build import SCENARIOS_DIR, build_files
from tools.scenes.layouts import SCENE_NAMES
from tools.scenes.reach import PLANNING_CELL_M, unreachable_tasks

FILES = ("scenario.json", "image.png", "truth.json", "semantic.json", "expected.json")


@cache
def fresh(name: str) -> dict[str, bytes]:
    return build_files(name)


def expected(name: str) -> dict:
    return json.loads((SCENARIOS_DIR / name / "expected.json").read_text())


def grounded(name: str):
    loaded = load_scenario(SCENARIOS_DIR / name)
    sc = loaded.scenario
    initial = ground_mission(MissionSpec(tasks=sc.tasks or [], avoid=sc.avoid), loaded.semantic_map, fleet=sc.fleet,
                             shape=loaded.grid_shape, meters_per_pixel=sc.meters_per_pixel)
    inserted = []
    for event in sc.events:
        if event.type == "task_insert":
            inserted += ground_mission(MissionSpec(tasks=event.tasks or []), loaded.semantic_map, fleet=sc.fleet,
                                       shape=loaded.grid_shape, meters_per_pixel=sc.meters_per_pixel,
                                       existing_ids=list(initial.leaves)).tasks
    return loaded, initial, inserted


#: The renderer's float maths is not bit-exact across CPUs (numpy's SIMD kernels differ between machines):
#: a handful of pixels may round to the neighbouring 8-bit level. More than this is a stale image.
IMAGE_LEVEL_TOLERANCE, IMAGE_PIXEL_SHARE = 1, 1e-4


def same_image(committed: bytes, fresh_png: bytes) -> bool:
    a = cv2.imdecode(np.frombuffer(committed, np.uint8), cv2.IMREAD_UNCHANGED).astype(np.int16)
    b = cv2.imdecode(np.frombuffer(fresh_png, np.uint8), cv2.IMREAD_UNCHANGED).astype(np.int16)
    if a.shape != b.shape:
        return False
    diff = np.abs(a - b).max(axis=-1)
    return int(diff.max()) <= IMAGE_LEVEL_TOLERANCE and (diff > 0).mean() <= IMAGE_PIXEL_SHARE


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_rebuild_is_byte_identical(name: str) -> None:
    """Re-rendering a scene reproduces every committed file byte for byte (the image up to CPU rounding)."""
    for filename, data in fresh(name).items():
        committed = (SCENARIOS_DIR / name / filename).read_bytes()
        if filename == "image.png" and committed != data:
            assert same_image(committed, data), f"{name}/{filename} is stale"
            continue
        assert committed == data, f"{name}/{filename} is stale"


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_loads_through_the_project_loader(name: str) -> None:
    """Every scenario loads and validates, with an image, a semantic map, an instruction and structured tasks."""
    loaded = load_scenario(SCENARIOS_DIR / name)
    assert loaded.semantic_map is not None and loaded.truth is not None
    assert loaded.scenario.instruction and loaded.scenario.tasks
    assert list(loaded.image_size) == loaded.truth["image_size"] == list(loaded.semantic_map.image_size)
    assert max(loaded.image_size) <= 1200
    for event in loaded.scenario.events:
        if event.type == "task_insert":
            assert event.instruction and event.tasks
    assert (SCENARIOS_DIR / name / "image.png").stat().st_size < 4_000_000


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_truth_and_semantic_agree(name: str) -> None:
    """semantic.json is the truth: same ids, labels, boxes, polygons; labels are ontology classes and
    the truth's planning semantics is what Phi applies; boxes bound polygons inside the image."""
    loaded = load_scenario(SCENARIOS_DIR / name)
    width, height = loaded.image_size
    truth = {o["id"]: o for o in loaded.truth["objects"]}
    assert [o.id for o in loaded.semantic_map.objects] == list(truth)
    for obj in loaded.semantic_map.objects:
        t = truth[obj.id]
        assert obj.label == t["label"] and t["label"] in CLASS_PLANNING
        assert list(obj.bbox) == t["bbox"] and [list(p) for p in obj.polygon] == t["polygon"]
        assert planning_semantics(obj).value == t["planning"]
        poly = np.asarray(t["polygon"])
        x0, y0, x1, y1 = t["bbox"]
        assert poly[:, 0].min() == x0 and poly[:, 1].max() == y1
        assert -1 <= x0 and -1 <= y0 and x1 <= width + 1 and y1 <= height + 1


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_expected_counts_match_grounding(name: str) -> None:
    """tasks_total = leaves of scenario.json's tasks plus the inserted tasks' leaves (ground_mission)."""
    loaded, initial, inserted = grounded(name)
    exp = expected(name)
    assert not initial.missing
    assert len(initial.tasks) == exp["tasks_initial"]
    assert len(inserted) == exp["inserted_tasks"]
    assert exp["tasks_total"] == len(initial.tasks) + len(inserted)
    assert exp["runtime_events"] == len(loaded.scenario.events)
    assert exp["uavs"] == len(loaded.scenario.fleet.uavs)
    assert exp["tasks_reachable"] == exp["tasks_total"] - len(exp["unreachable_tasks"])


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_unreachable_targets_are_enclosed(name: str) -> None:
    """The declared unreachable targets, and only they, lie outside the homes' component of the
    0.6 m-inflated grid, at image resolution and on the 0.5 m planning grid."""
    loaded, initial, inserted = grounded(name)
    sc = loaded.scenario
    tasks = initial.tasks + inserted
    exp = expected(name)
    for coarsen in (None, PLANNING_CELL_M):
        blocked = unreachable_tasks(tasks, loaded.semantic_map, sc.fleet, loaded.grid_shape, sc.meters_per_pixel,
                                    sc.avoid, coarsen_to_m=coarsen)
        assert sorted(blocked) == exp["unreachable_tasks"]


PAPER_TOTALS = {"agriculture": 95, "earthquake_office": 6, "warehouse": 16, "small_city": 38, "fire_outbreak": 36}


@pytest.mark.parametrize("name", sorted(PAPER_TOTALS))
def test_sized_like_the_paper(name: str) -> None:
    """Leaf counts follow the paper's Table III denominators."""
    assert expected(name)["tasks_total"] == PAPER_TOTALS[name]
