"""Plans, validation and the emulator share one flight model: for random scenes with obstacles (so routes
turn corners) the emulator flies every planned route within 1 % of the planner's timeline, and the
validator checks energy on that timeline (take-off, landing and hover included)."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from app.domain import flight
from app.domain.energy import FlightEnergyModel
from app.domain.execution import RouteUpload, TaskEvent, TaskItem
from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, OccupancyGrid
from app.domain.tasks import Task, TaskTarget
from app.fleet.emulator import MissionEmulator
from app.planner.validator import validate_plan
from app.services.pipeline import build_grids, plan_tasks
from tests.factories import settings

MPP = 0.5


def random_scene(seed: int):
    """A 60 m x 60 m field with a few random buildings, 2-3 UAVs with random flight settings, 6-10 targets,
    one of which waits for a long task on another UAV (so that UAV hovers until it is done)."""
    rng = np.random.default_rng(seed)
    cells = np.zeros((120, 120), dtype=np.uint8)
    for _ in range(5):
        r, c = rng.integers(20, 100, 2)
        cells[r : r + rng.integers(6, 20), c : c + rng.integers(6, 20)] = OCCUPIED
    cells[:12, :] = 0  # homes along the top edge stay free
    grids = build_grids(OccupancyGrid(cells, MPP), settings())
    uavs = [UAV(id=f"U{k}", capabilities=["camera", f"only{k}"], position=(5.0 + 4 * k, 3.0), speed_mps=float(rng.uniform(3, 10)),
                energy_per_m=0.0005, altitude_m=float(rng.uniform(8, 40)), accel_mps2=float(rng.uniform(1, 4)),
                jerk_mps3=float(rng.uniform(0.5, 3)), acceptance_m=float(rng.uniform(0.2, 3)),
                hover_energy_per_s=0.0004)
            for k in range(int(rng.integers(2, 4)))]
    free = np.argwhere(grids.fine.cells[24:, :] == 0)
    picks = free[rng.choice(len(free), int(rng.integers(6, 11)), replace=False)]
    # look.0 is long and only U0 can fly it; look.2 waits for it and only U1 can fly that: U1 hovers
    special = {0: (["only0"], 25.0, []), 2: (["only1"], 2.0, ["look.0"])}
    tasks = [Task(id=f"look.{k}", parent="look", kind="inspect", capabilities=special.get(k, (["camera"],))[0],
                  target=TaskTarget(position=((c + 0.5) * MPP, (r + 24 + 0.5) * MPP)),
                  service_time_s=special[k][1] if k in special else float(rng.uniform(0, 5)), service_energy=0.01,
                  after=special[k][2] if k in special else []) for k, (r, c) in enumerate(picks)]
    return Fleet(reserve=0.2, uavs=uavs), tasks, grids


def emulate(plan, fleet: Fleet, tasks: list[Task]) -> dict[tuple[str, str | None], float]:
    """Event times of the plan flown on the emulator (uploads like the supervisor's)."""
    by_id = {t.id: t for t in tasks}
    emu = MissionEmulator(fleet, step_s=0.5)
    events: dict[tuple[str, str | None], float] = {}
    emu.subscribe(lambda m: events.setdefault((m.kind.value, m.task or m.uav), m.t) if isinstance(m, TaskEvent) else None)

    async def fly() -> None:
        for r in plan.routes:
            items = tuple(TaskItem(task=e.task, waypoint=r.task_waypoints[e.task], service_s=e.end_s - e.start_s,
                                   energy=by_id[e.task].service_energy, not_before_s=e.start_s) for e in r.schedule)
            await emu.upload(RouteUpload(r.uav, tuple(r.waypoints), items))
        await emu.start()
        await emu.advance(3000.0)

    asyncio.run(fly())
    events["battery"] = emu.snapshot()  # type: ignore[assignment]
    return events


def planned_and_flown_agree(seed: int) -> float:
    """Plan a random scene, fly it on the emulator, assert the timelines agree; returns the planned waits [s]."""
    fleet, tasks, grids = random_scene(seed)
    outcome, violations = plan_tasks(name="random", fleet=fleet, tasks=tasks, grids=grids,
                                     settings=settings(solver_time_limit_s=5.0, solver_deterministic=True))
    assert not violations
    plan = outcome.plan
    assert any(len(r.waypoints) > len(r.tasks) + 2 for r in plan.routes), "no route turns a corner"
    waits = sum(e.start_s - e.arrival_s for r in plan.routes for e in r.schedule)
    flown = emulate(plan, fleet, tasks)
    snapshot = flown.pop("battery")
    for r in plan.routes:
        for e in r.schedule:
            assert flown[("started", e.task)] == pytest.approx(e.start_s, rel=0.01)
            assert flown[("done", e.task)] == pytest.approx(e.end_s, rel=0.01)
        if r.tasks:
            assert flown[("landed", r.uav)] == pytest.approx(r.start_s + r.duration_s, rel=0.01)
            assert snapshot[r.uav].battery == pytest.approx(r.battery_at_home, abs=1e-6)
    return waits


@pytest.mark.parametrize("seed", range(6))
def test_emulator_flies_the_planned_timeline_within_one_percent(seed):
    planned_and_flown_agree(seed)


def test_the_agreement_covers_hovering_waits():
    """Some random scenes make a UAV wait for a predecessor elsewhere: the waits agree as well."""
    waits = [planned_and_flown_agree(seed) for seed in range(6, 12)]
    assert sum(w > 0.5 for w in waits) >= 1, waits


def test_validator_checks_the_reserve_on_the_flown_timeline():
    """A plan valid when hover is free breaks the reserve once the same routes pay for take-off, landing and
    hover: the energy check is on the whole timeline, not on metres alone."""
    fleet, tasks, grids = random_scene(1)
    outcome, violations = plan_tasks(name="random", fleet=fleet, tasks=tasks, grids=grids,
                                     settings=settings(solver_time_limit_s=5.0, solver_deterministic=True))
    assert not violations
    route = max(outcome.plan.routes, key=lambda r: r.energy)
    uav = fleet.get(route.uav)
    left = uav.battery - route.energy - fleet.reserve
    profile = FlightEnergyModel().profile(uav)
    hovered = flight.takeoff_time(profile) + flight.landing_time(profile) + sum(e.start_s - e.arrival_s
                                                                                 for e in route.schedule)
    hover = uav.hover_energy_per_s + 1.5 * left / hovered  # more than the margin over the time it hovers
    costly = fleet.model_copy(update={"uavs": [u.model_copy(update={"hover_energy_per_s": hover}) if u.id == uav.id
                                               else u for u in fleet.uavs]})
    found = validate_plan(outcome.plan, fleet=costly, tasks=tasks, fine=grids.fine, raw=grids.raw)
    assert [v.kind for v in found if v.uav == uav.id] == ["energy"]
