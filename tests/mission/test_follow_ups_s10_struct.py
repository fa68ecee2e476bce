"""Staying with what a search finds is a visit after the search; a task on what a search finds comes after it
(CONVENTIONS.md, session-9 rulings "Tasks and order"). Every text here is written for this test, none is from a
bank."""

from __future__ import annotations

from app.domain.tasks import TaskKind
from tests.mission.structure import after_keys, read_spec, tasks_by_key

_spec, _key, _after = read_spec, tasks_by_key, after_keys


def test_find_and_hover_over_it_is_a_search_then_a_visit():
    spec = _spec("Please find the runaway goat in the quarry and hover over it until the farmer gets there.")
    tasks = _key(spec)
    assert set(tasks) == {"scan:animal", "visit:animal"}
    assert _after(spec, "visit:animal") == ["scan:animal"]
    assert tasks["visit:animal"].qualifiers == []  # the place is the search's
    assert spec.return_home is False


def test_staying_overhead_after_a_found_person_follows_the_delivery_said_before_it():
    spec = _spec("Sweep the dunes for the lost jogger with the thermal camera and drop a water bottle to her. "
                 "After that, stay overhead until the quad bike arrives.")
    assert set(_key(spec)) == {"scan:person", "deliver:person", "visit:person"}
    assert _after(spec, "visit:person") == ["deliver:person", "scan:person"]


def test_then_stay_over_them_after_a_delivery_is_a_visit_of_the_recipients():
    spec = _spec("Drop two lifejackets to the anglers on the sandbar, then stay over them until the tide boat comes.")
    assert set(_key(spec)) == {"deliver:person", "visit:person"}
    assert _after(spec, "visit:person") == ["deliver:person"]


def test_if_you_spot_one_the_task_comes_after_the_search():
    spec = _spec("Scan the beach for stranded seals. If you spot one, photograph it for the vet.")
    assert _after(spec, "photograph:animal") == ["scan:animal"]


def test_any_you_find_follows_the_inspection_that_finds_them():
    spec = _spec("Inspect the gutters on the sports hall and photograph any cracked joints you find.")
    keys = _key(spec)
    photo = next(k for k in keys if k.startswith("photograph:"))
    inspect = next(k for k in keys if k.startswith("inspect:"))
    assert _after(spec, photo) == [inspect]


def test_a_delivery_paired_with_its_load_puts_the_search_before_the_pair():
    spec = _spec("Search the moor for the missing walker, and if you find him, pick up the flask from the hut and "
                 "take it to him.")
    tasks = _key(spec)
    pickup = tasks["pickup:box"]
    assert tasks["deliver:person"].pair_with == pickup.id
    assert tasks["scan:person"].id in pickup.after


def test_hovering_where_the_uav_waits_is_no_visit():
    spec = _spec("Inspect the boiler flue, then hover there until we call you.")
    assert [t.kind for t in spec.tasks] == [TaskKind.inspect]
    spec = _spec("Patrol the fence line, then land on the helipad and stay there.")
    assert [t.kind for t in spec.tasks] == [TaskKind.patrol]


def test_staying_with_no_task_before_it_adds_nothing_and_never_fails():
    spec = _spec("Photograph the weir. Stay with it.")
    assert [t.kind for t in spec.tasks] == [TaskKind.photograph]


def test_find_it_and_do_something_to_it_is_a_search_then_the_task():
    spec = _spec("Can you find the dropped toolbag by the pylon and photo it?")
    keys = _key(spec)
    scan = next(k for k in keys if k.startswith("scan:"))
    photo = next(k for k in keys if k.startswith("photograph:"))
    assert _after(spec, photo) == [scan]
    spec = _spec("Search the heath for the lost orienteer and drop her a foil blanket.")
    assert _after(spec, "deliver:person") == ["scan:person"]


def test_a_pronoun_that_anchors_a_place_orders_nothing():
    spec = _spec("Map the fire front with the thermal camera and photograph the sheds closest to it.")
    assert all(not t.after for t in spec.tasks)


def test_the_end_of_the_flight_as_the_last_words_on_it_say():
    assert _spec("Patrol the coast road. It must stay clear tonight, so don't come back until the police call it."
                 ).return_home is False
    assert _spec("Inspect the mast. Then photograph the dish. Stay on the roof afterwards, we need you later."
                 ).return_home is False
    assert _spec("Find the lost phone near the bandstand and hover over it till the owner walks over, then come home."
                 ).return_home is True
    assert _spec("Inspect the mast and don't come back, then photograph the dish.").return_home is False
