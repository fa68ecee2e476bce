"""Robustness run (issue 14): random runtime-event sequences flown on the emulator, each run audited.

Every sequence picks a scene (a built-in scenario, the highway-crash scene of the issue, or a random
open field with buildings, precedence and a pickup-delivery pair), plans it, and flies it at speedup 0
with 1-5 random events (failures, battery drops, restores, structured insertions, cancellations,
recalls). Per run it checks, independently of the supervisor (:mod:`app.execution.audit`): no
constraint violation in the executed timeline or the report, every service started when the validated
plan in force scheduled it (one timeline), no unreported repeated work, every task done, cancelled or
deferred with a reason the final residual planner derived, no reachable task left undone (deferred
only because a search's time limit ended), every operational UAV home. Runs in parallel processes;
solver limits come from settings (small by default here).

    python -m app.cli bench robustness --sequences 1000 --seed 0 [--workers 2] [--json] [--rows runs.jsonl]

``--seed s`` picks the block of sequence seeds s x 1,000,000 + k; run k of seed 0 is ``run_sequence(k)``.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import random
import statistics
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(ROOT))

from app.config import Settings
from app.domain.events import EVENT_ADAPTER, Event
from app.domain.fleet import UAV, Fleet
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.plan import DeferReason, Plan
from app.domain.semantic import SemanticMap, SemanticObject
from app.domain.tasks import Task, TaskTarget
from app.errors import ConflictError, NotFoundError
from app.execution.audit import FlightLog, audit_run
from app.execution.report import ExecutionReport
from app.execution.runtime_events import CheckedEvent
from app.execution.supervisor import ExecutionSupervisor, MissionContext
from app.fleet.emulator import MissionEmulator
from app.mission.grounding import ground_mission
from app.mission.rules import RulesInterpreter
from app.perception.occupancy import semantic_to_grid
from app.planner.session import Grids
from app.services.pipeline import build_grids, plan_tasks, planner_config, scene_mission, scene_semantic_map
from app.services.scenarios import load_scenario

BUILTIN = sorted(p.name for p in (ROOT / "scenarios").iterdir() if (p / "scenario.json").is_file())
DERIVED = {r.value for r in DeferReason}
EVENT_WEIGHTS = {"uav_failure": 3, "battery_update": 3, "task_insert": 3, "task_cancel": 2, "return_home": 2,
                 "uav_restore": 2}


def bench_settings(**overrides: Any) -> Settings:
    """Small solver limits: a run is a few replans, each well under a second."""
    base = dict(solver_time_limit_s=0.5, replan_time_limit_s=0.15, solver_deterministic=True)
    base.update(overrides)
    return Settings(**base)


@dataclass
class Scene:
    name: str
    semantic_map: SemanticMap
    shape: tuple[int, int]
    mpp: float
    fleet: Fleet
    tasks: list[Task]
    grids: Grids


# --- scenes ------------------------------------------------------------------------------------------


def _box(oid: str, label: str, mpp: float, x0: float, y0: float, x1: float, y1: float) -> SemanticObject:
    px = [v / mpp for v in (x0, y0, x1, y1)]
    return SemanticObject(id=oid, label=label, bbox=tuple(px),
                          polygon=[(px[0], px[1]), (px[2], px[1]), (px[2], px[3]), (px[0], px[3])],
                          centroid=((x0 + x1) / 2, (y0 + y1) / 2))


def _grids(semantic_map: SemanticMap, shape: tuple[int, int], mpp: float, settings: Settings) -> Grids:
    return build_grids(semantic_to_grid(semantic_map, shape=shape, meters_per_pixel=mpp), settings)


def builtin_scene(name: str, settings: Settings) -> Scene:
    loaded = load_scenario(ROOT / "scenarios" / name)
    sc = loaded.scenario
    semantic_map = scene_semantic_map(loaded, settings)
    spec = scene_mission(loaded, settings, semantic_map)
    raw = semantic_to_grid(semantic_map, shape=loaded.grid_shape, meters_per_pixel=sc.meters_per_pixel,
                           avoid=spec.avoid)
    grounded = ground_mission(spec, semantic_map, fleet=sc.fleet, shape=loaded.grid_shape,
                              meters_per_pixel=sc.meters_per_pixel)
    return Scene(name, semantic_map, loaded.grid_shape, sc.meters_per_pixel, sc.fleet, list(grounded.tasks),
                 build_grids(raw, settings))


def highway_scene(settings: Settings) -> Scene:
    """The issue's repro shape: a crash on a highway, a burning car, vehicles to photograph only once
    the fire is out, water from a pond; two tankers and two scouts."""
    mpp, shape = 0.5, (80, 160)  # 80 m x 40 m
    objects = [
        _box("road_1", "road", mpp, 0, 16, 80, 24),
        _box("vehicle_1", "vehicle", mpp, 20, 17, 24, 19), _box("vehicle_2", "vehicle", mpp, 34, 21, 38, 23),
        _box("vehicle_3", "vehicle", mpp, 46, 17, 50, 19), _box("vehicle_4", "vehicle", mpp, 60, 21, 64, 23),
        _box("fire_1", "fire", mpp, 52, 17, 54, 19),
        _box("pond", "water", mpp, 8, 30, 16, 36),
    ]
    semantic_map = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp, objects=objects)
    fleet = Fleet(reserve=0.2, uavs=[
        UAV(id="Scout_1", capabilities=["camera"], position=(12, 4), speed_mps=4.0, energy_per_m=0.002),
        UAV(id="Scout_2", capabilities=["camera"], position=(16, 4), speed_mps=4.0, energy_per_m=0.002),
        UAV(id="Tanker_1", capabilities=["water_tank"], position=(4, 4), speed_mps=3.0, energy_per_m=0.003),
        UAV(id="Tanker_2", capabilities=["water_tank"], position=(8, 4), speed_mps=3.0, energy_per_m=0.003),
    ])
    spec = MissionSpec(tasks=[
        TaskSpec(id="collect_water", kind="collect_water", object_ids=["pond"], priority=8),
        TaskSpec(id="suppress_fire", kind="suppress", target_class="fire", pair_with="collect_water",
                 standoff_m=3.0, priority=9),
        TaskSpec(id="photograph_vehicle", kind="photograph", target_class="vehicle", after=["suppress_fire"],
                 standoff_m=2.0, priority=5),
    ])
    grounded = ground_mission(spec, semantic_map, fleet=fleet, shape=shape, meters_per_pixel=mpp)
    return Scene("highway", semantic_map, shape, mpp, fleet, list(grounded.tasks),
                 _grids(semantic_map, shape, mpp, settings))


def free_point(rng: random.Random, grids: Grids) -> tuple[float, float]:
    """A random point [m] whose surroundings (1.5 m, less on small indoor maps) are free on the inflated grid."""
    rows, cols = grids.fine.shape
    res = grids.fine.resolution_m
    margin_m = min(1.5, 0.04 * min(rows, cols) * res)
    for _ in range(500):
        x, y = rng.uniform(margin_m, cols * res - margin_m), rng.uniform(margin_m, rows * res - margin_m)
        if all(grids.fine.code_at((x + dx, y + dy)) == 0 for dx in (-margin_m, 0, margin_m) for dy in (-margin_m, 0, margin_m)):
            return round(x, 2), round(y, 2)
    raise RuntimeError("no free point on the scene")


def random_scene(rng: random.Random, settings: Settings) -> Scene:
    """An open field with buildings, 2-5 UAVs homed along the top edge, 4-12 point tasks with random
    precedence, scanner-only work and a pickup-delivery pair."""
    mpp = 0.5
    width, height = rng.randint(30, 60), rng.randint(30, 50)
    shape = (int(height / mpp), int(width / mpp))
    objects = []
    for k in range(rng.randint(0, 4)):
        x0, y0 = rng.uniform(5, width - 12), rng.uniform(10, height - 10)
        objects.append(_box(f"building_{k + 1}", "building", mpp, x0, y0, x0 + rng.uniform(3, 8), y0 + rng.uniform(3, 8)))
    semantic_map = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp, objects=objects)
    grids = _grids(semantic_map, shape, mpp, settings)
    n_uavs = rng.randint(2, 5)
    uavs = []
    for k in range(n_uavs):
        caps = ["camera"] + (["payload"] if k == 0 or rng.random() < 0.3 else []) + (["scanner"] if rng.random() < 0.4 else [])
        uavs.append(UAV(id=f"U{k + 1}", capabilities=caps, position=(2.0 + 3.0 * k, 2.0), battery=rng.uniform(0.7, 1.0),
                        speed_mps=rng.uniform(2.0, 5.0), energy_per_m=rng.uniform(0.002, 0.005),
                        payload_kg=2.0 if "payload" in caps else 0.0, altitude_m=5.0))
    fleet = Fleet(reserve=rng.choice([0.15, 0.2]), uavs=uavs)
    scanner = any("scanner" in u.capabilities for u in uavs)
    tasks: list[Task] = []
    for k in range(rng.randint(4, 12)):
        caps = ["scanner"] if scanner and rng.random() < 0.2 else ["camera"]
        after = [t.id for t in tasks if rng.random() < 0.12]
        tasks.append(Task(id=f"look.{k + 1}", parent="look", kind="inspect", target=TaskTarget(position=free_point(rng, grids)),
                          capabilities=caps, service_time_s=rng.uniform(1.0, 5.0), after=after))
    if rng.random() < 0.7:
        tasks.append(Task(id="pick.1", parent="pick", kind="pickup", target=TaskTarget(position=free_point(rng, grids)),
                          capabilities=["payload"], payload_kg=1.0))
        tasks.append(Task(id="drop.1", parent="drop", kind="deliver", target=TaskTarget(position=free_point(rng, grids)),
                          capabilities=["payload"], payload_kg=1.0, pair="pick.1"))
    return Scene(f"random_{width}x{height}", semantic_map, shape, mpp, fleet, tasks, grids)


# --- events ------------------------------------------------------------------------------------------


def random_events(rng: random.Random, scene: Scene, plan: Plan) -> list[Event]:
    """1-5 events spread over the first 80 % of the planned makespan."""
    horizon = max(plan.makespan_s, 5.0) * 0.8
    times = sorted(round(rng.uniform(0.5, horizon), 2) for _ in range(rng.randint(1, 5)))
    ids = [u.id for u in scene.fleet.uavs]
    failed: set[str] = {u.id for u in scene.fleet.uavs if not u.operational}
    task_ids = [t.id for t in scene.tasks]
    out: list[dict[str, Any]] = []
    for k, t in enumerate(times):
        kind = rng.choices(list(EVENT_WEIGHTS), weights=list(EVENT_WEIGHTS.values()))[0]
        alive = [u for u in ids if u not in failed]
        if kind == "uav_restore" and not failed:
            kind = "battery_update"
        if kind in ("uav_failure", "battery_update", "return_home") and len(alive) <= 1:
            kind = "task_insert"
        if kind == "uav_failure":
            uav = rng.choice(alive)
            failed.add(uav)
            out.append({"type": kind, "uav": uav, "t": t})
        elif kind == "battery_update":
            out.append({"type": kind, "uav": rng.choice(alive), "battery": round(rng.uniform(0.12, 0.6), 3), "t": t})
        elif kind == "uav_restore":
            uav = rng.choice(sorted(failed))
            failed.discard(uav)
            out.append({"type": kind, "uav": uav, "t": t,
                        **({"battery": round(rng.uniform(0.5, 1.0), 3)} if rng.random() < 0.5 else {})})
        elif kind == "return_home":
            out.append({"type": kind, "uav": rng.choice(alive), "t": t})
        elif kind == "task_cancel":
            out.append({"type": kind, "task": rng.choice(task_ids), "t": t})
        else:
            out.append({"type": "task_insert", "t": t, "tasks": _insert_specs(rng, scene, k)})
            task_ids.extend(s["id"] for s in out[-1]["tasks"])
    return [EVENT_ADAPTER.validate_python(e) for e in out]


def _insert_specs(rng: random.Random, scene: Scene, k: int) -> list[dict[str, Any]]:
    caps = sorted({c for u in scene.fleet.uavs for c in u.capabilities})
    specs = [{"id": f"ins{k}_look", "kind": "inspect", "position": list(free_point(rng, scene.grids)),
              "capabilities": [rng.choice(caps)], "priority": rng.randint(0, 10)}]
    if any(u.payload_kg >= 1.0 for u in scene.fleet.uavs) and rng.random() < 0.4:
        specs += [{"id": f"ins{k}_pick", "kind": "pickup", "position": list(free_point(rng, scene.grids)),
                   "payload_kg": 1.0, "priority": 6},
                  {"id": f"ins{k}_drop", "kind": "deliver", "position": list(free_point(rng, scene.grids)),
                   "payload_kg": 1.0, "pair_with": f"ins{k}_pick", "priority": 6}]
    if rng.random() < 0.3:
        specs[0]["after"] = [rng.choice([t.id for t in scene.tasks])]
    return specs


# --- one run -----------------------------------------------------------------------------------------


class OperatorSupervisor(ExecutionSupervisor):
    """Refuses an event the mission no longer accepts (the UAV already failed, the task already done),
    as the HTTP API answers 409, and flies on."""

    refused: list[str]

    def check(self, event: Event) -> CheckedEvent | None:  # type: ignore[override]
        try:
            return super().check(event)
        except (ConflictError, NotFoundError) as exc:
            self.__dict__.setdefault("refused", []).append(f"{event.type}: {exc}")
            return None

    async def apply(self, checked: CheckedEvent | None) -> None:
        if checked is not None:
            cpu0 = time.process_time()
            await super().apply(checked)
            # CPU time of the event's replan(s), next to the report's wall-time latency (shared cores)
            self.__dict__.setdefault("cpu_s", []).append(round(time.process_time() - cpu0, 4))


async def fly(scene: Scene, plan: Plan, events: list[Event], settings: Settings) -> tuple[ExecutionReport, list[str], int, Any]:
    """Fly ``plan`` with ``events``; the report, the audit's violations (timeline included) and repeated
    work, the supervisor."""
    ctx = MissionContext(name=scene.name, semantic_map=scene.semantic_map, shape=scene.shape,
                         meters_per_pixel=scene.mpp, grids=scene.grids, fleet=scene.fleet, tasks=list(scene.tasks),
                         planner=planner_config(settings), interpreter=RulesInterpreter())
    backend = MissionEmulator(scene.fleet, step_s=settings.emulator_step_s, speedup=0.0)
    log = FlightLog()
    backend.subscribe(log)
    supervisor = OperatorSupervisor(ctx, backend, settings=settings, on_plan_installed=log.plan_installed)
    report = await supervisor.run(plan, fleet=scene.fleet, tasks=list(scene.tasks), events=events)
    audit = audit_run(log, tasks=ctx.tasks, fleet=scene.fleet, applied_events=report.events,
                      cancelled=supervisor.state.cancelled)
    # a service started off the validated schedule is a breach of the one timeline, with or without
    # a constraint it happens to break
    return report, [*audit.violations, *audit.timeline], audit.repeated_work, supervisor


def pick_scene(rng: random.Random, settings: Settings, cache: dict[str, tuple[Scene, Plan]]) -> tuple[Scene, Plan]:
    """Half the runs on a built-in scene or the highway scene (planned once per process), half on a random one."""
    if rng.random() < 0.5:
        name = rng.choice([*BUILTIN, "highway"])
        if name not in cache:
            scene = highway_scene(settings) if name == "highway" else builtin_scene(name, settings)
            outcome, violations = plan_tasks(name=name, fleet=scene.fleet, tasks=scene.tasks, grids=scene.grids,
                                             settings=settings)
            assert not violations, violations
            cache[name] = (scene, outcome.plan)
        return cache[name]
    scene = random_scene(rng, settings)
    outcome, violations = plan_tasks(name=scene.name, fleet=scene.fleet, tasks=scene.tasks, grids=scene.grids,
                                     settings=settings)
    assert not violations, violations
    return scene, outcome.plan


_CACHE: dict[str, tuple[Scene, Plan]] = {}


def run_sequence(seed: int, settings: Settings | None = None) -> dict[str, Any]:
    """One random sequence: the per-run figures and every failed check (empty ``problems`` = clean)."""
    settings = settings or bench_settings()
    rng = random.Random(seed)
    t0 = time.perf_counter()
    scene, plan = pick_scene(rng, settings, _CACHE)
    events = random_events(rng, scene, plan)
    report, audit_violations, audit_repeats, supervisor = asyncio.run(fly(scene, plan, events, settings))
    not_derived = {t: why for t, why in report.unfinished.items() if why not in DERIVED}
    problems = [*report.violations, *audit_violations]
    timeline = sum(v.startswith("timeline [") for v in audit_violations)
    # reachable work left undone: only the search's time limit stood in its way (every other reason says
    # the fleet cannot do it: no path, no capable UAV, not enough energy, a predecessor that cannot be done)
    reachable_left = [t for t, why in report.unfinished.items() if why == DeferReason.over_time_limit.value]
    problems += [f"reachable {t} not done: {DeferReason.over_time_limit.value}" for t in reachable_left]
    if audit_repeats > report.repeated_work:
        problems.append(f"unreported repeated work: audit {audit_repeats}, report {report.repeated_work}")
    # a service may start again only after the replan said it had to be abandoned (its UAV could not
    # finish it and still get home); any other restart is the silent restart of the issue
    restarts = sum("counted as repeated work" in n for n in report.notes)
    abandoned = sum("cannot afford to finish" in n for n in report.notes)
    patient = sum("replanned with the planning search's stopping rule" in n for n in report.notes)
    if restarts > abandoned:
        problems.append(f"{restarts - abandoned} service(s) restarted by a replan")
    problems += [f"unfinished {t}: {why} (no derived deferral)" for t, why in not_derived.items()]
    not_home = report.operational_uavs - report.operational_uavs_home
    if not_home:
        problems.append(f"{not_home} operational UAV(s) not home")
    return {
        "seed": seed, "scene": scene.name, "events": [e.type for e in events],
        "applied": [e["type"] for e in report.events if e.get("installed") is not None and "rejected" not in e],
        "refused": len(getattr(supervisor, "refused", [])),
        "violations": len(report.violations) + len(audit_violations) - timeline, "timeline": timeline,
        "reachable_not_done": len(reachable_left),
        "repeated": report.repeated_work, "unreported_repeats": max(audit_repeats - report.repeated_work, 0),
        "abandoned": abandoned, "patient_replans": patient,
        "unfinished_no_reason": len(not_derived), "deferred": sorted(report.unfinished.values()),
        "tasks": report.tasks_total, "done": report.tasks_completed,
        "not_home": not_home, "latencies": report.replan_latency_s,
        "cpu_s": getattr(supervisor, "cpu_s", []), "rejected": len(report.replans_rejected),
        "wall_s": round(time.perf_counter() - t0, 3), "problems": problems,
    }


def summarise(rows: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    latencies = [x for r in rows for x in r["latencies"]]
    cpu = [x for r in rows for x in r["cpu_s"]]
    return {
        "sequences": len(rows), "events": sum(len(r["events"]) for r in rows),
        "events_refused": sum(r["refused"] for r in rows),
        "events_applied_by_type": dict(sorted(Counter(x for r in rows for x in r["applied"]).items())),
        "scenes": dict(sorted(Counter("random" if r["scene"].startswith("random_") else r["scene"] for r in rows).items())),
        "runs_with_problems": sum(1 for r in rows if r["problems"]),
        "constraint_violations": sum(r["violations"] for r in rows),
        "timeline_divergences": sum(r["timeline"] for r in rows),
        "repeated_work": sum(r["repeated"] for r in rows),
        "unreported_repeated_work": sum(r["unreported_repeats"] for r in rows),
        "services_abandoned": sum(r["abandoned"] for r in rows),
        "patient_replans": sum(r.get("patient_replans", 0) for r in rows),
        "tasks_done": f"{sum(r['done'] for r in rows)}/{sum(r['tasks'] for r in rows)} (cancelled excluded)",
        "unfinished_by_derived_reason": dict(sorted(Counter(x for r in rows for x in r["deferred"]).items())),
        "unfinished_without_derived_reason": sum(r["unfinished_no_reason"] for r in rows),
        "reachable_not_done": sum(r["reachable_not_done"] for r in rows),
        "uavs_not_home": sum(r["not_home"] for r in rows),
        "replans_rejected": sum(r["rejected"] for r in rows),
        "replan_latency_median_s": round(statistics.median(latencies), 4) if latencies else None,
        "replan_latency_p95_s": round(sorted(latencies)[math.ceil(0.95 * len(latencies)) - 1], 4) if latencies else None,
        "replan_cpu_median_s": round(statistics.median(cpu), 4) if cpu else None,
        "replan_cpu_p95_s": round(sorted(cpu)[math.ceil(0.95 * len(cpu)) - 1], 4) if cpu else None,
        "wall_s": round(wall_s, 1),
    }


#: ``--seed s`` runs the sequence seeds s x SEED_BLOCK + 0, 1, ...: different seeds never share a sequence
#: (seed 0 is sequences 0, 1, ..., so ``run_sequence(529)`` is run 529 of ``--seed 0``)
SEED_BLOCK = 1_000_000


def sequence_seeds(sequences: int, seed: int) -> range:
    start = seed * SEED_BLOCK
    return range(start, start + sequences)


def run_many(sequences: int, seed: int, workers: int, rows_path: Path | None = None,
             ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """``sequences`` runs from ``seed``'s block; each row is appended to ``rows_path`` (JSON lines) as it
    comes, so a run stopped early still has its figures (``summarise`` them)."""
    t0 = time.perf_counter()
    seeds = sequence_seeds(sequences, seed)
    rows: list[dict[str, Any]] = []
    out = rows_path.open("w") if rows_path else None
    try:
        if workers <= 1:
            results = map(run_sequence, seeds)
            pool = None
        else:
            pool = ProcessPoolExecutor(max_workers=workers)
            results = pool.map(run_sequence, seeds, chunksize=4)
        for row in results:
            rows.append(row)
            if out:
                out.write(json.dumps(row) + "\n")
                out.flush()
        if pool is not None:
            pool.shutdown()
    finally:
        if out:
            out.close()
    return rows, summarise(rows, time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sequences", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="the summary and the failing runs as JSON")
    parser.add_argument("--rows", type=Path, help="also write every run's figures to this file (JSON lines)")
    args = parser.parse_args(argv)
    rows, summary = run_many(args.sequences, args.seed, args.workers, args.rows)
    failing = [r for r in rows if r["problems"]]
    if args.json:
        print(json.dumps({"summary": summary, "failing": failing}, indent=1))
    else:
        for r in failing[:20]:
            print(f"seed {r['seed']} {r['scene']} {r['events']}: " + "; ".join(r["problems"][:3]))
        width = max(len(k) for k in summary)
        for key, value in summary.items():
            print(f"{key:<{width}}  {value}")
    return 1 if failing else 0


if __name__ == "__main__":
    sys.exit(main())
