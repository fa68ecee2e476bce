"""Issue 12b: the general mechanisms behind the tolerant reader, each on sentences written for these tests.

Morphology and spelling, word groups, clause structure and scoped marks; none of these sentences is in a bank.
"""

from __future__ import annotations

import pytest

from app.mission.rules import RulesInterpreter
from app.mission.tokens import _correct

RULES = RulesInterpreter()


def by_key(spec):
    return {f"{t.kind.value}:{t.target_class}": t for t in spec.tasks}


@pytest.mark.parametrize(("text", "expected"), [
    # spelling: one Damerau edit, a rare variant of a common word, the plural of a common English word
    ("Extinguish the fiers behind the barn.", {"suppress:fire"}),
    ("Map the forrest north of the lake.", {"scan:vegetation"}),
    ("Inspect the tyres on the parked trucks.", {"inspect:tyre"}),  # a part is a thing (CONVENTIONS.md, session 6)
    # word groups: people, animals and vehicles by role; a closed compound names its last part
    ("Search the gorge for a missing potholer.", {"scan:person"}),
    ("Photograph the heron by the reservoir.", {"photograph:animal"}),
    ("Put out the bonfire in the allotment.", {"suppress:fire"}),
    # 'the broken ones' are of the class last spoken of
    ("Inspect every street lamp, then photograph the broken ones.", {"inspect:street_lamp",
                                                                    "photograph:street_lamp"}),
    # a complement clause: what is checked is its subject
    ("Check whether the vents on the roof are blocked.", {"inspect:vent"}),
    # the particle of a phrasal verb after its pronoun; a dative receiver
    ("There is a small fire by the shed. Please put it out.", {"suppress:fire"}),
    # a search target named as the target
    ("Thermal payload, RTB on low battery, target is a lost climber.", {"scan:person"}),
])
def test_general_mechanisms_read_unseen_words(text, expected):
    """Each sentence uses words or constructions no table lists verbatim; the mechanism reads it."""
    assert set(by_key(RULES.interpret(text))) == expected


def test_rare_english_word_next_to_a_common_one_is_corrected_and_real_words_are_kept():
    """'forrest' (a name) is the forest misspelt; 'silo' is not a misspelt 'solo'; 'tyres' stays."""
    assert _correct("forrest", frozenset()) == "forest"
    assert _correct("silo", frozenset()) == "silo"
    assert _correct("tyres", frozenset()) == "tyres"


def test_optional_sentence_and_in_that_order_apply_to_the_tasks_they_follow():
    """'Only if there's time.' makes the previous sentence optional; 'in that order' orders the list."""
    tasks = by_key(RULES.interpret("Film the old lighthouse from the sea. Only if there's time, mind."))
    assert tasks["photograph:building"].required is False  # a lighthouse is a house: a building
    tasks = by_key(RULES.interpret("Inspect the sluice gate and photograph the weir, in that order."))
    assert tasks["photograph:weir"].after == [tasks["inspect:sluice_gate"].id]


def test_dative_delivery_and_condition_on_the_search():
    """'bring him the kit from the van' is a pickup and a delivery to him; 'if you find him' only conditions."""
    tasks = by_key(RULES.interpret("Check on the injured climber, then bring him the first-aid kit from the van."))
    assert set(tasks) == {"visit:person", "pickup:box", "deliver:person"}
    assert tasks["deliver:person"].pair_with == tasks["pickup:box"].id
    tasks = by_key(RULES.interpret("Sweep the reed beds with the thermal camera. If you spot him, hover overhead."))
    # session-9 ruling: staying with what a search finds is a visit, after the search
    assert set(tasks) == {"scan:person", "visit:person"}
    assert tasks["visit:person"].after == [tasks["scan:person"].id]


def test_filler_greetings_and_reasons_do_not_make_it_fail():
    """A task-less greeting sentence and a reason clause after an avoid zone are ignored, not errors."""
    spec = RULES.interpret("Morning, hope all is well. Could you patrol along the canal and let us know about "
                           "any boats? Keep clear of the lock, the current is strong there.")
    assert set(by_key(spec)) == {"patrol:water"}
    assert spec.avoid == ["lock"]
