"""Order scope and task count in prose (session 8). Every sentence is written for this test, none is from a bank."""

from __future__ import annotations

from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def _tasks(text: str):
    return {t.kind.value: t for t in RULES.interpret(text).tasks}


def test_an_optional_mark_does_not_hide_a_postposed_order_word():
    for text in ("Bring the box to the boat. Time permitting, film the new crane afterwards.",
                 "Bring the box to the boat. Film the new crane afterwards, time permitting."):
        tasks = _tasks(text)
        assert tasks["photograph"].after == [tasks["deliver"].id], text
        assert tasks["photograph"].required is False, text


def test_a_new_sentence_without_order_words_stays_unordered():
    tasks = _tasks("Bring the box to the boat. Time permitting, film the new crane.")
    assert tasks["photograph"].after == []


def test_an_elliptical_clause_of_a_task_noun_is_that_task():
    for text, kinds in (("Photograph the pumps. Then a quick look at the chimney.", {"photograph", "inspect"}),
                        ("Inspect the bridge and, if possible, a few photos of the culvert.", {"inspect", "photograph"}),
                        ("Carry the radio to the hut. Oh, and time permitting a pic of the mast.",
                         {"deliver", "photograph"})):
        assert set(_tasks(text)) == kinds, text
    tasks = _tasks("Photograph the pumps. Then a quick look at the chimney.")
    assert tasks["inspect"].target_class == "chimney" and tasks["inspect"].after == [tasks["photograph"].id]
    assert tasks["inspect"].required is True


def test_a_task_noun_after_its_verb_is_left_to_the_verb():
    from app.mission.telegraphic import elliptical_tasks
    for text in ("Take a quick look at the mast.", "Bring a map of the site to the office.",
                 "A quick thermal scan of the roof would be great."):
        assert elliptical_tasks(text) == text


def test_context_joined_to_the_request_by_so_is_context():
    reading = RULES.read("The heater on the north barn keeps tripping, so could you inspect its flue from 10 metres?")
    assert [t.kind.value for t in reading.spec.tasks] == ["inspect"]
    assert any("heater" in w for w in reading.warnings)  # the context is reported as ignored words
    reading = RULES.read("Gusts over 40 knots on the ridge today, so please keep away from the masts, and just "
                         "photograph the car park.")
    assert [t.kind.value for t in reading.spec.tasks] == ["photograph"] and reading.spec.avoid


def test_an_avoid_list_ends_at_a_distance():
    assert RULES.interpret("Stay out of the steam and keep 20 m off. Inspect the boiler.").avoid == ["steam"]
    assert RULES.interpret("Keep out of the dust and stand off 40 metres. Photograph the crusher.").avoid == ["dust"]
    spec = RULES.interpret("The forwarder is in block 2 today. Please keep away from it. Map the clearing.")
    assert spec.avoid == ["forwarder"]  # unchanged: the thing "it" names
    spec = RULES.interpret("Roofers are on the barn today. Do not fly over them. Photograph the silo.")
    assert spec.avoid == ["person"]


def test_an_avoid_verb_as_a_participle_is_an_avoid_zone():
    spec = RULES.interpret("Patrol the quay until midnight, keeping well away from the fuel barge.")
    assert spec.avoid == ["boat"] and [t.kind.value for t in spec.tasks] == ["patrol"]
    assert RULES.interpret("Inspect the fence line, staying clear of the cattle.").avoid == ["animal"]


def test_first_of_all_before_a_verb_keeps_the_task():
    tasks = _tasks("The gutters overflowed, so first of all inspect the downpipes, and then photograph the wall.")
    assert set(tasks) == {"inspect", "photograph"}
    assert tasks["photograph"].after == [tasks["inspect"].id]  # "first A, then B": the order, not a priority
    spec = RULES.interpret("First of all check the pump for leaks, and read the pressure gauge on its side.")
    assert [(t.target_class, t.priority) for t in spec.tasks] == [("pump", 5), ("pressure_gauge", 0)]


def test_a_wish_followed_by_a_request_of_the_same_kind_is_its_reason():
    spec = RULES.interpret("The insurers would like photos of the flooded garage. Could you photograph the garage doors?")
    assert [(t.kind.value, t.target_class) for t in spec.tasks] == [("photograph", "garage_door")]
    # the request names its object by a pronoun: the wish says what it is, the request how
    spec = RULES.interpret("The ecologists want footage of the seals on the sandbank. Can you film them from 60 m?")
    assert [(t.kind.value, t.target_class, t.standoff_m) for t in spec.tasks] == [("photograph", "animal", 60)]
    # a wish that is the whole request stays the task
    spec = RULES.interpret("The estates team wants a few photos of the chapel roof, and if you can, a look at the spire.")
    assert sorted(t.kind.value for t in spec.tasks) == ["inspect", "photograph"]
    # "we need you to ..." is the request itself
    assert len(RULES.interpret("We need you to photograph the bridge. Then inspect the pier.").tasks) == 2


