"""Session 7 reading rules, each on sentences of my own (not bank sentences)."""

from __future__ import annotations

import pytest

from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def keys(text: str) -> set[str]:
    return {f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks}


@pytest.mark.parametrize("text, want", [
    ("A goat is trapped on the cliff path. Visit her and stay there.", {"visit:animal"}),
    ("Two of the goats broke out last night. Sweep the common for them.", {"scan:animal"}),
    ("The old bull got loose. Search the orchard for him.", {"scan:animal"}),
])
def test_a_personal_pronoun_names_the_animal_last_mentioned(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("A climber is stuck below the Eagle crag. Search the gully for him.", {"scan:person"}),
    ("Bird droppings cover the roof panels. Clean them.", {"clean:solar_panel"}),
    ("A walker fell near the sheep pen. Visit her.", {"visit:person"}),
])
def test_an_animal_word_that_only_modifies_another_noun_is_no_referent(text, want):
    assert keys(text) == want


def quals(text: str) -> dict[str, list[str]]:
    return {f"{t.kind.value}:{t.target_class}": t.qualifiers for t in RULES.interpret(text).tasks}


@pytest.mark.parametrize("text, key, index", [
    ("Photograph the doors of garages 3 to 6.", "photograph:door", "index:3-6"),
    ("Clean the skylights in bays 2-5.", "clean:skylight", "index:2-5"),
    ("Check the pumps at wells W1 to W4 for leaks.", "inspect:pump", "index:1-4"),
    ("The cooling towers need a look. Inspect towers 2 to 3 with the thermal camera.", "inspect:tower", "index:2-3"),
])
def test_a_numbered_range_of_the_things_or_their_places_selects_by_index(text, key, index):
    assert index in quals(text)[key]


@pytest.mark.parametrize("text", [
    "Patrol the fence from 2 to 4 pm.",
    "Inspect the pylon from 10 to 20 m away.",
    "Survey the canal between km 3 and 5.",
])
def test_a_time_or_a_measure_is_no_selection(text):
    assert not any(q.startswith("index:") for qs in quals(text).values() for q in qs)


@pytest.mark.parametrize("text, want", [
    ("Comb the car park for the stolen van.", {"scan:vehicle"}),
    ("Search the beach for the lost rucksack.", {"scan:rucksack"}),
    ("Survey the car park for potholes.", {"scan:pothole"}),  # a condition too (session 7 ruling, s8-names)
    ("Our survey drone crashed in the reeds. Search the reeds for it and photograph it.",
     {"scan:uav", "photograph:uav"}),
])
def test_a_search_for_a_thing_scans_for_the_thing(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("Scan the quarry floor with lidar for the volume survey.", {"scan:floor"}),  # a purpose (a listed head names the class)
    ("Scan the track for fallen branches, then inspect every fallen branch.", {"scan:track", "inspect:branch"}),
])
def test_a_purpose_or_a_thing_with_its_own_task_keeps_the_place(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("The silo is unstable. Photograph it.", {"photograph:silo"}),
    ("The water tower looks rusty. Inspect it closely.", {"inspect:water_tower"}),
])
def test_a_thing_a_statement_names_is_what_a_later_pronoun_means(text, want):
    assert keys(text) == want


def test_looks_with_an_adjective_is_no_task():
    """'the mast looks bent' is a statement, 'look at the mast' a task."""
    assert keys("The mast looks bent near the top, so please photograph the mast.") == {"photograph:mast"}
    assert keys("Look at the mast.") == {"inspect:mast"}


@pytest.mark.parametrize("text", ["Morning, could you photograph the mast?", "Good afternoon all! Photograph the mast.",
                                  "G'day. Photograph the mast please."])
def test_an_opening_greeting_is_no_part_of_the_task(text):
    assert keys(text) == {"photograph:mast"}


def test_a_time_word_elsewhere_stays():
    (task,) = RULES.interpret("Photograph the mast in the morning light.").tasks
    assert task.target_class == "mast"


def test_the_strict_grammar_reads_the_merged_avoid_phrases():
    """'keep well clear of' was only the tolerant reader's; with one table the strict grammar reads it too."""
    spec = RULES.interpret("Photograph the mast. Keep well clear of the crane.")
    assert spec.avoid == ["crane"] and keys("Photograph the mast. Keep well clear of the crane.") == {"photograph:mast"}


def test_one_table_each_for_verbs_avoid_and_optional_phrases():
    from app.mission import lexicon
    from app.mission import reader_vocab as V
    assert set(V.TASK_VERBS) == set(lexicon.VERBS) - lexicon.STRICT_ONLY_VERBS
    assert all(V.TASK_VERBS[p] == lexicon.VERBS[p] for p in V.TASK_VERBS)
    assert set(V.AVOID_PHRASES) == set(lexicon.AVOID_PHRASES) - lexicon.STRICT_ONLY_AVOID
    assert {" ".join(p) for p in lexicon.AVOID_VERBS} == set(lexicon.AVOID_PHRASES)
    assert set(V.OPTIONAL_PHRASES) == {p for p, required in lexicon.OPTIONAL_PHRASES.items() if not required}
    assert {" ".join(p) for p in lexicon.OPTIONAL} == set(lexicon.OPTIONAL_PHRASES)


