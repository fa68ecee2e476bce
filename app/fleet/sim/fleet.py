"""N simulated MAVLink vehicles in one process: each on its own loopback port, all driven by one thread.

A vehicle serves UDP (the ground station connects with ``udpout://127.0.0.1:P``, the vehicle answers
whoever sent last, the way PX4 SITL answers its GCS) or TCP (``tcpout://127.0.0.1:P``, the way
ArduPilot SITL serves 5760+10N). Ports are bound to 0 so tests never collide. Fault injection:
:meth:`SimFleet.stop_heartbeats` (the link goes silent), :meth:`SimFleet.drop_battery`,
:meth:`SimFleet.refuse` (deny a command), :meth:`SimFleet.failsafe` (return or land by itself), each at an exact
simulated time with :meth:`SimFleet.at`.
"""

from __future__ import annotations

import logging
import selectors
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Self

from pymavlink.dialects.v20 import ardupilotmega as mav

from app.config import VehicleConnection
from app.domain.energy import default_energy_model
from app.domain.fleet import UAV, Fleet
from app.domain.scenario import GeoReference
from app.errors import FleetError, NotFoundError
from app.fleet.georef import map_to_geodetic
from app.fleet.signing import enable_signing
from app.fleet.sim.autopilot import Flavour, SimAutopilot, VehicleSpec

log = logging.getLogger("agenticswarm.fleet.sim")
TICK_S = 0.02  # wall period of the simulation loop [s]
HEARTBEAT_PERIOD_S, STATUS_PERIOD_S, POSITION_PERIOD_S = 1.0, 0.5, 0.05  # wall periods [s]


class _Writer:
    """File-like sink pymavlink's encoder writes packed bytes to."""

    def __init__(self, link: _Link) -> None:
        self.link = link

    def write(self, data: bytes) -> None:
        self.link.send(data)


@dataclass
class _Link:
    sock: socket.socket
    tcp: bool
    peer: tuple[str, int] | None = None
    client: socket.socket | None = None
    silent: bool = False

    def send(self, data: bytes) -> None:
        if self.silent:
            return
        try:
            if self.tcp and self.client is not None:
                self.client.sendall(data)
            elif not self.tcp and self.peer is not None:
                self.sock.sendto(data, self.peer)
        except OSError:  # the ground station went away; a vehicle keeps flying regardless
            if self.tcp:
                self.client = None


@dataclass
class SimVehicle:
    autopilot: SimAutopilot
    link: _Link
    codec: Any
    url: str
    heartbeats: bool = True
    next_beat: float = 0.0
    next_status: float = 0.0
    next_position: float = 0.0
    log: list[str] = field(default_factory=list)
    rejected: int = 0  # frames refused: unparsable, or (signing) unsigned or signed with another key


