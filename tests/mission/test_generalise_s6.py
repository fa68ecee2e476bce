"""Session 6: class names as CONVENTIONS.md settles them (families only, whole compounds, "X of Y" names X)."""

from __future__ import annotations

import pytest

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.tasks import TaskKind
from app.mission.naming import normalise_label
from app.mission.rules import RulesInterpreter
from benchmarks.bench_language import compound_conflict

RULES = RulesInterpreter()


def keys(text: str) -> list[str]:
    return sorted(f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks)


@pytest.mark.parametrize("label, cls", [
    ("hut", "building"), ("huts", "building"), ("post", "post"), ("shelves", "shelf"),
    ("barn", "building"),  # nouns outside the families that only resemble a listed class stay their own class; a hut
    # or a barn is a building (CONVENTIONS.md, session 9 ruling, which replaces "a hut is hut")
    ("the street", "road"), ("oak", "tree"),  # kinds of a listed class are it (session 6)
    ("hiker", "person"), ("lorry", "vehicle"), ("ferry", "boat"), ("crate", "box"), ("orchard", "vegetation"),
    ("quay", "pier"), ("school", "building"),  # the families
    ("gang", "person"), ("queues", "person"), ("crowd", "person"), ("flock", "animal"),  # groups are their members
    ("car park", "parking_lot"), ("solar array", "solar_panel"), ("rubble", "debris"),  # the class's own word
])
def test_synonyms_only_through_the_families(label, cls):
    assert normalise_label(label) == cls


@pytest.mark.parametrize("text, key", [
    ("Inspect the blades of turbine 7.", "inspect:blade"),  # X of Y names X
    ("Photograph the roof of the school.", "photograph:roof"),
    ("Inspect the base of the mast.", "inspect:base"),
    ("Inspect the turbine blades.", "inspect:turbine_blade"),  # the whole compound
    ("Film the fire front from 200 m.", "photograph:fire_front"),
    ("Inspect the classroom windows.", "inspect:classroom_window"),
    ("Inspect turbine 7.", "inspect:turbine"),  # an identifier is dropped
    ("Check the hut by the gate.", "inspect:building"),
])
def test_class_names_follow_the_compound_rule(text, key):
    assert key in keys(text)


def test_a_listed_head_names_the_class_and_drops_its_modifier():
    spec = RULES.interpret("Inspect the parapet wall.")
    assert [(t.target_class, t.qualifiers) for t in spec.tasks] == [("wall", [])]
    assert keys("Photograph the palm trees.") == ["photograph:tree"]
    assert keys("Inspect the storage tanks.") == ["inspect:tank"]


def test_out_of_the_way_of_is_no_part_name():
    spec = RULES.interpret("Inspect the pylons and keep out of the way of the tractor.")
    assert "way" not in spec.avoid


def _spec(cls: str, avoid: list[str] | None = None) -> MissionSpec:
    return MissionSpec(tasks=[TaskSpec(id="t", kind=TaskKind.inspect, target_class=cls, capabilities=["camera"])],
                       avoid=avoid or [])


def test_the_bench_tells_a_compound_reading_from_a_reading_error():
    case = {"tasks": [{"task": "inspect:cabinet", "caps": ["camera"]}], "avoid": [], "home": True}
    assert compound_conflict(_spec("inverter_cabinet"), case)
    assert not compound_conflict(_spec("cabinet_door"), case)  # another thing, not a reading of one compound
    assert not compound_conflict(_spec("pylon"), case)
    case = {"tasks": [{"task": "inspect:vehicle", "caps": ["camera"]}], "avoid": ["helicopter"], "home": True}
    assert compound_conflict(_spec("school_bus", ["police_helicopter"]), case)


def test_a_class_is_singular_and_a_listed_head_names_it():
    assert ("scan", "blower") in [(t.kind.value, t.target_class) for t in RULES.interpret(
        "Thermal scan of blowers B1-B4.").tasks]
    assert keys("Lidar survey of the settlement tanks ST1-ST4.") == ["scan:tank"]


def test_a_pickup_and_its_delivery_share_the_priority():
    spec = RULES.interpret("Fetch the insulin cooler from the pharmacy and bring it to the field hospital, "
                           "top priority please.")
    assert {t.kind.value: t.priority for t in spec.tasks} == {"pickup": 9, "deliver": 9}


def test_a_range_of_identifiers_selects_by_number():
    spec = RULES.interpret("Thermal scan of blowers B1-B4.")
    assert [(t.target_class, t.qualifiers) for t in spec.tasks] == [("blower", ["index:1-4"])]
    spec = RULES.interpret("Lidar scan racks A01-A30.")
    assert [(t.target_class, t.qualifiers) for t in spec.tasks] == [("rack", ["index:1-30"])]


