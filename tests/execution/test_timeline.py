"""One timeline (issue 14): what the fleet flies is what the validator checked, across replans.

The two repros of the issue, each audited independently of the supervisor (:mod:`app.execution.audit`):
the README walkthrough on the warehouse (a failure while BigDrone_1 serves a rack: the service must
finish, not start again) and a highway crash with a failure, a battery drop and an insertion (no
successor may start before the fire it waits for is out).
"""

from __future__ import annotations

import asyncio

import pytest

from app.domain.events import EVENT_ADAPTER
from app.domain.execution import RouteUpload, TaskEvent, TaskEventKind, TaskItem, VehicleMode
from app.domain.fleet import UAV, Fleet
from app.fleet.emulator import MissionEmulator
from benchmarks.bench_robustness import bench_settings, builtin_scene, fly, highway_scene, plan_tasks


def ev(**kw):
    return EVENT_ADAPTER.validate_python(kw)


def planned(scene, settings):
    outcome, violations = plan_tasks(name=scene.name, fleet=scene.fleet, tasks=scene.tasks, grids=scene.grids,
                                     settings=settings)
    assert not violations
    return outcome.plan


def fly_logged(scene, plan, events, settings):
    """(report, audit violations, audit repeated work, task events as flown)."""
    flown: list[TaskEvent] = []
    import benchmarks.bench_robustness as bench

    class Logged(MissionEmulator):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            self.subscribe(lambda m: flown.append(m) if isinstance(m, TaskEvent) else None)

    original, bench.MissionEmulator = bench.MissionEmulator, Logged
    try:
        report, violations, repeats, _ = asyncio.run(fly(scene, plan, list(events), settings))
    finally:
        bench.MissionEmulator = original
    return report, violations, repeats, flown


def test_warehouse_service_in_progress_finishes_across_a_replan():
    """README walkthrough: SmallDrone_1 fails while BigDrone_1 is inspecting a rack. The rack is served
    once, for its full service time, and the report's repeated work is what was really repeated (0)."""
    s = bench_settings()
    scene = builtin_scene("warehouse", s)
    plan = planned(scene, s)
    route = plan.route_of("BigDrone_1")
    entry = next(e for e in route.schedule if e.start_s > 10.0)
    t_fail = round(entry.start_s + 1.0, 3)  # mid-service
    report, violations, repeats, flown = fly_logged(scene, plan, [ev(type="uav_failure", uav="SmallDrone_1", t=t_fail)], s)
    starts = [m for m in flown if m.kind == TaskEventKind.started and m.task == entry.task]
    ends = [m for m in flown if m.kind == TaskEventKind.done and m.task == entry.task]
    assert len(starts) == 1 and len(ends) == 1, [(m.kind, m.uav, m.t) for m in starts + ends]
    assert starts[0].uav == ends[0].uav == "BigDrone_1"
    assert ends[0].t - starts[0].t == pytest.approx(entry.end_s - entry.start_s, abs=2e-3)
    assert report.repeated_work == repeats == 0
    assert violations == [] and report.violations == []
    assert report.events[0]["installed"]


@pytest.mark.parametrize("events", [
    [("uav_failure", "Tanker_2", 22.08), ("task_insert", None, 31.9), ("battery_update", "Scout_2", 34.5)],
    [("task_insert", None, 9.37), ("uav_failure", "Tanker_2", 20.5), ("battery_update", "Scout_2", 32.0)],
    [("battery_update", "Scout_1", 10.7), ("uav_failure", "Tanker_1", 11.9), ("task_insert", None, 22.5)],
])
def test_highway_crash_failure_battery_insert_keeps_precedence(events):
    """Issue repro: photographs wait for the fire to be out. Before the fix the trace reported
    'Scout_1/photograph_vehicle...: started before suppress_fire.fire_1 ended' although the flown times
    were in order (the schedule rounded to the nearest ms; the check ran before the tanker's end was heard)."""
    s = bench_settings()
    scene = highway_scene(s)
    plan = planned(scene, s)
    evs = []
    for kind, uav, t in events:
        if kind == "task_insert":
            evs.append(ev(type=kind, t=t, tasks=[{"id": "extra", "kind": "photograph", "position": [30.0, 30.0],
                                                  "after": ["suppress_fire.fire_1"]}]))
        elif kind == "battery_update":
            evs.append(ev(type=kind, uav=uav, battery=0.35, t=t))
        else:
            evs.append(ev(type=kind, uav=uav, t=t))
    report, violations, repeats, flown = fly_logged(scene, plan, evs, s)
    assert report.violations == [] and violations == []
    assert repeats == report.repeated_work  # water lost with a failed tanker is collected again, and said so
    ends = {m.task: m.t for m in flown if m.kind == TaskEventKind.done}
    for m in flown:
        if m.kind == TaskEventKind.started and m.task.startswith("photograph_vehicle"):
            assert m.t >= ends["suppress_fire.fire_1"] - 1e-3
    assert report.operational_uavs_home == report.operational_uavs
    assert all(why in ("insufficient_energy", "unreachable", "no_capable_uav") for why in report.unfinished.values())


def test_emulator_continues_the_service_a_new_route_opens_with():
    """An upload whose first item is the service in progress (at waypoint 0) goes on serving it: no
    second start, the remaining time only."""
    fleet = Fleet(reserve=0.1, uavs=[UAV(id="A", position=(0.0, 0.0), speed_mps=2.0)])
    emu = MissionEmulator(fleet, step_s=0.1)
    seen: list[TaskEvent] = []
    emu.subscribe(lambda m: seen.append(m) if isinstance(m, TaskEvent) else None)

    async def scenario() -> float:
        await emu.upload(RouteUpload("A", ((0, 0, 5), (4, 0, 5), (0, 0, 5)), (TaskItem("t", 1, 4.0, 0.01),)))
        await emu.start()
        while not seen:  # take off, fly 4 m, start serving (the flight model's timeline)
            await emu.advance(emu.now_s + 0.1)
        started = seen[0].t
        await emu.advance(started + 2.0)  # half of the 4 s service
        assert emu.snapshot()["A"].mode == VehicleMode.serving
        await emu.upload(RouteUpload("A", ((4, 0, 5), (0, 0, 5)),
                                     (TaskItem("t", 0, 2.0, 0.005, not_before_s=emu.now_s),)))
        await emu.advance(emu.now_s + 60.0)
        return started

    started = asyncio.run(scenario())
    kinds = [(m.kind, m.task, round(m.t - started, 3)) for m in seen if m.task]
    assert kinds == [(TaskEventKind.started, "t", 0.0), (TaskEventKind.done, "t", 4.0)]


def test_uav_that_cannot_reach_home_stops_flying_its_old_route():
    """A battery drop below the cost of the way home: the residual mission lands the UAV where it is.
    Before, no route was uploaded for it: it flew on with its old tasks until its battery ran dry."""
    from tests.execution.factories import run_mission

    # t = 30 s: airborne, 47 m out (the flight model's take-off takes the first ~18 s)
    sup, report = run_mission([ev(type="battery_update", uav="A", battery=0.01, t=30.0)])
    late = [t for t, u in sup.state.done_by.items() if u == "A" and sup.state.done_at[t] > 30.0]
    assert late == []
    assert not sup.state.uavs["A"].operational
    assert any("A lands where it is" in n for n in report.notes)
    assert not any("dropped out" in n for n in report.notes)
    assert report.operational_uavs == report.operational_uavs_home == 2
    assert report.tasks_completed == report.tasks_total
