"""Comparing a mission spec with an expected task structure (kinds, targets, capabilities,
precedence, pairs, avoid zones; counts, qualifiers, priority, optionality and standoff when given).

A task is named ``kind:class`` (the class normalised; ``position`` for an explicit point), so
ids, which the interpreter chooses freely, never matter.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from app.domain.mission import MissionSpec, TaskSpec
from app.domain.ontology import normalise_label

DATA = Path(__file__).parent / "data"
OPTIONAL_FIELDS = {"count": "count", "priority": "priority", "required": "required", "standoff_m": "standoff_m"}


def task_key(task: TaskSpec) -> str:
    if task.target_class is not None:
        return f"{task.kind.value}:{normalise_label(task.target_class)}"
    if task.position is not None:
        return f"{task.kind.value}:position"
    return f"{task.kind.value}:{','.join(task.object_ids or [])}"


def problems(spec: MissionSpec, case: dict[str, Any]) -> list[str]:
    """What differs between ``spec`` and the expected structure ``case`` (empty when they agree)."""
    found: list[str] = []
    keys = {t.id: task_key(t) for t in spec.tasks}
    by_key = {task_key(t): t for t in spec.tasks}
    if len(by_key) != len(spec.tasks):
        found.append(f"two tasks with the same kind and class: {sorted(keys.values())}")
    expected = {t["task"]: t for t in case["tasks"]}
    if set(by_key) != set(expected):
        found.append(f"tasks {sorted(by_key)} != expected {sorted(expected)}")
    for key, want in expected.items():
        got = by_key.get(key)
        if got is None:
            continue
        if sorted(got.capabilities or []) != sorted(want.get("caps", [])):
            found.append(f"{key}: capabilities {got.capabilities} != {want.get('caps', [])}")
        if sorted(keys.get(a, a) for a in got.after) != sorted(want.get("after", [])):
            found.append(f"{key}: after {sorted(keys.get(a, a) for a in got.after)} != {sorted(want.get('after', []))}")
        pair = keys.get(got.pair_with) if got.pair_with else None
        if pair != want.get("pair"):
            found.append(f"{key}: pair {pair} != {want.get('pair')}")
        if "qualifiers" in want and sorted(got.qualifiers) != sorted(want["qualifiers"]):
            found.append(f"{key}: qualifiers {got.qualifiers} != {want['qualifiers']}")
        for name, attr in OPTIONAL_FIELDS.items():
            if name in want and getattr(got, attr) != want[name]:
                found.append(f"{key}: {name} {getattr(got, attr)} != {want[name]}")
    if sorted(normalise_label(a) for a in spec.avoid) != sorted(case.get("avoid", [])):
        found.append(f"avoid {spec.avoid} != {case.get('avoid', [])}")
    if spec.return_home != case.get("home", True):
        found.append(f"return_home {spec.return_home} != {case.get('home', True)}")
    return found


def load_cases(name: str) -> list[dict[str, Any]]:
    return json.loads((DATA / name).read_text())["cases"]