@pytest.mark.parametrize("text, cls, qualifier", [
    ("Fetch the red tote from bay 12.", "box", "red"),
    ("Photograph any loose sheets.", "sheet", "loose"),
    ("Clean the dusty light fittings.", "light_fitting", "dusty"),  # the bare word, not renamed
    ("Photograph any leaking flanges.", "flange", "leaking"),
])
def test_a_filtering_adjective_is_a_qualifier(text, cls, qualifier):
    assert any(t.target_class == cls and qualifier in t.qualifiers for t in RULES.interpret(text).tasks)


@pytest.mark.parametrize("text, avoid", [
    # "it" gives the reason; session-7 ruling: a region word after no listed class stays (s8-names)
    ("Photograph the slab. Stay out of the flare stack area, it's lit.", ["flare_stack_area"]),
    ("Film the holes. Avoid the practice range, people will be hitting.", ["practice_range"]),
    ("Film the boats. Don't fly back afterwards, land on the pontoon.", []),  # "back" is no zone
    ("Inspect the mast. Dont go near the drop tower.", ["drop_tower"]),  # a negation typed without its apostrophe
    ("Inspect the blades. Do not fly under the rotors.", ["rotor"]),
    ("Scan the racks and mind the forklifts near the docks.", ["vehicle"]),
])
def test_avoid_zones_as_writers_state_them(text, avoid):
    assert RULES.interpret(text).avoid == avoid


def test_a_particle_after_its_object_joins_its_verb():
    spec = RULES.interpret("Fill up from the settlement pond and put the fire out.")
    assert sorted(f"{t.kind.value}:{t.target_class}" for t in spec.tasks) == ["collect_water:water", "suppress:fire"]
    assert keys("Pick the boxes up from the depot and drop them at the school.") == ["deliver:building", "pickup:box"]


def test_a_relative_clause_without_that_leaves_the_object():
    spec = RULES.interpret("Put out the fire, then photograph the hedge it was in.")
    assert keys("Put out the fire, then photograph the hedge it was in.") == ["photograph:vegetation", "suppress:fire"]
    assert [t.after for t in spec.tasks if t.kind.value == "photograph"] == [["suppress_fire"]]


def test_work_order_notation_is_read():
    reading = RULES.read("Wildfire op WF-22: (1) collect_water at Lake Tahn intake, (2) suppress fire in sector D via "
                         "bucket, same airframe as (1). Avoid smoke. RTB after drop.")
    assert sorted(f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks) == [
        "collect_water:water", "suppress:fire"]
    assert any("WF-22" in w for w in reading.warnings)  # the reference is reported as ignored, not silently dropped
    spec = RULES.interpret("BRG-INSP 2025-118: structure ID 4471; tasks: (a) inspect girders G1-G6 (zoom, 5 m "
                           "standoff), (b) photograph bearings at abutment A1; (a) before (b); avoid traffic lanes; RTB.")
    tasks = {t.kind.value: t for t in spec.tasks}
    assert tasks["photograph"].after == [tasks["inspect"].id]  # the order stated over labels, by their kinds
    spec = RULES.interpret("USAR-12 | Task A: scan the rubble (lidar) | Task B: deliver radios to the team | "
                           "B after A | avoid: smoke, fire | home: no")
    tasks = {t.kind.value: t for t in spec.tasks}
    assert tasks["deliver"].after == [tasks["scan"].id] and tasks["scan"].capabilities == ["scanner"]
    assert sorted(spec.avoid) == ["fire", "smoke"] and spec.return_home is False


def test_then_before_a_nominal_task_orders_it():
    spec = RULES.interpret("Lidar scan of both abutments, then thermal inspection of the penstock, then photograph "
                           "the tailrace.")
    after = {t.kind.value: t.after for t in spec.tasks}
    assert after == {"scan": [], "inspect": ["scan_abutment"], "photograph": ["inspect_penstock"]}


def test_what_a_suppression_puts_out_is_a_fire():
    assert keys("Put out whatever is burning there with the bucket.") == ["suppress:fire"]
    assert "suppress:fire" in keys("Refill at the fire pond and put out the blaze.")
    # "hot spot" is the one word "hotspot" (CONVENTIONS.md's scan:hotspot), which s8-names keeps as its own class
    # for a suppression too (writers 6 and 8: suppress:hotspot); writer 4's "put out the hot spot" (suppress:fire)
    # predates both rulings
    assert "suppress:hotspot" in keys("Refill at the fire pond and put out the hot spot.")


def test_if_you_get_a_chance_is_optional():
    spec = RULES.interpret("Film the whole site, and if you get a chance photograph the new signage.")
    assert {t.target_class: t.required for t in spec.tasks}.get("signage") is False


