"""Session 6, second round: a kind of a listed class is that class (CONVENTIONS.md, by WordNet's hypernyms)."""

from __future__ import annotations

import pytest

from app.mission import nouns
from app.mission.naming import normalise_label
from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def keys(text: str) -> list[str]:
    return sorted(f"{t.kind.value}:{t.target_class}" for t in RULES.interpret(text).tasks)


@pytest.mark.parametrize("noun, cls", [
    ("motorway", "road"), ("boulevard", "road"), ("footbridge", "bridge"), ("viaduct", "bridge"),
    ("septic_tank", "tank"), ("toolshed", "shed"), ("parapet", "wall"),
])
def test_wordnet_files_kinds_under_their_listed_class(noun, cls):
    assert nouns.listed_kind(noun) == cls


@pytest.mark.parametrize("noun", ["hut", "post", "mast", "shelf", "road", "bridge", "canopy"])
def test_resemblance_or_the_class_itself_is_no_kind(noun):
    assert nouns.listed_kind(noun) is None


def test_any_sense_counts_for_a_synonym_the_ontology_proposes():
    assert "tree" in nouns.listed_kinds("palm")  # first a hand's palm, then a tree
    assert nouns.listed_kind("palm") is None


@pytest.mark.parametrize("label, cls", [
    ("street", "road"), ("streets", "road"), ("the motorway", "road"), ("lane", "road"), ("highway", "road"),
    ("footbridge", "bridge"), ("viaduct", "bridge"), ("oaks", "tree"), ("palm", "tree"), ("pine", "tree"),
    ("hut", "building"), ("post", "post"), ("shelf", "shelf"), ("canopy", "canopy"), ("hedge", "vegetation"),
])
def test_ontology_synonyms_are_taken_when_they_are_kinds(label, cls):
    assert normalise_label(label) == cls


@pytest.mark.parametrize("text, key", [
    ("Patrol the motorway until dark.", "patrol:road"),
    ("Inspect the old viaduct.", "inspect:bridge"),
    ("Photograph the oak trees by the church.", "photograph:tree"),
    ("Inspect the septic tank behind the farmhouse.", "inspect:tank"),
    ("Check the hut by the gate.", "inspect:building"),  # session 9: a hut is a building
    ("Inspect the mast.", "inspect:mast"),
])
def test_instructions_name_kinds_by_their_listed_class(text, key):
    assert key in keys(text)
