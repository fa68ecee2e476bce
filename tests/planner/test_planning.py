"""Feasibility reasons, allocation constraints and the validator on the yard scene and open fields."""

import dataclasses
import math

import numpy as np
import pytest

from app.domain.fleet import UAV, Fleet, UAVState
from app.domain.plan import DeferReason
from app.planner.feasibility import analyse
from app.planner.validator import validate_plan
from app.services.pipeline import plan_semantic, plan_tasks
from tests.factories import MPP, SHAPE, open_grids, point_task, settings, yard_fleet, yard_map, yard_spec


def _plan(fleet, tasks, s=None, grids=None, **kw):
    s = s or settings()
    grids = grids or open_grids(s=s)
    outcome, violations = plan_tasks(name="t", fleet=fleet, tasks=tasks, grids=grids, settings=s, **kw)
    return outcome, violations


def test_yard_plan_defers_the_enclosed_person_as_unreachable_and_validates():
    mission = plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=yard_fleet(),
                            shape=SHAPE, meters_per_pixel=MPP, settings=settings())
    deferred = {d.task: d.reason for d in mission.plan.deferred}
    assert deferred["visit_people.person_4"] == DeferReason.unreachable
    # the delivery waits for *every* person, including the unreachable one
    assert deferred["deliver.0"] == DeferReason.dependency_unmet
    planned = mission.plan.assignment()
    assert {"visit_people.person_1", "visit_people.person_2", "visit_people.person_3"} <= set(planned)
    assert all(r.ends_at_home for r in mission.plan.routes)
    assert mission.violations == []


def test_capability_restricts_the_uav_and_missing_capability_is_no_capable_uav():
    fleet = Fleet(uavs=[UAV(id="Cam", capabilities=["camera"], position=(2, 2)),
                        UAV(id="Tank", capabilities=["water_tank"], position=(3, 2))])
    tasks = [point_task("photo", 20, 20, kind="photograph", capabilities=["camera"]),
             point_task("scan", 25, 20, kind="scan", capabilities=["scanner"])]
    outcome, violations = _plan(fleet, tasks)
    assert outcome.plan.assignment() == {"photo": "Cam"}
    assert [(d.task, d.reason) for d in outcome.plan.deferred] == [("scan", DeferReason.no_capable_uav)]
    assert violations == []


def test_return_reserve_binds_single_task_feasibility():
    """Out 30 m and back 30 m at 0.01/m is 0.6; with battery 0.75 and reserve 0.2 it cannot go."""
    fleet = Fleet(reserve=0.2, uavs=[UAV(id="A", position=(5, 5), battery=0.75, energy_per_m=0.01)])
    outcome, _ = _plan(fleet, [point_task("far", 35, 5, service_energy=0.0)])
    assert [(d.task, d.reason) for d in outcome.plan.deferred] == [("far", DeferReason.insufficient_energy)]
    fleet = Fleet(reserve=0.2, uavs=[UAV(id="A", position=(5, 5), battery=0.85, energy_per_m=0.01)])
    outcome, violations = _plan(fleet, [point_task("far", 35, 5, service_energy=0.0)])
    assert outcome.plan.assignment() == {"far": "A"}
    route = outcome.plan.routes[0]
    assert route.battery_at_home >= 0.2 - 1e-9 and violations == []


def test_whole_route_keeps_its_reserve_not_just_each_task():
    """Each of two tasks is feasible alone; both on one route would break the reserve."""
    fleet = Fleet(reserve=0.2, uavs=[UAV(id="A", position=(20, 5), battery=0.7, energy_per_m=0.01)])
    tasks = [point_task("west", 5, 20), point_task("east", 35, 20)]
    outcome, violations = _plan(fleet, tasks)
    assert len(outcome.plan.assignment()) == 1
    assert len(outcome.plan.deferred) == 1
    assert outcome.plan.deferred[0].reason == DeferReason.insufficient_energy
    assert outcome.plan.routes[0].battery_at_home >= 0.2 - 1e-9
    assert violations == []


def test_pickup_and_delivery_on_same_uav_in_order_and_precedence_across_uavs():
    fleet = Fleet(uavs=[UAV(id="Carrier", capabilities=["payload"], position=(2, 2), payload_kg=2),
                        UAV(id="Cam", capabilities=["camera"], position=(38, 38))])
    tasks = [
        point_task("survey", 30, 30, kind="photograph", capabilities=["camera"]),
        point_task("grab", 10, 30, kind="pickup", capabilities=["payload"], payload_kg=1),
        point_task("drop", 30, 10, kind="deliver", capabilities=["payload"], payload_kg=1, pair="grab",
                   after=["survey"]),
    ]
    outcome, violations = _plan(fleet, tasks)
    routes = {r.uav: r for r in outcome.plan.routes}
    assert routes["Carrier"].tasks == ["grab", "drop"]
    assert routes["Cam"].tasks == ["survey"]
    survey_end = routes["Cam"].schedule[0].end_s
    drop_start = routes["Carrier"].schedule[1].start_s
    assert drop_start >= survey_end - 1e-6
    assert violations == []


