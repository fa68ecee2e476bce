"""The rules interpreter: paraphrases, language features, errors that quote, speed."""

from __future__ import annotations

import statistics
import time

import pytest

from app.config import Settings
from app.errors import GroundingError
from app.mission import build_interpreter, interpret, mission_schema
from app.mission.rules import RulesInterpreter
from tests.mission.structure import load_cases, problems

RULES = RulesInterpreter()
DEV = load_cases("paraphrases_dev.json")
#: the first held-out set, less the three items studied and moved to dev (all 11 left passed when they moved)
HELD_OUT = load_cases("paraphrases_heldout.json")
#: the second held-out set, frozen before its first run (commit 7cf4345)
HELD_OUT_V2 = load_cases("paraphrases_heldout_v2.json")
#: held-out scores when each set was frozen; a regression below one fails, an improvement is welcome
HELD_OUT_FLOORS = {"paraphrases_heldout.json": (HELD_OUT, 11), "paraphrases_heldout_v2.json": (HELD_OUT_V2, 19)}


@pytest.mark.parametrize("case", DEV, ids=[c["text"][:60] for c in DEV])
def test_dev_paraphrases_give_the_expected_structure(case):
    """Every development paraphrase yields exactly its expected kinds, targets, capabilities and relations."""
    assert problems(RULES.interpret(case["text"]), case) == []


@pytest.mark.parametrize("name", sorted(HELD_OUT_FLOORS))
def test_held_out_paraphrases_score(name):
    """Each held-out set is scored, not tuned on: it may only get better."""
    cases, floor = HELD_OUT_FLOORS[name]
    passed = 0
    for case in cases:
        try:
            passed += not problems(RULES.interpret(case["text"]), case)
        except GroundingError:
            pass
    assert passed >= floor, f"{name}: {passed}/{len(cases)}"


@pytest.mark.parametrize("text, quoted", [
    ("Sing a song about the fires.", "Sing a song about the fires"),
    ("Inspect the racks and dance.", "dance"),
    ("Patrol.", "patrol"),
])
def test_what_it_cannot_parse_is_quoted(text, quoted):
    """A task whose action or object cannot be identified is an error that names the words."""
    with pytest.raises(GroundingError) as err:
        RULES.interpret(text)
    assert quoted.lower() in str(err.value).lower()


@pytest.mark.parametrize("text, task, quoted", [
    ("Inspect the racks with the purple drones.", "inspect_rack", "purple"),
    ("Visit the people that are asleep.", "visit_person", "that are asleep"),
])
def test_words_that_only_qualify_are_kept_or_named_in_warnings(text, task, quoted):
    """Issue 12: an adjunct never makes the mission fail; what is not kept is named in the warnings."""
    reading = RULES.read(text)
    assert [t.id for t in reading.spec.tasks] == [task]
    assert any(quoted in w.lower() for w in reading.warnings)


def test_counts_quantifiers_and_singulars():
    spec = RULES.interpret("Inspect both bridges, photograph the three fires, visit the nearest two people, "
                           "check every rack and photograph the table.")
    counts = {t.target_class: t.count for t in spec.tasks}
    assert counts == {"bridge": 2, "fire": 3, "person": 2, "rack": None, "table": 1}


def test_unknown_object_is_kept_as_an_open_class_for_grounding():
    """'the ladders' is no ontology class, but the map or targeted grounding may still have it."""
    (task,) = RULES.interpret("Inspect the ladders near the shed.").tasks
    assert (task.target_class, task.qualifiers) == ("ladder", ["near:shed"])


def test_named_uavs_and_explicit_points():
    spec = RULES.interpret("With BigDrone_1, visit position (12.5, 40).")
    (task,) = spec.tasks
    assert task.uavs == ["BigDrone_1"] and task.position == (12.5, 40.0) and task.target_class is None


def test_existing_ids_are_not_reused():
    spec = RULES.interpret("Inspect the racks.", existing_ids=["inspect_rack"])
    assert spec.tasks[0].id == "inspect_rack_2"


def test_scene_names_survive_for_grounding():
    """'the office' is a building by class, and keeps its name so grounding can prefer an object called so."""
    spec = RULES.interpret("Pick up the battery and deliver it to the office.", scene_classes=["box", "landing_pad"])
    names = {t.kind.value: (t.target_class, t.name) for t in spec.tasks}
    assert names == {"pickup": ("box", "battery"), "deliver": ("building", "office")}


def test_entry_points_and_schema():
    assert interpret("Scan the crop field.", settings=Settings()).tasks[0].capabilities == ["scanner"]
    assert hasattr(build_interpreter(Settings()), "interpret")
    schema = mission_schema()
    assert "tasks" in schema["properties"] and "TaskSpec" in schema["$defs"]


def test_latency_is_well_under_50_ms():
    """Median over every paraphrase, repeated (the typo corrector is cached after the first sight of a word)."""
    texts = [c["text"] for c in DEV + HELD_OUT + HELD_OUT_V2]
    timings = []
    for _ in range(3):
        for text in texts:
            start = time.perf_counter()
            try:
                RULES.interpret(text)
            except GroundingError:
                pass
            timings.append(time.perf_counter() - start)
    assert statistics.median(timings) < 0.05
    assert statistics.quantiles(timings, n=20)[-1] < 0.05  # p95
    assert max(timings) < 0.25
