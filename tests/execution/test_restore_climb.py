"""A UAV restored where it came down and still climbing when the next replan lands (issue 14, the
robustness run's seed 529: failure, restore, battery update -> a 0.41 s precedence overlap).

A restored UAV is on the ground: the replan of the restore plans its take-off. A replan a second
later saw it ``flying`` away from home and planned it as already at altitude, its first service
several seconds earlier than it could fly it; a successor on another UAV waited for that planned end
and started before the real one. The residual mission now plans a UAV that has not been seen in the
air since it last stood on the ground with a whole take-off (later than it flies, never earlier).
"""

from __future__ import annotations

import asyncio

import pytest

from app.domain import flight
from app.domain.energy import default_energy_model
from app.domain.events import EVENT_ADAPTER
from app.domain.execution import ExecutionState, TaskEventKind, UAVExecution, VehicleMode
from app.domain.fleet import UAV, Fleet
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task, TaskTarget
from app.execution.audit import FlightLog, audit_run
from app.planner.residual import residual_mission
from benchmarks.bench_robustness import Scene, _grids, bench_settings, fly, plan_tasks


def ev(**kw):
    return EVENT_ADAPTER.validate_python(kw)


def two_uav_scene(settings) -> Scene:
    """A (camera) must serve look.1; B (scanner) serves look.2 after it, waiting at look.2 meanwhile."""
    mpp, shape = 0.5, (80, 80)  # 40 m x 40 m, open
    semantic_map = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp, objects=[])
    fleet = Fleet(reserve=0.15, uavs=[
        UAV(id="A", capabilities=["camera"], position=(2.0, 2.0), speed_mps=3.0, energy_per_m=0.003, altitude_m=5.0),
        UAV(id="B", capabilities=["scanner"], position=(6.0, 2.0), speed_mps=3.0, energy_per_m=0.003, altitude_m=5.0),
    ])
    tasks = [
        Task(id="look.1", parent="look", kind="inspect", target=TaskTarget(position=(22.0, 24.0)),
             capabilities=["camera"], service_time_s=3.0),
        Task(id="look.2", parent="look", kind="inspect", target=TaskTarget(position=(26.0, 28.0)),
             capabilities=["scanner"], service_time_s=2.0, after=["look.1"]),
    ]
    return Scene("restore_climb", semantic_map, shape, mpp, fleet, tasks, _grids(semantic_map, shape, mpp, settings))


def flown(scene, settings, events):
    outcome, violations = plan_tasks(name=scene.name, fleet=scene.fleet, tasks=scene.tasks, grids=scene.grids,
                                     settings=settings)
    assert not violations
    return outcome.plan, asyncio.run(fly(scene, outcome.plan, events, settings))


@pytest.mark.parametrize("climbing_s", [0.5, 2.0, 4.0])
def test_replan_while_a_restored_uav_climbs_keeps_the_timeline(climbing_s):
    """failure (A, en route to look.1) -> restore (A, where it came down) -> any replan while A climbs."""
    s = bench_settings()
    scene = two_uav_scene(s)
    plan, _ = flown(scene, s, [])
    a_start = plan.route_of("A").schedule[0].start_s
    t_fail = round(a_start - 3.0, 2)  # in the air between home and look.1
    takeoff = flight.takeoff_time(default_energy_model().profile(scene.fleet.get("A")))
    assert climbing_s < takeoff  # the last replan lands mid-climb
    events = [ev(type="uav_failure", uav="A", t=t_fail), ev(type="uav_restore", uav="A", t=t_fail + 1.0),
              ev(type="battery_update", uav="B", battery=0.9, t=t_fail + 1.0 + climbing_s)]
    _, (report, violations, repeats, supervisor) = flown(scene, s, events)
    assert [e["installed"] for e in report.events] == [True, True, True]
    assert report.violations == [] and violations == []  # violations include the audit's timeline check
    assert repeats == report.repeated_work
    assert report.tasks_completed == report.tasks_total == 2
    assert report.operational_uavs_home == report.operational_uavs == 2
    # the flown times themselves (the audit checks them too): look.2 starts after look.1 ends
    assert supervisor.state.done_at["look.1"] <= supervisor.state.done_at["look.2"] - 2.0 + 1e-3


