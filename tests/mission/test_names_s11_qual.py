"""Session 11 (s11-qual): class names and anchors as a new writer states them. My own sentences, none from a bank."""

from __future__ import annotations

import pytest

from app.config import Settings
from app.mission import build_interpreter, nouns
from app.mission.naming import normalise_label, used_building
from app.mission.tidy import tidy_class


def _tasks(text: str) -> dict[str, tuple[str | None, list[str]]]:
    spec = build_interpreter(Settings()).interpret(text)
    return {t.kind.value: (t.target_class, sorted(t.qualifiers)) for t in spec.tasks}


def test_a_named_individual_is_no_sense_of_the_common_noun():
    assert nouns.senses("ford")[:1] == (nouns.OBJECT,)  # not "Ford" the carmaker
    assert _tasks("Drop a warning light to the ford.")["deliver"][0] == "ford"
    assert _tasks("Drop a thermos to the night warden.")["deliver"][0] == "person"  # a person's noun stays one


@pytest.mark.parametrize("words, building", [
    (["vet", "lab"], True), (["ranger", "hut"], True), (["beach", "huts"], True), (["elephant", "house"], True),
    (["crane", "cabin"], False), (["pumping", "station"], False), (["doll", "house"], False),
])
def test_a_building_named_by_its_use_in_a_compound(words, building):
    assert used_building(words) is building


def test_a_delivery_to_a_building_by_its_use():
    assert _tasks("Take the spare battery to the survey hut.")["deliver"][0] == "building"
    assert _tasks("Fetch the swab kit from the store and fly it to the vet lab.")["deliver"][0] == "building"
    assert normalise_label("ferry office") == "building"


@pytest.mark.parametrize("raw, clean", [
    ("cliff_face", "cliff_face"), ("bund_perimeter", "bund_perimeter"), ("tip_erosion", "tip_erosion"),
    ("car_park_perimeter", "parking_lot"),  # after a listed class the part word comes off (session 7's region rule)
    ("camera_housing", "camera_housing"), ("cooling_fins", "cooling_fin"),
])
def test_a_part_or_aspect_word_stays_in_the_compound_unless_after_a_listed_class(raw, clean):
    assert tidy_class(raw) == clean


def test_a_name_inside_a_sentence_and_a_wordnet_noun_are_no_typos():
    from app.mission.tokens import _correct, tokenize

    assert _correct("groyne", frozenset()) == "groyne"  # WordNet's noun, not a misspelt "gone"
    assert _correct("camra", frozenset()) == "camera"  # a typo is still mended
    words = [t.word for t in tokenize("Fly along the Ridgeway path. Camra on.")]
    assert "ridgeway" in words and "camera" in words  # a capital inside a sentence says a name; at its start not


@pytest.mark.parametrize("text, kind, qualifier", [
    ("Photograph the sheep at the bottom of the gully.", "photograph", "at:gully"),
    ("Drop the flask to the walkers at the far end of the causeway.", "deliver", "at:causeway"),
    ("Inspect the mast on Windy Knoll.", "inspect", "on:knoll"),  # a named place: the common noun it ends in
    ("Inspect the signal at Hexley West junction.", "inspect", "at:junction"),
    ("Inspect the lamp at the base of the mast.", "inspect", "at:base"),  # "X of Y names X": a base stays
])
def test_the_place_a_part_or_a_name_belongs_to_is_the_anchor(text, kind, qualifier):
    assert qualifier in _tasks(text)[kind][1]


def test_a_bare_name_is_no_anchor_and_a_proper_name_no_compound():
    assert _tasks("Photograph the footbridge at Wexcombe, 20 m off.")["photograph"][1] == []
    assert nouns.named("beacon hill") and not nouns.lexicalised(["beacon", "hill"])
    assert nouns.lexicalised(["water", "main"])


def test_around_a_thing_is_near_it():
    assert _tasks("Sweep round the generators for hot spots with the IR camera.")["scan"][1] == ["near:generator"]
    assert _tasks("Scan the lake around the boathouse for swimmers.")["scan"][1] == ["in:lake", "near:boathouse"]
    assert _tasks("Patrol the fence all year round.")["patrol"][1] == []


def test_a_number_after_a_noun_names_the_thing_and_selects_nothing():
    assert _tasks("Inspect pump 3 with the zoom lens.")["inspect"][1] == []
    assert "index:3" in _tasks("Photograph the third row of vines.")["photograph"][1]  # an ordinal selects
    assert "index:3-6" in _tasks("Inspect towers 3 to 6.")["inspect"][1]  # and so does a range


@pytest.mark.parametrize("text, kind, state", [
    ("Drop a float to the struggling paddler by the weir.", "deliver", "struggling"),
    ("Find the drifting dinghy in the estuary.", "scan", "drifting"),
    ("Photograph any rusty bollards on the quay.", "photograph", "rusty"),
    ("Inspect the sunken kerbs on the ramp.", "inspect", "sunken"),
    ("Deliver the flask to the barge waiting next to the lock.", "deliver", "waiting"),  # after the noun
])
def test_a_state_written_with_the_noun_is_a_qualifier(text, kind, state):
    assert state in _tasks(text)[kind][1]


@pytest.mark.parametrize("text, kind, word", [
    ("Pick up the tagging kit from the barn.", "pickup", "tagging"),  # what the kit is for
    ("Photograph the wooden poles on the lane.", "photograph", "wooden"),  # a material
    ("Inspect the feed tanks by the shed.", "inspect", "feed"),  # a noun modifier
    ("Photograph the big crane.", "photograph", "big"),  # a size
])
def test_what_says_no_state_is_no_qualifier(text, kind, word):
    assert word not in _tasks(text)[kind][1]


def test_a_search_for_it_seeks_what_the_sentence_before_introduced():
    tasks = _tasks("A kite has come down near the chapel. Search the lawn by the chapel for it, and if you find it, "
                   "hover over it.")
    assert tasks["scan"][0] == "kite" and tasks["visit"][0] == "kite"
    assert _tasks("A badger got into the boiler room. Search the boiler room for it.")["scan"][0] == "animal"


@pytest.mark.parametrize("text, cls", [
    ("Take the spare nozzle to the sprayer parked by the barn.", "sprayer"),  # a state only a thing has
    ("Fetch the swabs from the store and take them to ward 4.", "ward"),  # a number after it
    ("Deliver the filter to the dust monitor on the fence.", "dust_monitor"),  # stuff before it
    ("Deliver the battery to the lift operator.", "person"),  # a person's noun stays one
])
def test_a_delivery_to_a_noun_whose_first_sense_is_a_person_when_the_words_say_a_thing(text, cls):
    assert _tasks(text)["deliver"][0] == cls


def test_an_agent_noun_after_stuff_is_still_someone():
    assert _tasks("Deliver the spare gloves to the steel fixer on level 2.")["deliver"][0] == "person"
