"""One-line work orders cut at the mark their writer repeats, and the field words and references such orders use.
Every text here is written for this test, none is from a bank."""

from __future__ import annotations

from app.mission.cards import task_card
from tests.mission.structure import after_keys, read_spec, tasks_by_key

_spec, _key, _after = read_spec, tasks_by_key, after_keys


def test_a_repeated_tilde_cuts_the_order_and_on_contact_follows_the_search():
    spec = _spec("HRB-TASK 12 ~ search the breakwater for missing angler (FLIR) ~ on contact: drop life ring ~ RTB")
    assert set(_key(spec)) == {"scan:person", "deliver:person"}
    assert _after(spec, "deliver:person") == ["scan:person"]
    assert spec.return_home is True


def test_stars_with_an_order_before_the_task_and_a_lone_dot_with_field_words():
    spec = _spec("PLANT-WR 7 * T1 IR survey of the tank farm * T2 inspect the flare stack, zoom * "
                 "T3 after T1+T2: photograph the pump shed * RTB")
    assert len(spec.tasks) == 3
    assert len(_after(spec, "photograph:shed")) == 2
    spec = _spec("RW-ORD 88 . ITEM inspect the signal gantry on bridge 3 . SENSOR lidar . THEN photograph the "
                 "culvert . RTB")
    assert set(_key(spec)) == {"inspect:signal_gantry", "photograph:culvert"}
    assert _after(spec, "photograph:culvert") == ["inspect:signal_gantry"]


def test_arrows_between_items_order_them_and_a_find_follows_its_search():
    spec = _spec("VET JOB 4 >> (1) IR sweep paddocks 1-2 for lame sheep >> (2) mark each sheep found (hover) >> (3) RTB")
    assert set(_key(spec)) == {"scan:animal", "visit:animal"}
    assert _after(spec, "visit:animal") == ["scan:animal"]


def test_a_pair_said_by_label_and_a_sequence_with_dashes():
    spec = _spec("FIRE-ORD 5 :: [1] WATER from the reservoir :: [2] SUPPRESS scrub fire @ layby (pairs w/ 1) :: "
                 "[3] PHOTO burnt verge, after 2 :: RTB")
    tasks = _key(spec)
    assert {"collect_water:water", "suppress:fire"} <= set(tasks)
    assert tasks["suppress:fire"].pair_with == tasks["collect_water:water"].id
    card = task_card("DOCK WO 9 / 1 PICKUP: tool bag from the store / 2 DELIVER: tool bag to the crane cab / "
                     "3 PHOTO: the gangway / seq 1-2-3 / RTB")
    assert card is not None and len(card.items) == 3
    assert card.items[2].refs


def test_marks_inside_one_sentence_are_no_card():
    assert task_card("Survey the estate for flood damage, then photograph the worst houses. Order: survey > photo > "
                     "report. RTB.") is None


def test_arrows_between_bracketed_task_words_order_the_items():
    spec = _spec("RD-OPS#7: [inspect] expansion joints on the flyover (lidar) -> [photo] the drainage gullies -> RTB")
    assert len(spec.tasks) == 2
    photo = next(t for t in spec.tasks if t.kind.value == "photograph")
    assert photo.after == [next(t.id for t in spec.tasks if t.kind.value == "inspect")]
