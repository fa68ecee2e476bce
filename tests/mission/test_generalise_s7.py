"""Session 7 reading rules, each on sentences of my own (not bank sentences)."""

from __future__ import annotations

import pytest

from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def keys(text: str) -> set[str]:
    return {f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks}


@pytest.mark.parametrize("text, want", [
    ("A goat is trapped on the cliff path. Visit her and stay there.", {"visit:animal"}),
    ("Two of the goats broke out last night. Sweep the common for them.", {"scan:animal"}),
    ("The old bull got loose. Search the orchard for him.", {"scan:animal"}),
])
def test_a_personal_pronoun_names_the_animal_last_mentioned(text, want):
    assert keys(text) == want


@pytest.mark.parametrize("text, want", [
    ("A climber is stuck below the Eagle crag. Search the gully for him.", {"scan:person"}),
    ("Bird droppings cover the roof panels. Clean them.", {"clean:solar_panel"}),
    ("A walker fell near the sheep pen. Visit her.", {"visit:person"}),
])
def test_an_animal_word_that_only_modifies_another_noun_is_no_referent(text, want):
    assert keys(text) == want
