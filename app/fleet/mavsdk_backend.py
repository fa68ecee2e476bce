"""The MAVSDK fleet backend: flies uploaded routes on PX4 / ArduPilot vehicles through ``mavsdk`` 4.x
(the native binding) and turns their telemetry into task events and runtime events.

One ``Mavsdk`` instance serves the whole fleet; each UAV has its own connection URL and expected system
id (:class:`~app.fleet.mavsdk_config.MavsdkConfig`). Blocking MAVSDK calls run on the backend's own
thread pool (never the loop's default executor), each bounded by a timeout; MAVSDK callbacks only hop
onto the loop with ``call_soon_threadsafe``. What the telemetry means (arrivals, services, landings,
link loss, battery events, failsafe returns) is decided by :mod:`app.fleet.vehicle_tracker`; the readiness
gates live in :mod:`app.fleet.mavsdk_readiness`.
"""

from __future__ import annotations

import asyncio
import logging
import math
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Self

from mavsdk import Autopilot, MavsdkError

from app.domain.energy import default_energy_model
from app.domain.execution import FleetMessage, RouteUpload, Telemetry
from app.domain.fleet import Fleet
from app.errors import FleetError, NotFoundError
from app.fleet.backend import Listener
from app.fleet.georef import geodetic_to_map
from app.fleet.mavsdk_config import MavsdkConfig
from app.fleet.mavsdk_readiness import POLL_S, Craft, Unanswered, gate_connected, pass_gates
from app.fleet.mission_items import route_items
from app.fleet.signing import SigningRelay
from app.fleet.vehicle_tracker import MOVING, TrackerConfig, VehicleTracker

log = logging.getLogger("agenticswarm.fleet.mavsdk")
_LOG_LEVELS = {0: logging.DEBUG, 1: logging.INFO, 2: logging.WARNING, 3: logging.ERROR}
_mavsdk_log = logging.getLogger("mavsdk")


def _route_mavsdk_logs() -> None:
    """MAVSDK's own log lines go to the ``mavsdk`` logger instead of stdout (installed once)."""
    import mavsdk

    if getattr(_route_mavsdk_logs, "done", False):
        return
    mavsdk.log_subscribe(lambda level, message, file, line: (
        _mavsdk_log.log(_LOG_LEVELS.get(int(level), logging.INFO), "%s", message), True)[1])
    _route_mavsdk_logs.done = True  # type: ignore[attr-defined]


