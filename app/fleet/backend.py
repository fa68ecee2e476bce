"""The fleet backend: the cut-off point between the execution supervisor and whatever flies.

The embedded mission emulator (:mod:`app.fleet.emulator`) and the MAVSDK adapter implement
the same Protocol. Commands are awaited (they are I/O on a real vehicle); telemetry and task
events are pushed to subscribers. ``advance`` is the only clock: the emulator steps its
kinematics (instantly, or paced by a speedup factor), a real backend just waits on the wall
clock while the vehicles fly.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from app.domain.execution import FleetMessage, RouteUpload, Telemetry

Listener = Callable[[FleetMessage], None]


@runtime_checkable
class FleetBackend(Protocol):
    @property
    def now_s(self) -> float:
        """Mission time [s] of the backend's clock."""
        ...

    async def upload(self, route: RouteUpload) -> None:
        """Install ``route`` on its UAV, replacing whatever it was flying; it starts at once
        if the mission is running (a replan), else on :meth:`start`."""
        ...

    async def start(self) -> None:
        """Arm and take off every UAV with an uploaded route."""
        ...

    async def hold(self, uav_id: str) -> None:
        """Hover in place until a new route is uploaded."""
        ...

    async def return_home(self, uav_id: str) -> None:
        """Emergency return (RTL): straight home, landing there. Planned returns are uploaded routes."""
        ...

    async def advance(self, until_s: float) -> float:
        """Let the mission run until mission time ``until_s`` or until every vehicle is on the
        ground or failed, whichever is first; returns the mission time reached."""
        ...

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Receive every telemetry sample and task event; returns an unsubscribe function."""
        ...

    def snapshot(self) -> dict[str, Telemetry]:
        """Latest telemetry of every vehicle."""
        ...


@runtime_checkable
class FaultInjection(Protocol):
    """What a simulated fleet lets a scenario do to it (runtime events that are physical)."""

    def inject_failure(self, uav_id: str) -> None: ...

    def set_battery(self, uav_id: str, battery: float) -> None: ...

    def restore(self, uav_id: str, battery: float | None = None) -> None: ...
