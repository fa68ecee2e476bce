"""Planning-core benchmark (issue 14 targets): ``agenticswarm bench planning``.

Scenes: ``city`` (default) is the issue-14 scene (benchmarks/city_scene.py: vehicles to
photograph among 60 buildings, 1000x1000 px at 0.5 m/px, camera UAVs along the top edge);
``mixed`` the older 100 m scene with a mixed fleet, pickup-delivery pairs and precedence.
Each run is a subprocess, so peak memory (ru_maxrss) is per run; the table shows medians
of ``--repeats`` runs (plans are deterministic, so only timings and memory vary).

Columns: placed / placeable (tasks some UAV can fly alone), deferred by reason, route on the
planning metric against PyVRP references given the same wall time as the allocation
(free: route only, no cap; capped: every route within our makespan, on the planning metric; capped at
flown: within our flown makespan, on the same metric; and the objective route +
w_m x makespan, planning metric, of the plan against the free reference's), time to the first
complete plan (grids + feasibility + allocation + expansion + validation; wall time and, since
the machine may be shared, the CPU time the plan itself used), peak RSS,
makespan planned (the allocation's leg times, app/planner/legtime.py) and flown (the validated plan), UAVs used.

    python benchmarks/bench_planning.py [--sizes 8x100 10x200 20x500 30x1000] [--repeats 3] [--scene city]
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import statistics
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from city_scene import city_scene

from app.config import Settings
from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, OccupancyGrid
from app.domain.tasks import Task, TaskTarget

PIXELS = 1000
MPP = 0.1  # 100 m x 100 m
CAPS = ["camera", "scanner", "payload"]


def scene(n_uav: int, n_task: int, seed: int = 0):
    """Buildings on a 1000x1000-pixel map, a mixed fleet at two depots, mixed tasks with
    pickup-delivery pairs (~10 %) and cross-UAV precedence (~5 %)."""
    rng = np.random.default_rng(seed)
    cells = np.zeros((PIXELS, PIXELS), np.uint8)
    for _ in range(60):
        r, c = rng.integers(40, PIXELS - 120, size=2)
        h, w = rng.integers(30, 110, size=2)
        cells[r : r + h, c : c + w] = OCCUPIED
    cells[:60, :60] = 0
    cells[-60:, -60:] = 0
    raw = OccupancyGrid(cells, MPP)
    free = np.argwhere(cells == 0)
    uavs = []
    for i in range(n_uav):
        depot = (3.0, 3.0) if i % 2 == 0 else (97.0, 97.0)
        caps = [CAPS[i % 3]] + (["camera"] if i % 3 else [])
        uavs.append(UAV(id=f"U{i:02d}", capabilities=caps, position=depot, battery=1.0,
                        speed_mps=5.0, energy_per_m=0.0008 * (1 + (i % 2)), payload_kg=2.0))
    fleet = Fleet(reserve=0.2, uavs=uavs)
    tasks: list[Task] = []
    for j in range(n_task):
        r, c = free[rng.integers(len(free))]
        tasks.append(Task(id=f"T{j:04d}", kind="inspect", target=TaskTarget(position=((c + 0.5) * MPP, (r + 0.5) * MPP)),
                          capabilities=[CAPS[j % 2]], required=bool(rng.random() < 0.6), priority=int(rng.integers(0, 5)),
                          service_time_s=2.0, service_energy=0.002))
    for k in range(0, n_task // 10 * 2, 2):
        tasks[k] = tasks[k].model_copy(update={"kind": "pickup", "capabilities": ["payload"]})
        tasks[k + 1] = tasks[k + 1].model_copy(update={"kind": "deliver", "capabilities": ["payload"], "pair": tasks[k].id})
    for k in range(n_task // 10 * 2, n_task // 10 * 2 + n_task // 20):
        tasks[k + n_task // 20] = tasks[k + n_task // 20].model_copy(update={"after": [tasks[k].id]})
    return raw, fleet, tasks


def reference_routes(feas, vehicles, task_ids, penalties, seconds: float, shift_s: float | None) -> tuple[float, float, int]:
    """(route [m], makespan [s], placed) of PyVRP on the whole instance within ``seconds``."""
    from app.planner.warmstart import PyvrpModel

    model = PyvrpModel(feas, vehicles, task_ids, penalties)
    result, _ = model.solve(iterations=10**9, seconds=seconds, seed=1, shift_s=shift_s, neighbours=None)  # PyVRP's defaults
    if not result.best.is_feasible():
        return math.nan, math.nan, 0
    routes, _, length, makespan = model.measure(result.best)
    return length, makespan, sum(len(r) for r in routes.values())


def planned_length(feas, routes: dict[str, list[str]]) -> tuple[float, float]:
    """(route length [m], makespan [s]) on the planning metric (grid paths before smoothing), as PyVRP sees it."""
    from app.planner.legtime import time_matrix

    total = makespan = 0.0
    for uav_id, order in routes.items():
        if not order:
            continue  # an idle UAV stays on the ground
        keys = [("start", uav_id), *(("task", t) for t in order), ("home", uav_id)]
        dist = feas.distance_matrix(keys)
        legs = np.arange(len(keys) - 1)
        # as the allocation's time dimension: flight-model legs with take-off and landing (legtime.py)
        leg_s = time_matrix(feas, feas.problem.fleet.get(uav_id), keys, dist)[legs, legs + 1]
        makespan = max(makespan, float(leg_s.sum()) + sum(feas.problem.task(t).service_time_s for t in order))
        total += float(dist[legs, legs + 1].sum())
    return total, makespan


def run_one(n_uav: int, n_task: int, seed: int, scene_name: str, reference: bool) -> dict:
    from app.planner.allocation import drop_penalty
    from app.planner.warmstart import free_tasks
    from app.services.pipeline import build_grids, plan_tasks, planner_config

    raw, fleet, tasks = (city_scene if scene_name == "city" else scene)(n_uav, n_task, seed)
    settings = Settings()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    cpu0 = usage.ru_utime + usage.ru_stime
    t0 = time.perf_counter()
    grids = build_grids(raw, settings)
    outcome, violations = plan_tasks(name="bench", fleet=fleet, tasks=tasks, grids=grids, settings=settings)
    plan_s = time.perf_counter() - t0
    usage = resource.getrusage(resource.RUSAGE_SELF)
    cpu_s = usage.ru_utime + usage.ru_stime - cpu0  # on a shared machine: what the plan itself cost
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    feas, plan, alloc = outcome.feasibility, outcome.plan, outcome.allocation
    placed = {t for r in plan.routes for t in r.tasks}
    routes = {r.uav: r.tasks for r in plan.routes}
    row = {
        "uavs": n_uav, "tasks": len(tasks), "placeable": len(feas.plannable), "placed": len(placed),
        "deferred": dict(Counter(str(d.reason) for d in plan.deferred)),
        "route_m": planned_length(feas, routes)[0], "flown_m": plan.objective_terms["route_m"],
        "planned_makespan_s": planned_length(feas, routes)[1],
        "makespan_s": plan.makespan_s - 0.0, "uavs_used": sum(1 for r in plan.routes if r.tasks),
        "plan_s": plan_s, "plan_cpu_s": cpu_s, "feasibility_s": outcome.timings["feasibility_s"],
        "allocation_s": alloc.build_s + alloc.solve_s, "seed_s": alloc.seed_s, "peak_rss_mb": rss_mb,
        "violations": len(violations), "timed_out": alloc.timed_out, "cap_steps": len(alloc.seed_steps),
        "idle_moves": outcome.idle_moves,
    }
    if reference:
        config = planner_config(settings)
        vehicles = [u for u in fleet.uavs if u.operational]
        free = free_tasks(feas)
        penalties = {t: drop_penalty(feas.problem.task(t).required, feas.problem.task(t).priority, config) for t in free}
        seconds = max(row["allocation_s"], 0.1)
        row["ref_free_m"], row["ref_free_makespan_s"], row["ref_free_placed"] = reference_routes(
            feas, vehicles, free, penalties, seconds, None)
        row["ref_capped_m"], _, row["ref_capped_placed"] = reference_routes(
            feas, vehicles, free, penalties, seconds, planned_length(feas, routes)[1] + 0.1)
        # the same cap at the plan's flown makespan: the idle-UAV pass buys flown makespan that the
        # planning metric's makespan (the cap above) does not show
        row["ref_flown_capped_m"], _, row["ref_flown_capped_placed"] = reference_routes(
            feas, vehicles, free, penalties, seconds, row["makespan_s"] + 0.1)
        row["ref_tasks"] = len(free)
        # the same objective on both sides, route + w_m x makespan on the planning metric: the route-only
        # reference pays for its long makespan, as the plan pays for its short one
        row["objective_m"] = row["route_m"] + config.weight_makespan * row["planned_makespan_s"]
        row["ref_free_objective_m"] = row["ref_free_m"] + config.weight_makespan * row["ref_free_makespan_s"]
    return row


def _median(runs: list[dict], key: str) -> float:
    values = [r[key] for r in runs if key in r and not (isinstance(r[key], float) and math.isnan(r[key]))]
    return statistics.median(values) if values else math.nan


def table(rows: list[dict]) -> str:
    head = ("| UAVs / tasks | placed / placeable | deferred by reason | route m | vs PyVRP free | vs PyVRP capped "
            "| vs PyVRP capped at flown | objective vs PyVRP free | first complete plan s wall (CPU) | peak RSS MB | makespan s planned / flown "
            "| UAVs used |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        free = 100 * (r["route_m"] / r["ref_free_m"] - 1) if r.get("ref_free_m") else math.nan
        capped = 100 * (r["route_m"] / r["ref_capped_m"] - 1) if r.get("ref_capped_m") else math.nan
        at_flown = 100 * (r["route_m"] / r["ref_flown_capped_m"] - 1) if r.get("ref_flown_capped_m") else math.nan
        same = (100 * (r["objective_m"] / r["ref_free_objective_m"] - 1)
                if r.get("ref_free_objective_m") and r.get("objective_m") else math.nan)
        deferred = ", ".join(f"{k} {v}" for k, v in sorted(r["deferred"].items())) or "none"
        lines.append(
            f"| {r['uavs']} / {r['tasks']} | {r['placed']} / {r['placeable']} ({100 * r['placed'] / max(r['placeable'], 1):.1f} %) "
            f"| {deferred} | {r['route_m']:.0f} | {free:+.1f} % | {capped:+.1f} % | {at_flown:+.1f} % | {same:+.1f} % "
            f"| {r['plan_s']:.1f} ({r['plan_cpu_s']:.1f}) "
            f"| {r['peak_rss_mb']:.0f} | {r['planned_makespan_s']:.1f} / {r['makespan_s']:.1f} "
            f"({r['planned_makespan_s'] / r['makespan_s']:.2f}) | {r['uavs_used']} / {r['uavs']} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", nargs="*", default=["8x100", "10x200", "20x500", "30x1000"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scene", choices=["city", "mixed"], default="city")
    parser.add_argument("--no-reference", action="store_true", help="skip the PyVRP references")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        n_uav, n_task, seed = (int(x) for x in args.child)
        print(json.dumps(run_one(n_uav, n_task, seed, args.scene, not args.no_reference)))
        return
    rows = []
    for size in args.sizes:
        n_uav, n_task = (int(x) for x in size.split("x"))
        runs = []
        for _ in range(args.repeats):
            cmd = [sys.executable, __file__, "--scene", args.scene, "--child", str(n_uav), str(n_task), "0"]
            if args.no_reference:
                cmd.append("--no-reference")
            out = subprocess.run(cmd, capture_output=True, text=True, check=True)
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
        row = {k: _median(runs, k) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
               for k, v in runs[0].items()}
        row["repeats"] = len(runs)
        row["plan_s_runs"] = [round(r["plan_s"], 2) for r in runs]
        row["plan_cpu_s_runs"] = [round(r["plan_cpu_s"], 2) for r in runs]
        rows.append(row)
        print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}), flush=True)
    print()
    print(f"scene {args.scene}, medians of {args.repeats} run(s); route on the planning metric (grid paths); "
          "PyVRP references get the allocation's wall time")
    print(table(rows))


if __name__ == "__main__":
    main()
