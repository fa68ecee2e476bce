"""Session 5 mechanisms for unseen writers, each on sentences written for this file (none from a bank).

Word meanings come from WordNet 3.0's noun table (app/mission/nouns.py); inflections and lemmas from
lemminflect's tables (app/mission/wordclass.py).
"""

from __future__ import annotations

import pytest

from app.mission import hybrid, nouns
from app.mission.phrases import drop_possessors, singular
from app.mission.rules import RulesInterpreter
from app.mission.segmentation import sentence_texts, split_sentences
from app.mission.tidy import compound_head
from app.mission.tokens import tokenize
from app.mission.wordclass import verb_inflections

RULES = RulesInterpreter()


def keys(text: str) -> list[str]:
    return sorted(f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks)


@pytest.mark.parametrize("text, key", [
    ("Inspect the fire door on level 2.", "inspect:fire_door"),  # WordNet lists it as one noun
    ("Photograph the control tower.", "photograph:control_tower"),
    ("Inspect the warehouse sprinklers.", "inspect:warehouse_sprinkler"),  # the whole compound (CONVENTIONS.md, s6)
    ("Inspect the classroom heaters.", "inspect:classroom_heater"),
    ("Inspect the dormitory boiler.", "inspect:dormitory_boiler"),
    ("Photograph the hotel lobby chandelier.", "photograph:hotel_lobby_chandelier"),
])
def test_compounds_keep_their_whole_name(text, key):
    assert keys(text) == [key]


def test_compound_head_keeps_open_ground_and_other_modifiers():
    assert compound_head(["field", "station"]) == ["field", "station"]  # open ground names a kind
    assert compound_head(["antenna", "mast"]) == ["antenna", "mast"]
    assert compound_head(["water", "main"]) == ["water", "main"]
    assert compound_head(["hospital", "generator"]) == ["hospital", "generator"]  # the whole compound (s6)


@pytest.mark.parametrize("text, key", [
    ("Check on the lifeguard.", "visit:person"),
    ("Check on the shepherd near the barn.", "visit:person"),
    ("Photograph the wolves near the fence.", "photograph:animal"),
    ("Photograph the minibus.", "photograph:vehicle"),
    ("Inspect the tanker at the quay.", "inspect:boat"),  # a ship in WordNet
    ("Photograph the tanker truck.", "photograph:vehicle"),
    ("Take the toolkit to the crane operator.", "deliver:person"),  # a recipient that can be a person is one
])
def test_kinds_of_person_animal_boat_and_vehicle_come_from_wordnet(text, key):
    assert keys(text) == [key]


def test_a_made_thing_is_not_taken_for_a_person():
    assert nouns.kind_of("conveyor") is None and nouns.kind_of("speaker") is None and nouns.kind_of("crane") is None
    assert nouns.kind_of("nurse") == "person" and nouns.kind_of("calf") == "animal"


def test_capabilities_follow_a_class_the_last_pass_changed():
    task = RULES.interpret("Check on the lifeguard and mark where he is.").tasks[0]
    assert task.target_class == "person" and sorted(task.capabilities) == ["camera", "indicator"]


def test_singulars_come_from_the_lemma_tables():
    assert [singular(w) for w in ("calves", "nurses", "houses", "hoses", "wolves", "racks")] == [
        "calf", "nurse", "house", "hose", "wolf", "rack"]
    assert keys("Inspect the hoses on the pump.") == ["inspect:hose"]


def test_a_possessor_names_whose_not_what():
    assert drop_possessors("Photograph the ferry's gangway.") == "Photograph the gangway."
    assert drop_possessors("Avoid the generators' exhaust, then come back.") == "Avoid the exhaust, then come back."
    assert drop_possessors("the hiker's last known position") == "the hiker's last known position"  # a person's
    assert drop_possessors("there's time and it's done") == "there's time and it's done"  # contractions
    assert drop_possessors("The wind's picking up.") == "The wind's picking up."
    assert keys("Photograph the ferry's gangway.") == ["photograph:gangway"]


