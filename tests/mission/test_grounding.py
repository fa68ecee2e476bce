"""Grounding: the built-in scenarios agree with their structured tasks; names, qualifiers, anchors,
targeted grounding, pairing and standoff hints on a tiny documented map."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.domain.fleet import UAV, Fleet
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap, SemanticObject
from app.mission.grounding import ground_mission
from app.mission.rules import RulesInterpreter
from app.services.scenarios import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
MPP = 0.1
SHAPE = (400, 400)  # 40 m x 40 m
FLEET = Fleet(uavs=[UAV(id="U1", position=(1.0, 1.0), capabilities=["camera", "payload", "water_tank"])])


def obj(oid: str, label: str, x0: float, y0: float, x1: float, y1: float, **kw) -> SemanticObject:
    """An axis-aligned object given in metres."""
    px = tuple(v / MPP for v in (x0, y0, x1, y1))
    return SemanticObject(id=oid, label=label, bbox=px, centroid=((x0 + x1) / 2, (y0 + y1) / 2), **kw)


def tiny_map() -> SemanticMap:
    """A pond at the west, a bridge in the middle with one car on it, two cars off it, two boxes by a dock,
    a battery box far away, two fires, a building and a damaged building."""
    return SemanticMap(objects=[
        obj("pond", "water", 0, 10, 6, 20),
        obj("lake_2", "water", 34, 34, 40, 40),
        obj("bridge_1", "bridge", 15, 18, 25, 22),
        obj("car_on_bridge", "car", 19, 19, 21, 21),
        obj("car_far", "car", 30, 2, 32, 4),
        obj("car_near_pond", "car", 7, 12, 9, 14),
        obj("dock", "loading_dock", 2, 30, 8, 36),
        obj("box_1", "box", 4, 32, 5, 33),
        obj("box_2", "box", 7, 35, 8, 36),
        obj("battery_box", "box", 35, 5, 36, 6),
        obj("fire_1", "fire", 10, 2, 12, 4),
        obj("fire_2", "fire", 36, 30, 38, 32),
        obj("hall", "building", 28, 12, 34, 18),
        obj("ruin", "damaged_structure", 12, 30, 16, 34),
        obj("office_drop", "landing_pad", 20, 36, 22, 38),
    ])


def ground(spec: MissionSpec, semantic_map: SemanticMap | None = None, **kw):
    return ground_mission(spec, semantic_map or tiny_map(), fleet=FLEET, shape=SHAPE, meters_per_pixel=MPP, **kw)


def leaf_signature(result):
    """Leaves without ids: kind, target, capabilities, and relations by their targets."""
    target = {t.id: (t.kind.value, t.target.object_id, t.target.patch_id) for t in result.tasks}
    return sorted(
        (t.kind.value, t.target.object_id, t.target.patch_id, tuple(t.capabilities),
         tuple(sorted(target[a] for a in t.after if a in target)), target.get(t.pair))
        for t in result.tasks
    )


def scenario_jobs():
    for directory in sorted(SCENARIOS.glob("*/scenario.json")):
        loaded = load_scenario(directory.parent)
        sc = loaded.scenario
        if sc.instruction and sc.tasks:
            yield pytest.param(loaded, sc.instruction, sc.tasks, sc.avoid, id=f"{sc.name}")
        for k, event in enumerate(sc.events):
            if getattr(event, "type", "") == "task_insert" and event.instruction and event.tasks:
                yield pytest.param(loaded, event.instruction, event.tasks, [], id=f"{sc.name}-insert{k}")


@pytest.mark.parametrize("loaded, instruction, tasks, avoid", list(scenario_jobs()))
def test_instruction_grounds_like_the_structured_tasks(loaded, instruction, tasks, avoid):
    """Interpreting a scenario's words and grounding them gives the leaves its structured tasks give."""
    labels = [o.label for o in loaded.semantic_map.objects]
    spec = RulesInterpreter().interpret(instruction, scene_classes=labels)
    kw = dict(fleet=loaded.scenario.fleet, shape=loaded.grid_shape, meters_per_pixel=loaded.scenario.meters_per_pixel)
    mine = ground_mission(spec, loaded.semantic_map, **kw)
    reference = ground_mission(MissionSpec(tasks=tasks, avoid=avoid), loaded.semantic_map, **kw)
    assert leaf_signature(mine) == leaf_signature(reference)
    assert sorted(spec.avoid) == sorted(avoid)
    assert not mine.missing


