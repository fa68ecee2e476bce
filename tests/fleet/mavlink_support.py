"""Factories for tests that fly simulated MAVLink vehicles through the real MAVSDK client.

A 20 m yard geo-referenced in Zurich, vehicles simulated at ``SPEEDUP`` x wall time, and a resource
check: every such test must leave no thread, socket or file descriptor behind.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import threading
import time
from collections.abc import AsyncIterator, Coroutine
from typing import Any

from app.domain.execution import TaskEvent, Telemetry, VehicleAlert
from app.domain.fleet import UAV, Fleet
from app.domain.scenario import GeoReference
from app.fleet.georef import map_to_geodetic
from app.fleet.mavsdk_backend import MavsdkBackend
from app.fleet.mavsdk_config import MavsdkConfig, VehicleLink
from app.fleet.sim import SimFleet, VehicleSpec

GEOREF = GeoReference(lat=47.3977, lon=8.5456, alt_m=488.0, heading_deg=0.0)
SPEEDUP = 10.0


def yard_fleet(n: int = 3) -> Fleet:
    """``n`` UAVs 3 m apart along y at x = 2 m, 3 m/s, flying at 3 m."""
    return Fleet(reserve=0.1, uavs=[UAV(id=f"U{i}", capabilities=["camera"], position=(2.0, 2.0 + 3.0 * i),
                                        speed_mps=3.0, energy_per_m=0.004, altitude_m=3.0) for i in range(n)])


def home_of(uav: UAV) -> GeoReference:
    lat, lon, alt = map_to_geodetic(uav.home_point, GEOREF)
    return GeoReference(lat=lat, lon=lon, alt_m=alt)


def sim_for(fleet: Fleet, flavours: tuple[str, ...] = ("px4",), speedup: float = SPEEDUP, **spec: Any) -> SimFleet:
    """One simulated vehicle per UAV (system ids 1..n), flavours cycled over the fleet."""
    return SimFleet([VehicleSpec(u, i + 1, home_of(u), flavours[i % len(flavours)], **spec)  # type: ignore[arg-type]
                     for i, u in enumerate(fleet.uavs)], speedup=speedup)


def backend_for(fleet: Fleet, sim: SimFleet, **config: Any) -> MavsdkBackend:
    links = {uid: VehicleLink(url, i + 1) for i, (uid, url) in enumerate(sim.urls().items())}
    config.setdefault("time_scale", sim.speedup)
    config.setdefault("connect_timeout_s", 5.0)
    config.setdefault("health_timeout_s", 5.0)
    return MavsdkBackend(fleet, MavsdkConfig(vehicles=links, georef=GEOREF, **config))


class Recorder:
    """Collects what a backend publishes, split by kind."""

    def __init__(self) -> None:
        self.events: list[TaskEvent] = []
        self.alerts: list[tuple[float, VehicleAlert]] = []  # (wall clock [s], alert)
        self.telemetry: list[Telemetry] = []

    def __call__(self, message: Any) -> None:
        if isinstance(message, TaskEvent):
            self.events.append(message)
        elif isinstance(message, VehicleAlert):
            self.alerts.append((time.monotonic(), message))
        else:
            self.telemetry.append(message)

    def kinds(self, uav: str) -> list[tuple[str, str | None]]:
        return [(e.kind.value, e.task) for e in self.events if e.uav == uav]


async def fly_until_down(backend: MavsdkBackend, limit_s: float = 120.0) -> float:
    """Advance until no vehicle moves (or mission time ``limit_s``); returns the mission time."""
    while backend.now_s < limit_s:
        await backend.advance(backend.now_s + 5.0)
        if all(t.mode.value in ("landed", "failed", "holding") for t in backend.snapshot().values()):
            break
    return backend.now_s


@contextlib.asynccontextmanager
async def closing(backend: MavsdkBackend) -> AsyncIterator[MavsdkBackend]:
    """Close ``backend`` however the block ends (its links, MAVSDK servers and threads)."""
    try:
        yield backend
    finally:
        await backend.close()


def run(coro: Coroutine[Any, Any, Any], timeout_s: float = 30.0) -> Any:
    """Run ``coro`` on a fresh loop, bounded by ``timeout_s`` [s] of wall time."""
    return asyncio.run(asyncio.wait_for(coro, timeout_s))


def resources() -> tuple[int, int, tuple[str, ...]]:
    """Open descriptors, OS threads (native MAVSDK threads included) and Python thread names. Python's
    placeholders for native threads that ran a callback (``Dummy-N``) are left out: the OS count covers them."""
    return (len(os.listdir("/proc/self/fd")), len(os.listdir("/proc/self/task")),
            tuple(sorted(t.name for t in threading.enumerate() if not t.name.startswith("Dummy-"))))


def assert_released(before: tuple[int, int, tuple[str, ...]], wait_s: float = 3.0) -> None:
    deadline = time.monotonic() + wait_s
    while resources() != before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert resources() == before, f"left behind: {before} -> {resources()}"