def test_a_verb_read_as_an_object_is_dropped_and_named():
    reading = RULES.read("Thanks for the last run! Check on the goat.")
    assert [f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks] == ["visit:animal"]
    assert any("'thank'" in w and "verb here" in w for w in reading.warnings)
    assert keys("Cheers for yesterday! Inspect the mast and wait there.") == ["inspect:mast"]
    assert keys("Inspect silo, then trough.") == ["inspect:silo", "inspect:trough"]  # bare nouns stay objects


def test_a_spelling_alphabet_name_is_an_id():
    assert keys("Photograph gantry Echo.") == ["photograph:gantry"]


def test_no_entry_names_an_avoid_zone():
    assert RULES.interpret("Map the depot. No entry: the paint store.").avoid


def test_own_classes_that_every_writer_keeps():
    assert keys("Inspect the bench above the pit.") == ["inspect:bench"]
    assert keys("Photograph the cracked path by the pond.") == ["photograph:path"]


def test_inflections_come_from_lemminflect_everywhere():
    assert set(verb_inflections("take")["ed"]) == {"took", "taken"}
    assert verb_inflections("patrol")["ing"] == ("patrolling",)
    assert verb_inflections("lidar")["ed"] == ("lidared",)  # a verb the tables lack: their spelling rules
    triggers = hybrid.kind_triggers()
    assert ("brought",) in triggers[hybrid.TaskKind.deliver] and ("surveyed",) in triggers[hybrid.TaskKind.scan]


@pytest.mark.parametrize("text", [
    "Scan at 10.5 m. Then inspect; come home!",
    "Survey the field (146, 106) then photograph it. Land at the pad!",
    "Photograph rows 1-6... then RTB",
])
def test_one_definition_of_a_sentence(text):
    by_tokens = [[t.orig for t in s] for s in split_sentences(tokenize(text))]
    by_text = [[t.orig for t in tokenize(s) if t.word not in {".", ";", "!", "?"}] for s in sentence_texts(text)]
    assert by_text == [s for s in by_tokens if any(any(c.isalnum() for c in w) for w in s)]


def test_place_adjectives_leave_anchors_and_classes():
    task = RULES.interpret("Deliver a flare to the walker on the west summit.").tasks[0]
    assert "on:summit" in task.qualifiers
    assert keys("Photograph the south culvert.") == ["photograph:culvert"]


def test_an_abbreviation_before_a_noun_and_a_trailing_demonstrative_leave_the_name():
    assert RULES.interpret("Inspect the mast. Avoid the LV kiosk.").avoid == ["kiosk"]
    assert keys("Take the spare bit to the driller at the pit.") == ["deliver:person"]  # an agent noun


def test_an_adjective_after_and_is_a_manner_not_an_unknown_task():
    reading = RULES.read("Photograph the weir. Stay low and quiet.")
    assert [f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks] == ["photograph:weir"]
    with pytest.raises(Exception, match="glorp"):
        RULES.interpret("Photograph the weir and glorp.")


def test_it_refers_to_a_thing_not_an_event():
    assert keys("The footbridge by the weir was closed after the storm. Inspect it for cracks.") == [
        "inspect:bridge"]  # a kind of bridge (CONVENTIONS.md, session 6 clarification)


def test_every_place_listed_before_for_someone_is_where_they_are_sought():
    tasks = RULES.interpret("Search the meadow and the car park for the boy.").tasks
    assert [(t.kind.value, t.target_class) for t in tasks] == [("scan", "person")]
    assert {"in:meadow", "in:car_park"} <= set(tasks[0].qualifiers)


def test_a_delivery_with_no_recipient_goes_to_the_person_in_need():
    assert keys("A hiker is stuck on the ledge. Drop a radio.") == ["deliver:person"]


