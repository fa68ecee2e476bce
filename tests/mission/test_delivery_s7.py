"""Session 7's delivery ruling (CONVENTIONS.md): a delivery whose words name no source is `deliver` alone; grounding,
which knows the map, takes the load from a matching object there or leaves it to be loaded at home. The planner, the
validator, residual replanning and the emulator fly such a delivery like any other task."""

from __future__ import annotations

import pytest

from app.domain.events import EVENT_ADAPTER
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap
from app.domain.tasks import TaskKind
from app.mission.grounding import carried_class, draft_pickups
from app.mission.rules import RulesInterpreter
from app.services.pipeline import plan_tasks
from tests.execution.factories import field_fleet, point, run_mission, run_settings
from tests.factories import open_grids
from tests.mission.test_grounding import ground, obj, tiny_map

RULES = RulesInterpreter()


def kinds(spec: MissionSpec) -> dict[str, TaskSpec]:
    return {f"{t.kind.value}:{t.target_class or 'position'}": t for t in spec.tasks}


@pytest.mark.parametrize("text, dest", [
    ("Deliver the box to the landing pad.", "deliver:landing_pad"),
    ("Bring a medical kit to position (146, 106).", "deliver:position"),
    ("deliver medical supplies to every person", "deliver:person"),
    ("A hiker is stuck on the ledge. Drop a radio.", "deliver:person"),  # the tolerant reader
    ("Sandbags to the school gym, urgent.", "deliver:building"),  # a verbless item
])
def test_a_delivery_with_no_stated_source_is_a_delivery_alone(text, dest):
    spec = RULES.interpret(text)
    assert list(kinds(spec)) == [dest]
    (task,) = spec.tasks
    assert task.pair_with is None and task.item  # what it carries is kept for grounding


def test_the_interpretation_does_not_depend_on_the_scene():
    """The map's boxes are grounding's business: the same words give the same spec with or without a scene."""
    text = "Deliver the box to the landing pad."
    assert RULES.interpret(text) == RULES.interpret(text, scene_classes=["box", "landing_pad"])


@pytest.mark.parametrize("text, near", [  # "from X": at the place (CONVENTIONS.md session 9: the bank's in:)
    ("Carry the survey stakes from the site office to the crew at the north corner.", "at:office"),
    ("Bring the hard hats from the container to the gate.", "at:container"),
    ("Deliver the box from the loading dock to the pad.", "at:loading_dock"),
])
def test_a_stated_source_makes_a_pickup_of_the_carried_thing_there(text, near):
    spec = RULES.interpret(text)
    found = kinds(spec)
    pickup = found["pickup:box"]
    assert near in pickup.qualifiers
    (delivery,) = [t for t in spec.tasks if t.kind == TaskKind.deliver]
    assert delivery.pair_with == pickup.id


def test_a_stated_pickup_is_paired_as_before():
    spec = RULES.interpret("Pick up the battery and then deliver it to the drop zone.")
    assert set(kinds(spec)) == {"pickup:box", "deliver:drop_zone"}
    assert kinds(spec)["deliver:drop_zone"].pair_with == kinds(spec)["pickup:box"].id


def test_the_carried_count_is_kept():
    (task,) = RULES.interpret("Bring two boxes to the landing pad.").tasks
    assert task.item_count == 2


@pytest.mark.parametrize("item, cls", [
    ("medical supplies", "box"), ("first-aid kit", "box"), ("battery", "box"), ("radio", "radio"),
    ("survivors", None), ("water", None), ("building", None), (None, None), ("  ", None),
])
def test_what_can_be_carried(item, cls):
    assert carried_class(item) == cls


def delivery(**kw) -> MissionSpec:
    return MissionSpec(tasks=[TaskSpec(id="deliver_it", kind="deliver", **kw)])


