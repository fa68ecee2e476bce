"""The scenario front end: semantic.json or perception, structured tasks or the instruction."""

import json
import shutil
from pathlib import Path

import pytest

from app.domain.fleet import UAV, Fleet
from app.errors import InputError
from app.services.pipeline import plan_scenario, plan_semantic
from tests.factories import MPP, SHAPE, settings, yard_fleet, yard_map, yard_spec

SCENES = Path(__file__).resolve().parents[2] / "scenarios"


def _copy(name: str, tmp_path: Path, *, keep_semantic: bool, keep_tasks: bool) -> Path:
    out = tmp_path / name
    out.mkdir()
    shutil.copy(SCENES / name / "image.png", out / "image.png")
    if keep_semantic:
        shutil.copy(SCENES / name / "semantic.json", out / "semantic.json")
    scenario = json.loads((SCENES / name / "scenario.json").read_text())
    if not keep_tasks:
        scenario.pop("tasks", None)
    (out / "scenario.json").write_text(json.dumps(scenario))
    return out


def test_instruction_alone_grounds_like_the_structured_tasks(tmp_path):
    structured = plan_scenario(SCENES / "warehouse", settings=settings())
    worded = plan_scenario(_copy("warehouse", tmp_path, keep_semantic=True, keep_tasks=False), settings=settings())
    key = lambda m: sorted((t.kind, t.target.object_id, tuple(t.capabilities)) for t in m.tasks)
    assert key(worded) == key(structured)
    assert worded.violations == []
    graph = worded.to_json()["graph"]
    assert {"nodes", "edges"} <= graph.keys() and graph["nodes"]


def test_image_and_words_alone_run_perception_interpretation_and_plan_safely(tmp_path):
    mission = plan_scenario(_copy("indoor_arena", tmp_path, keep_semantic=False, keep_tasks=False), settings=settings())
    assert mission.semantic_map.objects
    assert all(o.source != "truth" for o in mission.semantic_map.objects)
    assert "perception_s" in mission.plan.timings
    assert mission.violations == []
    planned = {t for r in mission.plan.routes for t in r.tasks}
    deferred = {d.task for d in mission.plan.deferred}
    assert planned | deferred == {t.id for t in mission.tasks}


def test_scenario_without_tasks_or_instruction_is_an_input_error(tmp_path):
    scene = _copy("warehouse", tmp_path, keep_semantic=True, keep_tasks=False)
    data = json.loads((scene / "scenario.json").read_text())
    data.pop("instruction")
    (scene / "scenario.json").write_text(json.dumps(data))
    with pytest.raises(InputError, match="needs structured 'tasks' or an 'instruction'"):
        plan_scenario(scene, settings=settings())


def test_structured_tasks_naming_objects_of_a_missing_map_fall_back_to_the_instruction(tmp_path):
    """indoor_arena's tasks bind 'battery_box' and 'drop_zone', ids only its semantic.json has: from the
    image alone the instruction is grounded on the perceived map, and the plan says so."""
    mission = plan_scenario(_copy("indoor_arena", tmp_path, keep_semantic=False, keep_tasks=True), settings=settings())
    assert mission.violations == [] and mission.tasks
    assert any("battery_box" in w and "instruction" in w for w in mission.plan.warnings)
    assert mission.notes and mission.notes[0] == mission.plan.warnings[0]
    perceived = {o.id for o in mission.semantic_map.objects}
    assert all(t.target.object_id is None or t.target.object_id in perceived for t in mission.tasks)


def test_a_fleet_capability_no_task_asks_for_is_named_in_the_plan_warnings():
    """A misspelt capability ('camra') is kept on the UAV and named, with a 'did you mean', in plan.warnings."""
    base = yard_fleet()
    odd = UAV(id="Odd_1", capabilities=["camra"], position=(8.0, 38.0), speed_mps=4.0, energy_per_m=0.003)
    fleet = Fleet(reserve=base.reserve, uavs=[*base.uavs, odd])
    mission = plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=fleet, shape=SHAPE,
                            meters_per_pixel=MPP, settings=settings())
    named = [w for w in mission.plan.warnings if "camra" in w]
    assert named and "Odd_1" in named[0] and "camera" in named[0]
    assert not [w for w in plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=base,
                                         shape=SHAPE, meters_per_pixel=MPP, settings=settings()).plan.warnings
                if "unknown capability" in w]
