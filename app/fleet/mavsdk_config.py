"""How the MAVSDK backend reaches a fleet: per-UAV connection URL and system id, gate timeouts, event
thresholds. Built by the service layer from settings and the execution request; no I/O here."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from app.config import Settings, VehicleConnection
from app.domain.fleet import Fleet
from app.domain.scenario import GeoReference
from app.errors import InputError
from app.fleet.mission_items import Ending, Flavour
from app.fleet.signing import signing_key


@dataclass(frozen=True)
class VehicleLink:
    """One vehicle: a MAVSDK connection URL (``udpin://0.0.0.0:14541``, ``tcpout://127.0.0.1:5770``, ...),
    the MAVLink system id it must announce, and optionally the autopilot it must be."""

    url: str
    system_id: int
    flavour: Flavour | None = None
    signing_key: bytes | None = field(default=None, repr=False)  # MAVLink 2 signing (app.fleet.signing)

    def __post_init__(self) -> None:
        if not 1 <= self.system_id <= 255:
            raise InputError(f"system id must be 1..255, got {self.system_id}", where="vehicles.system_id")
        if "://" not in self.url:
            raise InputError(f"connection URL {self.url!r} needs a scheme (udpin://, udpout://, tcpout://, ...)",
                             where="vehicles.url")


@dataclass(frozen=True)
class MavsdkConfig:
    """Everything the MAVSDK backend needs besides the fleet. Wall-clock timeouts [s]."""

    vehicles: dict[str, VehicleLink]
    georef: GeoReference
    time_scale: float = 1.0  # mission seconds per wall second: the vehicles' own speed-up (SITL, simulator)
    #: the vehicles' own clock [s] when the ground station can read it (a simulator: ``SimFleet.clock``);
    #: None = the wall clock times ``time_scale``
    clock: Callable[[], float] | None = None
    #: mission time from the vehicles' own clocks instead (without ``clock``): the latest time since boot any
    #: vehicle reports in GPS_RAW_INT. For vehicles started together (one simulator, SITL instances launched
    #: at once) whose time may lag the wall clock or stand still; it advances in steps of that message.
    vehicle_clock: bool = False
    connect_timeout_s: float = 10.0  # gate "connected": the system id is heard on its URL
    health_timeout_s: float = 60.0  # gate "health": armable, global position and home OK (EKF, GPS)
    position_timeout_s: float = 10.0  # gate "global position": a valid position is streamed
    home_timeout_s: float = 10.0  # gate "home": the home position is known
    command_timeout_s: float = 6.0  # one command or mission transfer
    takeoff_timeout_s: float = 20.0  # ArduPilot GUIDED take-off until airborne
    link_timeout_s: float = 2.0  # no message for this long: the link is lost (uav_failure)
    battery_low: float = 0.15
    battery_drop: float = 0.08
    telemetry_period_s: float = 1.0  # mission seconds between telemetry samples published
    acceptance_m: float = 0.3
    ending: Ending = "land"
    workers: int = 0  # threads for blocking MAVSDK calls; 0 = 2 per vehicle + 4
    stream_rates_hz: dict[str, float] = field(default_factory=lambda: {"position": 10.0, "battery": 2.0,
                                                                        "landed_state": 2.0, "home": 0.5})

    def __post_init__(self) -> None:
        if self.time_scale <= 0:
            raise InputError(f"time_scale must be > 0, got {self.time_scale}", where="mavsdk.time_scale")
        ids = [v.system_id for v in self.vehicles.values()]
        if len(set(ids)) != len(ids):
            raise InputError(f"two vehicles share a system id ({sorted(ids)}): MAVSDK would merge them into one",
                             where="mavsdk.vehicles")


def sitl_link(kind: str, index: int, host: str = "127.0.0.1") -> VehicleLink:
    """The i-th SITL instance: PX4 listens for a GCS on UDP 14540+i, ArduPilot serves TCP 5760+10i."""
    if kind == "px4":
        return VehicleLink(f"udpin://0.0.0.0:{14540 + index}", index + 1, "px4")
    return VehicleLink(f"tcpout://{host}:{5760 + 10 * index}", index + 1, "ardupilot")


def mavsdk_config(
    settings: Settings,
    *,
    fleet: Fleet,
    georef: GeoReference | None,
    vehicles: dict[str, VehicleConnection] | None = None,
    time_scale: float = 1.0,
    vehicle_clock: bool = False,
) -> MavsdkConfig:
    """The backend's configuration from settings; ``vehicles`` (from the execution request) take precedence
    over ``mavsdk_vehicles``, and UAVs named by neither are SITL instances when ``mavsdk_sitl`` says so."""
    if georef is None:
        raise InputError("flying on MAVSDK needs the scene's georef {lat, lon, alt_m, heading_deg} (the image "
                         "origin's pose), given when the mission was posted", where="georef")
    given = {**settings.mavsdk_vehicles, **(vehicles or {})}
    links: dict[str, VehicleLink] = {}
    for index, uav in enumerate(fleet.uavs):
        if uav.id in given:
            c = given[uav.id]
            key = signing_key(c.signing_key.get_secret_value()) if c.signing_key is not None else None
            links[uav.id] = VehicleLink(c.url, c.system_id, c.autopilot, key)
        elif settings.mavsdk_sitl != "none":
            links[uav.id] = sitl_link(settings.mavsdk_sitl, index, settings.mavsdk_sitl_host)
    missing = [u.id for u in fleet.uavs if u.id not in links]
    if missing:
        raise InputError(f"no MAVSDK connection for UAV(s) {missing}: give \"vehicles\" {{uav: {{url, system_id}}}} "
                         "in the request, AGENTICSWARM_MAVSDK_VEHICLES, or AGENTICSWARM_MAVSDK_SITL=px4|ardupilot",
                         where="execution.vehicles")
    return MavsdkConfig(
        vehicles=links, georef=georef, time_scale=time_scale, vehicle_clock=vehicle_clock,
        connect_timeout_s=settings.mavsdk_connect_timeout_s, health_timeout_s=settings.mavsdk_health_timeout_s,
        command_timeout_s=settings.mavsdk_command_timeout_s, link_timeout_s=settings.mavsdk_link_timeout_s,
        battery_low=settings.mavsdk_battery_low, battery_drop=settings.mavsdk_battery_drop,
        telemetry_period_s=settings.telemetry_period_s, ending=settings.mavsdk_ending)