def test_grounding_takes_the_load_from_the_nearest_matching_object():
    """'Deliver the box to the landing pad' on a map with three boxes: one pickup, at the box nearest the pad."""
    result = ground(RULES.interpret("Deliver the box to the landing pad."))
    by_kind = {t.kind.value: t for t in result.tasks}
    assert set(by_kind) == {"pickup", "deliver"}
    assert by_kind["deliver"].target.object_id == "office_drop"
    assert by_kind["pickup"].target.object_id == "box_2"  # (7..8, 35..36): the box nearest the pad at (20..22, 36..38)
    assert by_kind["deliver"].pair == by_kind["pickup"].id
    assert [d.id for d in result.drafted] == ["pickup_box"]
    assert any("no source stated" in n and "pickup_box" in n for n in result.notes)


def test_each_delivery_gets_the_source_nearest_to_it():
    semantic = SemanticMap(objects=[obj("kit_w", "box", 1, 19, 2, 20), obj("kit_e", "box", 38, 19, 39, 20),
                                    obj("p_w", "person", 5, 19, 6, 20), obj("p_e", "person", 34, 19, 35, 20)])
    result = ground(delivery(target_class="person", item="first-aid kits"), semantic)
    pairs = {t.id: t for t in result.tasks}
    got = {pairs[t.pair].target.object_id: t.target.object_id for t in result.tasks if t.pair}
    assert got == {"kit_w": "p_w", "kit_e": "p_e"}


def test_a_stated_count_takes_that_many():
    """'two boxes to the landing pad': two pickups and two deliveries to the one pad."""
    result = ground(RULES.interpret("Bring two boxes to the landing pad."))
    pickups = [t for t in result.tasks if t.kind == TaskKind.pickup]
    deliveries = [t for t in result.tasks if t.kind == TaskKind.deliver]
    assert len(pickups) == len(deliveries) == 2
    assert len({t.target.object_id for t in pickups}) == 2
    assert {d.pair for d in deliveries} == {p.id for p in pickups}


def test_with_nothing_to_pick_up_the_payload_is_loaded_at_home():
    no_boxes = SemanticMap(objects=[o for o in tiny_map().objects if o.label != "box"])
    result = ground(RULES.interpret("Deliver the box to the landing pad."), no_boxes)
    (leaf,) = result.tasks
    assert leaf.kind == TaskKind.deliver and leaf.pair is None and leaf.capabilities == ["payload"]
    assert not result.drafted and not result.missing
    assert any("loaded at home" in n for n in result.notes)


def test_a_person_or_a_place_is_never_picked_up():
    result = ground(delivery(target_class="landing_pad", item="the building"))
    assert [t.kind for t in result.tasks] == [TaskKind.deliver]


def test_a_spec_with_its_own_unpaired_pickup_is_taken_as_written():
    spec = MissionSpec(tasks=[TaskSpec(id="p", kind="pickup", object_ids=["box_1"]),
                              TaskSpec(id="d", kind="deliver", object_ids=["office_drop"], item="box")])
    assert draft_pickups(spec, tiny_map())[0] == spec


def test_drafted_ids_do_not_clash_with_the_mission():
    spec, drafted, _ = draft_pickups(delivery(target_class="landing_pad", item="box"), tiny_map(),
                                     existing_ids=["pickup_box", "pickup_box.box_1"])
    assert [d.id for d in drafted] == ["pickup_box_2"] and spec.tasks[0].pair_with == "pickup_box_2"


def test_the_drafted_pickup_shares_the_delivery_s_order_priority_and_uavs():
    spec = MissionSpec(tasks=[TaskSpec(id="look", kind="inspect", target_class="building"),
                              TaskSpec(id="d", kind="deliver", object_ids=["office_drop"], item="box", priority=8,
                                       after=["look"], uavs=["U1"], count=None, item_count=1)])
    _, (pickup,), _ = draft_pickups(spec, tiny_map())
    assert (pickup.priority, pickup.after, pickup.uavs, pickup.count) == (8, ["look"], ["U1"], None)


def test_a_pickup_of_a_thing_the_map_lacks_is_flown_at_its_stated_source():
    """'the survey stakes from the site office' with no box on the map: picked up at the office."""
    no_boxes = SemanticMap(objects=[o for o in tiny_map().objects if o.label != "box"])
    spec = RULES.interpret("Carry the survey stakes from the loading dock to the landing pad.")
    result = ground(spec, no_boxes)
    by_kind = {t.kind.value: t for t in result.tasks}
    assert by_kind["pickup"].target.object_id == "dock" and by_kind["deliver"].pair == by_kind["pickup"].id
    assert not result.missing and any("picked up at 'dock'" in n for n in result.notes)


