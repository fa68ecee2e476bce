"""Idle UAVs take stretches of the longest route (app/planner/rebalance.py)."""

import numpy as np

from app.domain.fleet import UAV, Fleet
from app.planner.rebalance import use_idle_uavs
from app.planner.routes import expand_routes
from app.planner.validator import validate_plan
from app.services.pipeline import plan_tasks
from tests.factories import open_grids, point_task, settings


def _scene(b_home=(55.0, 5.0)):
    s = settings()
    grids = open_grids(width_m=60.0, height_m=60.0, s=s)
    fleet = Fleet(uavs=[UAV(id="A", position=(5.0, 5.0), energy_per_m=0.001),
                        UAV(id="B", position=b_home, energy_per_m=0.001)])
    # two clusters, one near each home, each task with a long service
    tasks = [point_task(f"a{k}", 8.0 + 3 * k, 20.0, service_time_s=30.0) for k in range(4)]
    tasks += [point_task(f"b{k}", 52.0 - 3 * k, 20.0, service_time_s=30.0) for k in range(4)]
    outcome, violations = plan_tasks(name="t", fleet=fleet, tasks=tasks, grids=grids, settings=s)
    assert violations == []
    return outcome, fleet, tasks, grids


def _makespan(feas, routes):
    return max((r.start_s + r.duration_s for r in expand_routes(feas, routes)), default=0.0)


def test_an_idle_uav_takes_the_stretch_near_its_home_and_the_plan_validates():
    outcome, fleet, tasks, grids = _scene()
    feas = outcome.feasibility
    one = {"A": [f"a{k}" for k in range(4)] + [f"b{k}" for k in range(3, -1, -1)], "B": []}
    routes, moves = use_idle_uavs(feas, one, mode="objective", weight_makespan=20.0, weight_route=1.0,
                                  max_route_duration_s=3600.0)
    assert one["B"] == [] and moves >= 1  # the input is untouched
    assert routes["B"] and set(routes["B"]) <= {f"b{k}" for k in range(4)}
    assert sorted(t for r in routes.values() for t in r) == sorted(t.id for t in tasks)
    assert _makespan(feas, routes) < _makespan(feas, one) - 60.0
    plan = outcome.plan.model_copy(update={"routes": expand_routes(feas, routes)})
    assert validate_plan(plan, fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw) == []


def test_objective_mode_keeps_an_idle_uav_when_the_makespan_is_not_worth_the_route():
    outcome, _, _, _ = _scene(b_home=(6.0, 5.0))  # beside A: any split flies more route
    feas = outcome.feasibility
    one = {"A": [f"a{k}" for k in range(4)] + [f"b{k}" for k in range(3, -1, -1)], "B": []}
    # route weighted so heavily that no makespan gain pays for B's flight out
    kept, moves = use_idle_uavs(feas, one, mode="objective", weight_makespan=20.0, weight_route=1e6,
                                max_route_duration_s=3600.0)
    assert moves == 0 and kept == one
    moved, moves = use_idle_uavs(feas, one, mode="makespan", weight_makespan=20.0, weight_route=1e6,
                                 max_route_duration_s=3600.0)
    assert moves >= 1 and moved["B"] and _makespan(feas, moved) < _makespan(feas, one)
    off, moves = use_idle_uavs(feas, one, mode="off", weight_makespan=20.0, weight_route=1.0,
                               max_route_duration_s=3600.0)
    assert moves == 0 and off == one


def test_a_plan_with_every_uav_busy_is_left_alone():
    outcome, _, _, _ = _scene()
    feas = outcome.feasibility
    routes = {u: list(r) for u, r in {r.uav: r.tasks for r in outcome.plan.routes}.items()}
    assert all(routes.values())
    again, moves = use_idle_uavs(feas, routes, mode="makespan", weight_makespan=20.0, weight_route=1.0,
                                 max_route_duration_s=3600.0)
    assert moves == 0 and again == routes
    assert np.isfinite(_makespan(feas, again))
