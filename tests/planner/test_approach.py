"""Approach points on the fine grid: a target with free ground within its extent plus standoff,
connected to a UAV, gets an approach whatever the planning cell (issue 14: a 2.5 m cell and a 2 m
standoff made open-ground vehicles 'unreachable')."""

import math

import numpy as np
from hypothesis import HealthCheck, assume, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from scipy import ndimage

from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, OccupancyGrid
from app.domain.tasks import Task, TaskTarget
from app.planner.feasibility import analyse
from app.planner.problem import PlanningProblem
from app.services.pipeline import build_grids, plan_tasks, planner_config
from tests.factories import settings

FIELD_M = 30.0
START = (2.0, 2.0)


@st.composite
def scenes(draw):
    """A field at a random image resolution with a rectangular target near its middle, a few other
    boxes, one UAV in a corner, and random planning cell, standoff and target size."""
    mpp = draw(st.sampled_from([0.1, 0.2, 0.25, 0.5]))
    cell_m = draw(st.floats(0.5, 4.0))
    standoff = draw(st.floats(0.2, 4.0))
    w, h = draw(st.floats(0.3, 5.0)), draw(st.floats(0.3, 5.0))
    x, y = draw(st.floats(12.0, 18.0)), draw(st.floats(12.0, 18.0))
    n = int(round(FIELD_M / mpp))
    cells = np.zeros((n, n), np.uint8)
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    for _ in range(draw(st.integers(0, 6))):
        bx, by = rng.uniform(0, FIELD_M - 3, 2)
        bw, bh = rng.uniform(0.5, 6.0, 2)
        if math.hypot(bx - START[0], by - START[1]) < 6:
            continue
        cells[int(by / mpp) : int((by + bh) / mpp), int(bx / mpp) : int((bx + bw) / mpp)] = OCCUPIED
    cells[int((y - h / 2) / mpp) : int(math.ceil((y + h / 2) / mpp)), int((x - w / 2) / mpp) : int(math.ceil((x + w / 2) / mpp))] = OCCUPIED
    task = Task(id="photo", kind="photograph", target=TaskTarget(position=(x, y), extent_m=0.5 * math.hypot(w, h)),
                capabilities=["camera"], standoff_m=standoff)
    return OccupancyGrid(cells, mpp), cell_m, task


def open_ground_within_reach(fine: OccupancyGrid, task: Task) -> bool:
    """Free fine cells within extent + standoff of the target that are connected to the UAV's start."""
    labels, _ = ndimage.label(fine.passable)
    start_label = labels[fine.cell_of(START)]
    rows, cols = np.indices(fine.shape)
    res = fine.resolution_m
    x, y = task.target.position
    near = np.hypot((cols + 0.5) * res - x, (rows + 0.5) * res - y) <= task.target.extent_m + task.standoff_m
    return bool(start_label and (near & (labels == start_label)).any())


@hsettings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_open_ground_within_standoff_always_gets_an_approach(scene):
    raw, cell_m, task = scene
    s = settings(planning_cell_m=cell_m, max_planning_cells=10**6, solver_time_limit_s=0.3)
    grids = build_grids(raw, s)
    assume(open_ground_within_reach(grids.fine, task))
    fleet = Fleet(reserve=0.1, uavs=[UAV(id="Cam", capabilities=["camera"], position=START, energy_per_m=0.001)])
    problem = PlanningProblem(fleet=fleet, tasks=[task], grid=grids.planning, fine=grids.fine, raw=grids.raw)
    feas = analyse(problem, planner_config(s))
    assert task.id not in feas.deferred, feas.deferred
    anchor = feas.service[task.id]
    assert math.dist(anchor.point, task.target.position) <= task.target.extent_m + task.standoff_m + 1e-6
    assert grids.fine.passable[grids.fine.cell_of(anchor.point)]

    outcome, violations = plan_tasks(name="approach", fleet=fleet, tasks=[task], grids=grids, settings=s)
    assert violations == []
    assert [t for r in outcome.plan.routes for t in r.tasks] == [task.id]


def test_a_coarse_cell_wider_than_the_standoff_still_finds_the_open_side():
    """A 4.6 m x 1.9 m vehicle in open ground, 2.5 m planning cells, 2 m standoff, no extent given:
    every planning cell within 2 m of its centre is blocked, the fine grid has free ground there."""
    mpp = 0.5
    cells = np.zeros((100, 100), np.uint8)
    cells[48:52, 43:52] = OCCUPIED  # 4.5 m x 2 m around (23.75, 25)
    task = Task(id="photo", kind="photograph", target=TaskTarget(position=(23.75, 25.0)), capabilities=["camera"])
    s = settings(planning_cell_m=2.5, max_planning_cells=10**6, solver_time_limit_s=0.3)
    grids = build_grids(OccupancyGrid(cells, mpp), s)
    fleet = Fleet(reserve=0.1, uavs=[UAV(id="Cam", capabilities=["camera"], position=START, energy_per_m=0.001)])
    outcome, violations = plan_tasks(name="approach", fleet=fleet, tasks=[task], grids=grids, settings=s)
    assert violations == []
    assert outcome.plan.deferred == []
