"""Session 9, issue 12: a delivery of several things (``item_count``) is grounded as that many units, each a
pickup/delivery pair; the units expanded are capped by what the fleet can carry; the plan says how many of those
asked it flies. Sentences and maps of my own."""

from __future__ import annotations

from collections import Counter

from app.domain.fleet import UAV, Fleet
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.plan import DeferReason, Deferred, Plan
from app.domain.semantic import SemanticMap
from app.domain.tasks import TaskKind
from app.mission.grounding import MAX_UNITS, delivery_lines, ground_mission
from app.mission.rules import RulesInterpreter
from tests.mission.test_grounding import MPP, SHAPE, ground, obj, tiny_map

RULES = RulesInterpreter()


def levee_map(n_bags: int = 0) -> SemanticMap:
    bags = [obj(f"bag_{k}", "sandbag", 2 + 3 * k, 20, 3 + 3 * k, 21) for k in range(n_bags)]
    return SemanticMap(objects=[obj("levee_1", "levee", 30, 30, 34, 34), obj("levee_2", "levee", 30, 5, 34, 9), *bags])


def deliveries(result):
    return [t for t in result.tasks if t.kind == TaskKind.deliver]


def pickups(result):
    return {t.id: t for t in result.tasks if t.kind == TaskKind.pickup}


def test_five_sandbags_to_the_levee_are_five_units_loaded_at_home():
    """No sandbag on the map: five pairs, each loaded at the home pad, each delivery after its own pickup."""
    spec = RULES.interpret("Deliver five sandbags to the levee.")
    result = ground(spec, levee_map())
    drops, picks = deliveries(result), pickups(result)
    assert len(drops) == len(picks) == 5
    assert {d.target.object_id for d in drops} == {"levee_2"}  # the reader asked one levee: the nearest
    assert sorted(d.pair for d in drops) == sorted(picks)  # one pickup each, none shared
    assert all(p.target.position == FLEET_HOME for p in picks.values())
    assert [d.id for d in drops] == [f"deliver_levee.levee_2.u{k}" for k in range(1, 6)]  # stable unit ids
    (d,) = result.deliveries
    assert (d.asked, len(d.leaves), d.item, d.cut) == (5, 5, "sandbags", None)
    assert any("home pad" in n for n in result.notes)


FLEET_HOME = (1.0, 1.0)


def test_units_past_what_the_map_shows_are_loaded_at_home():
    """Two bags on the map for five units: one unit each from the two bags, the other three from the home pad."""
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", object_ids=["levee_1"], item="sandbags", item_count=5)])
    result = ground(spec, levee_map(n_bags=2))
    sources = Counter(p.target.object_id for p in pickups(result).values())
    assert sources == {"bag_0": 1, "bag_1": 1, None: 3}
    assert sum(p.target.position == FLEET_HOME for p in pickups(result).values()) == 3
    assert any("loaded at the home pad" in n for n in result.notes)


def test_enough_sources_give_each_unit_its_own():
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", object_ids=["levee_1"], item="sandbags", item_count=3)])
    result = ground(spec, levee_map(n_bags=4))
    assert len({p.target.object_id for p in pickups(result).values()}) == 3
    assert not any("taken again" in n for n in result.notes)


def test_units_go_round_the_destinations():
    """Five bags to both levees: three and two (the total the words give, spread in turn)."""
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", target_class="levee", item="sandbags", item_count=5)])
    result = ground(spec, levee_map())
    assert Counter(d.target.object_id for d in deliveries(result)) == {"levee_1": 3, "levee_2": 2}


def test_one_thing_to_each_recipient_is_unchanged():
    """'a kit to each of the two climbers' (count 2, item_count 1): one delivery each, no units."""
    semantic = SemanticMap(objects=[obj("p1", "person", 10, 10, 11, 11), obj("p2", "person", 20, 10, 21, 11)])
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", target_class="person", count=2, item="first aid kit",
                                       item_count=1)])
    result = ground(spec, semantic)
    assert len(deliveries(result)) == 2 and not result.deliveries
    assert [d.id for d in deliveries(result)] == ["d.p1", "d.p2"]


