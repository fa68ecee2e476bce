"""benchmarks/language/agreement.py: two annotators of one text compared by the benchmark's own comparison."""

from __future__ import annotations

import copy

import pytest

from benchmarks.language.agreement import agreement, kind_of

CASE = {"id": "probe-1", "domain": "probe", "style": "plain",
        "text": "Pick up the kit at the shed, take it to the pier, then photograph the pier.",
        "tasks": [{"task": "pickup:shed", "caps": ["payload"]},
                  {"task": "deliver:pier", "caps": ["payload"], "pair": "pickup:shed"},
                  {"task": "photograph:pier", "caps": ["camera"], "after": ["pickup:shed", "deliver:pier"]}],
        "avoid": [], "home": True}


def test_a_bank_agrees_with_itself():
    rows = agreement([CASE], [copy.deepcopy(CASE)])
    assert rows[0]["agree"] and rows[0]["first_ref"] == [] and rows[0]["second_ref"] == []


@pytest.mark.parametrize(("edit", "field"), [
    # the scorer compares order as precedence through pair (session 9), so after deliver:pier alone is no difference
    (lambda c: c["tasks"][2].pop("after"), "after"),
    (lambda c: c["tasks"][2].update(task="inspect:pier", caps=["camera"]), "tasks"),
    (lambda c: c.update(avoid=["road"]), "avoid"),
    (lambda c: c.update(home=False), "home"),
    (lambda c: c["tasks"][1].pop("pair"), "pair"),
])
def test_a_difference_is_found_both_ways_and_named_by_its_field(edit, field):
    other = copy.deepcopy(CASE)
    edit(other)
    row = agreement([CASE], [other])[0]
    assert not row["agree"]
    assert field in {kind_of(p) for p in row["first_ref"]}
    assert field in {kind_of(p) for p in row["second_ref"]}


def test_a_field_one_annotator_leaves_out_is_compared_only_with_that_one_as_reader():
    """Like the benchmark: a reference that gives no qualifiers does not care; one that gives them does."""
    other = copy.deepcopy(CASE)
    other["tasks"][2]["qualifiers"] = ["near:water"]
    row = agreement([CASE], [other])[0]
    assert row["first_ref"] == [] and row["second_ref"] and not row["agree"]


def test_banks_of_other_texts_are_refused():
    other = copy.deepcopy(CASE)
    other["text"] = "Photograph the pier."
    with pytest.raises(SystemExit, match="texts differ"):
        agreement([CASE], [other])
