"""The supervisor's hooks for its owner: ``on_plan_installed`` hears of every installed plan, and
``restore_state`` starts a run from a saved S_t (how a mission resumes after a restart)."""

from __future__ import annotations

import asyncio
import dataclasses

import pytest

from app.domain.events import EVENT_ADAPTER
from app.domain.execution import TaskStatus
from app.errors import ConflictError
from app.execution.resume import resume
from app.execution.runs import state_to_json
from app.execution.supervisor import ExecutionSupervisor
from app.fleet.emulator import MissionEmulator
from tests.execution.factories import make_run, make_supervisor, run_mission, run_settings


def test_plan_installed_hook_hears_the_initial_plan_and_each_replan():
    """Called once per installed plan, with that plan and the live S_t: the initial plan before
    anything flies, then the residual plan after the failure, which gives A nothing."""
    heard = []
    sup, report = run_mission([EVENT_ADAPTER.validate_python({"type": "uav_failure", "uav": "A", "t": 3.0})],
                              on_plan_installed=lambda plan, state: heard.append((plan, state, state.t)))
    assert len(heard) == 2 and report.runtime_events == 1
    (initial, state0, t0), (replanned, state1, t1) = heard
    assert t0 == 0.0 and any(r.uav == "A" and r.tasks for r in initial.routes)
    assert t1 >= 3.0 and not any(r.uav == "A" and r.tasks for r in replanned.routes)
    assert replanned is sup.plan and state0 is state1 is sup.state


def test_restored_state_is_where_the_run_continues():
    """A run stopped part-way and resumed from its saved S_t flies only what was left: nothing done
    before is flown again, every task ends done, and the report says it resumed."""

    async def fly_until(t_s: float):
        sup, coro = make_run()
        task = asyncio.ensure_future(coro)
        while sup.backend.now_s < t_s:
            await asyncio.sleep(0)
        sup.report()  # S_t refreshed from the backend, as a progress save does
        snapshot = {"state": state_to_json(sup.state)}
        task.cancel()
        return sup, snapshot

    _, plan, _, _ = make_supervisor()
    when = {e.task: e for r in plan.routes for e in r.schedule}
    cut = (when["pick.1"].end_s + when["drop.1"].start_s) / 2  # pick.1 done, its delivery still on board
    first, snapshot = asyncio.run(fly_until(cut))
    done_before = {t for t, status in snapshot["state"]["status"].items() if status == "done"}
    assert "pick.1" in done_before and "drop.1" not in done_before

    s = run_settings()
    context = dataclasses.replace(first.ctx, tasks=list(first.ctx.tasks))
    resumed = resume(context, snapshot, settings=s)
    backend = MissionEmulator(resumed.vehicles, start_s=resumed.state.t)
    sup = ExecutionSupervisor(context, backend, settings=s)
    sup.restore_state(resumed.state)
    assert sup.state is resumed.state
    resumed_at = resumed.state.t  # S_t is live from here on
    report = asyncio.run(sup.run(resumed.plan, fleet=resumed.fleet, tasks=list(resumed.tasks)))

    flown_again = {t for t, _, _ in sup.record.services} & done_before
    assert not flown_again and report.repeated_work == 0
    assert all(sup.state.status[t] == TaskStatus.done for t in done_before)
    assert sup.state.done_by["drop.1"] == sup.state.done_by["pick.1"]  # the payload stayed on board
    assert report.tasks_completed == report.tasks_total == len(context.tasks)
    assert resumed_at >= cut and min(end for _, _, end in sup.record.services) >= resumed_at
    assert any(n.startswith("resumed after a restart at mission time") for n in report.notes)


def test_restore_state_refuses_another_fleet_or_a_started_run():
    sup, coro = make_run()
    coro.close()
    other = dataclasses.replace(sup.state, uavs={k: v for k, v in sup.state.uavs.items() if k != "A"})
    with pytest.raises(ConflictError, match="UAVs"):
        sup.restore_state(other)
    flown, _ = run_mission()
    with pytest.raises(ConflictError, match="before the first plan"):
        flown.restore_state(dataclasses.replace(flown.state))
