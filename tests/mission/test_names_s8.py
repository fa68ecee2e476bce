"""Session 8 class naming, coordination and qualifiers, each on sentences of my own (not bank sentences)."""

from __future__ import annotations

import pytest

from app.mission.naming import adverbial, normalise_label, own_compound, resembling_head
from app.mission.rules import RulesInterpreter
from app.mission.tidy import tidy_class

RULES = RulesInterpreter()


def keys(text: str) -> set[str]:
    return {f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks}


@pytest.mark.parametrize("text, want", [
    ("Photograph the meter panel in the plant room.", {"photograph:meter_panel"}),
    ("Inspect the gate posts along the drive.", {"inspect:gate_post"}),
    ("Check the ferry dock for damage.", {"inspect:ferry_dock"}),
    ("Photograph the steel columns in the barn.", {"photograph:column"}),  # session-9 ruling: a material is no part of it
])
def test_a_noun_before_a_head_that_only_resembles_a_listed_class_keeps_the_compound(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("Clean the grimy panels on the barn.", {"clean:solar_panel"}),  # a quality, not a kind
    ("Inspect the PV modules.", {"inspect:solar_panel"}),  # the ontology lists the compound
    ("Photograph the service lane.", {"photograph:road"}),  # a lane is a kind of road
    ("Inspect the rooftop.", {"inspect:roof"}),  # the listed class's own word
    ("Photograph the school bus.", {"photograph:vehicle"}),  # a family's member
])
def test_the_listed_class_stays_where_the_head_is_it_or_its_kind(text, want):
    assert keys(text) == want


def test_resembling_head_asks_the_word_classes_not_a_phrase_list():
    assert resembling_head("meter", "panel") and own_compound(["gate", "posts"])
    assert not resembling_head("grimy", "panel") and not resembling_head("north", "panel")
    assert not resembling_head("support", "column")  # "support column" is the ontology's own compound
    assert normalise_label("library shelves") == "library_shelf"


@pytest.mark.parametrize("text, want", [
    ("Photograph the water tower straight away.", {"photograph:water_tower"}),
    ("Inspect the chimney right now.", {"inspect:chimney"}),
])
def test_an_adverbial_is_no_part_of_the_class(text, want):
    assert keys(text) == want


def test_adverbial_words_are_told_from_nouns_that_name_things():
    assert adverbial("straight") and adverbial("right")
    assert not adverbial("home") and not adverbial("well") and not adverbial("tower")
    assert tidy_class("silo_straight") == "silo"
    assert tidy_class("warning_light") == "warning_light"


def quals(text: str) -> dict[str, list[str]]:
    return {f"{t.kind.value}:{t.target_class}": sorted(t.qualifiers) for t in RULES.interpret(text).tasks}


@pytest.mark.parametrize("text, want", [
    ("Sweep the slipway for diesel sheen.", {"scan:diesel_sheen": ["in:slipway"]}),
    ("Scan the quay wall for cracks.", {"scan:crack": ["in:quay_wall"]}),
    ("Search the scrubland for unexploded shells.", {"scan:unexploded_shell": ["in:scrubland"]}),
    ("Survey the hop garden for blight with the multispectral camera.", {"scan:blight": ["in:hop_garden"]}),
])
def test_scan_x_for_y_names_y_with_x_as_its_place(text, want):
    """CONVENTIONS.md, session 7 ruling: the class is what is searched for, whatever it is; the place is in:X."""
    assert quals(text) == want


@pytest.mark.parametrize("text, want", [
    ("Survey the tip with the lidar for volume.", {"scan:tip"}),  # a quantity: what the survey is for
    ("Map the quarry for the client.", {"scan:quarry"}),  # whom it is for
    ("Inspect the quay wall for cracks.", {"inspect:wall"}),  # the ruling is about scans
])
def test_a_purpose_or_an_inspection_keeps_the_place(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, zone", [
    ("Inspect the mast and keep out of the demolition zone.", "demolition_zone"),
    ("Photograph the pier and avoid the fireworks launch site.", "fireworks_launch_site"),
    ("Inspect the mast and stay out of the smoke area.", "smoke"),
    ("Photograph the pier and avoid the vehicle zone.", "vehicle"),
])
def test_a_region_word_is_dropped_after_a_listed_class_only(text, zone):
    """CONVENTIONS.md, session 7 ruling: "the fire area" is fire, "the blasting zone" blasting_zone."""
    assert RULES.interpret(text).avoid == [zone]


def test_region_compound_keeps_what_is_no_listed_class():
    from app.mission.naming import region_compound

    assert region_compound(["car", "park", "area"]) == ["car", "park"]
    assert region_compound(["quarry", "blast", "zone"]) == ["quarry", "blast", "zone"]
    assert region_compound(["north", "sector"]) == ["sector"]
    assert tidy_class("building_site") == "building_site" and tidy_class("tree_area") == "tree"


