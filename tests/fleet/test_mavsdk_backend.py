"""The MAVSDK backend flying simulated MAVLink vehicles (PX4 and ArduPilot flavours) through the real
MAVSDK 4.x client: routes, readiness gates, link loss, battery events, refusals and failsafes.
Every test is bounded by a wall-time timeout and checked for leftover threads and sockets."""

from __future__ import annotations

import asyncio
import math
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from app.domain.execution import AlertKind, RouteUpload, TaskItem, VehicleMode
from app.errors import FleetError
from app.fleet.backend import FleetBackend
from tests.fleet.mavlink_support import Recorder, backend_for, closing, fly_until_down, run, sim_for, yard_fleet

pytestmark = pytest.mark.usefixtures("released")


def out_and_back(uav_id: str, start: tuple[float, float], dx: float, task: str, service_s: float = 2.0) -> RouteUpload:
    """start -> start + (dx, 0) serving ``task`` -> start."""
    x, y = start
    return RouteUpload(uav_id, ((x, y, 3.0), (x + dx, y, 3.0), (x, y, 3.0)),
                       (TaskItem(task, 1, service_s, 0.02),))


def test_flies_a_route_on_three_vehicles_of_both_flavours():
    """Every task is started at its waypoint and done after its service; every vehicle lands home (< 1 m);
    distance and battery come from the vehicles' telemetry."""
    fleet = yard_fleet(3)

    async def go():
        with sim_for(fleet, ("px4", "ardupilot", "px4"), hold_energy_per_s=0.01) as sim:
            backend = backend_for(fleet, sim)
            assert isinstance(backend, FleetBackend)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                for i, uav in enumerate(fleet.uavs):
                    await backend.upload(out_and_back(uav.id, uav.position, 6.0 + 2 * i, f"t{i}"))
                await backend.start()
                end = await fly_until_down(backend, 90.0)
                return seen, backend.snapshot(), end, {u.id: sim.state(u.id) for u in fleet.uavs}

    seen, snap, end, truth = run(go(), 40.0)
    for i, uav in enumerate(fleet.uavs):
        assert seen.kinds(uav.id) == [("started", f"t{i}"), ("done", f"t{i}"), ("landed", None)]
        started, done = (e for e in seen.events if e.uav == uav.id and e.task)
        assert done.t - started.t == pytest.approx(2.0, abs=1.0)  # the hold is the service [mission s]
        assert math.dist(started.position, (uav.position[0] + 6.0 + 2 * i, uav.position[1])) < 1.0
        assert snap[uav.id].mode == VehicleMode.landed
        assert math.dist(snap[uav.id].position, uav.home_point) < 1.0
        assert snap[uav.id].odometer_m == pytest.approx(2 * (6.0 + 2 * i), abs=1.0)
        assert snap[uav.id].battery == pytest.approx(truth[uav.id]["battery"], abs=0.011)
        assert truth[uav.id]["armed"] is False
    assert end < 60.0


def test_connected_gate_names_the_vehicle_that_never_answers():
    fleet = yard_fleet(2)

    async def go():
        with sim_for(fleet) as sim:
            urls = sim.urls()
            backend = backend_for(fleet, sim, connect_timeout_s=1.0)
            # U1 is expected with a system id nobody announces
            from app.fleet.mavsdk_config import VehicleLink
            backend._crafts["U1"].link = VehicleLink(urls["U1"], 42)
            async with closing(backend):
                await backend.connect()

    with pytest.raises(FleetError, match=r"gate 'connected'.*'U1' \(system id 42"):
        run(go(), 20.0)


def test_health_gate_times_out_with_what_is_not_ok():
    """A vehicle whose sensors never get healthy (still booting) fails the health gate, by name."""
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet, ("ardupilot",), boot_s=1e6) as sim:
            backend = backend_for(fleet, sim, health_timeout_s=1.0)
            async with closing(backend):
                await backend.connect()

    with pytest.raises(FleetError, match=r"gate 'health'.*'U0'.*armable=False"):
        run(go(), 20.0)


