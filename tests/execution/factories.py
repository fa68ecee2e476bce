"""A 40 m x 40 m open field, three UAVs and seven tasks (one pickup-delivery pair): small enough
that a whole run with events takes well under a second."""

from __future__ import annotations

import asyncio

from app.domain.fleet import UAV, Fleet
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task, TaskTarget
from app.execution.supervisor import ExecutionSupervisor, MissionContext
from app.fleet.emulator import MissionEmulator
from app.mission.rules import RulesInterpreter
from app.services.pipeline import plan_tasks, planner_config
from tests.factories import open_grids, settings


def field_fleet() -> Fleet:
    return Fleet(reserve=0.2, uavs=[
        UAV(id="A", capabilities=["camera"], position=(2.0, 2.0), speed_mps=4.0, energy_per_m=0.002),
        UAV(id="B", capabilities=["camera"], position=(4.0, 2.0), speed_mps=4.0, energy_per_m=0.002),
        UAV(id="C", capabilities=["camera", "payload"], position=(6.0, 2.0), speed_mps=3.0, energy_per_m=0.003,
            payload_kg=2.0),
    ])


def point(tid: str, x: float, y: float, **kw) -> Task:
    kw.setdefault("capabilities", ["camera"])
    return Task(id=tid, parent=tid.split(".")[0], kind=kw.pop("kind", "inspect"), target=TaskTarget(position=(x, y)),
                service_time_s=2.0, **kw)


def field_tasks() -> list[Task]:
    return [
        point("look.1", 10, 30), point("look.2", 20, 35), point("look.3", 30, 30),
        point("look.4", 35, 10), point("look.5", 25, 15),
        point("pick.1", 15, 10, kind="pickup", capabilities=["payload"], payload_kg=1.0),
        point("drop.1", 30, 20, kind="deliver", capabilities=["payload"], payload_kg=1.0, pair="pick.1"),
    ]


def run_settings():
    return settings(solver_time_limit_s=0.5, replan_time_limit_s=0.2)


def make_supervisor(*, ablation=None, tasks=None, **supervisor_options):
    """(supervisor, its initial plan, fleet, tasks) on the field instance, nothing flown yet; ``supervisor_options``
    go to :class:`ExecutionSupervisor` (e.g. ``on_plan_installed``)."""
    s = run_settings()
    fleet, tasks = field_fleet(), tasks or field_tasks()
    grids = open_grids(s=s)
    overrides = {"ignore_capabilities": True} if ablation == "capability" else {}
    outcome, violations = plan_tasks(name="field", fleet=fleet, tasks=tasks, grids=grids, settings=s,
                                     config_overrides=overrides)
    assert not violations or ablation
    ctx = MissionContext(name="field", semantic_map=SemanticMap(image_size=(80, 80), meters_per_pixel=0.5, objects=[]),
                         shape=(80, 80), meters_per_pixel=0.5, grids=grids, fleet=fleet, tasks=list(tasks),
                         planner=planner_config(s), interpreter=RulesInterpreter())
    supervisor = ExecutionSupervisor(ctx, MissionEmulator(fleet), settings=s, ablation=ablation, **supervisor_options)
    return supervisor, outcome.plan, fleet, list(tasks)


def make_run(events=(), *, ablation=None, tasks=None, **supervisor_options):
    """(supervisor, coroutine running the mission) on the field instance (see :func:`make_supervisor`)."""
    supervisor, plan, fleet, tasks = make_supervisor(ablation=ablation, tasks=tasks, **supervisor_options)
    return supervisor, supervisor.run(plan, fleet=fleet, tasks=tasks, events=list(events))


def run_mission(events=(), **kw):
    supervisor, coro = make_run(events, **kw)
    return supervisor, asyncio.run(coro)