@pytest.mark.parametrize("text, want", [
    ("Photograph the leading edges of the rotor blades.", {"photograph:leading_edge"}),  # WordNet lists it
    ("Inspect the edges of the flat roof.", {"inspect:roof"}),  # an edge is where on the roof
    ("Check the mooring lines of the ferry.", {"inspect:mooring_line"}),
])
def test_a_measure_word_in_a_listed_compound_names_a_thing_of_its_own(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("Inspect the water tower's ladder and photograph the fence.", {"inspect:ladder", "photograph:fence"}),
    ("Photograph the old mill's drive shafts.", {"photograph:drive_shaft"}),
    ("Check the pump house's roof vents, 5 m standoff.", {"inspect:roof_vent"}),
])
def test_a_possessor_of_several_words_is_dropped_whole(text, want):
    """"X Y's Z" names Z (a possessor says whose), also when the possessor or the thing is a compound."""
    assert keys(text) == want


def test_a_time_or_a_person_possessor_is_not_cut_as_a_thing():
    from app.mission.phrases import drop_possessors

    assert drop_possessors("Inspect it after last night's hail storm.") == "Inspect it after last night's hail storm."
    assert drop_possessors("Take it to the crane operator's cab.") == "Take it to the crane cab."


@pytest.mark.parametrize("text, want", [
    ("Clean the lichen off the sundial.", {"clean:sundial"}),
    ("Please wash the salt off the beacon lenses.", {"clean:beacon_lens"}),
    ("Scrub the droppings off the weather vane.", {"clean:weather_vane"}),
])
def test_what_is_cleaned_is_what_the_dirt_comes_off(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, key, qualifier", [
    ("Clean the skylights on the depot, except the ones that are broken.", "clean:skylight", "not:broken"),
    ("Inspect the wells except the one that's been capped.", "inspect:well", "not:capped"),
])
def test_an_exception_said_by_a_relative_clause_is_a_not_qualifier(text, key, qualifier):
    assert qualifier in quals(text)[key]


def test_a_modal_or_an_adverb_is_no_filter():
    from app.mission.naming import no_filter_word

    assert quals("A photo of the leaning mast would be great.") == {"photograph:mast": ["leaning"]}
    assert no_filter_word("would") and no_filter_word("too")
    assert not any(map(no_filter_word, ("burnt", "lost", "leaning", "reefer", "in:yard")))


def test_a_range_in_words_selects_by_index():
    # CONVENTIONS.md session 9: a range of places names the place and adds the range
    assert quals("Photograph the cracked tiles in bays two to seven.") == {"photograph:tile": ["cracked", "in:bay", "index:2-7"]}


@pytest.mark.parametrize("text, want", [
    ("Douse the two hotspots by the track.", {"suppress:hotspot"}),
    ("Photograph the stacked pallets in the yard.", {"photograph:pallet"}),
    ("Inspect the concrete columns under the car park.", {"inspect:column"}),
    ("Douse the burning hay bales.", {"suppress:fire"}),  # anything else that burns is a fire
])
def test_nouns_writers_name_as_their_own(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("Take photos of the station roof for the council, and the footbridge ramps too.",
     {"photograph:roof", "photograph:footbridge_ramp"}),
    ("Inspect every hydrant on the estate and also the pump house.", {"inspect:hydrant", "inspect:building"}),
])
def test_a_second_object_after_a_comma_and_or_and_also_is_kept(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("Photograph the fuse boxes in the plant room.", {"photograph:fuse_box"}),
    ("Inspect the boxes on the dock.", {"inspect:box"}),
    ("Pick up the sample box from the lab and bring it to the van.", {"pickup:box", "deliver:vehicle"}),
])
def test_a_box_a_task_does_not_carry_keeps_its_compound(text, want):
    """CONVENTIONS.md: a box that is not a carried thing keeps its compound ("junction box")."""
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("The barley by the river looks flattened. Photograph them from above.", {"photograph:crop_field"}),
    ("A scout group is overdue. Search the moor for them.", {"scan:person"}),  # a group of people
    ("Watch the start line, and if anyone capsizes, drop them a float.", {"patrol:start_line", "deliver:person"}),
])
def test_them_names_people_only_when_the_words_name_someone(text, want):
    assert keys(text) == want


def test_a_work_order_control_word_is_no_part_of_a_class():
    from app.mission.naming import control_word

    assert tidy_class("rockslide_optional") == "rockslide" and tidy_class("mast_head_standoff") == "mast_head"
    assert control_word("rtb") and not control_word("home") and not control_word("priority")


def test_a_plural_english_uses_as_a_modifier_stays_and_is_no_filter():
    assert quals("Take the parcel to the arrivals desk.") == {"deliver:arrivals_desk": []}