def test_optional_work_is_dropped_before_required_work():
    fleet = Fleet(reserve=0.2, uavs=[UAV(id="A", position=(20, 5), battery=0.7, energy_per_m=0.01)])
    tasks = [point_task("nice", 5, 20, required=False, priority=9), point_task("must", 35, 20)]
    outcome, _ = _plan(fleet, tasks)
    assert outcome.plan.assignment() == {"must": "A"}
    assert [(d.task, d.reason) for d in outcome.plan.deferred] == [("nice", DeferReason.dropped_optional)]


def test_failed_uav_gets_no_work():
    fleet = Fleet(uavs=[UAV(id="A", position=(2, 2), state="failed"), UAV(id="B", position=(3, 3))])
    outcome, violations = _plan(fleet, [point_task("t", 20, 20)])
    assert outcome.plan.assignment() == {"t": "B"}
    assert [r.uav for r in outcome.plan.routes] == ["B"]
    assert violations == []


def test_reassignment_penalty_keeps_previous_owner():
    fleet = Fleet(uavs=[UAV(id="A", position=(10, 20)), UAV(id="B", position=(30, 20))])
    tasks = [point_task("near_b", 28, 22), point_task("near_a", 12, 22)]
    free, _ = _plan(fleet, tasks)
    assert free.plan.assignment() == {"near_b": "B", "near_a": "A"}
    sticky, violations = _plan(fleet, tasks, s=settings(weight_reassign=10_000),
                               previous_assignment={"near_b": "A", "near_a": "A"})
    assert sticky.plan.assignment() == {"near_b": "A", "near_a": "A"}
    assert violations == []


def test_validator_catches_tampered_plans():
    s = settings()
    grids = open_grids(s=s)
    fleet = Fleet(uavs=[UAV(id="A", capabilities=["camera"], position=(2, 2), energy_per_m=0.005)])
    tasks = [point_task("t", 30, 30, capabilities=["camera"])]
    outcome, violations = _plan(fleet, tasks, s=s, grids=grids)
    assert violations == []
    plan = outcome.plan
    poor = fleet.model_copy(update={"uavs": [fleet.uavs[0].model_copy(update={"battery": 0.4})]})
    kinds = {v.kind for v in validate_plan(plan, fleet=poor, tasks=tasks, fine=grids.fine, raw=grids.raw)}
    assert "energy" in kinds
    blind = fleet.model_copy(update={"uavs": [fleet.uavs[0].model_copy(update={"capabilities": []})]})
    kinds = {v.kind for v in validate_plan(plan, fleet=blind, tasks=tasks, fine=grids.fine, raw=grids.raw)}
    assert "capability" in kinds
    cut = plan.model_copy(deep=True)
    cut.routes[0].waypoints = cut.routes[0].waypoints[:-1]
    kinds = {v.kind for v in validate_plan(cut, fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw)}
    assert "not_home" in kinds


def test_validator_catches_a_route_through_a_building():
    mission = plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=yard_fleet(),
                            shape=SHAPE, meters_per_pixel=MPP, settings=settings())
    plan = mission.plan.model_copy(deep=True)
    route = next(r for r in plan.routes if r.tasks)
    # straight through building_1 (20..28 x 5..25 m)
    route.waypoints.insert(1, (24.0, 15.0, route.waypoints[0][2]))
    violations = validate_plan(plan, fleet=mission.fleet, tasks=mission.tasks, fine=mission.grids.fine,
                               raw=mission.grids.raw)
    assert any(v.kind == "collision" for v in violations)


def test_smoothed_routes_are_shorter_than_grid_paths_and_still_free():
    mission = plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=yard_fleet(),
                            shape=SHAPE, meters_per_pixel=MPP, settings=settings())
    feas = mission.outcome.feasibility
    for route in mission.plan.routes:
        keys = [("start", route.uav), *(("task", t) for t in route.tasks), ("home", route.uav)]
        planned = sum(feas.distance(a, b) for a, b in zip(keys, keys[1:]))
        assert route.distance_m <= planned + 1e-6


