"""A stay with a thing is a visit of it, a stay at a place no task; a stay "until" something with no return after it
is ``home`` false; "photograph anything you find" works on the search's finds (CONVENTIONS.md, session-9 and
session-11 rulings). Every text here is written for this test, none is from a bank."""

from __future__ import annotations

from tests.mission.structure import after_keys, read_spec, tasks_by_key

_spec, _key, _after = read_spec, tasks_by_key, after_keys


def test_a_stay_over_a_thing_alone_is_a_visit_of_it_not_a_refusal():
    spec = _spec("Morning, could you hover over the broken-down tractor by the cattle grid until the mechanic turns up?")
    assert set(_key(spec)) == {"visit:vehicle"}
    assert spec.return_home is False


def test_a_stay_at_a_place_is_no_task_but_keeps_the_drone_out():
    spec = _spec("Photograph the flooded car park. Then hover beside the ticket office until the warden arrives.")
    assert set(_key(spec)) == {"photograph:parking_lot"}
    assert spec.return_home is False


def test_a_return_after_the_stay_brings_it_home():
    spec = _spec("Inspect the boat ramp for damage. Then hover beside the flagpole until the tide turns, and after "
                 "that come home.")
    assert set(_key(spec)) == {"inspect:boat_ramp"} or len(spec.tasks) == 1
    assert spec.return_home is True


def test_staying_with_the_searched_for_herd_is_a_visit_after_the_search():
    spec = _spec("Search the moor for the escaped ponies and then circle above the herd till the farmer gets there.")
    assert set(_key(spec)) == {"scan:animal", "visit:animal"}
    assert _after(spec, "visit:animal") == ["scan:animal"]
    assert spec.return_home is False


def test_staying_where_a_delivery_went_is_no_new_visit():
    spec = _spec("Take the sample kit to the research boat at the jetty. Then hover over the research boat until "
                 "they wave.")
    assert "visit:boat" not in _key(spec)


def test_hold_overhead_and_wait_with_him_after_a_delivery_to_people():
    spec = _spec("flare drop to the stuck kayakers under the cliff, then hold overhead")
    assert set(_key(spec)) == {"deliver:person", "visit:person"}
    assert _after(spec, "visit:person") == ["deliver:person"]
    spec = _spec("Deliver the spare battery to the surveyor at the trig point. Then wait with him until he is done.")
    assert set(_key(spec)) == {"deliver:person", "visit:person"}
    assert spec.return_home is False


def test_hold_on_station_is_no_return():
    assert _spec("patrol the car park fence till midnight then hold on station").return_home is False


def test_anything_you_find_is_what_the_search_sought():
    spec = _spec("Sweep the beach for stray drums with the zoom camera, and photograph anything you find.")
    assert set(_key(spec)) == {"scan:drum", "photograph:drum"}
    assert _after(spec, "photograph:drum") == ["scan:drum"]
    assert _key(spec)["photograph:drum"].qualifiers == []
    spec = _spec("Could you scan the runway for loose debris and pick up any you spot?")
    assert set(_key(spec)) == {"scan:debris", "pickup:debris"}
    assert _after(spec, "pickup:debris") == ["scan:debris"]


def test_staying_with_what_a_patrol_turns_up_is_a_visit_after_the_patrol():
    spec = _spec("Patrol the reservoir fence after dark. If you see anyone, hover over them until the warden arrives.")
    assert set(_key(spec)) == {"patrol:fence", "visit:person"}
    assert _after(spec, "visit:person") == ["patrol:fence"]
    assert spec.return_home is False


def test_hover_over_anyone_you_find_is_a_visit_of_the_search_finds():
    spec = _spec("Sweep the car park for anyone sleeping rough with the thermal camera, then hover over anyone you find "
                 "until the outreach van gets there.")
    assert set(_key(spec)) == {"scan:person", "visit:person"}
    assert _after(spec, "visit:person") == ["scan:person"]


def test_a_condition_on_what_an_inspection_shows_orders_and_filters_the_task():
    spec = _spec("Could you look closely at the weather vane on the church roof, and if it's broken, photograph it?")
    tasks = _key(spec)
    assert len(tasks) == 2
    photo = next(t for k, t in tasks.items() if k.startswith("photograph:"))
    assert photo.qualifiers == ["damaged"]
    assert photo.after == [next(t.id for k, t in tasks.items() if k.startswith("inspect:"))]


def test_a_search_whose_place_comes_first_is_read_not_refused():
    spec = _spec("Please search beneath the jetty for the missing swimmer with the thermal camera.")
    tasks = _key(spec)
    assert set(tasks) == {"scan:person"}
    assert "near:jetty" in tasks["scan:person"].qualifiers


def test_each_one_you_find_is_one_search_and_the_task_on_its_finds():
    spec = _spec("Survey the vineyard for broken posts and photograph each one you find.")
    assert set(_key(spec)) == {"scan:post", "photograph:post"}
    assert _after(spec, "photograph:post") == ["scan:post"]
    spec = _spec("Search the marsh for the stranded walkers, then drop a radio to each one you find.")
    assert set(_key(spec)) == {"scan:person", "deliver:person"}


def test_until_that_belongs_to_another_task_says_nothing_of_the_return():
    spec = _spec("Check on the hikers sitting at the trailhead, then patrol the track until the ranger arrives.")
    assert spec.return_home is True
    assert _spec("Keep watch along the promenade till sunset.").return_home is True


def test_stay_put_and_charging_after_the_return_are_no_tasks():
    spec = _spec("Inspect the shelf brackets in aisle 3, and if you see any loose, mark them and stay put until the "
                 "fitter comes.")
    assert {k.split(":")[0] for k in _key(spec)} == {"inspect", "visit"}
    assert spec.return_home is False
    spec = _spec("Photograph the collapsed wall on the canal path. Then come back and charge up.")
    assert len(spec.tasks) == 1 and spec.return_home is True