@pytest.mark.parametrize("text, check", [
    ("If you got time, could you wash the skylights?", lambda s: s.tasks[0].required is False),
    ("Map the orchard, then land where you took off.", lambda s: len(s.tasks) == 1 and s.return_home),
    ("Inspect the pylons and keep out of the way of the tractor.", lambda s: s.avoid == ["vehicle"]),
    ("Survey the quarry. Do not go anywhere near the fuel tanks.", lambda s: s.avoid == ["tank"]),
    ("Winch a radio down to the climber.", lambda s: [t.kind.value for t in s.tasks] == ["deliver"]),
    ("Scan that stretch of the canal.", lambda s: s.tasks[0].target_class == "water"),
])
def test_phrases_every_writer_uses(text, check):
    assert check(RULES.interpret(text))


def test_which_things_are_picked_up_stays_with_them():
    task = RULES.interpret("Pick up the three sacks near the barn and drop them at the gate.").tasks[0]
    assert task.kind.value == "pickup" and "near:barn" in task.qualifiers


def test_a_delivery_to_a_name_is_to_a_person_and_mark_position_is_the_visit():
    assert keys("Take the keys to Tomasz at the gate.") == ["deliver:person"]
    assert keys("Check on the hurt cyclist by the bridge, mark position.") == ["visit:person"]


@pytest.mark.parametrize("text, key", [
    ("Could you give the boat a quick wash?", "clean:boat"),
    ("Please give the gantry a thorough inspection.", "inspect:gantry"),
    ("The fence by the stables needs a photo.", "photograph:fence"),
])
def test_light_verb_constructions_with_a_task_noun(text, key):
    assert keys(text) == [key]


def test_who_needs_something_is_not_its_object_and_a_count_of_passes_names_nothing():
    assert keys("Photograph the murals. The insurers need a record.") == ["photograph:mural"]
    assert keys("Thermal scan of the paddock, two passes, then RTB.") == ["scan:crop_field"]


def test_a_pre_or_post_word_says_when():
    assert keys("Post-storm checks: inspect the weir, then photograph the sluice.") == [
        "inspect:weir", "photograph:sluice"]


def test_telegraphic_items_water_camera_and_a_bare_distance():
    assert RULES.interpret("Photograph the weir, zoom cam, 12 m, then RTB.").tasks[0].standoff_m == 12
    spec = RULES.interpret("Take water from the reservoir and put out the fire by the hut.")
    assert sorted(t.kind.value for t in spec.tasks) == ["collect_water", "suppress"]


def test_each_one_that_is_and_a_trailing_range_item_select():
    task = RULES.interpret("Kayaks are loose on the lake. Photograph each one that is drifting.").tasks[0]
    assert task.target_class == "boat" and task.qualifiers == ["drifting"]
    task = RULES.interpret("Clean the dusty panels with the brush kit, rows 3 to 7 only.").tasks[0]
    assert "index:3-7" in task.qualifiers


def test_an_ing_modifier_that_is_no_noun_says_what_it_is_doing():
    assert RULES.interpret("Map the yard and keep clear of the shunting engine.").avoid == ["engine"]
    assert compound_head(["running", "track"]) == ["running", "track"]  # an -ing noun names a kind


def test_a_discourse_so_and_all_n_of_them():
    assert keys("Race starts at 2, so could you film the marker buoys?") == ["photograph:marker_buoy"]
    assert RULES.interpret("Could you inspect the silos, all four of them?").tasks[0].count == 4


def test_a_task_noun_after_its_article_and_instrument_is_a_noun():
    assert keys("The keepers want a thermal check on the giraffes.") == ["inspect:animal"]


def test_all_n_refers_to_the_latest_plural_mention_with_its_count():
    task = RULES.interpret("The three masts on the ridge lean after the storm. Photograph all three.").tasks[0]
    assert (task.target_class, task.count) == ("mast", 3)
