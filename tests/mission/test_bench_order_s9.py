"""The language benchmark compares order as precedence (CONVENTIONS.md, session 9): two labellings that make the
same tasks wait for the same others are the same order, whether a pair's member lists the earlier task itself or
follows it through its pair. Sentences of my own."""

from app.domain.mission import MissionSpec
from app.mission.rules import RulesInterpreter
from benchmarks.bench_language import precedence, problems

TEXT = "Photograph the gate, then pick up the toolbox from the shed and bring it to the office."


def _spec() -> MissionSpec:
    return RulesInterpreter().interpret(TEXT)


def _case(deliver_after: list[str]) -> dict:
    return {"text": TEXT, "tasks": [
        {"task": "photograph:gate", "caps": ["camera"]},
        {"task": "pickup:box", "caps": ["payload"], "after": ["photograph:gate"]},
        {"task": "deliver:building", "caps": ["payload"], "after": deliver_after, "pair": "pickup:box"}]}


def test_precedence_follows_after_and_pair_through_each_other() -> None:
    order = precedence({"p": {"a"}, "d": {"p"}, "a": set(), "z": {"d", "a"}})
    assert order == {"p": {"a"}, "d": {"p", "a"}, "a": set(), "z": {"a", "p", "d"}}


def test_a_cycle_does_not_loop_and_a_task_never_follows_itself() -> None:
    assert precedence({"a": {"b"}, "b": {"a"}}) == {"a": {"b"}, "b": {"a"}}


def test_earlier_task_on_both_members_or_on_the_pickup_alone_is_one_order() -> None:
    spec = _spec()
    pickups = [t for t in spec.tasks if t.kind.value == "pickup"]
    assert pickups and pickups[0].after, "the reader orders the pickup after the photograph"
    for deliver_after in (["photograph:gate"], ["photograph:gate", "pickup:box"], []):
        wrong = [p for p in problems(spec, _case(deliver_after)) if " after " in p]
        assert wrong == [], (deliver_after, wrong)


def test_a_missing_order_is_still_a_difference() -> None:
    case = _case([])
    case["tasks"][1]["after"] = []
    wrong = [p for p in problems(_spec(), case) if " after " in p]
    assert wrong and wrong[0].startswith("pickup:box: after")