@pytest.mark.parametrize("text", ["First of all, check the silo.", "First of all check the silo."])
def test_first_of_all_is_a_priority_before_the_verb(text):
    reading = RULES.read(text)
    assert [(t.kind.value, t.target_class, t.priority) for t in reading.spec.tasks] == [("inspect", "silo", 5)]
    assert not reading.warnings


def test_deliveries_as_writers_phrase_them():
    assert keys("Pick up the kit and drop it in the bin.") == ["deliver:bin", "pickup:box"]
    assert "deliver:dispatch" in keys("Grab the parcel and bring it to dispatch.")  # a destination, not a verb
    assert keys("Would you mind reading the meters on the pump house?") == ["inspect:meter"]
    assert "photograph:person" in keys("Patrol the shoreline and record any people in the water.")


def test_a_group_of_people_named_by_a_compound_is_person():
    assert keys("Deliver the tester to the maintenance gang at the junction.") == ["deliver:person"]


@pytest.mark.parametrize("text, key", [
    ("Inspect the underside of the roof over bay 6.", "inspect:roof"),  # where on the thing, not a thing
    ("Inspect the collapsed stretch of path.", "inspect:path"),  # a measure word names what it measures
    ("Patrol the perimeter fence segments 1-12.", "patrol:fence"),
])
def test_regions_and_measures_name_their_thing(text, key):
    assert keys(text) == [key]


def test_a_return_sentence_is_read_with_the_tasks():
    spec = RULES.interpret("GOLF-TURF 06: NDVI scan (multispectral) fairways F1-F18; RTB.")
    assert [(t.kind.value, t.target_class, t.capabilities) for t in spec.tasks] == [("scan", "grass", ["scanner"])]  # fairways are grass (session 9)
    assert spec.return_home is True


def test_an_instrument_as_the_verb_is_a_scan_with_it():
    spec = RULES.interpret("IR the substation transformers.")
    assert [(t.kind.value, t.capabilities) for t in spec.tasks] == [("scan", ["thermal_camera"])]
    spec = RULES.interpret("Thermal the roof and photograph the gate.")
    assert {t.kind.value: t.capabilities for t in spec.tasks} == {"scan": ["thermal_camera"], "photograph": ["camera"]}


def test_number_words_that_list_which_ones_select_by_number():
    spec = RULES.interpret("Take pictures of gondolas three to seven.")
    assert [(t.target_class, t.qualifiers) for t in spec.tasks] == [("gondola", ["index:3-7"])]


@pytest.mark.parametrize("text, key, caps", [
    ("Vine rows 1-15, photos.", "photograph:vegetation", ["camera"]),  # the object first, the task next
    ("Aeration basins, thermal pass.", "scan:aeration_basin", ["thermal_camera"]),
])
def test_verbless_items_in_either_order(text, key, caps):
    spec = RULES.interpret(text)
    assert [(f"{t.kind.value}:{t.target_class}", t.capabilities) for t in spec.tasks] == [(key, caps)]


@pytest.mark.parametrize("text", [
    "Inspect the heating pipes with the infrared camera. Photograph the boiler house roof afterwards, if possible.",
    "Inspect the roof. Photograph the gate afterwards.",
])
def test_an_order_word_after_a_new_sentence_s_task_follows_the_sentence_before(text):
    spec = RULES.interpret(text)
    first, second = spec.tasks
    assert first.after == [] and second.after == [first.id]


def test_a_search_of_a_surface_is_in_it():
    # CONVENTIONS.md session 9: "scan / search / sweep X for Y" is scan:Y with in:X, a surface too (this test asserted
    # on:X before the ruling)
    spec = RULES.interpret("Check the arts block roof for people with the infrared camera.")
    assert [[q.split("_")[0] for q in t.qualifiers] for t in spec.tasks] == [["in:arts"]]  # the anchor as written
    assert keys("Sweep the pier for anyone left behind.") == ["scan:person"]
    assert RULES.interpret("Sweep the pier for anyone left behind.").tasks[0].qualifiers == ["in:pier"]


def test_a_time_clause_at_the_end_orders_its_clause():
    spec = RULES.interpret("Search the water for the swimmer. Drop a lifebuoy to him once you find him.")
    scan, drop = spec.tasks
    assert (scan.kind.value, drop.kind.value) == ("scan", "deliver") and drop.after == [scan.id]


@pytest.mark.parametrize("text, key", [
    ("Inspect the jet bridge at gate 7.", "inspect:jet_bridge"),  # a noun of its own WordNet lists
    ("Patrol the pipe racks.", "patrol:pipe_rack"),
    ("Map the water table.", "scan:water_table"),
    ("Scan the storage racks.", "scan:rack"),  # a listed head names the class
])
def test_an_ambiguous_listed_head_keeps_a_listed_compound(text, key):
    assert keys(text) == [key]
