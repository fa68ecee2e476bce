"""Session 5, second round: graceful degradation (issue 12), each mechanism on sentences written for this file
(none from a bank): context sentences and headings are ignored words, verbless telegraphic tasks are tasks,
adjuncts of time and state are no objects, wide standoffs are accepted, and class names are never glued
from instruments, numbers, times or verbs.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, OccupancyGrid
from app.domain.mission import MissionSpec
from app.domain.tasks import MAX_STANDOFF_M, Task, TaskTarget
from app.errors import GroundingError
from app.mission.rules import RulesInterpreter
from app.mission.segmentation import is_request
from app.mission.telegraphic import as_imperative
from app.services.pipeline import build_grids, plan_tasks
from tests.factories import settings

RULES = RulesInterpreter()


def keys(text: str) -> list[str]:
    return sorted(f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks)


# -- 1a: a sentence with no task reading, in an instruction with tasks elsewhere, is context

@pytest.mark.parametrize("text, key, ignored", [
    ("Evening all, apologies for the late call, a jogger has gone missing. Search the heath for him.",
     "scan:person", "a jogger has gone missing"),
    ("The east orchard is showing leaf curl. Photograph the chimney.", "photograph:chimney",
     "The east orchard is showing leaf curl"),
    ("The west culvert is blocked again. Inspect the sluice gate.", "inspect:sluice_gate",
     "The west culvert is blocked again"),
    ("Hello, security desk here. Patrol the car park.", "patrol:parking_lot", "security desk here"),
    ("Fire in the hold, port side! Photograph the deck.", "photograph:deck", "port side"),
])
def test_a_sentence_without_a_task_is_context_reported_as_ignored(text, key, ignored):
    reading = RULES.read(text)
    assert [f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks] == [key]
    assert any(ignored.lower() in w.lower() and "ignored" in w for w in reading.warnings), reading.warnings


def test_an_opening_clause_of_context_leaves_the_request_it_precedes():
    reading = RULES.read("The roof check is overdue, so could you photograph the chimney?")
    assert [f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks] == ["photograph:chimney"]
    assert any("The roof check is overdue" in w for w in reading.warnings)


@pytest.mark.parametrize("text, bad", [
    ("Hi crew, could you splork the grommets by the barn? Cheers!", "splork"),  # a request that cannot be read
    ("Well, that one. As usual.", "that one"),  # no sentence holds a task
    ("Blah blah over there.", "Blah"),  # one sentence: nothing else to read
])
def test_a_request_that_cannot_be_read_still_refuses_and_names_its_words(text, bad):
    with pytest.raises(GroundingError) as err:
        RULES.interpret(text)
    assert bad.lower() in str(err.value).lower()


@pytest.mark.parametrize("sentence, asks", [
    ("Could you vorp the zindles?", True),  # an unknown verb may be the action
    ("Sort the crates.", True),
    ("The culvert is blocked again.", False),
    ("Man the pumps!", True),  # a verb before its object
    ("Man down, north stairwell!", False),  # a noun: no object follows
    ("SECTOR 7 TASKING.", False),
    ("Sorry for the wait, a cow is loose.", False),
    ("Ta very much.", False),  # thanks
    ("(2) inspect the hatch", True),  # an item's number before its verb
])
def test_a_request_opens_with_a_verb_a_statement_with_its_subject(sentence, asks):
    assert is_request(sentence) is asks


# -- 1b: headings and work-order ids

@pytest.mark.parametrize("text, key", [
    ("HARBOUR TASKING ZONE 4. Photograph the crane.", "photograph:crane"),
    ("Works order WO-7731: inspect the culvert.", "inspect:culvert"),
    ("PIPE-INSP 2026-044: inspect the valve.", "inspect:valve"),
])
def test_a_heading_or_work_order_id_is_no_task(text, key):
    reading = RULES.read(text)
    assert [f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks] == [key]
    heading = text.split(":")[0].split(".")[0]
    assert any(heading.split()[-1] in w for w in reading.warnings), reading.warnings


# -- 1c: verbless telegraphic tasks

@pytest.mark.parametrize("clause, imperative", [
    ("Blankets to the families at the school.", "Deliver the blankets to the families at the school."),
    ("Keys from reception to block D", "Pick up the keys from the reception and deliver it to the block D"),
    ("Pics of the flooded underpass, asap", "Photograph the flooded underpass, asap"),
    ("Pylon insp on line 3, zoom", "Inspect the pylon on line 3, zoom"),
    ("Deer count, west meadow", "Scan the deer, west meadow"),
    ("Dune sweep for walkers", "Search the dune for walkers"),
    ("Thermal on the roof vents", "Scan the roof vents with the thermal camera"),
    ("Insp the boiler flue.", "Inspect the boiler flue."),
    ("Photograph the roof.", None),  # has its verb
    ("The wind is strong.", None),  # no task shape
])
def test_a_verbless_task_reads_as_the_imperative_it_abbreviates(clause, imperative):
    assert as_imperative(clause) == imperative


@pytest.mark.parametrize("text, expected", [
    ("Blankets to the stranded hikers on the ridge.", ["deliver:person"]),
    ("Spare radio from the cabin to the ranger.", ["deliver:person", "pickup:box"]),
    ("Pix of the capsized dinghy, asap.", ["photograph:boat"]),
    ("Culvert insp, zoom cam.", ["inspect:culvert"]),
    ("Cattle count, north paddock.", ["scan:animal"]),
    ("Thermal on the transformer, urgent.", ["scan:transformer"]),
])
def test_verbless_tasks_are_read(text, expected):
    reading = RULES.read(text)
    assert sorted(f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks) == expected
    assert any("without a verb" in w for w in reading.warnings)


def test_a_verbless_delivery_with_a_source_is_a_pickup_then_a_delivery_by_one_uav():
    spec = RULES.interpret("Spare radio from the cabin to the ranger.")
    pickup = next(t for t in spec.tasks if t.kind.value == "pickup")
    deliver = next(t for t in spec.tasks if t.kind.value == "deliver")
    assert deliver.pair_with == pickup.id


# -- 1e: a wide standoff is a normal request; an absurd one a clear refusal

def test_a_standoff_of_two_hundred_metres_is_accepted_and_a_huge_one_refused():
    spec = RULES.interpret("Film the fire front from 200 metres away.")
    assert [t.standoff_m for t in spec.tasks] == [200]
    with pytest.raises(GroundingError) as err:
        RULES.interpret("Film the fire front from 9000 metres away.")
    assert "standoff_m" in str(err.value) and str(int(MAX_STANDOFF_M)) in str(err.value)
    with pytest.raises(ValueError):
        MissionSpec.model_validate({"tasks": [{"id": "a", "kind": "photograph", "target_class": "fire",
                                               "standoff_m": MAX_STANDOFF_M + 1}]})


@pytest.mark.parametrize("standoff", [150.0, 200.0, MAX_STANDOFF_M])
def test_the_planner_serves_a_wide_obstacle_from_a_wide_standoff(standoff):
    """A 120 m wide blocked area (a fire front) in a 700 m field: with a standoff of 150-500 m the task is served
    from open ground within extent + standoff, the plan passes the validator, in well under a few seconds."""
    mpp = 1.0
    n = 700
    cells = np.zeros((n, n), np.uint8)
    yy, xx = np.indices((n, n))
    centre = (400.0, 400.0)
    cells[np.hypot(xx + 0.5 - centre[0], yy + 0.5 - centre[1]) <= 60] = OCCUPIED
    task = Task(id="film", kind="photograph", target=TaskTarget(position=centre, extent_m=10.0),
                capabilities=["camera"], standoff_m=standoff)
    s = settings(planning_cell_m=5.0, max_planning_cells=10**6, solver_time_limit_s=0.3)
    grids = build_grids(OccupancyGrid(cells, mpp), s)
    fleet = Fleet(reserve=0.1, uavs=[UAV(id="Cam", capabilities=["camera"], position=(20.0, 20.0),
                                         energy_per_m=0.0005)])
    t0 = time.process_time()
    outcome, violations = plan_tasks(name="standoff", fleet=fleet, tasks=[task], grids=grids, settings=s)
    assert time.process_time() - t0 < 10.0
    assert violations == []
    assert outcome.plan.deferred == []
    served = [t for r in outcome.plan.routes for t in r.tasks]
    assert served == ["film"]
    assert math.dist((20.0, 20.0), centre) > standoff  # the UAV really had to approach


# -- 2: a class name is never glued from stray words

@pytest.mark.parametrize("glued, name", [
    ("roof_tiles_lidar", "roof_tile"),  # an instrument
    ("chimney_thermal_ir", "chimney"),
    ("kiosks_four", "kiosk"),  # a number word after the head
    ("jetty_lights_tonite", "jetty_light"),  # a time word, then a plural head
    ("pylons_corridor", "pylon"),  # words after a plural head noun
    ("silo_lidar_task", "silo"),  # the job
    ("marina_wants_aerials", "marina"),  # a finite verb: the name ends before it
    ("security_camera", "security_camera"),  # a camera that heads the name is the thing
    ("sports_hall", "sports_hall"),  # plurals English uses as modifiers stay
    ("tailings_dam", "tailings_dam"),
    ("water_main", "water_main"),
])
def test_a_class_name_holds_no_instrument_number_time_verb_or_words_after_a_plural_head(glued, name):
    from app.mission.tidy import tidy_class

    assert tidy_class(glued) == name


def test_glued_words_leave_the_class_in_a_sentence():
    assert keys("Scan the kiosks four, lidar.") == ["scan:kiosk"]


# -- 1d: adjuncts of time, state and manner are no objects

@pytest.mark.parametrize("text, key, ignored", [
    ("Patrol the tow path along the canal during the regatta, nice and slowly.", "patrol:tow_path", "during the regatta"),
    ("Dune sweep for walkers in distress, top priority.", "scan:person", "in distress"),
    ("Photograph the marquee throughout the ceremony, slow and steady.", "photograph:marquee",
     "throughout the ceremony"),
])
def test_adjuncts_of_time_state_and_manner_are_ignored_words(text, key, ignored):
    reading = RULES.read(text)
    assert [f"{t.kind.value}:{t.target_class}" for t in reading.spec.tasks] == [key]
    assert any(ignored in w for w in reading.warnings), reading.warnings


def test_drop_adjuncts_keeps_the_rest_of_the_sentence():
    from app.mission.phrases import drop_adjuncts

    assert drop_adjuncts("Search the bay for kayakers in trouble, then return.") == (
        "Search the bay for kayakers, then return.", ["in trouble"])
    assert drop_adjuncts("Scan the car park during the match and photograph the gate.") == (
        "Scan the car park and photograph the gate.", ["during the match"])
    assert drop_adjuncts("Inspect the north and south walls.") == ("Inspect the north and south walls.", [])


@pytest.mark.parametrize("long, name", [
    ("boiler_flue_damper", "boiler_flue_damper"),  # the whole compound (CONVENTIONS.md, session 6)
    ("pump_house_valve_wheel", "pump_house_valve_wheel"),
    ("air_handling_unit", "air_handling_unit"),  # a gerund inside: one term
    ("hot_air_balloon", "hot_air_balloon"),  # WordNet lists it
])
def test_a_long_compound_keeps_at_most_its_last_two_words(long, name):
    from app.mission.tidy import tidy_class

    assert tidy_class(long) == name


@pytest.mark.parametrize("region, name", [
    ("pylon_exclusion_zone", "pylon_exclusion_zone"),  # session-7 ruling: after no listed class, whole (s8-names)
    ("tree_exclusion_zone", "tree"),  # after a listed class the region words go
    ("crane_swing_radius", "crane"),
    ("substation_airspace", "substation"),
    ("campsite_zones", "campsite_zone"),
    ("play_area", "play_area"),  # no concrete thing before it: the region is the thing
    ("exclusion_zone", "exclusion_zone"),
    ("drop_zone", "drop_zone"),  # WordNet lists it: the zone is the thing
    ("landing_zone", "landing_zone"),  # an activity before the region word
])
def test_a_region_of_a_thing_names_the_thing(region, name):
    from app.mission.tidy import tidy_class

    assert tidy_class(region) == name


def test_an_avoided_region_of_a_thing_avoids_the_thing():
    assert RULES.interpret("Photograph the jetty. Avoid the tree exclusion zone.").avoid == ["tree"]
    # session-7 ruling: after no listed class the region compound is whole (s8-names)
    assert RULES.interpret("Photograph the jetty. Avoid the pylon exclusion zone.").avoid == ["pylon_exclusion_zone"]


@pytest.mark.parametrize("text", [
    "Inspect the pump and photograph the tank afterwards.",
    "Inspect the pump and photograph the tank after that.",
    "Inspect the pump and, finally, photograph the tank.",
])
def test_an_order_word_after_a_task_orders_it_after_the_task_before(text):
    spec = RULES.interpret(text)
    by_kind = {t.kind.value: t for t in spec.tasks}
    assert by_kind["photograph"].after == [by_kind["inspect"].id]
    assert by_kind["inspect"].after == []


@pytest.mark.parametrize("text, cls", [
    ("Search the estuary for the paddleboarders and, if you find them, hover over them until help comes.", "person"),
    ("Sweep the moor for the stray ewes and stay above them.", "animal"),
])
def test_staying_over_what_a_search_finds_is_a_visit_after_the_search(text, cls):
    spec = RULES.interpret(text)
    search = next(t for t in spec.tasks if t.kind.value == "scan")
    visit = next(t for t in spec.tasks if t.kind.value == "visit")
    assert search.target_class == visit.target_class == cls
    assert visit.after == [search.id]
    assert spec.return_home is False


def test_staying_over_a_place_adds_no_visit():
    spec = RULES.interpret("Search the car park for the boy and stay over the gate.")
    assert [t.kind.value for t in spec.tasks] == ["scan"]


@pytest.mark.parametrize("text", [
    "Scan the yard, inspect the racks and deliver the crate to the desk. Order: scan > inspect > deliver.",
    "Scan the yard; inspect the racks; deliver the crate to the desk; sequence: scan, inspect, then deliver.",
])
def test_a_stated_sequence_of_kinds_orders_their_tasks(text):
    spec = RULES.interpret(text)
    by_kind = {t.kind.value: t for t in spec.tasks}
    assert by_kind["inspect"].after == [by_kind["scan"].id]
    assert by_kind["deliver"].after == [by_kind["inspect"].id]


def test_a_stated_sequence_never_closes_a_cycle():
    spec = RULES.interpret("Photograph the gate, then inspect the fence. Order: inspect > photograph.")
    by_kind = {t.kind.value: t for t in spec.tasks}
    assert by_kind["inspect"].after == [by_kind["photograph"].id]
    assert by_kind["photograph"].after == []


@pytest.mark.parametrize("text", [
    "Photograph the roof. RTB on completion.",
    "Photograph the roof, then come home when done.",
    "Inspect the mast and return after the last pass.",
])
def test_a_time_adjunct_after_a_return_is_no_error(text):
    reading = RULES.read(text)
    assert len(reading.spec.tasks) == 1 and reading.spec.return_home is True
    assert not any("return home" in w for w in reading.warnings), reading.warnings