@pytest.mark.parametrize("text, caps", [
    ("Inspect the flue of the old boiler house with the thermal camera and photograph the roof.", ["thermal_camera"]),
    ("Survey the wheat for rust with the multispectral camera tomorrow.", ["scanner"]),
])
def test_an_instrument_a_reader_passed_over_is_still_needed(text, caps):
    assert RULES.interpret(text).tasks[0].capabilities == caps


@pytest.mark.parametrize("text", ["Lifebuoy to the swimmer by the pier, now!", "Photograph the mast. Now.",
                                  "Inspect the roof as soon as you can."])
def test_now_at_a_sentence_end_and_as_soon_as_you_can_are_urgent(text):
    assert {t.priority for t in RULES.interpret(text).tasks} == {8}


def test_now_elsewhere_is_no_priority():
    assert {t.priority for t in RULES.interpret("Now photograph the mast.").tasks} == {0}


@pytest.mark.parametrize("text, metres", [
    ("Inspect the mast from a good 30 metres out.", 30), ("Photograph the nest from no closer than 40 m.", 40),
    ("Inspect the gauge from about a metre and a half away.", 1.5), ("Photograph the valve from 2 and a half metres.", 2.5),
    ("Inspect the sensor from half a metre.", 0.5),
])
def test_distances_said_otherwise_are_standoffs(text, metres):
    (task,) = RULES.interpret(text).tasks
    assert task.standoff_m == metres


@pytest.mark.parametrize("text, cls, qualifiers", [
    ("Photograph the leaning gravestones by the gate.", "gravestone", ["leaning", "near:gate"]),
    ("Map the dry patches in the lawn.", "patch", ["dry", "in:grass"]),  # session-9 ruling: a lawn is grass, anchors too
    ("Photograph the worst gullies.", "gully", []),
    ("Inspect the log boom.", "log_boom", []),  # a noun the word tables file as a verb keeps its place
    ("Inspect the mooring bollards.", "mooring_bollard", []),
])
def test_a_describing_first_word_is_no_part_of_the_class(text, cls, qualifiers):
    (task,) = RULES.interpret(text).tasks
    assert (task.target_class, sorted(task.qualifiers)) == (cls, sorted(qualifiers))


@pytest.mark.parametrize("text, key, state", [
    ("Check the culverts and photograph any that are blocked.", "photograph:culvert", "blocked"),
    ("Look at the hydrants, then photograph those that are leaking.", "photograph:hydrant", "leaking"),
])
def test_the_state_said_of_any_filters_that_task(text, key, state):
    assert state in quals(text)[key]


def test_a_place_said_of_any_is_no_state():
    assert quals("Inspect the pylons and photograph any that are in the water.")["photograph:pylon"] == ["in:water"]


def test_by_and_a_gerund_says_how_not_where():
    assert quals("Count the boats in the marina by photographing them.") == {"scan:boat": ["in:marina"]}
    assert "near:loading_bay" in quals("Photograph the damaged racks near the loading bay.")["photograph:rack"]


def test_a_time_clause_ends_at_and_then_a_verb():
    spec = RULES.interpret("Patrol the canal path until noon and then land at the boathouse.")
    assert keys("Patrol the canal path until noon and then land at the boathouse.") == {"patrol:canal_path"}
    assert spec.return_home is False


@pytest.mark.parametrize("text, home", [
    ("Inspect the mast. Land at the forward base when done.", False),
    ("Inspect the mast and land at the base.", True),
    ("Inspect the mast and land back at base.", True),
])
def test_another_base_is_not_home(text, home):
    assert RULES.interpret(text).return_home is home


def test_a_street_corner_is_where_not_what():
    reading = RULES.read("Photograph the crossing at Oak and 7th.")
    assert {f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks} == {"photograph:crossing"}
    assert reading.spec.tasks[0].qualifiers == []
    assert any("Oak and 7th" in w for w in reading.warnings)
    from app.mission.phrases import street_corners
    assert street_corners("Patrol the fence on Monday and Tuesday.")[1] == []  # two names, neither a street


def test_a_persons_thing_is_the_thing_and_a_persons_position_stays():
    assert keys("Bring the rigger's wrench from the van to the landing pad.") == {"pickup:box", "deliver:landing_pad"}
    from app.mission.phrases import drop_possessors
    assert drop_possessors("Fly to the hiker's position.") == "Fly to the hiker's position."


@pytest.mark.parametrize("text", ["Hi, ops here. Photograph the mast.", "Tower here, photograph the mast please.",
                                  "Estates here. Photograph the mast."])
def test_the_writers_name_opening_a_sentence_is_no_part_of_the_task(text):
    assert keys(text) == {"photograph:mast"}


def test_here_after_a_verb_or_a_subject_stays():
    from app.mission.phrases import drop_greetings
    for text in ("Stay here.", "Photograph everything here.", "The crew is here, photograph them."):
        assert drop_greetings(text) == (text, [])


def test_a_look_before_a_task_on_a_pronoun_inspects_the_same_thing():
    assert keys("The old chimney is leaning. Could you take a close look and photograph it?") == {
        "inspect:chimney", "photograph:chimney"}
