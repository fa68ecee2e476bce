"""Issue 12: instructions as operators write them; adjuncts kept or named, scoped order, one capability table.

The sentences here are written for these tests (not taken from the language bank's test split).
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.domain.fleet import UAV, capability_warning, normalise_capability
from app.errors import GroundingError, InputError
from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def keys(spec):
    return {t.id: f"{t.kind.value}:{t.target_class}" for t in spec.tasks}


def by_key(spec):
    return {f"{t.kind.value}:{t.target_class}": t for t in spec.tasks}


def test_adjuncts_become_capability_qualifier_and_standoff():
    """An instrument is a capability, a place a qualifier, a distance a standoff [m]; nothing fails."""
    spec = RULES.interpret("Hello! Could you please scan the old warehouse with the FLIR camera for anyone "
                           "trapped, and photograph the water tower from 12 metres away? Thanks!")
    tasks = by_key(spec)
    assert set(tasks) == {"scan:person", "photograph:water_tower"}
    assert tasks["scan:person"].capabilities == ["thermal_camera"]
    assert set(tasks["scan:person"].qualifiers) == {"trapped", "in:warehouse"}
    assert tasks["photograph:water_tower"].standoff_m == 12.0


def test_a_new_sentence_does_not_inherit_then():
    """'then' binds the clauses it joins; the next sentence starts unordered unless its words say so."""
    spec = RULES.interpret("Search the meadow for the missing walkers, then drop a radio to each of them. "
                           "Photograph the two damaged barns.")
    tasks = by_key(spec)
    names = keys(spec)
    assert [names[a] for a in tasks["deliver:person"].after] == ["scan:person"]
    done = tasks["photograph:damaged_structure"]  # a damaged barn: a barn is a building (session 9)
    assert done.after == [] and done.count == 2


def test_once_the_fire_is_out_refers_to_the_suppression():
    spec = RULES.interpret("Fill up at the reservoir and put out the fire by the barn. "
                           "Once the fire is out, photograph the barn.")
    tasks = by_key(spec)
    names = keys(spec)
    assert names[tasks["suppress:fire"].pair_with] == "collect_water:water"
    assert [names[a] for a in tasks["photograph:building"].after] == ["suppress:fire"]


def test_exceptions_ranges_and_hyponyms():
    spec = RULES.interpret("Inspect all the tanks except the empty ones, clean panels 3 to 7 and photograph "
                           "the kayaks near the jetty.")
    tasks = by_key(spec)
    assert tasks["inspect:tank"].qualifiers == ["not:empty"]
    assert tasks["clean:solar_panel"].qualifiers == ["index:3-7"]
    assert "photograph:boat" in tasks


def test_returns_phrased_otherwise():
    assert RULES.interpret("Check the gauges, then fly back to where you started.").return_home is True
    assert RULES.interpret("Patrol the fence and hover over the gate until relieved.").return_home is False


def test_an_unknown_noun_naming_a_thing_stays_a_class():
    (task,) = RULES.interpret("Hi, could you inspect the grain silo for rust, please?").tasks
    assert (task.kind.value, task.target_class) == ("inspect", "grain_silo")


def test_an_unreadable_task_in_a_run_is_an_error_naming_the_words():
    with pytest.raises(GroundingError) as err:
        RULES.interpret("Please wibble the florps near the pond.")
    assert "wibble" in str(err.value) and "florps" in str(err.value)


@pytest.mark.parametrize("written, name", [
    ("Medical kit", "payload"), ("winch", "payload"), ("cargo hook", "payload"), ("gripper", "payload"),
    ("FLIR", "thermal_camera"), ("IR", "thermal_camera"), ("thermal", "thermal_camera"),
    ("sprayer", "water_tank"), ("bucket", "water_tank"), ("water tank", "water_tank"), ("camera", "camera"),
])
def test_fleet_capabilities_normalise_through_one_table(written, name):
    assert normalise_capability(written) == name
    assert UAV(id="U1", position=(0.0, 0.0), capabilities=[written]).capabilities == [name]


def test_an_unknown_fleet_capability_is_a_warning_with_a_did_you_mean():
    uav = UAV(id="U1", position=(0.0, 0.0), capabilities=["camra", "payload"])
    assert uav.capabilities == ["camra", "payload"]  # kept, never silently dropped
    (warning,) = uav.capability_warnings()
    assert "camra" in warning and "did you mean 'camera'" in warning
    assert capability_warning("scanner") is None


_VOCABULARY = (
    "the a and then inspect photograph survey drop deliver pick up fire fires people person with from to near "
    "in on except rows 2 to 5 IR thermal camera lidar please could you metres 10 m away once is out after before "
    "return home stay on station avoid smoke boat kayak hiker vineyard silo glorp frobnicate , . ; : ? ! ' - "
    "each of them it its their every all both two three half dozen for anyone trapped until relieved so that"
)
WORDS = st.sampled_from(_VOCABULARY.split())


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.lists(WORDS, max_size=30).map(" ".join), st.text(max_size=120)))
def test_random_english_never_raises_anything_but_a_domain_error(text):
    """Fuzz (issue 12): any text gives a spec or a GroundingError/InputError, never a traceback."""
    try:
        RULES.interpret(text)
    except (GroundingError, InputError):
        pass