# -- the planning and execution path with a delivery alone (loaded at home) --

def deliver_only_tasks():
    return [point("look.1", 10, 30), point("look.2", 30, 30),
            point("drop.1", 30, 20, kind="deliver", capabilities=["payload"], payload_kg=1.0),
            point("drop.2", 12, 12, kind="deliver", capabilities=["payload"], payload_kg=1.0, after=["look.1"])]


def test_the_planner_and_the_validator_accept_a_delivery_alone():
    """Planned and passed by the independent validator (plan_tasks validates); both deliveries go to the one UAV
    with a payload bay, none is deferred."""
    s = run_settings()
    fleet, tasks, grids = field_fleet(), deliver_only_tasks(), open_grids(s=s)
    outcome, violations = plan_tasks(name="drop", fleet=fleet, tasks=tasks, grids=grids, settings=s)
    assert violations == []
    assignment = outcome.plan.assignment()
    assert assignment["drop.1"] == assignment["drop.2"] == "C" and not outcome.plan.deferred


def ev(**kw):
    return EVENT_ADAPTER.validate_python(kw)


def test_the_emulator_flies_deliveries_alone_and_replanning_keeps_them():
    """A run with deliveries loaded at home: all served by the payload UAV; a failure and a battery drop replan the
    residual mission without a violation or repeated work."""
    sup, report = run_mission([ev(type="uav_failure", uav="A", t=3.0), ev(type="battery_update", uav="C",
                                                                         battery=0.8, t=4.0)],
                              tasks=deliver_only_tasks())
    assert report.tasks_completed == report.tasks_total == 4
    assert sup.state.done_by["drop.1"] == sup.state.done_by["drop.2"] == "C"
    assert report.constraint_violations == 0 and report.repeated_work == 0 and not report.replans_rejected


def test_an_inserted_delivery_with_nothing_to_pick_up_flies_alone():
    """A task_insert in words, on a map with no box: the delivery is loaded at home and completed."""
    insert = ev(type="task_insert", t=2.0, instruction="Bring a medical kit to position (20, 20).")
    _sup, report = run_mission([insert])
    assert report.inserted_tasks == report.inserted_tasks_completed == 1
    assert report.tasks_completed == report.tasks_total == 8
    assert report.constraint_violations == 0


@pytest.mark.parametrize("text, near", [
    ("Please take the spare fuses to the stage manager. They're in the tool shed.", "near:tool_shed"),
    ("Could you drop the key at the gatehouse? It's in the site office, top drawer.", "near:site_office"),
    ("We need the samples taken to the lab; they've been bagged and are waiting at the field tent.", "near:field_tent"),
])
def test_a_source_said_in_a_later_clause_makes_the_pickup(text, near):
    found = kinds(RULES.interpret(text))
    pickup = found["pickup:box"]
    assert pickup.qualifiers == [near]
    (delivery,) = [t for t in found.values() if t.kind == TaskKind.deliver]
    assert delivery.pair_with == pickup.id


@pytest.mark.parametrize("text", [
    "Drop blankets to the hikers. They're at the summit.",  # 'they' are the hikers
    "Deliver the radio to the crew. The wind is strong at the ridge.",  # no pronoun for the thing
])
def test_where_the_receivers_are_is_no_source(text):
    assert not any(t.kind == TaskKind.pickup for t in RULES.interpret(text).tasks)


@pytest.mark.parametrize("text", [
    "can you fetch it and drop it at the office",
    "A kite came down on the stand roof. Could you grab one of the pieces and bring it to the gate?",
])
def test_a_pickup_of_a_pronoun_is_a_pickup_of_the_carried_thing(text):
    found = kinds(RULES.interpret(text))
    assert "pickup:box" in found
    (delivery,) = [t for t in found.values() if t.kind == TaskKind.deliver]
    assert delivery.pair_with == found["pickup:box"].id