def test_heartbeat_loss_is_a_uav_failure_within_4_s():
    fleet = yard_fleet(2)

    async def go():
        with sim_for(fleet) as sim:
            backend = backend_for(fleet, sim)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                for uav in fleet.uavs:
                    await backend.upload(out_and_back(uav.id, uav.position, 15.0, f"t{uav.id}"))
                await backend.start()
                await backend.advance(3.0)
                stopped = time.monotonic()
                sim.stop_heartbeats("U1")
                while not seen.alerts and time.monotonic() - stopped < 8.0:
                    await backend.advance(backend.now_s + 5.0)  # returns early on an event
                return seen, stopped, backend.snapshot()

    seen, stopped, snap = run(go(), 30.0)
    failures = [(wall, a) for wall, a in seen.alerts if a.kind == AlertKind.uav_failure]
    assert [a.uav for _, a in failures] == ["U1"]
    assert failures[0][0] - stopped <= 4.0
    assert snap["U1"].mode == VehicleMode.failed and snap["U0"].mode != VehicleMode.failed


def test_battery_drop_is_a_battery_update():
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet) as sim:
            backend = backend_for(fleet, sim)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                await backend.upload(out_and_back("U0", (2.0, 2.0), 15.0, "t"))
                await backend.start()
                await backend.advance(3.0)
                sim.drop_battery("U0", 0.45)
                await backend.advance(backend.now_s + 30.0)
                return seen

    seen = run(go(), 30.0)
    updates = [a for _, a in seen.alerts if a.kind == AlertKind.battery_update]
    # BATTERY_STATUS streams at 2 Hz of wall time = 5 mission s at 10x: the reading may be up to 15 m of flight later
    assert len(updates) == 1 and updates[0].uav == "U0" and 0.38 <= updates[0].battery <= 0.46


def test_a_refused_arm_drops_that_vehicle_only():
    """One vehicle denies arming: the others fly, it is reported failed with the reason; if every vehicle
    refuses, start() fails with a clear error."""
    fleet = yard_fleet(2)

    async def go(refusing: tuple[str, ...]):
        with sim_for(fleet, ("px4", "ardupilot")) as sim:
            for uid in refusing:
                sim.refuse(uid, mav.MAV_CMD_COMPONENT_ARM_DISARM)
            backend = backend_for(fleet, sim)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                for uav in fleet.uavs:
                    await backend.upload(out_and_back(uav.id, uav.position, 5.0, f"t{uav.id}"))
                await backend.start()
                await fly_until_down(backend, 60.0)
                return seen, backend.snapshot()

    seen, snap = run(go(("U1",)), 40.0)
    [(_, alert)] = seen.alerts
    assert alert.kind == AlertKind.uav_failure and alert.uav == "U1" and "arm failed (COMMAND_DENIED)" in alert.detail
    assert snap["U1"].mode == VehicleMode.failed and snap["U0"].mode == VehicleMode.landed
    with pytest.raises(FleetError, match="no vehicle could start.*'U0': arm failed"):
        run(go(("U0", "U1")), 40.0)


def test_a_self_initiated_return_is_reported_and_lands_home():
    """At 2x: the flight mode comes with the 1 Hz heartbeat, and a faster return would be over before it."""
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet, ("ardupilot",), speedup=2.0) as sim:
            backend = backend_for(fleet, sim)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                await backend.upload(out_and_back("U0", (2.0, 2.0), 15.0, "t"))
                await backend.start()
                await backend.advance(6.0)
                sim.failsafe("U0", "rtl")
                await fly_until_down(backend, 60.0)
                return seen, backend.snapshot()

    seen, snap = run(go(), 30.0)
    assert [a.kind for _, a in seen.alerts] == [AlertKind.return_home]
    assert seen.kinds("U0")[-1] == ("landed", None) and ("done", "t") not in seen.kinds("U0")
    assert math.dist(snap["U0"].position, (2.0, 2.0)) < 1.0


