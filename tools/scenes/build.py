"""Build the committed scenario directories: ``python -m tools.scenes build [--check] [NAME...]``.

For each scene module in ``tools.scenes.layouts`` this renders ``image.png`` and ``truth.json``,
derives ``semantic.json``, writes ``scenario.json`` (instruction, structured tasks, fleet,
events) and ``expected.json``. ``--check`` writes nothing and fails when a committed file
differs from a fresh build.

expected.json fields (what a correct system must achieve on the scene):

- ``uavs``: fleet size; ``failed_uavs``: UAVs a runtime event fails; ``operational_uavs_end``:
  UAVs still operational at the end (the denominator of "operational UAVs home").
- ``objects_per_class``: ground-truth objects per ontology class.
- ``targets_per_task``: leaf tasks each structured mission task grounds to (``ground_mission``
  on semantic.json), inserted tasks included.
- ``tasks_initial``: leaves of scenario.json's ``tasks``; ``inserted_tasks``: leaves the
  ``task_insert`` events add (``inserted_specs``: their mission-level tasks); ``tasks_total``:
  both (Table III's denominator).
- ``unreachable_objects`` / ``unreachable_tasks``: targets with no collision-free route
  from any home (flood fill on the 0.6 m-inflated grid); ``tasks_reachable`` = total minus these.
- ``runtime_events``: scheduled events; ``paper``: the paper's Table III column, for reference.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from app.domain.mission import MissionSpec
from app.domain.scenario import Scenario
from app.domain.semantic import SemanticMap
from app.mission.grounding import ground_mission
from tools.scenes.layouts import SCENE_NAMES
from tools.scenes.layouts.common import SceneDef
from tools.scenes.reach import PLANNING_CELL_M, unreachable_tasks
from tools.scenes.renderer import render, semantic_from_truth

SCENARIOS_DIR = Path(__file__).resolve().parents[2] / "scenarios"
PNG_PARAMS = [cv2.IMWRITE_PNG_COMPRESSION, 6]


def load_scene(name: str) -> SceneDef:
    return importlib.import_module(f"tools.scenes.layouts.{name}").scene()


def scenario_json(defn: SceneDef) -> dict[str, Any]:
    out: dict[str, Any] = {"name": defn.layout.name, "meters_per_pixel": defn.layout.meters_per_pixel}
    if defn.georef:
        out["georef"] = defn.georef
    out["instruction"] = defn.instruction
    if defn.scene_profile:
        out["scene_profile"] = defn.scene_profile
    out["fleet"] = defn.fleet
    out["tasks"] = defn.tasks
    if defn.avoid:
        out["avoid"] = defn.avoid
    out["return_home"] = True
    out["events"] = defn.events
    Scenario.model_validate(out)  # fail the build, not the user
    return out


def expected_json(defn: SceneDef, scenario: dict[str, Any], semantic: dict[str, Any], truth: dict[str, Any],
                  shape: tuple[int, int]) -> dict[str, Any]:
    """What a correct system must achieve; raises when the declared unreachable set is wrong."""
    model = Scenario.model_validate(scenario)
    smap = SemanticMap.model_validate(semantic)
    mpp = model.meters_per_pixel
    initial = ground_mission(MissionSpec(tasks=model.tasks or [], avoid=model.avoid), smap, fleet=model.fleet,
                             shape=shape, meters_per_pixel=mpp)
    if initial.missing:
        raise ValueError(f"{defn.layout.name}: mission names what the map lacks: {initial.missing}")
    inserted_tasks, per_task, inserted_specs = [], {k: len(v) for k, v in initial.leaves.items()}, 0
    for event in model.events:
        if event.type == "task_insert" and event.tasks:
            inserted_specs += len(event.tasks)
            grounded = ground_mission(MissionSpec(tasks=event.tasks), smap, fleet=model.fleet, shape=shape,
                                      meters_per_pixel=mpp, existing_ids=list(initial.leaves))
            inserted_tasks.extend(grounded.tasks)
            per_task.update({k: len(v) for k, v in grounded.leaves.items()})
    all_tasks = initial.tasks + inserted_tasks
    blocked = unreachable_tasks(all_tasks, smap, model.fleet, shape, mpp, model.avoid)
    coarse = unreachable_tasks(all_tasks, smap, model.fleet, shape, mpp, model.avoid, coarsen_to_m=PLANNING_CELL_M)
    if coarse != blocked:
        raise ValueError(f"{defn.layout.name}: reachability differs on the {PLANNING_CELL_M} m planning grid: "
                         f"{sorted(set(coarse) ^ set(blocked))} (widen the passages)")
    blocked_objects = sorted({t.target.object_id for t in all_tasks if t.id in blocked and t.target.object_id})
    pointless = [t.id for t in all_tasks if t.id in blocked and not t.target.object_id]
    if pointless or blocked_objects != sorted(defn.unreachable):
        raise ValueError(f"{defn.layout.name}: unreachable objects are {blocked_objects}, "
                         f"the layout declares {sorted(defn.unreachable)}; unreachable points {pointless}")
    failed = sorted({e.uav for e in model.events if e.type == "uav_failure"})
    return {
        "name": defn.layout.name,
        "image_size": truth["image_size"],
        "meters_per_pixel": mpp,
        "uavs": len(model.fleet.uavs),
        "failed_uavs": failed,
        "operational_uavs_end": len(model.fleet.uavs) - len(failed),
        "objects_per_class": dict(sorted(Counter(o["label"] for o in truth["objects"]).items())),
        "targets_per_task": per_task,
        "tasks_initial": len(initial.tasks),
        "inserted_specs": inserted_specs,
        "inserted_tasks": len(inserted_tasks),
        "tasks_total": len(all_tasks),
        "unreachable_objects": blocked_objects,
        "unreachable_tasks": sorted(blocked),
        "tasks_reachable": len(all_tasks) - len(blocked),
        "runtime_events": len(model.events),
        "paper": defn.paper,
        "notes": defn.notes,
    }


def _dumps(data: Any) -> bytes:
    return (json.dumps(data, indent=1) + "\n").encode()


def build_files(name: str) -> dict[str, bytes]:
    """Every file of one scenario directory, as bytes."""
    defn = load_scene(name)
    image, truth = render(defn.layout, None, defn.seed)
    ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), PNG_PARAMS)
    assert ok
    semantic = semantic_from_truth(truth)
    scenario = scenario_json(defn)
    expected = expected_json(defn, scenario, semantic, truth, image.shape[:2])
    return {
        "scenario.json": _dumps(scenario),
        "image.png": np.asarray(png).tobytes(),
        "truth.json": _dumps(truth),
        "semantic.json": _dumps(semantic),
        "expected.json": _dumps(expected),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.scenes", description="build the committed scenarios")
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="render and write scenarios/<name>/")
    b.add_argument("--check", action="store_true", help="compare with the committed files; write nothing")
    b.add_argument("--out", type=Path, default=SCENARIOS_DIR, help="scenarios directory")
    b.add_argument("names", nargs="*", help=f"scenes (default: all of {', '.join(SCENE_NAMES)})")
    args = parser.parse_args(argv)
    names = args.names or list(SCENE_NAMES)
    unknown = [n for n in names if n not in SCENE_NAMES]
    if unknown:
        print(f"unknown scene(s) {unknown}; known: {list(SCENE_NAMES)}", file=sys.stderr)
        return 2
    stale = []
    for name in names:
        files = build_files(name)
        directory = args.out / name
        if args.check:
            stale += [f"{name}/{f}" for f, data in files.items()
                      if not (directory / f).is_file() or (directory / f).read_bytes() != data]
            continue
        directory.mkdir(parents=True, exist_ok=True)
        for filename, data in files.items():
            (directory / filename).write_bytes(data)
        print(f"wrote {directory} ({len(files['image.png']) / 1e6:.1f} MB image)")
    if stale:
        print("stale: " + ", ".join(stale) + " (rebuild with: python -m tools.scenes build)", file=sys.stderr)
        return 1
    return 0
