"""Property: on random instances every returned plan passes the independent validator, and every
task is either planned exactly once or deferred with a reason."""

import numpy as np
from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, UNCERTAIN, OccupancyGrid
from app.domain.tasks import Task, TaskTarget
from app.services.pipeline import build_grids, plan_tasks
from tests.factories import settings

CAPS = ["camera", "payload", "scanner"]
MPP = 0.5
ROWS, COLS = 60, 80  # 30 m x 40 m


@st.composite
def instances(draw):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    cells = np.zeros((ROWS, COLS), np.uint8)
    for _ in range(draw(st.integers(0, 8))):
        r, c = rng.integers(0, ROWS - 8), rng.integers(0, COLS - 8)
        h, w = rng.integers(2, 12), rng.integers(2, 12)
        cells[r : r + h, c : c + w] = OCCUPIED if rng.random() < 0.85 else UNCERTAIN
    grid = OccupancyGrid(cells, MPP)
    free = np.argwhere(cells == 0)
    n_uav = draw(st.integers(1, 4))
    uavs = []
    for i in range(n_uav):
        r, c = free[rng.integers(len(free))]
        uavs.append(UAV(
            id=f"U{i}", capabilities=list(rng.choice(CAPS, rng.integers(1, 4), replace=False)),
            position=((c + 0.5) * MPP, (r + 0.5) * MPP), battery=float(rng.uniform(0.3, 1.0)),
            energy_per_m=float(rng.uniform(0.002, 0.01)), speed_mps=float(rng.uniform(2, 6)), payload_kg=2.0,
            state="failed" if rng.random() < 0.15 else "operational",
        ))
    fleet = Fleet(reserve=float(rng.uniform(0.05, 0.3)), uavs=uavs)
    n_tasks = draw(st.integers(1, 14))
    tasks: list[Task] = []
    for j in range(n_tasks):
        r, c = rng.integers(0, ROWS), rng.integers(0, COLS)
        kw = {}
        if tasks and rng.random() < 0.25:
            kw["after"] = [tasks[int(rng.integers(len(tasks)))].id]
        tasks.append(Task(
            id=f"T{j}", kind="inspect", target=TaskTarget(position=((c + 0.5) * MPP, (r + 0.5) * MPP)),
            capabilities=[str(rng.choice(CAPS))], required=bool(rng.random() < 0.7),
            priority=int(rng.integers(0, 5)), service_time_s=float(rng.uniform(0, 5)),
            service_energy=float(rng.uniform(0, 0.02)), **kw,
        ))
    # couple a few disjoint pairs (first pickup, second delivery, no other relations)
    free_ids = [t for t in tasks if not t.after and not any(t.id in o.after for o in tasks)]
    for k in range(0, min(len(free_ids) - 1, 4), 2):
        first, second = free_ids[k], free_ids[k + 1]
        idx = tasks.index(second)
        tasks[tasks.index(first)] = first.model_copy(update={"kind": "pickup", "capabilities": ["payload"]})
        tasks[idx] = second.model_copy(update={"kind": "deliver", "capabilities": ["payload"], "pair": first.id})
    return grid, fleet, tasks


@hsettings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances())
def test_random_plans_never_violate_constraints(instance):
    grid, fleet, tasks = instance
    s = settings(solver_time_limit_s=0.3, planning_cell_m=0.5)
    grids = build_grids(grid, s)
    outcome, violations = plan_tasks(name="prop", fleet=fleet, tasks=tasks, grids=grids, settings=s)
    assert violations == []
    planned = [t for r in outcome.plan.routes for t in r.tasks]
    deferred = [d.task for d in outcome.plan.deferred]
    assert len(planned) == len(set(planned))
    assert sorted(planned + deferred) == sorted(t.id for t in tasks)
    for route in outcome.plan.routes:
        assert route.ends_at_home
        assert route.battery_at_home >= fleet.reserve_of(fleet.get(route.uav)) - 1e-9
