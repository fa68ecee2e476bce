"""Work orders in notations the card reader had not seen: any short code as an item label, verbs shortened by
their consonants, items on one line without labels, fields of an item in the segments after it, inline labels,
and the people an earlier search found named by its label. Every text here is written for this test, none is
from a bank."""

from __future__ import annotations

from app.mission.cards import _shortened, task_card
from app.mission.rules import RulesInterpreter


def _spec(text: str):
    return RulesInterpreter().read(text).spec


def _by_kind(spec):
    return {t.kind.value: t for t in spec.tasks}


def test_any_short_code_labels_an_item_and_is_referred_to_with_or_without_its_word():
    text = ("HARBOUR JOB HJ-40\n"
            "SEQ 1  INSPECT   mooring bollards on the east quay\n"
            "SEQ 2  PHOTOGRAPH  crane rails, after SEQ 1\n"
            "SEQ 3  CLEAN     camera housing on the pilot tower, optional")
    tasks = _by_kind(_spec(text))
    assert set(tasks) == {"inspect", "photograph", "clean"}
    assert tasks["photograph"].after == [tasks["inspect"].id]
    assert tasks["clean"].required is False
    tasks = _by_kind(_spec("PARK CARD 7\nQ1. SURVEY: duck pond (lidar)\nQ2. PHOTOGRAPH: boathouse roof, after Q1"))
    assert tasks["photograph"].after == [tasks["scan"].id]
    tasks = _by_kind(_spec("YARD PACK 9\n  op.10  survey   slipway 2\n  op.20  photograph  hull plates, after op.10"))
    assert tasks["photograph"].after == [tasks["scan"].id]


def test_verbs_shortened_by_their_consonants_are_the_one_verb_they_fit():
    assert _shortened("dlvr") == "deliver" and _shortened("ptrl") == "patrol" and _shortened("srvy") == "survey"
    assert _shortened("cpt") is None and _shortened("lvl") is None  # place words stay places
    text = ("ORDER 12\nTASK 01 PTRL  perimeter fence\nTASK 02 PHOT  gatehouse roof, after 01\n"
            "TASK 03 DLVR  spare radio -> gatehouse")
    tasks = _by_kind(_spec(text))
    assert set(tasks) == {"patrol", "photograph", "deliver"}
    assert tasks["photograph"].after == [tasks["patrol"].id]


def test_one_line_items_without_labels_take_the_fields_after_them():
    spec = _spec("SITE 4 | INSP chimney stack | sensor: zoom | standoff: 12 m | THEN PHOTO boiler house | AVOID flue gas")
    tasks = _by_kind(spec)
    assert set(tasks) == {"inspect", "photograph"}
    assert tasks["inspect"].standoff_m == 12 and "camera" in (tasks["inspect"].capabilities or [])
    assert tasks["photograph"].after == [tasks["inspect"].id]
    assert spec.avoid


def test_inline_labels_and_a_stated_order_on_one_line():
    spec = _spec("WO-5: (1) scan car park, find=oil, sensor=multispectral (2) photograph oil stains (3) 1->2 "
                 "(4) stay on station")
    tasks = _by_kind(spec)
    assert tasks["scan"].target_class == "oil"  # what the scan looks for, the car park its place
    assert tasks["photograph"].after == [tasks["scan"].id]
    assert spec.return_home is False


def test_the_people_an_earlier_search_found_are_named_by_its_label():
    text = ("MOUNTAIN TASK 3\nOBJ A: SEARCH  tgt=persons  area=north gully  sens=IR\n"
            "OBJ B: DROP    foil blankets -> OBJ A contacts\nRTB: negative")
    spec = _spec(text)
    tasks = _by_kind(spec)
    assert tasks["deliver"].target_class == "person" and tasks["deliver"].after == [tasks["scan"].id]
    assert spec.return_home is False


def test_a_time_window_and_a_sensor_column_are_notes_not_words_of_the_place():
    card = task_card("EVENT GRID 2\nID  VERB    OBJECT               OPTS\nE1  patrol  car park entrance    IR, 18:00-20:00\n"
                     "E2  photo   litter by the stage  low prio")
    assert card is not None
    assert "18" not in card.items[0].text and "with thermal" in card.items[0].text


def test_prose_with_pipes_but_one_task_is_no_card():
    assert task_card("Please inspect the gate | thanks | cheers") is None


def test_lines_opening_with_a_task_word_in_capitals_are_a_card_without_labels():
    spec = _spec("SITE NOTE 12\nSCAN roof membrane, block C, thermal\nPHOTO wet patches, after SCAN\nAVOID smoke\nRTB")
    tasks = _by_kind(spec)
    assert set(tasks) == {"scan", "photograph"} and tasks["photograph"].after == [tasks["scan"].id]
    assert spec.avoid == ["smoke"]


def test_keyed_lines_a_sensor_line_and_then_each_of_the_found():
    spec = _spec("CARD 5\nOBJ: casualty search, zone=car park\nSENSOR: IR\nTHEN: visit+mark each\nNO-FLY: smoke")
    tasks = _by_kind(spec)
    assert tasks["scan"].target_class == "person" and "thermal_camera" in (tasks["scan"].capabilities or [])
    assert tasks["visit"].target_class == "person" and tasks["visit"].after == [tasks["scan"].id]
    assert spec.avoid == ["smoke"]


def test_a_water_source_line_pairs_with_the_suppression_and_a_note_line_holds_two_notes():
    spec = _spec("FIRE CARD 3\n[1] WATER   src: Mill Pond\n[2] SUPPRESS tgt: fire in sector 4\n"
                 "RTB on completion. No-fly: smoke.")
    tasks = _by_kind(spec)
    assert tasks["suppress"].pair_with == tasks["collect_water"].id
    assert spec.avoid == ["smoke"] and spec.return_home is True


def test_a_card_wide_distance_line_under_the_last_item_stays_card_wide():
    spec = _spec("ORDER 8\n  step A - scan the chimneys\n  step B - photo the flue caps, after A\ndistance: 15 m min")
    assert all(t.standoff_m == 15 for t in spec.tasks)