@pytest.mark.parametrize("flavour", ["px4", "ardupilot"])
def test_a_new_route_in_flight_replaces_the_mission(flavour):
    """Pause, upload, resume: the vehicle serves the new route's task and not the old one."""
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet, (flavour,)) as sim:
            backend = backend_for(fleet, sim)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                await backend.upload(out_and_back("U0", (2.0, 2.0), 20.0, "old"))
                await backend.start()
                await backend.advance(4.0)
                here = backend.snapshot()["U0"].position
                t0 = time.monotonic()
                await backend.upload(RouteUpload("U0", ((*here, 3.0), (here[0], 8.0, 3.0), (2.0, 2.0, 3.0)),
                                                 (TaskItem("new", 1, 1.0, 0.01),)))
                swap = time.monotonic() - t0
                await fly_until_down(backend, 80.0)
                return seen, swap, backend.snapshot()

    seen, swap, snap = run(go(), 40.0)
    assert seen.kinds("U0") == [("started", "new"), ("done", "new"), ("landed", None)]
    assert swap < 1.0
    assert math.dist(snap["U0"].position, (2.0, 2.0)) < 1.0


def test_a_silent_vehicle_cannot_stall_a_replan():
    """In flight, a route for a vehicle that has gone silent fails fast and drops that vehicle out (a
    uav_failure alert) instead of raising: one vehicle never stops the mission."""
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet) as sim:
            backend = backend_for(fleet, sim, command_timeout_s=1.0)
            seen = Recorder()
            backend.subscribe(seen)
            async with closing(backend):
                await backend.upload(out_and_back("U0", (2.0, 2.0), 15.0, "t"))
                await backend.start()
                sim.stop_heartbeats("U0")
                t0 = time.monotonic()
                await backend.upload(out_and_back("U0", (2.0, 2.0), 5.0, "t2"))
                return time.monotonic() - t0, seen

    took, seen = run(go(), 30.0)
    assert took < 3.5
    assert [(a.kind, a.uav) for _, a in seen.alerts] == [(AlertKind.uav_failure, "U0")]


def test_hold_on_a_lost_vehicle_returns_at_once():
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet) as sim:
            backend = backend_for(fleet, sim)
            async with closing(backend):
                await backend.upload(out_and_back("U0", (2.0, 2.0), 15.0, "t"))
                await backend.start()
                sim.stop_heartbeats("U0")
                while backend.snapshot()["U0"].mode != VehicleMode.failed:
                    await backend.advance(backend.now_s + 5.0)
                t0 = time.monotonic()
                await asyncio.wait_for(backend.hold("U0"), 0.5)
                return time.monotonic() - t0

    assert run(go(), 30.0) < 0.5


def test_a_timed_fault_happens_at_its_simulated_time_and_holds_the_world():
    """``SimFleet.at``: the step that would pass t ends there, so the action sees exactly t; with ``hold``
    simulated time then stands still (the vehicles keep talking) until ``release``."""
    fleet = yard_fleet(1)
    seen: list[float] = []

    async def go():
        with sim_for(fleet) as sim:
            sim.at(1.5, lambda: seen.append(sim.state("U0")["t"]), hold=True)
            while not seen:
                await asyncio.sleep(0.01)
            held = sim.clock()
            await asyncio.sleep(0.3)  # 3 simulated seconds at 10x, were it running
            still = sim.clock()
            sim.release()
            await asyncio.sleep(0.2)
            return held, still, sim.clock()

    held, still, later = run(go(), 10.0)
    assert seen == [1.5] and held == 1.5 and still == 1.5
    assert later > 1.5


def test_mission_time_on_the_vehicles_clock_follows_them_when_they_stand_still():
    """With ``vehicle_clock`` the backend's mission time is the vehicles' own (GPS_RAW_INT time since boot):
    it stands still while the simulated world is held, whatever the wall clock does, and runs on after."""
    fleet = yard_fleet(1)

    async def go():
        with sim_for(fleet) as sim:
            backend = backend_for(fleet, sim, vehicle_clock=True)
            async with closing(backend):
                await backend.upload(out_and_back("U0", (2.0, 2.0), 15.0, "t"))
                await backend.start()
                zero = sim.clock() - backend.now_s
                await backend.advance(2.0)
                sim.hold()
                await asyncio.sleep(0.1)  # the samples sent before the hold are read
                held = backend.now_s
                await asyncio.sleep(0.5)  # 5 mission s at 10x on the wall clock
                still = backend.now_s
                sim.release()
                await backend.advance(held + 2.0)
                return held, still, backend.now_s, sim.clock() - zero

    held, still, later, simulated = run(go(), 30.0)
    assert held >= 2.0 and still == held
    assert later >= held + 2.0 and abs(later - simulated) < 0.6  # within one GPS_RAW_INT period (0.05 s wall)