class MavsdkBackend:
    """Fleet backend over MAVSDK (see :class:`app.fleet.backend.FleetBackend`); ``await close()`` when done."""

    def __init__(self, fleet: Fleet, config: MavsdkConfig, *, start_s: float = 0.0) -> None:
        missing = [u.id for u in fleet.uavs if u.id not in config.vehicles]
        if missing:
            raise FleetError(f"no connection configured for UAV(s) {missing}: give each a URL and system id",
                             where="execution.vehicles")
        self.config = config
        self.fleet = fleet
        self._energy = default_energy_model()  # the planner's flight model: arrival estimates, corner radii
        tracking = TrackerConfig(battery_low=config.battery_low, battery_drop=config.battery_drop)
        self._crafts = {u.id: Craft(u.id, config.vehicles[u.id], VehicleTracker(u, tracking)) for u in fleet.uavs}
        self._start_s = start_s
        self._clock0: float | None = None
        self._listeners: list[Listener] = []
        self._loop: asyncio.AbstractEventLoop | None = None
        self._pool: ThreadPoolExecutor | None = None
        self._mavsdk: Any = None
        self._watchdog: asyncio.Task | None = None
        self._connecting: asyncio.Task | None = None
        self._wake = asyncio.Event()
        self._running = False
        self._closed = False
        self._next_telemetry = 0.0
        self._relays: list[SigningRelay] = []

    # --- lifecycle -------------------------------------------------------------------------------

    async def connect(self) -> None:
        """Connect every vehicle and pass its readiness gates (connected, health, global position, home)."""
        if self._connecting is None:
            self._connecting = asyncio.ensure_future(self._connect())
        await asyncio.shield(self._connecting)

    async def _connect(self) -> None:
        from mavsdk import ComponentType
        from mavsdk.mavsdk import Configuration, Mavsdk

        _route_mavsdk_logs()
        self._loop = asyncio.get_running_loop()
        workers = self.config.workers or 2 * len(self._crafts) + 4
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="mavsdk-call")
        self._mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        for craft in self._crafts.values():
            url = craft.link.url
            if craft.link.signing_key is not None:  # MAVSDK cannot sign: a loopback relay signs for it
                relay = SigningRelay(craft.link.url, craft.link.signing_key)
                self._relays.append(relay.start())
                url = relay.url
            try:
                await self._blocking(self._mavsdk.add_any_connection_with_handle, url)
            except MavsdkError as exc:  # a URL MAVSDK cannot parse, a port it cannot bind
                raise FleetError(f"UAV {craft.uid!r}: cannot open {craft.link.url!r} ({exc})",
                                 where="execution.vehicles") from None
        await gate_connected(self._mavsdk, self._crafts.values(), timeout_s=self.config.connect_timeout_s,
                             blocking=self._blocking)
        await asyncio.gather(*(self._attach(c) for c in self._crafts.values()))
        self._watchdog = asyncio.ensure_future(self._watch())
        streams = asyncio.ensure_future(asyncio.gather(*(self._request_streams(c) for c in self._crafts.values())))
        try:
            await pass_gates(self._crafts.values(), self.config, blocking=self._blocking)  # while streams are asked for
        finally:
            await streams

    async def close(self) -> None:
        """Stop watching, end every subscription, wait for calls in flight, then destroy MAVSDK."""
        if self._closed:
            return
        self._closed = True
        if self._watchdog is not None:
            self._watchdog.cancel()
            await asyncio.gather(self._watchdog, return_exceptions=True)
        if self._connecting is not None and not self._connecting.done():
            self._connecting.cancel()
            await asyncio.gather(self._connecting, return_exceptions=True)
        for craft in self._crafts.values():
            for unsubscribe, handle in craft.subscriptions:
                try:
                    unsubscribe(handle)
                except (RuntimeError, ValueError):  # already released by MAVSDK: nothing left to end
                    log.debug("unsubscribe failed", exc_info=True)
            craft.subscriptions.clear()
        if self._pool is not None:  # waits for calls in flight (MAVSDK's own timeouts end them) off the loop
            closer = threading.Thread(target=self._pool.shutdown, name="mavsdk-close", daemon=True)
            closer.start()
            while closer.is_alive():
                await asyncio.sleep(POLL_S)
        if self._mavsdk is not None:
            self._mavsdk.destroy()
            self._mavsdk = None
        for relay in self._relays:
            relay.close()
        self._relays.clear()

    async def __aenter__(self) -> Self:
        await self.connect()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    # --- gates -----------------------------------------------------------------------------------

    async def _attach(self, craft: Craft) -> None:
        """Plugins and subscriptions of one vehicle."""
        from mavsdk.plugins.action import Action
        from mavsdk.plugins.mission_raw import MissionRaw
        from mavsdk.plugins.telemetry import Telemetry as TelemetryPlugin

        system = craft.system
        craft.flavour = "ardupilot" if system.autopilot_type() == Autopilot.ARDUPILOT else "px4"
        if craft.link.flavour and craft.link.flavour != craft.flavour:
            raise FleetError(f"UAV {craft.uid!r} (system id {craft.link.system_id}) announces {craft.flavour}, "
                             f"configured as {craft.link.flavour} (gate 'autopilot')", where="execution.vehicles")
        craft.telemetry, craft.action, craft.mission = TelemetryPlugin(system), Action(system), MissionRaw(system)
        tel, uid = craft.telemetry, craft.uid
        for name, plugin, kind in (("position", tel, "position"), ("battery", tel, "battery"),
                                   ("flight_mode", tel, "flight_mode"), ("health", tel, "health"),
                                   ("landed_state", tel, "landed"), ("armed", tel, "armed"), ("home", tel, "home"),
                                   ("mission_progress", craft.mission, "progress")):
            handle = getattr(plugin, f"subscribe_{name}")(self._callback(uid, kind))
            craft.subscriptions.append((getattr(plugin, f"unsubscribe_{name}"), handle))
        if self.config.vehicle_clock and self.config.clock is None:
            handle = tel.subscribe_raw_gps(self._callback(uid, "clock"))
            craft.subscriptions.append((tel.unsubscribe_raw_gps, handle))
        handle = system.subscribe_is_connected(lambda connected, _ud, uid=uid: self._hop(uid, "link", connected))
        craft.subscriptions.append((system.unsubscribe_is_connected, handle))

    async def _request_streams(self, craft: Craft) -> None:
        """ArduPilot streams only what is asked for (without it health never reads OK); failures are logged."""
        if craft.flavour != "ardupilot":
            return
        tel = craft.telemetry
        results = await asyncio.gather(*(self._command(craft, f"rate {name}", getattr(tel, f"set_rate_{name}"), hz)
                                         for name, hz in self.config.stream_rates_hz.items()), return_exceptions=True)
        for error in (r for r in results if isinstance(r, Exception)):
            log.warning("stream rate request failed", extra={"uav": craft.uid, "error": str(error)})

    def _callback(self, uid: str, kind: str) -> Callable[[Any, Any], None]:
        return lambda data, _user_data=None: self._hop(uid, kind, data)

    def _hop(self, uid: str, kind: str, data: Any) -> None:
        """MAVSDK's callback thread -> the loop (never block or call MAVSDK here)."""
        loop = self._loop
        if loop is None or self._closed:
            return
        try:
            loop.call_soon_threadsafe(self._on_sample, uid, kind, data)
        except RuntimeError:  # the loop is closing
            pass

    # --- telemetry -> messages ---------------------------------------------------------------------

    def _on_sample(self, uid: str, kind: str, data: Any) -> None:
        craft, now = self._crafts[uid], self.now_s
        tr = craft.tracker
        if kind != "link":
            craft.last_seen = time.monotonic()
        out: list[FleetMessage] = []
        if kind != "link" and tr.lost:
            out += tr.on_link(now, True)
        if kind == "position" and not math.isnan(data.latitude_deg):
            x, y, _ = geodetic_to_map(data.latitude_deg, data.longitude_deg, self.config.georef)
            out += tr.on_position(now, (x, y), data.relative_altitude_m)
        elif kind == "battery":
            out += tr.on_battery(now, data.remaining_percent / 100.0)
        elif kind == "flight_mode":
            out += tr.on_flight_mode(now, data.name)
        elif kind == "clock":
            craft.boot_s = max(craft.boot_s, data.timestamp_us / 1e6)
        elif kind == "health":
            craft.health = data
        elif kind == "home":
            craft.home = data
        elif kind == "landed":
            out += tr.on_landed(now, data.name not in ("ON_GROUND", "UNKNOWN"), tr.armed)
        elif kind == "armed":
            out += tr.on_landed(now, tr.in_air, bool(data))
        elif kind == "progress":
            out += tr.on_progress(now, data.current, data.total)
        elif kind == "link" and not data:
            out += tr.on_link(now, False, "MAVSDK reports the system disconnected (no heartbeat)")
        self._emit(out)

    async def _watch(self) -> None:
        """Link watchdog, service timers and the periodic telemetry samples."""
        watched = listening = time.monotonic()
        while True:
            await asyncio.sleep(POLL_S)
            now, wall = self.now_s, time.monotonic()
            if wall - watched > self.config.link_timeout_s / 2:
                listening = wall  # the loop itself was held up (a long computation): nothing was heard meanwhile
            watched = wall
            out: list[FleetMessage] = []
            for craft in self._crafts.values():
                # silence counts while the loop could hear: messages queued during a stall are read after it
                silent = wall - max(craft.last_seen, listening)
                if craft.last_seen and silent > self.config.link_timeout_s and not craft.tracker.lost:
                    out += craft.tracker.on_link(now, False, f"no message for {silent:.1f} s")
                out += craft.tracker.tick(now)
            if self._running and now >= self._next_telemetry:
                self._next_telemetry = now + self.config.telemetry_period_s
                out += [c.tracker.telemetry(now) for c in self._crafts.values()]
            self._emit(out)

    def _emit(self, messages: list[FleetMessage]) -> None:
        for message in messages:
            if not isinstance(message, Telemetry):
                log.info("fleet message", extra={"fleet_message": repr(message)})
                self._wake.set()
            for listener in list(self._listeners):
                listener(message)

    # --- calls -----------------------------------------------------------------------------------

    async def _blocking(self, fn: Callable[..., Any], *args: Any) -> Any:
        assert self._pool is not None
        return await asyncio.get_running_loop().run_in_executor(self._pool, fn, *args)

    async def _command(self, craft: Craft, what: str, fn: Callable[..., Any], *args: Any,
                       timeout_s: float | None = None) -> Any:
        """One blocking MAVSDK call with a timeout; failures become a FleetError naming vehicle and command."""
        timeout_s = timeout_s or self.config.command_timeout_s
        try:
            return await asyncio.wait_for(self._blocking(fn, *args), timeout_s)
        except TimeoutError:
            raise Unanswered(f"UAV {craft.uid!r}: {what} got no answer within {timeout_s:g} s") from None
        except MavsdkError as exc:  # ActionError, MissionRawError, ... carry .result (TIMEOUT, COMMAND_DENIED)
            result = getattr(getattr(exc, "result", None), "name", type(exc).__name__)
            kind = Unanswered if result in ("TIMEOUT", "NO_SYSTEM", "CONNECTION_ERROR") else FleetError
            raise kind(f"UAV {craft.uid!r}: {what} failed ({result})") from None

    # --- FleetBackend ------------------------------------------------------------------------------

    @property
    def now_s(self) -> float:
        if self._clock0 is None:
            return self._start_s
        return self._start_s + self._clock() - self._clock0

    def _clock(self) -> float:
        """Mission-scaled seconds: the vehicles' own clock if the config has one or reads it from their
        telemetry (``vehicle_clock``), else wall x time_scale."""
        if self.config.clock is not None:
            return self.config.clock()
        if self.config.vehicle_clock:
            return max(c.boot_s for c in self._crafts.values())
        return time.monotonic() * self.config.time_scale

    async def upload(self, route: RouteUpload) -> None:
        """Before :meth:`start` a failure raises. In flight a vehicle that cannot take its new route drops
        out instead (a uav_failure alert: unreachable, or refusing), so one vehicle never stops the mission."""
        await self.connect()
        await asyncio.sleep(0)  # telemetry queued while the plan was computed is read first
        craft = self._craft(route.uav)
        tr = craft.tracker
        if not route.waypoints:
            raise FleetError(f"route for {route.uav!r} has no waypoints")
        if tr.failed:
            if not self._running:
                raise FleetError(f"UAV {route.uav!r} is out of the mission ({tr.refused or 'link lost'}) "
                                 "and cannot take a route")
            log.warning("route for an unreachable vehicle dropped", extra={"uav": route.uav})
            return  # its failure is reported already; the replan that follows leaves it out
        if not self._running:
            async with craft.busy:
                return await self._install(craft, route)
        try:
            async with craft.busy:
                await self._install(craft, route)
        except Unanswered as exc:
            self._emit(tr.on_link(self.now_s, False, str(exc)))
        except FleetError as exc:
            self._emit(tr.on_refused(self.now_s, str(exc)))

    async def _install(self, craft: Craft, route: RouteUpload) -> None:
        tr = craft.tracker
        # The plan was made from a snapshot: a task this vehicle finished meanwhile is flown past, not again.
        route = RouteUpload(route.uav, route.waypoints, tuple(i for i in route.items if i.task not in tr.done_here))
        if tr.self_return and not route.items:
            return  # already going home on its own failsafe: let it land
        airborne = self._running and tr.in_air
        uav = tr.uav
        start = (*tr.position, route.waypoints[0][2]) if airborne else route.waypoints[0]
        flown = RouteUpload(route.uav, (start, *route.waypoints[1:]), route.items)
        layout = route_items(flown, georef=self.config.georef, home=uav.home_point, speed_mps=uav.speed_mps,
                             altitude_m=uav.altitude_m, flavour=craft.flavour, airborne=airborne,
                             start_s=self.now_s, acceptance_m=self.config.acceptance_m, ending=self.config.ending,
                             profile=self._energy.profile(uav))
        if self._running and tr.unchanged(route.items, layout.lands):
            return  # same tasks in the same order: it keeps flying the mission it has
        from mavsdk.plugins.mission_raw import MissionItem

        items = [MissionItem(i.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2, i.param3,
                             i.param4, i.x, i.y, i.z, i.mission_type) for i in layout.items]
        if airborne and tr.mode in MOVING:
            tr.commanded("hold")
            await self._command(craft, "pause mission", craft.mission.pause_mission)
        await self._command(craft, "mission upload", craft.mission.upload_mission, items)
        tr.install(layout, route.items, [(w[0], w[1]) for w in flown.waypoints])
        craft.route = flown
        # The vehicle now reports the new mission from its first item: that is what puts the tracker in step
        # (MAVSDK calls back on changes only, so its latest progress is read here as well).
        await self._command(craft, "set current item", craft.mission.set_current_mission_item, layout.first_seq)
        progress = await self._command(craft, "mission progress", craft.mission.mission_progress)
        self._emit(tr.on_progress(self.now_s, progress.current, progress.total))
        if not self._running:
            return
        if airborne:
            await self._command(craft, "mission start", craft.mission.start_mission)
            tr.launched()
        else:
            await self._launch(craft)

    async def start(self) -> None:
        await self.connect()
        if self.config.vehicle_clock and self.config.clock is None:
            deadline = time.monotonic() + self.config.position_timeout_s
            while not any(c.boot_s for c in self._crafts.values()):  # mission time starts from their clock
                if time.monotonic() > deadline:
                    raise FleetError(f"no vehicle reported its time since boot (GPS_RAW_INT) within "
                                     f"{self.config.position_timeout_s:g} s: the vehicles' clock cannot be read",
                                     where="execution.clock")
                await asyncio.sleep(POLL_S / 2)
        self._clock0 = self._clock()  # mission-scaled, so now_s = start + clock - this
        self._running = True
        crafts = [c for c in self._crafts.values() if c.tracker.layout is not None and not c.tracker.failed]
        results = await asyncio.gather(*(self._locked_launch(c) for c in crafts), return_exceptions=True)
        failures = [(c, r) for c, r in zip(crafts, results) if isinstance(r, BaseException)]
        if crafts and len(failures) == len(crafts):
            raise FleetError("no vehicle could start: " + "; ".join(str(r) for _, r in failures))
        for craft, error in failures:  # the others fly; this one drops out and its work is replanned
            self._emit(craft.tracker.on_refused(self.now_s, str(error)))

    async def _locked_launch(self, craft: Craft) -> None:
        async with craft.busy:
            if not craft.tracker.launched_at:  # a replan may have launched it meanwhile
                await self._launch(craft)

    async def _launch(self, craft: Craft) -> None:
        """Arm and fly the uploaded mission: PX4 takes off from the mission's NAV_TAKEOFF; ArduPilot takes
        off in GUIDED first (it will not take off in AUTO from the ground), then switches to AUTO."""
        if craft.flavour == "ardupilot":
            altitude = craft.route.waypoints[0][2] if craft.route and craft.route.waypoints[0][2] > 0 \
                else craft.tracker.uav.altitude_m
            await self._command(craft, "set take-off altitude", craft.action.set_takeoff_altitude, altitude)
            await self._command(craft, "arm", craft.action.arm)
            await self._command(craft, "take-off (GUIDED)", craft.action.takeoff)
            deadline = time.monotonic() + self.config.takeoff_timeout_s
            while craft.tracker.altitude_m < 0.5 and not craft.tracker.in_air:
                if time.monotonic() > deadline:
                    raise FleetError(f"UAV {craft.uid!r}: not airborne {self.config.takeoff_timeout_s:g} s "
                                     "after take-off (gate 'airborne')")
                await asyncio.sleep(POLL_S / 2)
        else:
            await self._command(craft, "arm", craft.action.arm)
        await self._command(craft, "mission start", craft.mission.start_mission)
        craft.tracker.launched()

    async def hold(self, uav_id: str) -> None:
        craft = self._craft(uav_id)
        craft.tracker.commanded("hold")
        if craft.tracker.failed or craft.action is None:
            return  # unreachable, or never started: nothing to command
        async with craft.busy:
            await self._command(craft, "hold", craft.action.hold)

    async def return_home(self, uav_id: str) -> None:
        craft = self._craft(uav_id)
        if craft.tracker.failed or craft.action is None:
            return
        craft.tracker.commanded("rtl")
        async with craft.busy:
            await self._command(craft, "return to launch", craft.action.return_to_launch)

    async def advance(self, until_s: float) -> float:
        """Wait on the wall clock while the vehicles fly; returns early on a runtime event so the
        supervisor can react at once."""
        if not self._running:
            return self.now_s
        self._wake.clear()
        while self.now_s < until_s - 1e-9 and not self._wake.is_set():
            if not any(c.tracker.mode in MOVING for c in self._crafts.values()):
                break
            wait = min(POLL_S, (until_s - self.now_s) / self.config.time_scale)
            try:
                await asyncio.wait_for(self._wake.wait(), max(wait, 0.001))
            except TimeoutError:
                pass
        return self.now_s

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener) if listener in self._listeners else None

    def snapshot(self) -> dict[str, Telemetry]:
        now = self.now_s
        return {uid: c.tracker.telemetry(now) for uid, c in self._crafts.items()}

    def _craft(self, uav_id: str) -> Craft:
        try:
            return self._crafts[uav_id]
        except KeyError:
            raise NotFoundError(f"unknown UAV {uav_id!r} (fleet has {sorted(self._crafts)})") from None
