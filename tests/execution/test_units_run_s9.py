"""Issue 12, session 9: a delivery of several things flown on the emulator. Units delivered before a replan stay
delivered (never flown again), a unit whose load is on board stays with its carrier, and every replan validates."""

from __future__ import annotations

import asyncio

from app.domain.events import EVENT_ADAPTER
from app.domain.execution import ExecutionState, TaskEvent, TaskEventKind, TaskStatus, UAVExecution, VehicleMode
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap
from app.domain.tasks import TaskKind
from app.execution.report import RunRecorder
from app.execution.trace import ExecutionTrace
from app.mission.grounding import ground_mission
from app.planner.residual import residual_mission
from tests.execution.factories import field_fleet, make_run, point
from tests.factories import box


def unit_tasks(n: int = 4):
    """n units to a drop point 28 m from the payload UAV C, loaded at the home pads (no source on the map)."""
    semantic = SemanticMap(image_size=(200, 200), meters_per_pixel=0.2, objects=[box("drop", "landing_pad", 28, 20, 30, 22)])
    spec = MissionSpec(tasks=[TaskSpec(id="kits", kind="deliver", object_ids=["drop"], item="kits", item_count=n)])
    grounded = ground_mission(spec, semantic, fleet=field_fleet(), shape=(200, 200), meters_per_pixel=0.2)
    assert len([t for t in grounded.tasks if t.kind == TaskKind.deliver]) == n
    return grounded.tasks


def ev(**kw):
    return EVENT_ADAPTER.validate_python(kw)


def test_units_delivered_before_a_replan_stay_delivered():
    """A battery update on the carrier mid-run: the replanned routes hold none of the units already delivered, and
    each unit is delivered once, by the one UAV with a payload bay."""
    tasks = unit_tasks()
    drops = [t.id for t in tasks if t.kind == TaskKind.deliver]
    installed: list[tuple[set[str], set[str]]] = []  # (units delivered, units in the routes) per installed plan

    def on_plan(plan, state) -> None:
        delivered = {d for d in drops if state.status.get(d) == TaskStatus.done}
        installed.append((delivered, {t for r in plan.routes for t in r.tasks}))

    supervisor, coro = make_run([ev(type="battery_update", uav="C", battery=0.9, t=60.0)], tasks=tasks,
                                on_plan_installed=on_plan)
    report = asyncio.run(coro)
    assert len(installed) >= 2  # the initial plan and the replan
    delivered, routed = installed[-1]
    assert delivered and not delivered & routed  # some were delivered before the replan, and are not flown again
    assert all(supervisor.state.status[d] == TaskStatus.done for d in drops)
    assert {supervisor.state.done_by[d] for d in drops} == {"C"}
    assert report.repeated_work == 0 and report.constraint_violations == 0 and not report.replans_rejected
    assert report.tasks_completed == report.tasks_total == len(tasks)


def test_the_trace_flags_a_second_load_in_a_full_bay():
    """As flown: a second pickup of unknown weight before the first is delivered overfills the bay; after the
    delivery the same pickup is fine."""
    fleet = field_fleet()
    tasks = [point("p0", 5, 5, kind="pickup", capabilities=["payload"]),
             point("d0", 9, 9, kind="deliver", capabilities=["payload"], pair="p0"),
             point("p1", 6, 6, kind="pickup", capabilities=["payload"]),
             point("d1", 9, 9, kind="deliver", capabilities=["payload"], pair="p1")]

    def fly(order: list[str]) -> list[str]:
        state = ExecutionState(uavs={u.id: UAVExecution(u.id, u.position, u.battery) for u in fleet.uavs},
                               status={t.id: TaskStatus.pending for t in tasks})
        record = RunRecorder()
        trace = ExecutionTrace(fleet=fleet, tasks=tasks, state=state, record=record)
        for k, task in enumerate(order):
            trace.on_message(TaskEvent(TaskEventKind.started, "C", 2.0 * k, task))
            trace.on_message(TaskEvent(TaskEventKind.done, "C", 2.0 * k + 1, task))
        return [key[0] for key in record.violations]

    assert fly(["p0", "p1", "d0", "d1"]) == ["payload_bay"]
    assert fly(["p0", "d0", "p1", "d1"]) == []


def test_a_load_from_home_stays_with_the_uav_that_took_off_with_it():
    """Residual replanning: a delivery loaded at home is pinned to its airborne UAV; on the ground at home (or
    with its UAV down) any UAV with a bay may take it."""
    fleet = field_fleet()
    fleet = fleet.model_copy(update={"uavs": [*fleet.uavs, fleet.uavs[2].model_copy(update={"id": "D",
                                                                                            "position": (8.0, 2.0)})]})
    drop = point("drop", 30, 30, kind="deliver", capabilities=["payload"])

    def allowed(mode: VehicleMode, operational: bool = True):
        state = ExecutionState(uavs={u.id: UAVExecution(u.id, u.position, u.battery, operational=operational or u.id != "C",
                                                        mode=mode if u.id == "C" else VehicleMode.landed)
                                     for u in fleet.uavs},
                               status={"drop": TaskStatus.pending}, assignment={"drop": "C"})
        (task,) = residual_mission(tasks=[drop], fleet=fleet, state=state).tasks
        return task.uavs

    assert allowed(VehicleMode.flying) == ["C"]
    assert allowed(VehicleMode.landed) is None
    assert "C" not in allowed(VehicleMode.failed, operational=False)
