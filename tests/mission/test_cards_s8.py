"""Task cards: a work order laid out one task to a line, read by layout (labels, columns, KEY: value lines),
whatever the writer's notation. Every sentence here is written for this test, none is from a bank."""

from __future__ import annotations

import pytest

from app.errors import GroundingError
from app.mission.cards import task_card
from app.mission.rules import RulesInterpreter


def _spec(text: str):
    return RulesInterpreter().interpret(text)


def _by_kind(spec):
    return {t.kind.value: t for t in spec.tasks}


def test_numbered_lines_with_an_order_by_label_and_avoid_and_return_lines():
    spec = _spec("JOB 12-A\n1) PHOTOGRAPH the water tower\n2) INSPECT the footbridge (after 1)\n"
                 "3) SCAN the car park\nNFZ: smoke\nRTB")
    tasks = _by_kind(spec)
    assert set(tasks) == {"photograph", "inspect", "scan"}
    assert tasks["inspect"].after == [tasks["photograph"].id]
    assert tasks["scan"].after == [] and tasks["photograph"].after == []  # a new item starts unordered
    assert spec.avoid == ["smoke"] and spec.return_home is True


def test_table_rows_with_columns_an_optional_mark_and_a_standoff():
    spec = _spec("SHEET 7\n#1 inspect | chimney | zoom | standoff 12 m\n#2 photo | gate | after #1\n"
                 "#3 clean | skylights | if time\nRTB")
    tasks = _by_kind(spec)
    assert tasks["inspect"].target_class == "chimney" and tasks["inspect"].standoff_m == 12
    assert tasks["photograph"].after == [tasks["inspect"].id]
    assert tasks["clean"].required is False


def test_a_pickup_and_delivery_on_two_steps_pair_and_a_later_step_follows_both():
    spec = _spec("STEP 1 pickup: tool bag @ store room\nSTEP 2 deliver: -> boiler room (same drone)\n"
                 "STEP 3 inspect: boiler flue, after step 2\nReturn: base")
    tasks = _by_kind(spec)
    assert tasks["deliver"].pair_with == tasks["pickup"].id
    assert set(tasks["inspect"].after) == {tasks["pickup"].id, tasks["deliver"].id}


def test_bullets_order_by_the_task_word_and_a_count_written_after_the_things():
    spec = _spec("- SCAN: pylons x3\n- PHOTO: the substation\n- INSPECT: the fence (after scan)\n- AVOID: none\n"
                 "- RTB: no")
    tasks = _by_kind(spec)
    assert tasks["scan"].count == 3
    assert tasks["inspect"].after == [tasks["scan"].id]
    assert spec.avoid == [] and spec.return_home is False


def test_a_search_line_names_the_people_sought_after_the_place():
    spec = _spec("A. thermal scan - the quarry, persons trapped\nB. deliver: radios -> persons found (after A)")
    tasks = _by_kind(spec)
    assert tasks["scan"].target_class == "person" and "trapped" in tasks["scan"].qualifiers
    assert tasks["deliver"].after == [tasks["scan"].id]


def test_lines_of_prose_are_sentences_not_a_card():
    assert task_card("Photograph the tower.\nThen inspect the bridge.") is None
    spec = _spec("Photograph the tower.\nThen inspect the bridge.")
    tasks = _by_kind(spec)
    assert tasks["inspect"].after == [tasks["photograph"].id]


def test_an_item_that_cannot_be_read_refuses_naming_its_words():
    with pytest.raises(GroundingError) as err:
        _spec("1. photograph the tower\n2. frobnicate the glorps")
    assert "frobnicate" in str(err.value).lower()


def test_a_range_before_its_noun_and_glued_metres():
    spec = _spec("> PATROL: B4-B9 hedgerow until dusk\n> INSPECT: stile S2 (standoff 6m)\n> AVOID: cattle")
    tasks = _by_kind(spec)
    assert tasks["patrol"].target_class == "vegetation" and "index:4-9" in tasks["patrol"].qualifiers  # a hedgerow
    assert tasks["inspect"].standoff_m == 6 and spec.avoid == ["animal"]
