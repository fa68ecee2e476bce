"""Task cards in notations the s8 reader was not built on: fields named by key, records in braces, tables under a
header row, verbs shortened, card-wide priority / standoff / order lines, and a line that cannot be read. Every
text here is written for this test, none is from a bank."""

from __future__ import annotations

import pytest

from app.errors import GroundingError
from app.mission.cards import task_card
from app.mission.rules import RulesInterpreter


def _read(text: str):
    return RulesInterpreter().read(text)


def _by_kind(spec):
    return {t.kind.value: t for t in spec.tasks}


def test_key_value_fields_on_one_line_split_by_double_slashes():
    spec = _read("ORD 7 // T1 SCAN tgt=person area=forest sens=FLIR pri=HIGH // T2 PHOTO tgt=bridge dep=T1 // RTB").spec
    tasks = _by_kind(spec)
    assert tasks["scan"].target_class == "person" and tasks["scan"].priority == 8
    assert "thermal_camera" in (tasks["scan"].capabilities or [])
    assert tasks["photograph"].target_class == "bridge" and tasks["photograph"].after == [tasks["scan"].id]
    assert spec.return_home is True


def test_records_in_braces_are_fields_by_key():
    spec = _read("REQ 5 :: {op: inspect, tgt: chimney, dist: 9 m} ; {op: photograph, tgt: gate, after: op1}").spec
    tasks = _by_kind(spec)
    assert tasks["inspect"].target_class == "chimney" and tasks["inspect"].standoff_m == 9
    assert tasks["photograph"].after == [tasks["inspect"].id]


def test_a_table_under_a_header_row_is_read_by_its_columns():
    text = ("YARD LIST 4\n"
            "#   task     obj             where        note\n"
            "1   scan     containers      row 3        lidar\n"
            "2   insp     crane rail      quay 2       after 1\n"
            "3   photo    gatehouse       -            opt\n"
            "RTB")
    card = task_card(text)
    assert card is not None and len(card.items) == 3
    assert any("task" in r and "obj" in r for r in card.references)  # the header row is no item
    tasks = _by_kind(_read(text).spec)
    assert tasks["inspect"].after == [tasks["scan"].id]
    assert tasks["photograph"].required is False


def test_a_pipe_table_with_a_priority_column():
    spec = _read("PRIO | TASK\n9 | deliver: first aid kit -> roof helipad\n-- | inspect: helipad lights (after delivery)"
                 "\n-- | photo: east stairwell").spec
    tasks = _by_kind(spec)
    assert tasks["deliver"].priority == 9
    assert tasks["inspect"].after == [tasks["deliver"].id]


def test_a_shortened_verb_is_the_one_task_verb_it_begins():
    tasks = _by_kind(_read("- deliv: spare battery -> mast hut\n- insp: mast guy wires\nRTB").spec)
    assert set(tasks) == {"deliver", "inspect"}


def test_card_wide_priority_standoff_and_order_lines():
    text = "WO 3\nA) scan spillway\nB) photo sluice gates\nC) inspect weir\nall sequential\ndistance: 30 m min\nB low prio"
    tasks = _by_kind(_read(text).spec)
    assert tasks["photograph"].after == [tasks["scan"].id] and tasks["inspect"].after == [tasks["photograph"].id]
    assert {t.standoff_m for t in tasks.values()} == {30}
    assert tasks["photograph"].priority == 1 and tasks["scan"].priority == 0


def test_an_optional_mark_and_a_standoff_written_as_columns():
    tasks = _by_kind(_read("1) inspect antenna @ 8m\n2) clean camera dome (opt)\n3) photo: roof, 20m").spec)
    assert tasks["inspect"].standoff_m == 8 and tasks["photograph"].standoff_m == 20
    assert tasks["clean"].required is False and tasks["inspect"].required is True


@pytest.mark.parametrize("end, home", [("hold at pad after 2 (no RTB)", False), ("STAY ON STATION", False),
                                        ("end: dock at charging pad", False), ("ret: base", True)])
def test_the_end_of_the_flight_in_its_several_notations(end, home):
    spec = _read(f"1) scan car park\n2) photo main gate\n{end}").spec
    assert spec.return_home is home and len(spec.tasks) == 2


def test_a_line_that_cannot_be_read_is_named_and_the_card_flies_without_it():
    reading = _read("JOB 9\n1) scan the orchard\n2) inspect the of by\n3) photo the barn")
    assert sorted(t.kind.value for t in reading.spec.tasks) == ["photograph", "scan"]
    assert any(w.startswith("could not read the card line '2) inspect the of by'") for w in reading.warnings)


def test_a_note_line_that_cannot_be_read_is_named():
    reading = _read("1) scan the orchard\n2) photo the barn\nzorbify the quux")
    assert len(reading.spec.tasks) == 2
    assert any("zorbify the quux" in w for w in reading.warnings)


def test_a_card_no_line_of_which_can_be_read_is_refused_with_its_words():
    with pytest.raises(GroundingError):
        RulesInterpreter().interpret("1) frobnicate the zorblax\n2) wangle the thingamajig")