class SimFleet:
    """Simulated vehicles for tests and the demo; a context manager that owns its thread and sockets."""

    def __init__(self, specs: Iterable[VehicleSpec], *, speedup: float = 1.0,
                 travel_energy: Callable[[UAV, float], float] | None = None) -> None:
        if speedup <= 0:
            raise FleetError(f"the simulator needs speedup > 0, got {speedup}")
        self.speedup = speedup
        energy = travel_energy or default_energy_model().travel_energy  # the planner's own model (DESIGN.md)
        self._selector = selectors.DefaultSelector()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.vehicles: dict[str, SimVehicle] = {}
        for spec in specs:
            if spec.uav.id in self.vehicles:
                raise FleetError(f"UAV {spec.uav.id!r} is simulated twice")
            self.vehicles[spec.uav.id] = self._open(spec, energy)
        self._thread = threading.Thread(target=self._run, name="mavlink-sim", daemon=True)
        self._mission_s = 0.0  # simulated seconds flown so far (the vehicles' own clock)
        self._frozen = 0  # while > 0 the vehicles stand still in time (they go on talking)
        self._timed: list[tuple[float, int, Callable[[], None], bool]] = []  # (t, order, action, hold), by t

    @classmethod
    def for_fleet(cls, fleet: Fleet, georef: GeoReference, *, flavours: tuple[Flavour, ...] = ("px4",),
                  speedup: float = 1.0, **spec: Any) -> SimFleet:
        """One vehicle per operational UAV at its home (system ids 1..n in fleet order), flavours cycled."""
        specs = []
        for index, uav in enumerate(u for u in fleet.uavs if u.operational):
            lat, lon, alt = map_to_geodetic(uav.home_point, georef)
            home = GeoReference(lat=lat, lon=lon, alt_m=alt)
            specs.append(VehicleSpec(uav, index + 1, home, flavours[index % len(flavours)], battery=uav.battery,
                                     **spec))
        return cls(specs, speedup=speedup)

    def clock(self) -> float:
        """Simulated seconds elapsed [s]: ``speedup`` per wall second, except while :meth:`frozen`. A
        backend that reads its mission time from here (``MavsdkConfig.clock``) keeps in step with the
        vehicles whatever the wall clock does."""
        with self._lock:
            return self._mission_s

    @contextmanager
    def frozen(self) -> Iterator[None]:
        """Simulated time stands still inside (nestable): the vehicles keep streaming and answering, but
        neither move nor spend. A test holds the world still while the ground station computes, so how
        long that takes on a loaded machine does not change what is flown (lock-step simulation)."""
        self.hold()
        try:
            yield
        finally:
            self.release()

    def hold(self) -> None:
        """Stop simulated time until as many :meth:`release` calls (see :meth:`frozen`)."""
        with self._lock:
            self._frozen += 1

    def release(self) -> None:
        with self._lock:
            self._frozen = max(self._frozen - 1, 0)

    def at(self, t: float, action: Callable[[], None], *, hold: bool = False) -> None:
        """Run ``action`` in the simulator's thread when simulated time reaches ``t`` [s]: the step that would
        pass ``t`` ends there, so the action happens at exactly ``t`` whatever the wall clock did. With
        ``hold``, simulated time stands still from then on until :meth:`release` (a fault injected while a
        ground station in another process notices it and replans)."""
        with self._lock:
            self._timed.append((t, len(self._timed), action, hold))
            self._timed.sort(key=lambda e: (e[0], e[1]))

    def connections(self) -> dict[str, VehicleConnection]:
        """What the MAVSDK backend needs to reach every vehicle (URL, system id, autopilot)."""
        return {uid: VehicleConnection(url=v.url, system_id=v.autopilot.spec.system_id,
                                       autopilot=v.autopilot.spec.flavour,
                                       signing_key=(v.autopilot.spec.signing_key.hex()
                                                    if v.autopilot.spec.signing_key else None))
                for uid, v in self.vehicles.items()}

    def _open(self, spec: VehicleSpec, energy: Callable[[UAV, float], float]) -> SimVehicle:
        tcp = spec.flavour == "ardupilot"  # ArduPilot SITL serves TCP; PX4 SITL talks UDP
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM if tcp else socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", 0))
        sock.setblocking(False)
        if tcp:
            sock.listen(1)
        port = sock.getsockname()[1]
        link = _Link(sock, tcp)
        codec = mav.MAVLink(_Writer(link), srcSystem=spec.system_id, srcComponent=mav.MAV_COMP_ID_AUTOPILOT1)
        codec.robust_parsing = True
        if spec.signing_key is not None:  # signs what it sends; unsigned or foreign-key frames parse as BAD_DATA
            enable_signing(codec, spec.signing_key)
        autopilot = SimAutopilot(spec, send=codec.send, travel_energy=energy)
        vehicle = SimVehicle(autopilot, link, codec, f"{'tcpout' if tcp else 'udpout'}://127.0.0.1:{port}")
        self._selector.register(sock, selectors.EVENT_READ, (vehicle, "listen" if tcp else "udp"))
        return vehicle

    # --- lifecycle -----------------------------------------------------------------------------

    def start(self) -> SimFleet:
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the thread and close every socket (idempotent)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(5.0)
        for key in list(self._selector.get_map().values()):
            self._selector.unregister(key.fileobj)
        for v in self.vehicles.values():
            if v.link.client is not None:
                v.link.client.close()
            v.link.sock.close()
        self._selector.close()

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def urls(self) -> dict[str, str]:
        """Connection URL of every vehicle, for the ground station."""
        return {uid: v.url for uid, v in self.vehicles.items()}

    # --- fault injection ---------------------------------------------------------------------

    def stop_heartbeats(self, uav_id: str, *, link: bool = True) -> None:
        """Stop the heartbeat; with ``link`` (default) the whole link goes silent, as on a radio loss."""
        with self._lock:
            v = self._vehicle(uav_id)
            v.heartbeats, v.link.silent = False, link

    def resume_heartbeats(self, uav_id: str) -> None:
        with self._lock:
            v = self._vehicle(uav_id)
            v.heartbeats, v.link.silent = True, False

    def drop_battery(self, uav_id: str, battery: float) -> None:
        """Set the state of charge (fraction) at once, as a failing cell does."""
        with self._lock:
            self._vehicle(uav_id).autopilot.battery = min(max(battery, 0.0), 1.0)

    def refuse(self, uav_id: str, command: int, times: int = -1) -> None:
        """Deny MAVLink ``command`` (a MAV_CMD id) the next ``times`` times (-1: always)."""
        with self._lock:
            self._vehicle(uav_id).autopilot.refused[command] = times

    def failsafe(self, uav_id: str, action: str = "rtl") -> None:
        """The vehicle returns home (``rtl``) or lands where it is (``land``) on its own."""
        with self._lock:
            ap = self._vehicle(uav_id).autopilot
            (ap._cmd_land if action == "land" else ap._cmd_rtl)(None, ())

    def state(self, uav_id: str) -> dict[str, Any]:
        """Ground truth of one vehicle (tests): local east/north/up [m], battery, armed, behaviour, odometer."""
        with self._lock:
            ap = self._vehicle(uav_id).autopilot
            return {"enu": tuple(ap.enu), "battery": ap.battery, "armed": ap.armed, "behaviour": ap.behaviour,
                    "odometer_m": ap.odometer_m, "t": ap.t, "mission_items": len(ap.mission)}

    def _vehicle(self, uav_id: str) -> SimVehicle:
        try:
            return self.vehicles[uav_id]
        except KeyError:
            raise NotFoundError(f"no simulated vehicle {uav_id!r} (have {sorted(self.vehicles)})") from None

    # --- the loop ----------------------------------------------------------------------------

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            for key, _ in self._selector.select(TICK_S):
                vehicle, role = key.data
                with self._lock:
                    self._read(vehicle, role, key.fileobj)
            now = time.monotonic()
            dt, last = (now - last) * self.speedup, now
            due = None
            with self._lock:
                if self._frozen:
                    dt = 0.0
                if self._timed and self._mission_s + dt >= self._timed[0][0]:
                    t, _, action, hold = self._timed.pop(0)
                    dt, due = max(t - self._mission_s, 0.0), action
                    self._frozen += hold
                self._mission_s += dt
                for v in self.vehicles.values():
                    try:
                        v.autopilot.step(dt)
                        self._stream(v, now)
                    except Exception:  # a defect in one simulated vehicle must not silence the others
                        log.exception("simulated vehicle %s failed a step", v.autopilot.spec.uav.id)
            if due is not None:
                try:
                    due()  # outside the lock: it may call the fault injections
                except Exception:
                    log.exception("timed action at t=%.3f s failed", self._mission_s)

    def _read(self, v: SimVehicle, role: str, sock: Any) -> None:
        try:
            if role == "listen":
                client, _ = sock.accept()
                client.setblocking(False)
                if v.link.client is not None:
                    self._selector.unregister(v.link.client)
                    v.link.client.close()
                v.link.client = client
                v.next_beat = v.next_status = 0.0  # a new ground station hears the vehicle at once
                self._selector.register(client, selectors.EVENT_READ, (v, "tcp"))
                return
            if role == "udp":
                data, peer = sock.recvfrom(65536)
                if v.link.peer is None:
                    v.next_beat = v.next_status = 0.0  # a new ground station hears the vehicle at once
                v.link.peer = peer
            else:
                data = sock.recv(65536)
                if not data:
                    self._selector.unregister(sock)
                    sock.close()
                    v.link.client = None
                    return
        except (BlockingIOError, ConnectionError):
            return
        if v.link.silent:
            return  # a dead radio hears nothing either
        try:
            for msg in v.codec.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA":
                    v.autopilot.receive(msg)
                else:
                    v.rejected += 1
        except Exception:
            log.exception("simulated vehicle %s failed on a message", v.autopilot.spec.uav.id)

    def _stream(self, v: SimVehicle, now: float) -> None:
        beat, status = now >= v.next_beat, now >= v.next_status
        if beat or status or now >= v.next_position:
            # first, and with every other group: what follows is stamped with the vehicle's own time
            # (GPS_RAW_INT), so a ground station on that clock dates a change to when it happened
            v.next_position = now + POSITION_PERIOD_S
            v.autopilot.position()
        if beat:
            v.next_beat = now + HEARTBEAT_PERIOD_S
            if v.heartbeats:
                v.autopilot.heartbeat()
        if status:
            v.next_status = now + STATUS_PERIOD_S
            v.autopilot.status()
