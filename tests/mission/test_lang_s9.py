"""Session 9 (issue 12): numbered nouns, one singular, optional phrases from the table, the session-9 qualifier ruling. Sentences of my own."""

import pytest

from app.mission.rules import RulesInterpreter


def _strict(text: str) -> list[tuple[str, str | None, list[str], int | None]]:
    reading = RulesInterpreter().read(text)
    assert not any(w.startswith("read tolerantly") for w in reading.warnings), reading.warnings
    return [(t.kind.value, t.target_class, sorted(t.qualifiers), t.count) for t in reading.spec.tasks]


@pytest.mark.parametrize(("text", "task"), [
    # session 9 ruling ("turbine 7" is turbine; only a range or an ordinal selects): the number adds no index
    ("Inspect compartment 3.", ("inspect", "compartment", [], None)),
    ("Photograph generator 12 and come back.", ("photograph", "generator", [], None)),
    ("Check pylon P14.", ("inspect", "pylon", [], None)),
    ("Inspect hatches 3 to 5.", ("inspect", "hatch", ["index:3-5"], None)),
])
def test_an_unlisted_noun_with_its_number_is_that_class_selected_by_the_number(text, task) -> None:
    assert _strict(text) == [task]


def test_one_numbered_anchor_is_a_place() -> None:
    assert _strict("Photograph the cracked insulators on pole 41.") == [
        ("photograph", "insulator", ["cracked", "on:pole"], None)]


@pytest.mark.parametrize(("text", "qualifiers"), [  # CONVENTIONS.md session 9: "in aisle 11" in:aisle, "aisles 4-9" adds the range
    ("Clean the dirty panels in rows 4 to 9.", ["dirty", "in:row", "index:4-9"]),
    ("Clean the panels in row 3.", ["in:row"]),
])
def test_a_numbered_row_is_a_place_and_a_range_of_rows_selects(text, qualifiers) -> None:
    assert _strict(text) == [("clean", "solar_panel", qualifiers, None)]


def test_a_range_of_anchors_selects_and_names_the_place() -> None:
    assert _strict("Inspect the jet bridges at gates 4 to 7.") == [("inspect", "jet_bridge", ["at:gate", "index:4-7"], None)]


@pytest.mark.parametrize(("word", "one"), [("posts", "post"), ("boxes", "box"), ("buses", "bus"), ("calves", "calf"),
                                           ("moorings", "mooring"), ("gas", "gas"), ("shelves", "shelves")])
def test_one_singular_for_the_readers_and_the_class_names(word: str, one: str) -> None:
    from app.mission import naming, phrases

    assert phrases.singular is naming.singular
    assert naming.singular(word) == one


@pytest.mark.parametrize("text", ["Inspect the mast. If you get a chance, a quick look at the guy wires.",
                                  "Inspect the mast. Where feasible, a quick look at the guy wires.",
                                  "Inspect the mast. If you can, a quick look at the guy wires."])
def test_any_optional_phrase_of_the_table_may_open_an_elliptical_task(text: str) -> None:
    tasks = RulesInterpreter().interpret(text).tasks
    assert [(t.kind.value, t.target_class, t.required) for t in tasks] == [
        ("inspect", "mast", True), ("inspect", "guy_wire", False)]


def _qualifiers(text: str) -> list[list[str]]:
    return [sorted(t.qualifiers) for t in RulesInterpreter().interpret(text).tasks]


@pytest.mark.parametrize(("text", "qualifier"), [
    ("Photograph the kayaks along the jetty.", "on:jetty"),
    ("Inspect the cracked pillars under the overpass.", "near:overpass"),
    ("Clean the dusty light fittings above the staircase.", "near:staircase"),
    ("Photograph the vans behind the depot.", "near:depot"),
    ("Photograph the vans at the depot.", "at:depot"),
    ("Photograph the vans inside the depot.", "in:depot"),
])
def test_a_place_is_qualified_by_its_preposition_as_the_session_9_ruling_says(text: str, qualifier: str) -> None:
    assert qualifier in _qualifiers(text)[0]


def test_the_bench_reads_at_as_the_banks_in() -> None:
    from benchmarks.bench_language import normalise_qualifier

    assert normalise_qualifier("at:barn") == normalise_qualifier("in:barn")


@pytest.mark.parametrize("word", ["in:lab", "in:vet_lab", "in:pump_house", "in:care_home", "in:hut", "in:school"])
def test_the_bench_compares_a_building_by_its_use_as_building_either_spelling(word: str) -> None:
    # CONVENTIONS.md, session 11: an anchor is named like a class; writers spell it either way
    from benchmarks.bench_language import normalise_qualifier

    assert normalise_qualifier(word) == "in:building"
    assert normalise_qualifier("in:plant_room") == "in:plant_room"  # a room inside keeps its name
    assert normalise_qualifier("on:station_road") == "on:road"


def test_a_named_place_is_anchored_by_the_common_noun_its_name_ends_in() -> None:
    # "waiting" is a state of the ruling (a filter, before or after the noun)
    assert _qualifiers("Mark the people waiting on roofs along Elm St.") == [["on:roof", "on:street", "waiting"]]
    assert _qualifiers("Inspect the bolts on the Ferris wheel.") == [["on:ferris_wheel"]]


def _classes(text: str) -> list[str | None]:
    return [t.target_class for t in RulesInterpreter().interpret(text).tasks]


@pytest.mark.parametrize("noun", ["hut", "barn", "lodge", "lab", "depot", "bungalow", "gatehouse", "cowshed"])
def test_a_building_named_by_its_type_is_a_building(noun: str) -> None:
    assert _classes(f"Photograph the {noun}.") == ["building"]


@pytest.mark.parametrize(("text", "cls"), [("Photograph the shed.", "shed"), ("Inspect the church tower.", "church_tower"),
                                           ("Inspect the plant room.", "plant_room"),
                                           ("Photograph the vulture aviary.", "vulture_aviary")])
def test_a_listed_class_a_structure_a_room_or_a_compound_keeps_its_name(text: str, cls: str) -> None:
    assert _classes(text) == [cls]


def test_next_to_is_a_place_not_the_next_task() -> None:
    tasks = RulesInterpreter().interpret("Inspect the two feed bins next to the barn.").tasks
    assert [(t.kind.value, t.target_class, t.qualifiers) for t in tasks] == [("inspect", "feed_bin", ["near:barn"])]


@pytest.mark.parametrize(("text", "cls"), [
    ("Photograph the radio.", "box"), ("Find the keys.", "box"), ("Scan the runway for FOD.", "debris"),
    ("Survey the pine stands.", "vegetation"), ("Scan the spruce block.", "vegetation"),
    ("Photograph the tomato rows.", "crop_field"), ("Scan the golf greens.", "grass"), ("Inspect the fairways.", "grass"),
    ("Photograph the pitch of the roof.", "pitch"),
])
def test_the_session_9_class_rulings(text: str, cls: str) -> None:
    assert _classes(text) == [cls]