def test_once_you_find_her_orders_the_task_after_the_way_to_it():
    tasks = _tasks("Search the paddock for the lost girl and, once you find her, fly down and mark her with the strobe.")
    assert tasks["visit"].after == [tasks["scan"].id]


def test_a_time_clause_at_the_end_orders_the_last_clause():
    tasks = _tasks("Search the moor for the ponies and drop the hay to the farmer when you find them.")
    assert tasks["deliver"].after == [tasks["scan"].id]
    tasks = _tasks("Thermal sweep of the quarry for the boy, winch him a radio when found.")
    assert tasks["deliver"].after == [tasks["scan"].id]
    spec = RULES.interpret("Photograph the roof and return home when you are done.")
    assert spec.return_home is True and len(spec.tasks) == 1


def test_a_sentence_opening_with_and_still_takes_its_postposed_order_word():
    tasks = _tasks("Photograph the tanker at gate 2. And if you can, deliver the valve to the fitters afterwards.")
    assert tasks["deliver"].after == [tasks["photograph"].id] and tasks["deliver"].required is False


def test_finding_is_a_search_unless_what_is_found_is_marked():
    tasks = _tasks("A climber fell below the north face. Could you find him with the thermal camera, then drop a radio "
                   "to him?")
    assert set(tasks) == {"scan", "deliver"} and tasks["scan"].target_class == "person"
    assert tasks["scan"].capabilities == ["thermal_camera"] and tasks["deliver"].after == [tasks["scan"].id]
    assert RULES.interpret("Find the goats on the hill.").tasks[0].capabilities == ["scanner"]  # a search's defaults
    assert [t.kind.value for t in RULES.interpret("Find and mark the injured rider.").tasks] == ["visit"]
    # session-9 ruling: "find X and do Y to it" is scan:X and the Y task after it (staying with it, marking it: a visit)
    for text in ("Find the stranded ewe and hover over it.", "Find the lost boy and mark him with the strobe."):
        found = {t.kind.value: t for t in RULES.interpret(text).tasks}
        assert set(found) == {"scan", "visit"} and found["visit"].after == [found["scan"].id], text


def test_an_order_word_after_the_last_clause_follows_every_task_before_it():
    tasks = {t.target_class: t for t in RULES.interpret(
        "Could you inspect the collapsed wall and the broken gate next to it, and if possible map the spoil heap with the "
        "lidar afterwards?").tasks}
    assert set(tasks["spoil_heap"].after) == {tasks["wall"].id, tasks["gate"].id}
    assert tasks["spoil_heap"].required is False


def test_a_hyphenated_task_verb_is_its_verb():
    spec = RULES.interpret("A walker is overdue. Could one of you grid-search the moor with infrared?")
    assert [(t.kind.value, t.capabilities) for t in spec.tasks] == [("scan", ["thermal_camera"])]
    spec = RULES.interpret("Clean the self-cleaning panels on row 3.")
    assert [t.kind.value for t in spec.tasks] == ["clean"]


def test_a_dash_joins_context_to_the_request_like_a_comma():
    reading = RULES.read("ok so the gusts have picked up - can you guys monitor the fire break along the farm track "
                         "continuously, thermal please, and keep well away from the smoke to the east?")
    assert [t.kind.value for t in reading.spec.tasks] == ["patrol"] and reading.spec.avoid == ["smoke"]


def test_checking_on_a_thing_is_an_inspection_on_someone_a_visit():
    spec = RULES.interpret("IR check on the pump at Mill Lane station.")
    assert [(t.kind.value, t.capabilities) for t in spec.tasks] == [("inspect", ["thermal_camera"])]
    assert [t.kind.value for t in RULES.interpret("Check on the shepherd stuck on the ridge.").tasks] == ["visit"]
    assert [t.kind.value for t in RULES.interpret("Check on the heifer in the barn.").tasks] == ["visit"]


def test_but_ends_an_avoid_list_and_opens_the_request():
    spec = RULES.interpret("Keep well clear of the fire and smoke, but could you film the loading bay from 30 metres? "
                           "Then check the hydrant next to it.")
    tasks = {t.kind.value: t for t in spec.tasks}
    assert set(tasks) == {"photograph", "inspect"} and tasks["photograph"].standoff_m == 30
    assert sorted(spec.avoid) == ["fire", "smoke"]
