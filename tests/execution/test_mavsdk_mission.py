"""A built-in scenario (warehouse) flown end to end on simulated MAVLink vehicles through the real MAVSDK
client: one vehicle's heartbeat stops and another's battery drops mid-mission, both noticed by the backend
itself (no posted event), replanned, and flown to the end. The scenario's own task insert is left out:
this energy-tight fleet cannot absorb it on top of losing a vehicle (the emulator agrees).

Lock-step: the backend reads mission time from the simulator's clock, and the simulated world stands still
while the ground station computes a replan. Otherwise every wall second a loaded machine spends planning is
five seconds the vehicles fly on a plan made for where they were: at 0.6 s of extra planning time per
replan a survivor landed under its reserve, at 1.5 s a task was lost (measured by slowing the planner)."""

from __future__ import annotations

import asyncio
import dataclasses
import math
from pathlib import Path

import pytest

import app.execution.supervisor as supervisor_module
from app.fleet.mavsdk_backend import MavsdkBackend
from app.fleet.mavsdk_config import mavsdk_config
from app.fleet.sim import SimFleet
from app.services.scenario_run import execute_scenario
from app.services.scenarios import load_scenario
from tests.factories import settings as make_settings
from tests.fleet.mavlink_support import assert_released, resources

WAREHOUSE = Path(__file__).resolve().parents[2] / "scenarios" / "warehouse"
TIME_SCALE = 5.0  # mission seconds per wall second
HOLD_ENERGY_PER_S = 0.001  # the warehouse's inspections: 0.004 battery over 4 s
DROP = 0.1


async def at_mission_time(backend: MavsdkBackend, t: float) -> None:
    while backend.now_s < t:
        await asyncio.sleep(0.02)


async def faults(sim: SimFleet, backend: MavsdkBackend) -> None:
    """SmallDrone_2 goes silent at 8 s (noticed 2 s of wall time later); BigDrone_1 loses 10 % of its
    charge at once at 40 s."""
    await at_mission_time(backend, 8.0)
    sim.stop_heartbeats("SmallDrone_2")
    await at_mission_time(backend, 40.0)
    sim.drop_battery("BigDrone_1", sim.state("BigDrone_1")["battery"] - DROP)


@pytest.mark.slow
def test_warehouse_on_mavlink_vehicles_with_a_heartbeat_loss_and_a_battery_drop(tmp_path, monkeypatch):
    before = resources()
    world: list[SimFleet] = []
    plan_and_validate = supervisor_module.plan_and_validate

    def lockstep(*args, **kwargs):  # the replan's search, with simulated time held still
        with world[0].frozen():
            return plan_and_validate(*args, **kwargs)

    monkeypatch.setattr(supervisor_module, "plan_and_validate", lockstep)
    scenario = load_scenario(WAREHOUSE).scenario
    settings = make_settings()

    async def go():
        with SimFleet.for_fleet(scenario.fleet, scenario.georef, flavours=("px4", "ardupilot", "px4"),
                                speedup=TIME_SCALE, hold_energy_per_s=HOLD_ENERGY_PER_S) as sim:
            world.append(sim)
            config = dataclasses.replace(mavsdk_config(settings, fleet=scenario.fleet, georef=scenario.georef,
                                                       vehicles=sim.connections(), time_scale=TIME_SCALE),
                                         clock=sim.clock)
            backend = MavsdkBackend(scenario.fleet, config)
            injector = asyncio.ensure_future(faults(sim, backend))
            try:
                report = await execute_scenario(WAREHOUSE, settings=settings, backend=backend, events=[])
            finally:
                injector.cancel()
                await asyncio.gather(injector, return_exceptions=True)
                await backend.close()
            return report, {u.id: sim.state(u.id) for u in scenario.fleet.uavs}

    report, truth = asyncio.run(asyncio.wait_for(go(), 55.0))
    vehicle = [(e["type"], e["uav"]) for e in report.events if e.get("source") == "vehicle"]
    assert vehicle == [("uav_failure", "SmallDrone_2"), ("battery_update", "BigDrone_1")]
    assert all(e["installed"] for e in report.events)
    assert report.affected_tasks > 0 and report.affected_tasks_recovered == report.affected_tasks
    assert report.repeated_work == 0 and report.constraint_violations == 0, report.violations
    assert report.operational_uavs == 2 and report.operational_uavs_home == 2
    assert report.tasks_completed == report.tasks_total - len(report.unfinished)
    for uid in ("BigDrone_1", "SmallDrone_1"):  # the operational ones landed at home, disarmed
        east, north, up = truth[uid]["enu"]
        assert math.hypot(east, north) < 1.0 and up == 0.0 and not truth[uid]["armed"]
    flown = truth["BigDrone_1"]["odometer_m"] + truth["SmallDrone_1"]["odometer_m"]
    assert report.distance_m > flown - 3.0  # from telemetry: the survivors' whole flights, plus the lost one's start
    assert_released(before)
