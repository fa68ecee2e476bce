"""Readiness of MAVSDK vehicles: one vehicle's handles (:class:`Craft`) and the gates every vehicle passes
before anything flies (connected, health, global position, home), each with its own timeout and an error
that names the vehicle and the gate. Wall-clock times [s]."""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Awaitable, Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from mavsdk import Autopilot

from app.domain.execution import RouteUpload
from app.errors import FleetError
from app.fleet.mavsdk_config import MavsdkConfig, VehicleLink
from app.fleet.vehicle_tracker import VehicleTracker

POLL_S = 0.05  # wall period of gates, the link watchdog and timers [s]
GENERIC_GRACE_S = 2.0  # a system whose heartbeat names no known autopilot is accepted after this [s]
Blocking = Callable[..., Awaitable[Any]]  # runs a blocking MAVSDK call off the loop


class Unanswered(FleetError):
    """A vehicle did not answer a command in time (as opposed to refusing it)."""


@dataclass
class Craft:
    """One vehicle: its link, MAVSDK handles and what its telemetry says."""

    uid: str
    link: VehicleLink
    tracker: VehicleTracker
    system: Any = None
    flavour: str = "px4"
    telemetry: Any = None
    action: Any = None
    mission: Any = None
    subscriptions: list[tuple[Callable[[Any], None], Any]] = field(default_factory=list)
    last_seen: float = 0.0  # wall clock of the last message [s]
    boot_s: float = 0.0  # the vehicle's own time since boot, latest GPS_RAW_INT [s] (with MavsdkConfig.vehicle_clock)
    health: Any = None
    home: Any = None
    route: RouteUpload | None = None
    busy: asyncio.Lock = field(default_factory=asyncio.Lock)  # one mission transfer or command sequence at a time


async def gate_connected(mavsdk: Any, crafts: Iterable[Craft], *, timeout_s: float, blocking: Blocking) -> None:
    """Gate 'connected': every vehicle's system id heard on its URL, its autopilot named by a heartbeat."""
    deadline = time.monotonic() + timeout_s
    waiting = {c.uid: c for c in crafts}
    first_heard: dict[int, float] = {}
    while waiting:
        for system in await blocking(mavsdk.get_systems):
            sid = system.get_system_id()
            heard = first_heard.setdefault(sid, time.monotonic())
            # A system appears on its first message; it reads GENERIC until a heartbeat names the
            # autopilot. An autopilot that stays GENERIC is taken as it is after GENERIC_GRACE_S.
            named = system.autopilot_type() in (Autopilot.PX4, Autopilot.ARDUPILOT) \
                or time.monotonic() - heard > GENERIC_GRACE_S
            for uid, craft in list(waiting.items()):
                if craft.link.system_id == sid and system.has_autopilot() and named:
                    craft.system = system
                    del waiting[uid]
        if waiting and time.monotonic() > deadline:
            names = ", ".join(f"{u!r} (system id {c.link.system_id} on {c.link.url})" for u, c in waiting.items())
            raise FleetError(f"gate 'connected' failed after {timeout_s:g} s: no autopilot heard for UAV {names}",
                             where="execution.vehicles")
        await asyncio.sleep(POLL_S)


async def pass_gates(crafts: Iterable[Craft], config: MavsdkConfig, *, blocking: Blocking) -> None:
    """Gates 'health' (armable, global position and home OK), 'global position' and 'home', in order."""
    crafts = list(crafts)
    gates: list[tuple[str, float, Callable[[Craft], bool]]] = [
        ("health", config.health_timeout_s, lambda c: c.health is not None and c.health.is_armable
         and c.health.is_global_position_ok and c.health.is_home_position_ok),
        ("global position", config.position_timeout_s, lambda c: not math.isnan(c.tracker.position[0])
         and c.last_seen > 0),
        ("home", config.home_timeout_s, lambda c: c.home is not None and not math.isnan(c.home.latitude_deg)),
    ]
    for name, timeout, passed in gates:
        deadline = time.monotonic() + timeout
        while not all(passed(c) for c in crafts):
            # MAVSDK pushes health with each heartbeat (1 Hz); its getters have the newest state
            await asyncio.gather(*(_refresh(c, blocking) for c in crafts if not passed(c)))
            if all(passed(c) for c in crafts):
                break
            if time.monotonic() > deadline:
                detail = "; ".join(f"UAV {c.uid!r} (system id {c.link.system_id}): {why(c, name)}"
                                   for c in crafts if not passed(c))
                raise FleetError(f"gate {name!r} failed after {timeout:g} s: {detail}", where="execution.vehicles")
            await asyncio.sleep(POLL_S)


async def _refresh(craft: Craft, blocking: Blocking) -> None:
    craft.health = await blocking(craft.telemetry.health)
    craft.home = await blocking(craft.telemetry.home)


def why(craft: Craft, gate: str) -> str:
    """What a vehicle that has not passed ``gate`` reports (for the error)."""
    h = craft.health
    if gate == "health" and h is not None:
        return f"armable={h.is_armable}, global position ok={h.is_global_position_ok}, home ok={h.is_home_position_ok}"
    return "nothing received" if craft.last_seen == 0 else f"not reported yet (last flight mode {craft.tracker.flight_mode})"
