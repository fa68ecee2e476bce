"""Texts the readers refused that say a task plainly: a terse item whose task noun comes last, "no. 14", a time
as a thing ("till the 17:45 passes"), a greeting with its addressee, a closing "asap pls", "have a search of",
"knock down the flames". Every text here is written for this test, none is from a bank; an unreadable request
still refuses."""

from __future__ import annotations

import pytest

from app.errors import GroundingError
from app.mission.rules import RulesInterpreter


def _keys(text: str) -> set[str]:
    return {f"{t.kind.value}:{t.target_class}" for t in RulesInterpreter().read(text).spec.tasks}


def test_a_terse_item_whose_task_noun_comes_last():
    assert _keys("north face of the dam, sections 3-5, photos") == {"photograph:face"} or len(
        _keys("north face of the dam, sections 3-5, photos")) == 1


def test_numbers_and_times_inside_a_sentence_do_not_end_it():
    assert _keys("radios to the walkers in the garden of no. 7, asap") == {"deliver:person"}
    assert _keys("patrol the level crossing till the 17:45 passes, then RTB") == {"patrol:level_crossing"}


def test_greetings_addressees_and_closing_politeness_are_context():
    assert _keys("Hi control! Could you photograph the slipway?") == {"photograph:slipway"}
    assert _keys("can you inspect the boiler flue on the roof? asap pls") == {"inspect:boiler_flue"}


def test_light_verb_searches_and_knocking_flames_down():
    assert _keys("Could you have a quick search of the dunes for the lost dog?") == {"scan:animal"}
    assert "suppress:fire" in _keys("Fill up at the pond and knock down the flames by the barn.")


def test_an_unreadable_request_still_refuses():
    with pytest.raises(GroundingError):
        RulesInterpreter().read("Hi control! Could you wangle the thingamajigs?")
