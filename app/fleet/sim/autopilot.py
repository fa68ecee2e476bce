"""One simulated multicopter autopilot: MAVLink command and mission protocol, flight modes, kinematics
and battery, with no sockets (:mod:`app.fleet.sim.fleet` carries its bytes).

It answers what MAVSDK 4.x sends (arm, NAV_TAKEOFF, DO_SET_MODE, NAV_LAND, DO_REPOSITION, mission
upload / start / pause / set current, message requests) and streams what MAVSDK reads (heartbeat,
SYS_STATUS health bits, GLOBAL_POSITION_INT, GPS_RAW_INT, HOME_POSITION, EXTENDED_SYS_STATE,
BATTERY_STATUS, MISSION_CURRENT). ``flavour`` picks the heartbeat's autopilot (PX4 custom modes, or
ArduCopter mode numbers with ArduPilot's quirks: home at mission item 0, GUIDED take-off only, mode
reset to STABILIZE at the end of boot, auto-disarm on the ground). Positions are local east/north/up
[m] around home; mission time ``t`` [s] runs ``speedup`` times faster than the wall clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

from pymavlink.dialects.v20 import ardupilotmega as mav

from app.domain.fleet import UAV
from app.domain.scenario import GeoReference
from app.fleet.georef import geodetic_to_map, map_to_geodetic

Flavour = Literal["px4", "ardupilot"]
CLIMB_MPS = 2.0  # vertical speed of take-off, landing and altitude changes [m/s]
TAKEOFF_ALT_M = 2.5  # PX4's MIS_TAKEOFF_ALT default [m]
AUTO_DISARM_S = 10.0  # ArduCopter disarms this long after arming without a take-off [s]
ARRIVED_M = 0.05  # a target closer than this is reached [m]
HEALTH_BITS = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
               | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
               | mav.MAV_SYS_STATUS_SENSOR_GPS | mav.MAV_SYS_STATUS_PREARM_CHECK)
# PX4 custom modes: main mode in bits 16-23, AUTO sub-mode in bits 24-31
PX4_AUTO, PX4_POSCTL = 4, 3
PX4_TAKEOFF, PX4_LOITER, PX4_MISSION, PX4_RTL, PX4_LAND = 2, 3, 4, 5, 6
# ArduCopter mode numbers
AP_STABILIZE, AP_AUTO, AP_GUIDED, AP_LOITER, AP_RTL, AP_LAND, AP_BRAKE = 0, 3, 4, 5, 6, 9, 17


def px4_mode(main: int, sub: int = 0) -> int:
    """PX4 ``custom_mode`` of (main mode, sub-mode)."""
    return (main << 16) | (sub << 24)


@dataclass
class VehicleSpec:
    """What a simulated vehicle is: its UAV (speed, energy rate), MAVLink identity and home."""

    uav: UAV
    system_id: int
    home: GeoReference  # lat, lon, alt_m (AMSL of the ground) of the take-off point
    flavour: Flavour = "px4"
    battery: float = 1.0
    hold_energy_per_s: float = 0.0  # battery fraction per second loitering at a mission hold (task service)
    boot_s: float = 0.3  # mission seconds until sensors are healthy (ArduPilot then resets to STABILIZE)
    failsafe_battery: float = 0.0  # below this fraction the vehicle returns home by itself (0: never)
    signing_key: bytes | None = field(default=None, repr=False)  # MAVLink 2 signing: only signed frames obeyed


@dataclass
class _Item:
    command: int
    params: tuple[float, float, float, float]
    target: tuple[float, float, float] | None  # east, north, up [m], or None for non-positional items
    autocontinue: bool = True


@dataclass
class SimAutopilot:
    """State machine of one vehicle; ``send`` puts a pymavlink message on its link."""

    spec: VehicleSpec
    send: Callable[[Any], None]
    travel_energy: Callable[[UAV, float], float]
    t: float = 0.0
    armed: bool = False
    custom_mode: int = 0
    behaviour: str = "idle"  # idle | takeoff | hold | goto | mission | rtl | land
    enu: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    battery: float = 1.0
    speed_mps: float = 0.0
    goal: tuple[float, float, float] | None = None
    mission: list[_Item] = field(default_factory=list)
    current: int = 0
    hold_left_s: float | None = None
    armed_at: float | None = None
    refused: dict[int, int] = field(default_factory=dict)  # command id -> refusals left (-1: always)
    booted: bool = False
    odometer_m: float = 0.0
    _upload: list[Any] | None = None
    _upload_count: int = 0

    def __post_init__(self) -> None:
        self.battery = self.spec.battery
        self.speed_mps = self.spec.uav.speed_mps
        self.custom_mode = px4_mode(PX4_AUTO, PX4_LOITER) if self.px4 else AP_STABILIZE

    @property
    def px4(self) -> bool:
        return self.spec.flavour == "px4"

    @property
    def in_air(self) -> bool:
        return self.enu[2] > 0.05 or self.behaviour == "takeoff"

    # --- geodesy -------------------------------------------------------------------------------

    def _geo(self, enu: tuple[float, float, float] | list[float]) -> tuple[float, float, float]:
        return map_to_geodetic((enu[0], -enu[1], enu[2]), self.spec.home)

    def _local(self, lat: float, lon: float, up: float) -> tuple[float, float, float]:
        x, y, _ = geodetic_to_map(lat, lon, self.spec.home)
        return x, -y, up

    # --- incoming ------------------------------------------------------------------------------

    def receive(self, msg: Any) -> None:
        """Handle one message from the ground station."""
        kind = msg.get_type()
        target = getattr(msg, "target_system", self.spec.system_id)
        if target not in (0, self.spec.system_id):
            return
        handler = getattr(self, f"_on_{kind.lower()}", None)
        if handler is not None:
            handler(msg)

    def _ack(self, msg: Any, result: int) -> None:
        self.send(mav.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(),
                                                  msg.get_srcComponent()))

    def _on_command_long(self, msg: Any) -> None:
        self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7))

    def _on_command_int(self, msg: Any) -> None:
        self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.x / 1e7, msg.y / 1e7, msg.z))

    def _command(self, msg: Any, p: tuple[float, ...]) -> None:
        left = self.refused.get(msg.command, 0)
        if left:
            self.refused[msg.command] = left - 1 if left > 0 else left
            return self._ack(msg, mav.MAV_RESULT_DENIED)
        handler = COMMANDS.get(msg.command)
        result = handler(self, msg, p) if handler else mav.MAV_RESULT_UNSUPPORTED
        self._ack(msg, result)

    def _cmd_arm(self, msg: Any, p: tuple[float, ...]) -> int:
        if p[0] >= 0.5:
            if not self.booted:
                return mav.MAV_RESULT_TEMPORARILY_REJECTED
            self.armed, self.armed_at = True, self.t
        elif self.in_air and int(p[1]) != 21196:
            return mav.MAV_RESULT_DENIED
        else:
            self.armed, self.behaviour = False, "idle"
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_takeoff(self, msg: Any, p: tuple[float, ...]) -> int:
        if not self.armed or (not self.px4 and self.custom_mode != AP_GUIDED):
            return mav.MAV_RESULT_DENIED
        alt = p[6] if p[6] == p[6] and p[6] > 0 and not self.px4 else TAKEOFF_ALT_M
        self.goal, self.behaviour = (self.enu[0], self.enu[1], alt), "takeoff"
        if self.px4:
            self.custom_mode = px4_mode(PX4_AUTO, PX4_TAKEOFF)
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_set_mode(self, msg: Any, p: tuple[float, ...]) -> int:
        if self.px4:
            main, sub = int(p[1]), int(p[2])
            behaviour = {PX4_MISSION: "mission", PX4_LOITER: "hold", PX4_RTL: "rtl", PX4_LAND: "land"}.get(
                sub, "hold") if main == PX4_AUTO else "hold"
            self.custom_mode = px4_mode(main, sub if main == PX4_AUTO else 0)
        else:
            mode = int(p[1])
            behaviour = {AP_AUTO: "mission", AP_RTL: "rtl", AP_LAND: "land"}.get(mode, "hold")
            self.custom_mode = mode
        return self._enter(behaviour)

    def _enter(self, behaviour: str) -> int:
        if behaviour == "mission":
            if not self.mission:
                return mav.MAV_RESULT_FAILED
            self.current = max(self.current, 0 if self.px4 else 1)
            self.hold_left_s = None  # a paused hold starts again: the service is flown whole
            self.behaviour = "mission"  # on the ground it waits for arming, then takes off
            return mav.MAV_RESULT_ACCEPTED
        self.behaviour = behaviour if self.in_air else "idle"
        self.goal = None
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_land(self, msg: Any, p: tuple[float, ...]) -> int:
        self.custom_mode = px4_mode(PX4_AUTO, PX4_LAND) if self.px4 else AP_LAND
        self.behaviour = "land" if self.in_air else "idle"
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_rtl(self, msg: Any, p: tuple[float, ...]) -> int:
        self.custom_mode = px4_mode(PX4_AUTO, PX4_RTL) if self.px4 else AP_RTL
        self.behaviour = "rtl" if self.in_air else "idle"
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_reposition(self, msg: Any, p: tuple[float, ...]) -> int:
        if not self.in_air:
            return mav.MAV_RESULT_DENIED
        up = p[6] - self.spec.home.alt_m if p[6] == p[6] else self.enu[2]
        self.goal, self.behaviour = self._local(p[4], p[5], up), "goto"
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_mission_start(self, msg: Any, p: tuple[float, ...]) -> int:
        self.custom_mode = px4_mode(PX4_AUTO, PX4_MISSION) if self.px4 else AP_AUTO
        return self._enter("mission")

    def _cmd_set_current(self, msg: Any, p: tuple[float, ...]) -> int:
        self._set_current(int(p[0]))
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_change_speed(self, msg: Any, p: tuple[float, ...]) -> int:
        if p[1] > 0:
            self.speed_mps = p[1]
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_pause(self, msg: Any, p: tuple[float, ...]) -> int:
        if p[0] < 0.5:
            self.behaviour = "hold" if self.in_air else "idle"
        else:
            self._enter("mission")
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_accept(self, msg: Any, p: tuple[float, ...]) -> int:
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_request_message(self, msg: Any, p: tuple[float, ...]) -> int:
        message_id = int(p[0]) if msg.command == mav.MAV_CMD_REQUEST_MESSAGE else mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION
        sender = {mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self._autopilot_version,
                  mav.MAVLINK_MSG_ID_HOME_POSITION: self._home_position}.get(message_id)
        if sender is None:
            return mav.MAV_RESULT_ACCEPTED  # streamed anyway, or of no interest to a simulated vehicle
        sender()
        return mav.MAV_RESULT_ACCEPTED

    # --- mission protocol (vehicle side) -----------------------------------------------------------

    def _on_mission_count(self, msg: Any) -> None:
        if getattr(msg, "mission_type", 0) != mav.MAV_MISSION_TYPE_MISSION or msg.count == 0:
            if msg.count == 0 and getattr(msg, "mission_type", 0) == mav.MAV_MISSION_TYPE_MISSION:
                self.mission, self.current = [], 0
            return self._mission_ack(msg, mav.MAV_MISSION_ACCEPTED)
        self._upload, self._upload_count = [None] * msg.count, msg.count
        self._request_item(msg, 0)

    def _request_item(self, msg: Any, seq: int) -> None:
        self.send(mav.MAVLink_mission_request_int_message(msg.get_srcSystem(), msg.get_srcComponent(), seq,
                                                          mav.MAV_MISSION_TYPE_MISSION))

    def _mission_ack(self, msg: Any, result: int) -> None:
        self.send(mav.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(), result,
                                                  getattr(msg, "mission_type", 0)))

    def _on_mission_item_int(self, msg: Any) -> None:
        if self._upload is None or not 0 <= msg.seq < self._upload_count:
            return
        self._upload[msg.seq] = msg
        missing = next((i for i, item in enumerate(self._upload) if item is None), None)
        if missing is not None:
            return self._request_item(msg, missing)
        self._install([self._decode(item) for item in self._upload])
        self._upload = None
        self._mission_ack(msg, mav.MAV_MISSION_ACCEPTED)

    def _decode(self, msg: Any) -> _Item:
        positional = msg.command in (mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_NAV_LAND)
        target = None
        if positional and (msg.x or msg.y):
            up = msg.z if msg.frame in (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) \
                else msg.z - self.spec.home.alt_m
            target = self._local(msg.x / 1e7, msg.y / 1e7, up)
        elif msg.command == mav.MAV_CMD_NAV_TAKEOFF:
            target = (math.nan, math.nan, msg.z)
        return _Item(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4), target, bool(msg.autocontinue))

    def _install(self, items: list[_Item]) -> None:
        self.mission = items
        self.hold_left_s = None
        self._set_current(0 if self.px4 else min(1, len(items) - 1))

    def _on_mission_clear_all(self, msg: Any) -> None:
        self.mission, self.current = [], 0
        if self.behaviour == "mission":
            self.behaviour = "hold" if self.in_air else "idle"
        self._mission_ack(msg, mav.MAV_MISSION_ACCEPTED)

    def _on_mission_set_current(self, msg: Any) -> None:
        self._set_current(msg.seq)

    def _on_mission_request_list(self, msg: Any) -> None:
        self.send(mav.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), 0,
                                                    getattr(msg, "mission_type", 0)))

    def _set_current(self, seq: int) -> None:
        self.current, self.hold_left_s = max(0, seq), None
        self.send_mission_current()

    # --- outgoing ------------------------------------------------------------------------------

    def heartbeat(self) -> None:
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
        autopilot = mav.MAV_AUTOPILOT_PX4 if self.px4 else mav.MAV_AUTOPILOT_ARDUPILOTMEGA
        status = mav.MAV_STATE_ACTIVE if self.armed else (mav.MAV_STATE_STANDBY if self.booted else mav.MAV_STATE_BOOT)
        self.send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_QUADROTOR, autopilot, base, self.custom_mode, status, 3))

    def status(self) -> None:
        """SYS_STATUS (health bits), battery and landed state: the 2 Hz group."""
        health = HEALTH_BITS if self.booted else 0
        percent = int(round(self.battery * 100))
        self.send(mav.MAVLink_sys_status_message(HEALTH_BITS, HEALTH_BITS, health, 0, 16_000, -1, percent,
                                                 0, 0, 0, 0, 0, 0))
        self.send(mav.MAVLink_battery_status_message(0, mav.MAV_BATTERY_FUNCTION_ALL, mav.MAV_BATTERY_TYPE_LIPO,
                                                     32767, [16_000] + [65535] * 9, -1, -1, -1, percent))
        landed = (mav.MAV_LANDED_STATE_TAKEOFF if self.behaviour == "takeoff" else
                  mav.MAV_LANDED_STATE_LANDING if self.behaviour == "land" and self.in_air else
                  mav.MAV_LANDED_STATE_IN_AIR if self.in_air else mav.MAV_LANDED_STATE_ON_GROUND)
        self.send(mav.MAVLink_extended_sys_state_message(mav.MAV_VTOL_STATE_UNDEFINED, landed))
        self.send_mission_current()
        if self.booted:
            self._home_position()

    def position(self) -> None:
        """GLOBAL_POSITION_INT and GPS_RAW_INT: the fast group. GPS_RAW_INT's time since boot is the vehicle's
        own clock, which a ground station can keep mission time on (``MavsdkConfig.vehicle_clock``)."""
        lat, lon, alt = self._geo(self.enu)
        self.send(mav.MAVLink_gps_raw_int_message(int(self.t * 1e6), 3 if self.booted else 0, int(lat * 1e7),
                                                  int(lon * 1e7), int(alt * 1000), 80, 100, 0, 0, 12))
        self.send(mav.MAVLink_global_position_int_message(int(self.t * 1000) & 0xFFFFFFFF, int(round(lat * 1e7)),
                                                          int(round(lon * 1e7)), int(alt * 1000),
                                                          int(self.enu[2] * 1000), 0, 0, 0, 65535))

    def send_mission_current(self) -> None:
        self.send(mav.MAVLink_mission_current_message(self.current, len(self.mission)))

    def _home_position(self) -> None:
        home = self.spec.home
        self.send(mav.MAVLink_home_position_message(int(round(home.lat * 1e7)), int(round(home.lon * 1e7)),
                                                    int(home.alt_m * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0))

    def _autopilot_version(self) -> None:
        caps = (mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)
        self.send(mav.MAVLink_autopilot_version_message(caps, 0x01_0F_00_FF, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                                                        0, 0, self.spec.system_id))

    # --- kinematics ----------------------------------------------------------------------------

    def step(self, dt: float) -> None:
        """Advance ``dt`` mission seconds [s]."""
        self.t += dt
        if not self.booted and self.t >= self.spec.boot_s:
            self.booted = True
            if not self.px4:  # ArduPilot: the boot-time mode reset (note: a mode set before this is lost)
                self.custom_mode = AP_STABILIZE
        if self.armed and not self.in_air and self.behaviour == "idle" and not self.px4 \
                and self.armed_at is not None and self.t - self.armed_at > AUTO_DISARM_S:
            self.armed = False
        if self.armed and self.spec.failsafe_battery and self.battery < self.spec.failsafe_battery \
                and self.in_air and self.behaviour not in ("rtl", "land"):
            self._cmd_rtl(None, ())
        if not self.armed:
            return
        if self.behaviour == "takeoff" and self.goal is not None:
            if self._fly(self.goal, dt):
                self.behaviour = "hold"
                if self.px4:
                    self.custom_mode = px4_mode(PX4_AUTO, PX4_LOITER)
        elif self.behaviour == "goto" and self.goal is not None:
            self._fly(self.goal, dt)
        elif self.behaviour == "mission":
            self._mission_step(dt)
        elif self.behaviour == "rtl":
            if self._fly((0.0, 0.0, max(self.enu[2], 0.5)), dt):
                self.behaviour = "land"
        elif self.behaviour == "land":
            self._descend(dt)
        if self.battery <= 0.0 and self.in_air and self.behaviour != "land":
            self.behaviour = "land"  # depleted: forced landing where it is

    def _fly(self, goal: tuple[float, float, float], dt: float) -> bool:
        """Move towards ``goal`` (horizontal at cruise speed, vertical at the climb rate); True on arrival."""
        dx, dy, dz = goal[0] - self.enu[0], goal[1] - self.enu[1], goal[2] - self.enu[2]
        if math.isnan(dx):
            dx = dy = 0.0
        gap = math.hypot(dx, dy)
        step = min(gap, self.speed_mps * dt)
        if gap > 1e-9:
            self.enu[0] += dx * step / gap
            self.enu[1] += dy * step / gap
        self.enu[2] += math.copysign(min(abs(dz), CLIMB_MPS * dt), dz)
        self.odometer_m += step
        self.battery = max(self.battery - self.travel_energy(self.spec.uav, step), 0.0)
        return gap - step <= ARRIVED_M and abs(goal[2] - self.enu[2]) <= ARRIVED_M

    def _descend(self, dt: float) -> None:
        self.enu[2] = max(self.enu[2] - CLIMB_MPS * dt, 0.0)
        if self.enu[2] <= 0.0:
            self.armed, self.behaviour = False, "idle"  # touch-down: disarm

    def _mission_step(self, dt: float) -> None:
        if self.current >= len(self.mission):
            self.behaviour = "hold"
            return
        item = self.mission[self.current]
        if not self.px4 and self.current == 0:  # ArduPilot: item 0 is home, never flown
            return self._set_current(1)
        if item.command == mav.MAV_CMD_DO_CHANGE_SPEED:
            if item.params[1] > 0:
                self.speed_mps = item.params[1]
            return self._advance()
        if item.command == mav.MAV_CMD_NAV_TAKEOFF:
            goal = (self.enu[0], self.enu[1], item.target[2] if item.target else TAKEOFF_ALT_M)
            if self._fly(goal, dt):
                self._advance()
            return
        if item.command == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self.behaviour = "rtl"
            return
        if item.command == mav.MAV_CMD_NAV_LAND:
            goal = item.target or (self.enu[0], self.enu[1], 0.0)
            if self.hold_left_s is None and not self._fly((goal[0], goal[1], self.enu[2]), dt):
                return
            self.hold_left_s = 0.0
            self._descend(dt)
            if not self.armed:
                self.send(mav.MAVLink_mission_item_reached_message(self.current))
            return
        if item.command != mav.MAV_CMD_NAV_WAYPOINT or item.target is None:
            return self._advance()
        if self.hold_left_s is None:
            if not self._fly(item.target, dt):
                return
            self.hold_left_s = item.params[0]
            return
        used = min(self.hold_left_s, dt)
        self.hold_left_s -= used
        self.battery = max(self.battery - self.spec.hold_energy_per_s * used, 0.0)
        if self.hold_left_s <= 1e-9:  # reached = the waypoint and its hold are done (PX4 and ArduPilot alike)
            self.send(mav.MAVLink_mission_item_reached_message(self.current))
            self._advance()

    def _advance(self) -> None:
        self._set_current(self.current + 1)
        if self.current >= len(self.mission):
            self.current = len(self.mission) - 1
            self.behaviour = "hold"


COMMANDS: dict[int, Callable[[SimAutopilot, Any, tuple[float, ...]], int]] = {
    mav.MAV_CMD_COMPONENT_ARM_DISARM: SimAutopilot._cmd_arm,
    mav.MAV_CMD_NAV_TAKEOFF: SimAutopilot._cmd_takeoff,
    mav.MAV_CMD_DO_SET_MODE: SimAutopilot._cmd_set_mode,
    mav.MAV_CMD_NAV_LAND: SimAutopilot._cmd_land,
    mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: SimAutopilot._cmd_rtl,
    mav.MAV_CMD_DO_REPOSITION: SimAutopilot._cmd_reposition,
    mav.MAV_CMD_MISSION_START: SimAutopilot._cmd_mission_start,
    mav.MAV_CMD_DO_SET_MISSION_CURRENT: SimAutopilot._cmd_set_current,
    mav.MAV_CMD_DO_CHANGE_SPEED: SimAutopilot._cmd_change_speed,
    mav.MAV_CMD_DO_PAUSE_CONTINUE: SimAutopilot._cmd_pause,
    mav.MAV_CMD_SET_MESSAGE_INTERVAL: SimAutopilot._cmd_accept,
    mav.MAV_CMD_REQUEST_MESSAGE: SimAutopilot._cmd_request_message,
    mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: SimAutopilot._cmd_request_message,
}
