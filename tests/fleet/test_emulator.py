"""The mission emulator as a fleet backend: kinematics, battery, service, events, faults. Exact figures
use the paper's linear model (instant acceleration, no take-off); test_flight_model.py covers the flight model."""

from __future__ import annotations

import asyncio

import pytest

from app.domain.energy import LinearEnergyModel
from app.domain.execution import RouteUpload, TaskEvent, TaskEventKind, TaskItem, VehicleMode
from app.domain.fleet import UAV, Fleet
from app.errors import FleetError, NotFoundError
from app.fleet.backend import FaultInjection, FleetBackend
from app.fleet.emulator import MissionEmulator


def one_uav() -> Fleet:
    return Fleet(reserve=0.1, uavs=[UAV(id="A", position=(0.0, 0.0), speed_mps=2.0, energy_per_m=0.01)])


def square_route(**item) -> RouteUpload:
    """0,0 -> 10,0 (task) -> 0,0: 20 m at 2 m/s plus a 3 s service."""
    return RouteUpload("A", ((0, 0, 5), (10, 0, 5), (0, 0, 5)),
                       (TaskItem(task="t1", waypoint=1, service_s=3.0, energy=0.05, **item),))


def run(coro):
    return asyncio.run(coro)


def test_is_a_fleet_backend():
    emu = MissionEmulator(one_uav(), energy_model=LinearEnergyModel())
    assert isinstance(emu, FleetBackend) and isinstance(emu, FaultInjection)


@pytest.mark.parametrize("step_s", [0.1, 0.25, 1.0, 7.0])
def test_times_and_battery_do_not_depend_on_the_step(step_s):
    """Exact integration inside a step: service at 5 s..8 s, landing at 13 s, 20 m flown."""
    emu = MissionEmulator(one_uav(), energy_model=LinearEnergyModel(), step_s=step_s)
    events: list[TaskEvent] = []
    emu.subscribe(lambda m: events.append(m) if isinstance(m, TaskEvent) else None)

    async def go():
        await emu.upload(square_route())
        await emu.start()
        await emu.advance(30.0)
    run(go())
    by_kind = {(e.kind, e.task): e for e in events}
    assert by_kind[(TaskEventKind.started, "t1")].t == pytest.approx(5.0)
    assert by_kind[(TaskEventKind.done, "t1")].t == pytest.approx(8.0)
    assert by_kind[(TaskEventKind.landed, None)].t == pytest.approx(13.0)
    snap = emu.snapshot()["A"]
    assert snap.mode == VehicleMode.landed and snap.odometer_m == pytest.approx(20.0)
    assert snap.battery == pytest.approx(1.0 - 0.2 - 0.05)


def test_waits_for_scheduled_start():
    emu = MissionEmulator(one_uav(), energy_model=LinearEnergyModel())
    events = []
    emu.subscribe(lambda m: events.append(m) if isinstance(m, TaskEvent) else None)

    async def go():
        await emu.upload(square_route(not_before_s=9.0))
        await emu.start()
        await emu.advance(40.0)
    run(go())
    assert [e.t for e in events if e.kind == TaskEventKind.started] == [pytest.approx(9.0)]


def test_failure_stops_the_vehicle_and_is_published():
    emu = MissionEmulator(one_uav(), energy_model=LinearEnergyModel())
    events = []
    emu.subscribe(lambda m: events.append(m) if isinstance(m, TaskEvent) else None)

    async def go():
        await emu.upload(square_route())
        await emu.start()
        await emu.advance(2.0)
        emu.inject_failure("A")
        await emu.advance(20.0)
    run(go())
    snap = emu.snapshot()["A"]
    assert snap.mode == VehicleMode.failed and snap.position == pytest.approx((4.0, 0.0))
    assert [e.kind for e in events] == [TaskEventKind.failed]
    with pytest.raises(FleetError):
        run(emu.upload(square_route()))


def test_depleted_battery_is_a_failure():
    emu = MissionEmulator(one_uav(), energy_model=LinearEnergyModel())
    emu.set_battery("A", 0.05)  # 5 m of flight

    async def go():
        await emu.upload(square_route())
        await emu.start()
        await emu.advance(20.0)
    run(go())
    snap = emu.snapshot()["A"]
    assert snap.mode == VehicleMode.failed and snap.position[0] == pytest.approx(5.0)


def test_unknown_uav_is_not_found():
    with pytest.raises(NotFoundError, match="unknown UAV 'Z'"):
        run(MissionEmulator(one_uav(), energy_model=LinearEnergyModel()).hold("Z"))


def test_real_time_mode_paces_the_clock():
    import time
    emu = MissionEmulator(one_uav(), energy_model=LinearEnergyModel(), speedup=50.0)

    async def go():
        await emu.upload(square_route())
        await emu.start()
        t0 = time.perf_counter()
        await emu.advance(5.0)
        return time.perf_counter() - t0
    assert run(go()) >= 0.09  # 5 s at 50x is 0.1 s of wall time
