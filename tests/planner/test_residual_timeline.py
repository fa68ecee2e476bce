"""A service in progress at replan time is committed: the residual problem, the schedule and the
validator all see it end where the vehicle will end it (issue 14, "one timeline")."""

from __future__ import annotations

from app.domain.execution import ExecutionState, TaskStatus, UAVExecution
from app.domain.fleet import UAV, Fleet
from app.planner.residual import InService, residual_mission
from app.planner.session import plan_and_validate
from app.planner.validator import validate_plan
from app.services.pipeline import planner_config
from tests.factories import open_grids, point_task, settings


def two_uavs() -> Fleet:
    return Fleet(reserve=0.2, uavs=[
        UAV(id="A", position=(10.0, 10.0), speed_mps=2.0, energy_per_m=0.002),
        UAV(id="B", position=(30.0, 10.0), speed_mps=2.0, energy_per_m=0.002),
    ])


def mid_service_state() -> tuple[list, ExecutionState]:
    """A serves ``x`` (at its position) since t = 9 s, 10 s of service; ``y`` must wait for ``x``."""
    tasks = [point_task("x", 10.0, 10.0, service_time_s=10.0, service_energy=0.05),
             point_task("y", 30.0, 30.0, after=["x"]), point_task("z", 12.0, 30.0)]
    state = ExecutionState(t=10.0, uavs={
        "A": UAVExecution("A", (10.0, 10.0), 0.9, route=["x", "z"], active_task="x"),
        "B": UAVExecution("B", (30.0, 10.0), 0.9, route=["y"]),
    }, status={"x": TaskStatus.active, "y": TaskStatus.pending, "z": TaskStatus.pending},
        assignment={"x": "A", "z": "A", "y": "B"})
    return tasks, state


def test_residual_commits_the_service_in_progress():
    tasks, state = mid_service_state()
    res = residual_mission(tasks=tasks, fleet=two_uavs(), state=state,
                           in_service=[InService(task="x", uav="A", end_s=19.0, energy_left=0.045)])
    assert "x" in res.completed and "x" not in {t.id for t in res.tasks}
    assert res.ready_s == {"A": 19.0} and res.release_s == {"x": 19.0}
    assert res.fleet.get("A").battery == 0.9 - 0.045


def test_replan_schedule_waits_for_the_committed_service_and_validates():
    """A's route starts when x ends; y (after x) starts no earlier; moving A's start earlier is caught."""
    tasks, state = mid_service_state()
    s = settings(solver_time_limit_s=0.3)
    res = residual_mission(tasks=tasks, fleet=two_uavs(), state=state,
                           in_service=[InService(task="x", uav="A", end_s=19.0, energy_left=0.045)])
    grids = open_grids(s=s)
    outcome, violations = plan_and_validate(
        fleet=res.fleet, tasks=res.tasks, grids=grids, config=planner_config(s), completed=res.completed,
        mission_time_s=res.mission_time_s, ready_s=res.ready_s, release_s=res.release_s)
    assert violations == []
    plan = outcome.plan
    assert plan.route_of("A").start_s == 19.0
    entries = {e.task: e for r in plan.routes for e in r.schedule}
    assert entries["y"].start_s >= 19.0
    if "z" in plan.route_of("A").tasks:
        assert entries["z"].arrival_s >= 19.0
    early = plan.model_copy(deep=True)
    early.route_of("A").start_s = 10.0
    found = validate_plan(early, fleet=res.fleet, tasks=res.tasks, fine=grids.fine, raw=grids.raw,
                          completed=res.completed, completed_end_s=res.release_s, ready_s=res.ready_s)
    assert any(v.kind == "schedule" and v.uav == "A" for v in found)


def test_schedule_times_never_precede_the_flight():
    """Start and end are rounded up to the ms: a successor waiting for a rounded end cannot begin before
    its predecessor really ended (the emulator starts a service at the real arrival)."""
    s = settings(solver_time_limit_s=0.3)
    tasks = [point_task("a", 13.337, 21.111, service_time_s=1.2345), point_task("b", 27.7, 8.9, after=["a"],
                                                                                  service_time_s=0.7777)]
    outcome, violations = plan_and_validate(fleet=two_uavs(), tasks=tasks, grids=open_grids(s=s),
                                            config=planner_config(s))
    assert violations == []
    for route in outcome.plan.routes:
        for e in route.schedule:
            assert e.start_s >= e.arrival_s and e.end_s - e.start_s >= tasks[0 if e.task == "a" else 1].service_time_s
