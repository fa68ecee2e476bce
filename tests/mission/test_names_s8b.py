"""Class names of session 8b (issue 12): plural leftovers and spelling variants of one word. Sentences of my own."""

import pytest

from app.mission.phrases import singular
from app.mission.rules import RulesInterpreter


def _classes(text: str) -> list[tuple[str, str | None]]:
    return [(t.kind.value, t.target_class) for t in RulesInterpreter().interpret(text).tasks]


def test_a_plural_the_tables_keep_as_a_lemma_is_made_singular() -> None:
    assert singular("moorings") == "mooring"
    assert singular("racks") == "rack"
    assert _classes("Check the moorings along the east pontoon.") == [("inspect", "mooring")]


@pytest.mark.parametrize("word", ["debris", "gas", "glass"])
def test_words_that_only_end_in_s_stay(word: str) -> None:
    assert singular(word) == word


@pytest.mark.parametrize("text", ["Sweep the loading bay for hot spots.", "Sweep the loading bay for hot-spots.",
                                  "Sweep the loading bay for hotspots."])
def test_an_open_or_hyphenated_spelling_of_a_listed_one_word_noun_is_that_noun(text: str) -> None:
    assert _classes(text) == [("scan", "hotspot")]


def test_a_closed_form_nobody_lists_stays_open() -> None:
    assert _classes("Photograph the lamp post by the gate.") == [("photograph", "lamp_post")]
    assert _classes("Inspect the sluice gate.") == [("inspect", "sluice_gate")]


def _tolerant(text: str) -> list[tuple[str | None, list[str]]]:
    from app.mission.reader import read
    return [(t.target_class, sorted(t.qualifiers)) for t in read(text).spec.tasks]


def test_the_tolerant_reader_keeps_a_describing_word_before_a_listed_head() -> None:
    assert _tolerant("Photograph the dead trees by the gate.") == [("tree", ["dead", "near:gate"])]
    # the strict reader already did; a sentence the strict grammar cannot read falls to the tolerant reader
    spec = RulesInterpreter().interpret("Survey plots 2 to 4. Photograph the dead hedges if there is time.")
    assert [sorted(t.qualifiers) for t in spec.tasks if t.kind.value == "photograph"] == [["dead"]]


def test_a_word_that_is_a_noun_too_names_a_kind_not_a_filter() -> None:
    assert _tolerant("Photograph the pilot boat.") == [("boat", [])]


def test_one_numbered_anchor_is_a_place_a_range_selects() -> None:
    spec = RulesInterpreter().interpret("Photograph the dented containers on berth 3.")
    assert [sorted(t.qualifiers) for t in spec.tasks] == [["dented", "on:berth"]]
    spec = RulesInterpreter().interpret("Check the insulators on pole 41.")
    assert [t.qualifiers for t in spec.tasks] == [["on:pole"]]
    spec = RulesInterpreter().interpret("Inspect the labels in racks 1 to 8.")  # session 9: the place, and the range
    assert [sorted(t.qualifiers) for t in spec.tasks] == [["in:rack", "index:1-8"]]
