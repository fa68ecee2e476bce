"""Planning-core benchmark on synthetic 1000x1000-pixel scenes (issue 2 targets).

Each size runs in its own subprocess so peak memory (ru_maxrss) is per size. Reports the
median of ``--repeats`` runs: path matrix, allocation, expansion, total, planned/required
counts, and the ratio of one A* per pair (sampled, extrapolated) to the batched matrix.

    python benchmarks/bench_planning.py [--sizes 8x100 10x200 30x1000] [--repeats 3] [--reference-s 30]
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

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


def run_one(n_uav: int, n_task: int, time_limit: float, seed: int) -> dict:
    from app.planner.paths import astar
    from app.services.pipeline import build_grids, plan_tasks

    raw, fleet, tasks = scene(n_uav, n_task, seed)
    settings = Settings(solver_time_limit_s=time_limit)
    t0 = time.perf_counter()
    grids = build_grids(raw, settings)
    grid_s = time.perf_counter() - t0
    outcome, violations = plan_tasks(name="bench", fleet=fleet, tasks=tasks, grids=grids, settings=settings)
    total = time.perf_counter() - t0
    feas = outcome.feasibility
    # A* per pair, sampled: the allocator needs (sources x targets) pairs.
    pairs = len(feas.source_row) * len(feas.target_col)
    rng = np.random.default_rng(1)
    sample = 40
    cells = [a.cell for a in feas.service.values() if a is not None]
    cols = grids.planning.shape[1]
    t1 = time.perf_counter()
    for _ in range(sample):
        a, b = rng.choice(cells, 2)
        astar(grids.planning, divmod(int(a), cols), divmod(int(b), cols), settings.uncertain_cost)
    astar_per_pair = (time.perf_counter() - t1) / sample
    plan = outcome.plan
    planned = {t for r in plan.routes for t in r.tasks}
    plannable_required = [t for t in feas.plannable if feas.problem.task(t).required]
    return {
        "uavs": n_uav, "tasks": n_task, "grid_cells": int(grids.planning.cells.size),
        "grid_s": grid_s, "feasibility_s": outcome.timings["feasibility_s"],
        "build_s": outcome.allocation.build_s, "solve_s": outcome.allocation.solve_s,
        "expansion_s": outcome.timings["expansion_s"], "total_s": total,
        "planned": len(planned), "required_plannable": len(plannable_required),
        "required_planned": sum(1 for t in plannable_required if t in planned),
        "objective": outcome.allocation.objective, "violations": len(violations),
        "astar_all_pairs_est_s": astar_per_pair * pairs, "pairs": pairs,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", nargs="*", default=["8x100", "10x200", "30x1000"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=None, help="solver limit; default by size")
    parser.add_argument("--reference-s", type=float, default=0.0, help="also solve 8x100 with this limit")
    parser.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        n_uav, n_task, limit, seed = int(args.child[0]), int(args.child[1]), float(args.child[2]), int(args.child[3])
        print(json.dumps(run_one(n_uav, n_task, limit, seed)))
        return
    default_limits = {100: 0.6, 200: 3.0, 1000: 3.0}
    rows = []
    for size in args.sizes:
        n_uav, n_task = (int(x) for x in size.split("x"))
        limit = args.time_limit or default_limits.get(n_task, 5.0)
        runs = []
        for rep in range(args.repeats):
            out = subprocess.run([sys.executable, __file__, "--child", str(n_uav), str(n_task), str(limit), "0"],
                                 capture_output=True, text=True, check=True)
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
        med = {k: statistics.median(r[k] for r in runs) for k in runs[0] if isinstance(runs[0][k], (int, float))}
        med["matrix_speedup"] = med["astar_all_pairs_est_s"] / max(med["feasibility_s"], 1e-9)
        med["time_limit_s"] = limit
        rows.append(med)
        print(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in med.items()}))
    if args.reference_s:
        out = subprocess.run([sys.executable, __file__, "--child", "8", "100", str(args.reference_s), "0"],
                             capture_output=True, text=True, check=True)
        ref = json.loads(out.stdout.strip().splitlines()[-1])
        base = next((r for r in rows if r["tasks"] == 100), None)
        if base:
            print(json.dumps({"reference_objective_30s": ref["objective"], "objective_1s_median": base["objective"],
                              "gap_pct": 100 * (base["objective"] - ref["objective"]) / ref["objective"]}))


if __name__ == "__main__":
    main()
