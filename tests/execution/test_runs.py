"""Whole runs on the field instance: one test per runtime event type, the report's invariants,
and the residual ablation."""

from __future__ import annotations

import asyncio

import pytest

from app.domain.events import EVENT_ADAPTER
from app.domain.execution import TaskStatus
from app.errors import ConflictError, GroundingError, NotFoundError
from tests.execution.factories import make_run, make_supervisor, point, run_mission


def ev(**kw):
    return EVENT_ADAPTER.validate_python(kw)


def assert_clean(report):
    assert report.constraint_violations == 0, report.violations
    assert report.operational_uavs_home == report.operational_uavs
    assert report.repeated_work == 0
    assert not report.replans_rejected


def test_no_events_completes_everything():
    _, report = run_mission()
    assert report.tasks_completed == report.tasks_total == 7
    assert report.runtime_events == 0 and report.replan_latency_s == []
    assert_clean(report)


def test_uav_failure_recovers_its_work():
    """The failed UAV's unfinished tasks are reassigned and completed; it is not counted home."""
    sup, report = run_mission([ev(type="uav_failure", uav="A", t=3.0)])
    assert report.affected_tasks > 0
    assert report.affected_tasks_recovered == report.affected_tasks
    assert report.tasks_completed == report.tasks_total
    assert report.operational_uavs == 2
    assert all(u != "A" for t, u in sup.state.done_by.items() if sup.state.done_at[t] > 3.0)
    assert_clean(report)


def test_battery_update_keeps_the_reserve():
    """A sagging battery sheds work rather than breaking the reserve."""
    _sup, report = run_mission([ev(type="battery_update", uav="B", battery=0.3, t=2.0)])
    assert report.affected_tasks_recovered == report.affected_tasks
    assert report.tasks_completed == report.tasks_total
    assert_clean(report)


def test_uav_restore_brings_a_failed_uav_back():
    sup, report = run_mission([ev(type="uav_failure", uav="A", t=1.0), ev(type="uav_restore", uav="A", t=4.0)])
    assert report.operational_uavs == 3 and sup.state.uavs["A"].operational
    assert report.tasks_completed == report.tasks_total
    assert_clean(report)


def test_task_insert_structured():
    insert = ev(type="task_insert", t=3.0, tasks=[{"id": "extra", "kind": "inspect", "position": [5.0, 35.0],
                                                   "capabilities": ["camera"]}])
    _, report = run_mission([insert])
    assert report.inserted_tasks == report.inserted_tasks_completed == 1
    assert report.tasks_total == 8 and report.tasks_completed == 8
    assert_clean(report)


def test_task_cancel_drops_the_pair_together():
    sup, report = run_mission([ev(type="task_cancel", task="pick.1", t=0.5)])
    assert sup.state.status["pick.1"] == sup.state.status["drop.1"] == TaskStatus.cancelled
    assert report.tasks_total == 5 and report.tasks_completed == 5 and report.tasks_cancelled == 2
    assert_clean(report)


def test_return_home_recalls_the_uav():
    sup, report = run_mission([ev(type="return_home", uav="C", t=2.0)])
    late = [t for t, u in sup.state.done_by.items() if u == "C" and sup.state.done_at[t] > 2.0]
    assert late == [] and report.operational_uavs_home == 3
    assert_clean(report)


def test_delivery_stays_with_the_uav_carrying_the_payload():
    sup, report = run_mission([ev(type="uav_failure", uav="A", t=9.0)])
    assert sup.state.done_by["pick.1"] == sup.state.done_by["drop.1"]
    assert_clean(report)


@pytest.mark.parametrize("event, error", [
    ({"type": "uav_failure", "uav": "Nope"}, NotFoundError),
    ({"type": "battery_update", "uav": "Nope", "battery": 0.5}, NotFoundError),
    ({"type": "uav_restore", "uav": "A"}, ConflictError),
    ({"type": "task_cancel", "task": "nothing"}, NotFoundError),
    ({"type": "return_home", "uav": "Nope"}, NotFoundError),
    ({"type": "task_insert", "tasks": [{"id": "look", "kind": "inspect", "position": [5, 5]}]}, Exception),
])
def test_bad_events_leave_the_mission_untouched(event, error):
    """Validation happens before any change: same statuses, same task list."""
    sup, *_ = make_supervisor()
    before = (dict(sup.state.status), len(sup.ctx.tasks))
    with pytest.raises(error):
        sup.check(ev(**event))
    assert (dict(sup.state.status), len(sup.ctx.tasks)) == before


def test_text_insert_without_a_match_is_a_grounding_error():
    sup, *_ = make_supervisor()
    with pytest.raises(GroundingError):
        sup.check(ev(type="task_insert", instruction="Photograph the purple giraffe."))


def test_an_unreadable_scheduled_insert_is_rejected_and_the_mission_flies_on():
    """Issue 12: a task_insert whose words cannot be read is rejected as that event; the rest completes."""
    _sup, report = run_mission([ev(type="task_insert", t=2.0, instruction="Frobnicate every glorp.")])
    assert report.tasks_completed == report.tasks_total == 7
    (event,) = report.events
    assert event["installed"] is False and "glorp" in event["rejected"]
    assert any("task_insert rejected" in n for n in report.notes)


def test_live_injection():
    async def go():
        sup, coro = make_run()
        task = asyncio.ensure_future(coro)
        while sup.backend.now_s < 1.0:
            await asyncio.sleep(0)
        await sup.inject(ev(type="uav_failure", uav="B"))
        return sup, await task
    sup, report = asyncio.run(go())
    assert report.runtime_events == 1 and not sup.state.uavs["B"].operational
    assert report.tasks_completed == report.tasks_total


def test_without_residual_replanning_work_is_repeated():
    """§V-D: forgetting progress redoes completed tasks."""
    _, report = run_mission([ev(type="uav_failure", uav="A", t=22.0)], ablation="residual")  # after take-off and a task
    assert report.repeated_work > 0


def test_without_capability_reasoning_violations_are_counted():
    """Payload work spread over the fleet by makespan alone: UAVs without the payload bay serve it."""
    tasks = [point(f"carry.{k}", x, y, kind="pickup", capabilities=["payload"], payload_kg=1.0)
             for k, (x, y) in enumerate([(5, 38), (38, 38), (38, 5), (20, 20)])]
    _, report = run_mission(ablation="capability", tasks=tasks)
    assert report.constraint_violations > 0
    assert any(v.startswith(("capability", "payload")) for v in report.violations)