def test_a_stated_pickup_supplies_the_units():
    spec = MissionSpec(tasks=[
        TaskSpec(id="p", kind="pickup", object_ids=["dock"]),
        TaskSpec(id="d", kind="deliver", object_ids=["office_drop"], pair_with="p", item="crates", item_count=3)])
    result = ground(spec)
    picks = pickups(result)
    assert len(picks) == 3 and {p.target.object_id for p in picks.values()} == {"dock"}  # a stated place holds several
    assert {d.pair for d in deliveries(result)} == set(picks)
    assert any("taken again" in n for n in result.notes)


def test_a_stated_pickup_count_still_selects_that_many_things():
    """'Pick up five boxes ...' names things on the map: three boxes there, two reported missing (as before)."""
    result = ground(RULES.interpret("Pick up five boxes and deliver them to the landing pad."), tiny_map())
    assert len(pickups(result)) == 3 and ("pickup_box", "2 more box (5 asked)") in result.missing


def test_a_huge_count_is_capped_by_what_the_fleet_can_carry():
    """10,000 bags for one UAV: no more units than its battery allows trips, and the cut is said."""
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", object_ids=["levee_1"], item="sandbags",
                                       item_count=10_000)])
    result = ground(spec, levee_map())
    (d,) = result.deliveries
    assert 0 < len(d.leaves) < 50 and len(result.tasks) == 2 * len(d.leaves)
    assert d.cut and "fleet can carry at most" in d.cut
    assert any("of 10000 sandbags expanded" in n for n in result.notes)


def test_the_leaf_budget_caps_the_units():
    """A fleet that could carry every bag still gets no more leaves than the budget allows."""
    fleet = Fleet(uavs=[UAV(id=f"U{k}", position=(1.0 + k, 1.0), capabilities=["payload"], energy_per_m=1e-6)
                        for k in range(5)])
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", object_ids=["levee_1"], item="sandbags",
                                       item_count=10_000),
                              TaskSpec(id="look", kind="inspect", target_class="levee")])
    result = ground_mission(spec, levee_map(), fleet=fleet, shape=SHAPE, meters_per_pixel=MPP, max_leaves=42)
    assert len(result.tasks) <= 42
    assert len(result.deliveries[0].leaves) == (42 - 2) // 2
    assert "leaf budget" in result.deliveries[0].cut
    unbounded = ground_mission(spec, levee_map(), fleet=fleet, shape=SHAPE, meters_per_pixel=MPP)
    assert len(unbounded.deliveries[0].leaves) == MAX_UNITS


def test_with_no_capable_uav_nothing_is_expanded():
    fleet = Fleet(uavs=[UAV(id="Cam", position=(1.0, 1.0), capabilities=["camera"])])
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", object_ids=["levee_1"], item="sandbags", item_count=5)])
    result = ground_mission(spec, levee_map(), fleet=fleet, shape=SHAPE, meters_per_pixel=MPP)
    assert [t.id for t in result.tasks] == ["d.levee_1"]  # deferred by the planner with its reason


def test_the_delivery_lines_count_what_the_plan_flies():
    spec = MissionSpec(tasks=[TaskSpec(id="d", kind="deliver", object_ids=["levee_1"], item="five sandbags",
                                       item_count=5)])
    result = ground(spec, levee_map())
    leaves = result.deliveries[0].leaves
    plan = Plan(deferred=[Deferred(task=leaves[3], reason=DeferReason.payload_capacity),
                          Deferred(task=leaves[4], reason=DeferReason.insufficient_energy)])
    (line,) = delivery_lines(result.deliveries, plan, done=leaves[:3])
    assert (line["asked"], line["planned"], line["unplanned"]) == (5, 3, leaves[3:])
    assert line["line"].startswith("d: 3 of 5 sandbags to levee_1; 2 deferred")
    assert "payload_capacity: 1" in line["line"] and "insufficient_energy: 1" in line["line"]


def test_an_unknown_weight_unit_is_what_tiny_map_grounding_kept():
    """The two-box case of session 7 still takes two distinct boxes (now as units u1, u2)."""
    result = ground(RULES.interpret("Bring two boxes to the landing pad."), tiny_map())
    assert sorted(t.id for t in deliveries(result)) == ["deliver_landing_pad.office_drop.u1",
                                                        "deliver_landing_pad.office_drop.u2"]
    assert len({p.target.object_id for p in pickups(result).values()}) == 2