def test_last_plan_gives_the_climbing_uav_its_take_off():
    """The plan installed mid-climb starts A's first service no earlier than a whole take-off from now."""
    s = bench_settings()
    scene = two_uav_scene(s)
    plan, _ = flown(scene, s, [])
    t_fail = round(plan.route_of("A").schedule[0].start_s - 3.0, 2)
    installed = []
    import benchmarks.bench_robustness as bench

    original = bench.OperatorSupervisor.install

    async def spy(self, plan, **kw):
        installed.append((self.state.t, plan))
        return await original(self, plan, **kw)

    bench.OperatorSupervisor.install = spy
    try:
        events = [ev(type="uav_failure", uav="A", t=t_fail), ev(type="uav_restore", uav="A", t=t_fail + 1.0),
                  ev(type="battery_update", uav="B", battery=0.9, t=t_fail + 3.0)]
        flown(scene, s, events)
    finally:
        bench.OperatorSupervisor.install = original
    takeoff = flight.takeoff_time(default_energy_model().profile(scene.fleet.get("A")))
    t_last, last = installed[-1]
    assert t_last == pytest.approx(t_fail + 3.0)
    first = last.route_of("A").schedule[0]
    assert first.task == "look.1"
    assert first.start_s >= t_last + takeoff - 1e-3


def test_residual_plans_a_take_off_for_a_grounded_uav_reported_flying():
    """``grounded`` marks a UAV on the ground however its mode reads; without it the position rule holds."""
    fleet = Fleet(reserve=0.1, uavs=[UAV(id="A", position=(2.0, 2.0)), UAV(id="B", position=(6.0, 2.0))])
    tasks = [Task(id="t1", kind="inspect", target=TaskTarget(position=(10.0, 10.0)), capabilities=[])]
    state = ExecutionState(t=30.0, uavs={
        "A": UAVExecution("A", (12.0, 8.0), 0.9, mode=VehicleMode.flying),
        "B": UAVExecution("B", (14.0, 8.0), 0.9, mode=VehicleMode.flying),
    })
    plain = residual_mission(tasks=tasks, fleet=fleet, state=state)
    marked = residual_mission(tasks=tasks, fleet=fleet, state=state, grounded={"A"})
    assert [u.airborne for u in plain.fleet.uavs] == [None, None]
    assert [u.airborne for u in marked.fleet.uavs] == [False, None]


def test_audit_flags_a_service_started_off_its_schedule():
    """The one-timeline check of the audit: a start later than the plan in force is reported, a start on
    time is not; each start is held to the plan installed last before it was heard."""
    from app.domain.execution import TaskEvent
    from app.domain.plan import Plan, Route, ScheduleEntry

    def plan_with(start):
        entry = ScheduleEntry(task="t1", arrival_s=start, start_s=start, end_s=start + 1.0)
        return Plan(routes=[Route(uav="A", tasks=["t1"], schedule=[entry],
                                  waypoints=[(0.0, 0.0, 5.0), (1.0, 1.0, 5.0), (0.0, 0.0, 5.0)],
                                  task_waypoints={"t1": 1}, distance_m=2.8, energy=0.01, battery_at_home=0.99,
                                  duration_s=start + 3.0, ends_at_home=True)])

    fleet = Fleet(reserve=0.1, uavs=[UAV(id="A", position=(0.0, 0.0))])
    tasks = [Task(id="t1", kind="inspect", target=TaskTarget(position=(1.0, 1.0)), capabilities=[])]
    for started, expect in ((5.0, 0), (5.0004, 0), (6.5, 1)):
        log = FlightLog()
        log.plan_installed(plan_with(9.0))  # superseded before the start
        log(TaskEvent(TaskEventKind.landed, "A", 0.5, None, (0.0, 0.0), 1.0))
        log.plan_installed(plan_with(5.0))
        log(TaskEvent(TaskEventKind.started, "A", started, "t1", (1.0, 1.0), 0.9))
        log(TaskEvent(TaskEventKind.done, "A", started + 1.0, "t1", (1.0, 1.0), 0.9))
        audit = audit_run(log, tasks=tasks, fleet=fleet, applied_events=[])
        assert len(audit.timeline) == expect, audit.timeline
        if expect:
            assert "scheduled at 5.000 s" in audit.timeline[0]
