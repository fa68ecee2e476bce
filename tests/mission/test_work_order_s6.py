"""Session 6, second round: work-order notation a seventh style of writer uses (labels after a bare reference)."""

from __future__ import annotations

import pytest

from app.mission.phrases import instrument_first, work_order
from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def keys(text: str) -> list[str]:
    return sorted(f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks)


def test_a_reference_in_capitals_before_the_first_label_is_dropped():
    text, dropped = work_order("ZZ-OPS T1 inspect the mast; T2 photo the gate; seq T1>T2.")
    assert dropped == ["ZZ-OPS"]
    assert "T1" not in text and "Order: inspect > photograph." in text


def test_a_label_inside_the_reference_before_its_colon_is_the_first_label():
    text, dropped = work_order("XR-9 T1: scan the yard; T2: inspect the shed; seq T1>T2.")
    assert dropped == ["XR-9"] and "Order: scan > inspect." in text


@pytest.mark.parametrize("text, expected", [
    ("QQ T1 IR inspect the north mast; T2 photo exhaust fans; seq T1>T2.",
     ["inspect:mast", "photograph:exhaust_fan"]),
    ("QQ-1 / T1 scan sector C for persons / T2 photo the gate / no RTB.", ["photograph:gate", "scan:person"]),
    ("QQ T1 lidar survey plots A-D; T2 photo silo exterior; no seq; RTB.", ["photograph:silo", "scan:plot"]),
])
def test_every_labelled_task_is_read(text, expected):
    assert keys(text) == expected


def test_an_order_over_a_task_of_no_known_kind_is_dropped_not_refused():
    spec = RULES.interpret("QQ: T1 inspect the mast; T2 IR nacelle; seq T1>T2.")
    assert [t.kind.value for t in spec.tasks] == ["inspect"]


def test_an_instrument_that_is_also_a_verb_goes_with_the_task_word_after_it():
    assert instrument_first("lidar scan stockpiles; inspect hoist.") == "scan stockpiles with lidar; inspect hoist."
    assert instrument_first("Lidar scan, lawns.") == "Lidar scan, lawns."  # a verbless item
    assert instrument_first("thermal pass over the basins") == "thermal pass over the basins"  # not a verb



@pytest.mark.parametrize("text", ["scan stockpiles; inspect hoist.", "Scan stockpiles and inspect the hoist."])
def test_a_task_verb_before_a_bare_plural_is_no_subject(text):
    assert keys(text) == ["inspect:hoist", "scan:stockpile"]  # not "stockpiles" as the verb of "scan"


@pytest.mark.parametrize("text, expected", [
    ("QQ T1 lidar survey cutting ch 3.1-3.4 km; T2 photo culvert ch 3.2; seq T1>T2.",
     ["photograph:culvert", "scan:cutting"]),  # a chainage is a position, not part of the name
    ("QQ: T1 photo-doc the north gate; T2 spot-inspect the valves; seq T1>T2.",
     ["inspect:valve", "photograph:gate"]),
])
def test_work_order_verbs_and_chainages(text, expected):
    assert keys(text) == expected


# -- session 7 (tests/mission/test_generalise_s7.py has the other session-7 rules) --

def _after(text: str) -> dict[str, list[str]]:
    from app.mission.rules import RulesInterpreter
    spec = RulesInterpreter().interpret(text)
    key = {t.id: f"{t.kind.value}:{t.target_class}" for t in spec.tasks}
    return {key[t.id]: sorted(key[a] for a in t.after) for t in spec.tasks}


def test_a_bare_label_chain_orders_the_labelled_tasks():
    got = _after("SITE-7: T1 PATROL THE FENCE; T2 PHOTO THE WINDSOCK; T1>T2")
    assert got["photograph:windsock"] == ["patrol:fence"]


def test_an_order_by_number_over_unlabelled_clauses():
    got = _after("JOB 12: SCAN THE ORCHARD; PHOTO THE WINDSOCK; SEQ 1>2")
    assert got["photograph:windsock"] == ["scan:vegetation"]


def test_labels_in_capitals_and_their_order():
    got = _after("TASK A: INSPECT THE SILO; TASK B: PHOTO THE BARN; B AFTER A")
    assert got["photograph:building"] == ["inspect:silo"]  # a barn is a building (CONVENTIONS.md, session 9)


def test_an_abbreviated_verb_opens_a_labelled_clause():
    got = _after("PLANT-3: T1 INSP BOILER FLUES; T2 PHOTO CHIMNEY; SEQ T1>T2")
    assert got["photograph:chimney"] == ["inspect:boiler_flue"]


def test_work_order_abbreviations_are_the_words_they_shorten():
    from app.mission.rules import RulesInterpreter
    spec = RulesInterpreter().interpret("OPS-4: T1 PATROL HWY 9; T2 INSPECT XFMR BANK; AVOID RWY 18; RTB")
    assert {f"{t.kind.value}:{t.target_class}" for t in spec.tasks} == {"patrol:road", "inspect:transformer_bank"}
    assert spec.avoid == ["runway"]


def test_a_search_for_people_written_as_code_before_its_place():
    from app.mission.rules import RulesInterpreter
    spec = RulesInterpreter().interpret("T1 SCAN PERSON ZONE 4 IR; T2 PHOTO THE WINDSOCK; RTB")
    assert {f"{t.kind.value}:{t.target_class}" for t in spec.tasks} == {"scan:person", "photograph:windsock"}


def test_metres_glued_to_the_number_in_capitals():
    from app.mission.rules import RulesInterpreter
    (task,) = RulesInterpreter().interpret("INSPECT THE MAST FROM 12M").tasks
    assert task.standoff_m == 12