@pytest.mark.parametrize("straight_line", [False, True])
def test_scalar_distance_is_the_distance_matrix_entry(straight_line):
    """Property: ``distance(a, b)`` is exactly ``distance_matrix(keys)[i, j]`` for every ordered pair
    of distinct keys, with grid or straight-line costs: anchors without an approach (the enclosed
    person), a failed UAV's start (no path source), an unknown task; and 0 from an anchor to itself."""
    fleet = yard_fleet()
    fleet = fleet.model_copy(update={"uavs": [fleet.uavs[0].model_copy(update={"state": UAVState.failed}), *fleet.uavs[1:]]})
    mission = plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=fleet,
                            shape=SHAPE, meters_per_pixel=MPP, settings=settings())
    planned = mission.outcome.feasibility
    feas = analyse(planned.problem, dataclasses.replace(planned.config, straight_line_costs=straight_line))
    keys = [(kind, u.id) for u in fleet.uavs for kind in ("start", "home")]
    keys += [("task", t.id) for t in feas.problem.tasks] + [("task", "no_such_task")]
    assert any(feas._anchor(k) is None for k in keys[:-1])  # a missing anchor is among them
    matrix = feas.distance_matrix(keys)
    scalar = np.array([[feas.distance(a, b) for b in keys] for a in keys])
    off_diagonal = ~np.eye(len(keys), dtype=bool)
    assert np.array_equal(scalar[off_diagonal], matrix[off_diagonal])
    assert np.isfinite(scalar[off_diagonal]).any() and np.isinf(scalar[-1, :-1]).all()
    present = [i for i, k in enumerate(keys) if feas._anchor(k) is not None]
    assert (scalar[present, present] == 0.0).all()


@pytest.mark.parametrize("mode", ["altitude_layers", "separation_check"])
def test_deconfliction_modes_keep_plans_valid(mode):
    mission = plan_semantic(name="yard", semantic_map=yard_map(), spec=yard_spec(), fleet=yard_fleet(),
                            shape=SHAPE, meters_per_pixel=MPP, settings=settings(deconfliction=mode))
    alts = {r.uav: r.waypoints[0][2] for r in mission.plan.routes}
    if mode == "altitude_layers":
        assert len(set(alts.values())) == len(alts)
    assert mission.violations == []
    assert all(math.isfinite(r.duration_s) for r in mission.plan.routes)


def test_validator_catches_a_schedule_faster_than_the_uav_can_fly():
    s = settings()
    grids = open_grids(s=s)
    fleet = Fleet(uavs=[UAV(id="A", position=(2, 2), speed_mps=2.0)])
    tasks = [point_task("far", 30, 30, service_time_s=3.0)]
    outcome, violations = _plan(fleet, tasks, s=s, grids=grids)
    assert violations == []
    hasty = outcome.plan.model_copy(deep=True)
    entry = hasty.routes[0].schedule[0]
    entry.arrival_s = entry.start_s = 1.0
    entry.end_s = 4.0
    details = [v.detail for v in validate_plan(hasty, fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw)]
    assert any("cannot be there before" in d for d in details)
    short = outcome.plan.model_copy(deep=True)
    short.routes[0].schedule[0].end_s = short.routes[0].schedule[0].start_s + 1.0
    details = [v.detail for v in validate_plan(short, fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw)]
    assert any("served 1.00 s of 3.00 s" in d for d in details)


def test_limited_path_sweeps_plan_everything_and_only_lengthen_long_legs():
    """Past ``sweep_full_max_tasks`` task sweeps stop at a limit and longer legs go via hubs: every
    task is still placed, the plan validates, legs from a start or to a home are exact and no leg is
    shorter than its true shortest path."""
    from app.domain.grid import OCCUPIED, OccupancyGrid
    from app.services.pipeline import build_grids

    rng = np.random.default_rng(5)
    cells = np.zeros((160, 160), np.uint8)
    for _ in range(12):
        r, c = rng.integers(20, 140, size=2)
        cells[r : r + 14, c : c + 9] = OCCUPIED
    s = settings()
    grids = build_grids(OccupancyGrid(cells, 0.5), s)
    free = np.argwhere(grids.planning.passable[10:, :]) + [10, 0]
    picks = free[rng.choice(len(free), 40, replace=False)]
    res = grids.planning.resolution_m
    tasks = [point_task(f"t{k}", (c + 0.5) * res, (r + 0.5) * res, service_time_s=1.0) for k, (r, c) in enumerate(picks)]
    fleet = Fleet(uavs=[UAV(id=f"U{i}", position=(10.0 + 25 * i, 2.0), energy_per_m=0.0005) for i in range(3)])
    limited, violations = plan_tasks(name="t", fleet=fleet, tasks=tasks, grids=grids, settings=s,
                                     config_overrides=dict(sweep_full_max_tasks=5, sweep_neighbours=4, sweep_landmarks=3))
    assert violations == [] and not limited.plan.deferred
    assert math.isfinite(limited.feasibility.paths.limit_m)
    full = analyse(limited.feasibility.problem, dataclasses.replace(limited.feasibility.config, sweep_full_max_tasks=10**6))
    assert math.isinf(full.paths.limit_m)
    keys = [("task", t.id) for t in tasks] + [(kind, u.id) for u in fleet.uavs for kind in ("start", "home")]
    got, exact = limited.feasibility.distance_matrix(keys), full.distance_matrix(keys)
    assert (got >= exact - 1e-9).all() and (got > exact + 1e-6).any()
    ends = np.array([k[0] != "task" for k in keys])
    assert np.allclose(got[ends, :][:, ~ends], exact[ends, :][:, ~ends])
    assert np.allclose(got[~ends, :][:, ends], exact[~ends, :][:, ends])