def test_scenarios_are_present():
    assert len(list(scenario_jobs())) >= 6


def spec_of(**kw) -> MissionSpec:
    return MissionSpec(tasks=[TaskSpec(id="t", **kw)])


@pytest.mark.parametrize("qualifiers, expected", [
    (["on:bridge"], {"car_on_bridge"}),
    (["near:pond"], {"car_near_pond"}),
    (["reachable"], {"car_on_bridge", "car_far", "car_near_pond"}),
])
def test_qualifiers_filter_on_evidence(qualifiers, expected):
    """Spatial qualifiers filter by the anchor; 'reachable' keeps all (the planner defers with a reason)."""
    result = ground(spec_of(kind="photograph", target_class="vehicle", qualifiers=qualifiers))
    assert {t.target.object_id for t in result.tasks} == expected


def test_a_filter_the_map_cannot_evaluate_keeps_all_and_says_so():
    result = ground(spec_of(kind="photograph", target_class="vehicle", qualifiers=["in:tunnel", "red"]))
    assert len(result.tasks) == 3
    assert any("tunnel" in n for n in result.notes) and any("red" in n for n in result.notes)


def test_damaged_buildings_are_damaged_structures():
    result = ground(spec_of(kind="inspect", target_class="building", qualifiers=["damaged"]))
    assert [t.target.object_id for t in result.tasks] == ["ruin"]


def test_names_prefer_the_object_called_so():
    """'the battery' is a box, and the box called battery; with no building on the map, 'the office' is
    the object called so (the warehouse's drop pad)."""
    spec = RulesInterpreter().interpret("Pick up the battery and deliver it to the office.")
    without_buildings = SemanticMap(objects=[o for o in tiny_map().objects if o.label != "building"])
    result = ground(spec, without_buildings)
    assert {t.kind.value: t.target.object_id for t in result.tasks} == {"pickup": "battery_box",
                                                                         "deliver": "office_drop"}


def test_count_near_an_anchor_ranks_by_the_anchor():
    spec = RulesInterpreter().interpret("Pick up the box at the loading dock.")
    (leaf,) = ground(spec).tasks
    assert leaf.target.object_id in {"box_1", "box_2"}


def test_missing_entities_are_reported_and_targeted_grounding_is_asked():
    asked = []

    def find_entity(label):
        asked.append(label)
        return [obj("ladder_1", "ladder", 5, 5, 6, 6)] if label == "ladder" else []

    spec = MissionSpec(tasks=[TaskSpec(id="a", kind="inspect", target_class="ladder"),
                              TaskSpec(id="b", kind="inspect", target_class="crane")])
    result = ground(spec, find_entity=find_entity)
    assert asked == ["ladder", "crane"]
    assert [t.id for t in result.tasks] == ["a.ladder_1"] and [o.id for o in result.discovered] == ["ladder_1"]
    assert result.missing == [("b", "crane")]


def test_count_shortfall_is_reported():
    result = ground(spec_of(kind="suppress", target_class="fire", count=3))
    assert len(result.tasks) == 2 and result.missing == [("t", "1 more fire (3 asked)")]


def test_each_fire_gets_its_nearest_water_source_and_stable_ids():
    spec = RulesInterpreter().interpret("Collect water before suppressing the fires.")
    result = ground(spec)
    pairs = {t.target.object_id: by_id.target.object_id for t in result.tasks if t.pair
             for by_id in result.tasks if by_id.id == t.pair}
    assert pairs == {"fire_1": "pond", "fire_2": "lake_2"}
    again = ground(spec)
    assert [t.id for t in again.tasks] == [t.id for t in result.tasks]
    assert {"suppress_fire.fire_1", "suppress_fire.fire_2"} <= {t.id for t in result.tasks}


def test_standoff_tasks_get_a_hint_toward_the_fleet():
    result = ground(spec_of(kind="photograph", object_ids=["hall"], standoff_m=2.0))
    (leaf,) = result.tasks
    hint = result.standoff_hints[leaf.id]
    assert hint[0] < leaf.target.position[0] and hint[1] < leaf.target.position[1]  # the fleet is at (1, 1)
