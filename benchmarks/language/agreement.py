#!/usr/bin/env python3
"""How far two annotators of the same texts agree under CONVENTIONS.md, and how the reader scores against each.

    python benchmarks/language/agreement.py FIRST.json SECOND.json [--reader] [--json OUT]

Both files are banks of the same cases (same ids and texts), labelled independently. One annotator's labels are
turned into the spec a reader would return and compared with the other's by the benchmark's own comparison
(:func:`benchmarks.bench_language.problems`: classes exact, anchors and avoid zones normalised, count, qualifiers,
priority, optional and standoff compared where the reference gives them), both ways. A case agrees when neither
way finds a difference. ``--reader`` also scores the default interpreter against each annotator, against either,
and on the cases where the two agree: a reader cannot be asked to match one writer more closely than a second
careful writer does."""
from __future__ import annotations

import argparse
import json
import re
import sys
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app.domain.mission import MissionSpec, TaskKind, TaskSpec
from benchmarks.bench_language import problems


def _task_id(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.\-]", "_", key)


def spec_of(case: dict[str, Any]) -> MissionSpec:
    """The spec an exact reader would return for this annotated case (ids are the ``kind:class`` keys, made safe)."""
    tasks = []
    for t in case["tasks"]:
        kind, _, cls = t["task"].partition(":")
        tasks.append(TaskSpec.model_construct(
            id=_task_id(t["task"]), kind=TaskKind(kind), target_class=cls, object_ids=None, position=None,
            qualifiers=list(t.get("qualifiers", [])), count=t.get("count"), capabilities=list(t.get("caps", [])),
            priority=t.get("priority", 0), required=t.get("required", True),
            after=[_task_id(a) for a in t.get("after", [])],
            pair_with=_task_id(t["pair"]) if t.get("pair") else None, standoff_m=t.get("standoff_m")))
    return MissionSpec.model_construct(tasks=tasks, avoid=list(case.get("avoid", [])),
                                       return_home=case.get("home", True))


def kind_of(problem: str) -> str:
    """A difference's field: 'tasks', 'after', 'qualifiers', 'avoid', 'home', ... (for counting, not for reading)."""
    if problem.startswith("tasks "):
        return "tasks"
    if problem.startswith(("avoid", "home", "two tasks")):
        return problem.split(" ", 1)[0]
    return problem.split(": ", 1)[-1].split(" ", 1)[0]


def agreement(first: list[dict[str, Any]], second: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per case: the differences with the first as reference, with the second as reference, and whether they agree."""
    by_id = {c["id"]: c for c in second}
    if set(by_id) != {c["id"] for c in first}:
        raise SystemExit("the two banks do not hold the same case ids")
    out = []
    for a in first:
        b = by_id[a["id"]]
        if a["text"] != b["text"]:
            raise SystemExit(f"{a['id']}: the two banks' texts differ")
        ab, ba = problems(spec_of(b), a), problems(spec_of(a), b)
        out.append({"id": a["id"], "style": a.get("style"), "agree": not ab and not ba, "first_ref": ab,
                    "second_ref": ba})
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("first")
    parser.add_argument("second")
    parser.add_argument("--reader", action="store_true", help="also score the default interpreter against each")
    parser.add_argument("--json", help="write the per-case outcomes here")
    args = parser.parse_args(argv)
    first = json.loads(Path(args.first).read_text())["cases"]
    second = json.loads(Path(args.second).read_text())["cases"]
    rows = agreement(first, second)
    n = len(rows)
    agree = sum(r["agree"] for r in rows)
    one_way = sum(not r["first_ref"] for r in rows), sum(not r["second_ref"] for r in rows)
    print(f"{n} cases: the two annotators agree exactly on {agree} ({100 * agree / n:.1f} %); the second matches "
          f"the first as a reader would on {one_way[0]}, the first the second on {one_way[1]}")
    fields = Counter(f for r in rows if not r["agree"] for f in {kind_of(p) for p in r["first_ref"] + r["second_ref"]})
    print("cases differing, by field: " + ", ".join(f"{k} {v}" for k, v in fields.most_common()))
    styles = Counter(r["style"] for r in rows)
    print("agreement by style: " + "  ".join(
        f"{s} {sum(r['agree'] for r in rows if r['style'] == s)}/{styles[s]}" for s in sorted(styles)))
    if args.reader:
        from app.config import Settings
        from app.mission import build_interpreter

        interpreter = build_interpreter(Settings())
        by_id = {c["id"]: c for c in second}
        exact = Counter()
        for r, a in zip(rows, first):
            try:
                spec = interpreter.interpret(a["text"])
                ok_a, ok_b = not problems(spec, a), not problems(spec, by_id[a["id"]])
            except Exception:  # noqa: BLE001 - a refusal or a crash is simply not exact here
                ok_a = ok_b = False
            r["reader_first"], r["reader_second"] = ok_a, ok_b
            exact["first"] += ok_a
            exact["second"] += ok_b
            exact["either"] += ok_a or ok_b
            if r["agree"]:
                exact["agreed"] += ok_a
        print(f"reader exact: against the first {exact['first']}/{n}, the second {exact['second']}/{n}, either "
              f"{exact['either']}/{n}; on the {agree} cases the annotators agree on: {exact['agreed']}/{agree}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
