"""The language benchmark compares a delivery's labelled ``count`` with the things delivered (CONVENTIONS.md, session
7): the spec's ``item_count``, or one thing to each recipient. Sentences of my own."""

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.tasks import TaskKind
from app.mission.rules import RulesInterpreter
from benchmarks.bench_language import problems, stated_count


def _read(text: str) -> MissionSpec:
    return RulesInterpreter().interpret(text)


def _case(task: str, count: int) -> dict:
    return {"text": "", "tasks": [{"task": task, "count": count, "caps": ["payload"]}]}


def test_two_boxes_to_one_pad_are_a_count_of_two() -> None:
    spec = _read("Deliver two boxes to the landing pad.")
    (task,) = spec.tasks
    assert (task.kind, task.count, task.item_count) == (TaskKind.deliver, 1, 2)
    assert stated_count(task) == 2
    assert problems(spec, _case("deliver:landing_pad", 2)) == []
    assert problems(spec, _case("deliver:landing_pad", 1)) == ["deliver:landing_pad: count 2 != 1"]


def test_the_interpreter_fills_item_count_from_the_words() -> None:
    for text, n in [("Take 4 medical kits to the field hospital.", 4),
                    ("Bring a couple of radios to the ranger station.", 2),
                    ("Drop off five sandbags at the levee, then come back.", 5)]:
        (task,) = [t for t in _read(text).tasks if t.kind == TaskKind.deliver]
        assert task.item_count == n, text


def test_one_thing_to_each_of_several_recipients_counts_the_recipients() -> None:
    spec = _read("Drop a first-aid kit to the two climbers on the ledge.")
    (task,) = spec.tasks
    assert (task.count, task.item_count) == (2, 1)
    assert problems(spec, _case("deliver:person", 2)) == []


def test_other_kinds_keep_their_own_count() -> None:
    task = TaskSpec(id="s", kind=TaskKind.scan, target_class="person", count=3, item_count=None)
    assert stated_count(task) == 3
    deliver = TaskSpec(id="d", kind=TaskKind.deliver, target_class="person", count=3)
    assert stated_count(deliver) == 3
