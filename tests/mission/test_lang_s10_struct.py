"""Tasks the readers lost: light verbs new writers use ("have a peek at", "take a snap of") and requests said in
the passive ("the gatehouse must be checked too"). Every text here is written for this test, none is from a
bank."""

from __future__ import annotations

from app.mission.rules import RulesInterpreter
from app.mission.telegraphic import passive_requests


def _keys(text: str) -> set[str]:
    return {f"{t.kind.value}:{t.target_class}" for t in RulesInterpreter().read(text).spec.tasks}


def _kinds(text: str) -> list[str]:
    return [t.kind.value for t in RulesInterpreter().read(text).spec.tasks]


def test_peeks_and_snaps_are_inspections_and_photographs():
    assert _keys("Map the allotments with the lidar and then have a quick peek at the greenhouse roof.") == {
        "scan:allotment", "inspect:roof"}
    assert _kinds("Could you read the gas meter, and if possible take a snap of the boiler house?") == [
        "inspect", "photograph"]
    assert _keys("Please peek at the drain covers behind the cafe.") == {"inspect:drain_cover"}


def test_a_modal_passive_is_the_request_it_words():
    assert passive_requests("Map the quarry. The haul road must be checked too.") == (
        "Map the quarry. Check the haul road too.")
    assert passive_requests("The slipway should also be photographed.") == "Photograph the slipway."
    assert passive_requests("The road must be closed.") == "The road must be closed."  # no task verb: unchanged
    assert _kinds("Survey the quarry floor. The haul road must be checked too.") == ["scan", "inspect"]


def test_a_bare_each_stands_for_the_things_named_before_it():
    from app.mission.telegraphic import each_as_them
    assert each_as_them("Inspect the gates and take a few photos of each.") == (
        "Inspect the gates and take a few photos of them.")
    assert each_as_them("Photograph each one from 10 m.") == "Photograph each one from 10 m."  # a standoff follows
    assert _kinds("Check the flood barriers along the quay and take some photos of each, thanks") == [
        "inspect", "photograph"]


def test_an_opening_interjection_or_a_statement_with_an_unknown_noun_is_context_not_a_refusal():
    from app.mission.segmentation import is_request
    assert not is_request("ugh, the gulls are back.") and not is_request("Hi team, landslip just hit.")
    assert not is_request("lol the goats have eaten the fence again.")
    assert is_request("wangle the thingamajigs")  # an unknown word before its object may be the action
    assert _kinds("omg the van got stuck lol. can u photograph the gate at the depot? ta") == ["photograph"]
