"""A route in MAVLink mission items (MISSION_ITEM_INT fields), PX4 and ArduPilot flavours; pure functions.

Layout: [home placeholder (ArduPilot only: item 0 is home and never flown)], NAV_TAKEOFF to the cruise
altitude (not when the vehicle is already flying), DO_CHANGE_SPEED to the UAV's cruise speed (and again
wherever a segment's speed differs), one NAV_WAYPOINT per route waypoint at the cruise altitude with hold
time = the service time of the tasks served there (plus any wait for a scheduled start, with arrivals
from the flight model of app.domain.flight when a profile is given) and an acceptance radius: tight at
the task waypoints (the service point must be reached), the model's corner radius at pass-through
corners; then NAV_LAND at home (or NAV_RETURN_TO_LAUNCH) when the route ends at home. Both PX4 and
ArduPilot accept every item (NaN = "keep current", e.g. yaw). Altitudes are relative to home [m];
speeds [m/s]; times [s].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from app.domain import flight
from app.domain.execution import RouteUpload
from app.domain.fleet import Point2
from app.domain.scenario import GeoReference
from app.fleet.georef import map_to_geodetic

NAV_WAYPOINT, NAV_RETURN_TO_LAUNCH, NAV_LAND, NAV_TAKEOFF, DO_CHANGE_SPEED = 16, 20, 21, 22, 178
FRAME_GLOBAL, FRAME_MISSION, FRAME_GLOBAL_RELATIVE_ALT_INT = 0, 2, 6
SPEED_TYPE_GROUND = 1
HOME_MATCH_M = 0.5  # a route whose last waypoint is this close to home ends with a landing there [m]

Flavour = Literal["px4", "ardupilot"]
Ending = Literal["land", "rtl"]


@dataclass(frozen=True)
class RawItem:
    """One MISSION_ITEM_INT; x / y are degrees x 1e7, z metres in ``frame``."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = 0


@dataclass(frozen=True)
class MissionLayout:
    """The items and where the route is in them: ``waypoint_seq[i]`` flies route waypoint i; ``task_seq``
    maps each task to the item that serves it; ``first_seq`` is where flying starts."""

    items: tuple[RawItem, ...]
    waypoint_seq: tuple[int, ...]
    task_seq: dict[str, int]
    hold_s: tuple[float, ...]
    first_seq: int
    lands: bool


def hold_times(route: RouteUpload, *, speed_mps: float, start_s: float, climb_s: float = 0.0,
               profile: flight.FlightProfile | None = None) -> list[float]:
    """Hold [s] at each route waypoint: the services there, plus the wait until a task's scheduled start
    when the vehicle would arrive early (arrival from mission time ``start_s`` + ``climb_s``: with the
    flight model's stop-to-stop legs when ``profile`` is given, else at cruise speed)."""
    holds = [0.0] * len(route.waypoints)
    stops = {item.waypoint for item in route.items}
    arrival, clock, last_stop = [0.0] * len(route.waypoints), start_s + climb_s, 0
    for i, wp in enumerate(route.waypoints):
        if i and profile is None:
            clock += math.dist(route.waypoints[i - 1][:2], wp[:2]) / speed_mps
        elif i and i in stops:
            clock += flight.leg_time(profile, route.waypoints[last_stop : i + 1])
            last_stop = i
        arrival[i] = clock
        for item in sorted((it for it in route.items if it.waypoint == i), key=lambda it: it.not_before_s):
            wait = max(item.not_before_s - clock, 0.0)
            holds[i] += wait + item.service_s
            clock += wait + item.service_s
    return holds


def route_items(
    route: RouteUpload,
    *,
    georef: GeoReference,
    home: Point2,
    speed_mps: float,
    altitude_m: float,
    flavour: Flavour = "px4",
    airborne: bool = False,
    start_s: float = 0.0,
    acceptance_m: float = 0.3,
    ending: Ending = "land",
    profile: flight.FlightProfile | None = None,
    segment_speeds_mps: Sequence[float] | None = None,
) -> MissionLayout:
    """Mission items of ``route`` (map frame, through ``georef``) for a vehicle at ``altitude_m`` [m above
    home] flying ``speed_mps`` [m/s]; ``airborne`` skips the take-off (a replan in flight). ``acceptance_m``
    is the radius at task waypoints; with a flight ``profile`` the pass-through waypoints get its corner
    radius and holds follow its timeline. ``segment_speeds_mps[i]`` is the speed from waypoint i to i + 1
    (default: ``speed_mps`` throughout); a DO_CHANGE_SPEED goes in wherever it changes."""
    if not route.waypoints:
        raise ValueError(f"route for {route.uav!r} has no waypoints")
    items: list[RawItem] = []

    def add(frame: int, command: int, p1: float, p2: float, p3: float, p4: float,
            point: tuple[float, ...] | None, z: float) -> int:
        x = y = 0
        if point is not None:
            lat, lon, _ = map_to_geodetic(point[:2], georef)
            x, y = int(round(lat * 1e7)), int(round(lon * 1e7))
        items.append(RawItem(len(items), frame, command, 1 if not items else 0, 1, p1, p2, p3, p4, x, y, z))
        return len(items) - 1

    def cruise(point: tuple[float, ...]) -> float:
        return point[2] if len(point) > 2 and point[2] > 0 else altitude_m

    nan = math.nan
    if flavour == "ardupilot":
        add(FRAME_GLOBAL, NAV_WAYPOINT, 0, 0, 0, 0, home, georef.alt_m)
    first = len(items)
    climb_s = 0.0
    if not airborne:
        add(FRAME_GLOBAL_RELATIVE_ALT_INT, NAV_TAKEOFF, 0, 0, 0, nan, route.waypoints[0], cruise(route.waypoints[0]))
        climb_s = flight.takeoff_time(profile) if profile is not None else cruise(route.waypoints[0]) / 2.0
    speeds = list(segment_speeds_mps or [speed_mps] * max(len(route.waypoints) - 1, 1))
    add(FRAME_MISSION, DO_CHANGE_SPEED, SPEED_TYPE_GROUND, speeds[0], -1, 0, None, 0.0)
    holds = hold_times(route, speed_mps=speed_mps, start_s=start_s, climb_s=climb_s, profile=profile)
    stops = {item.waypoint for item in route.items}
    corner_m = profile.acceptance_m if profile is not None else acceptance_m
    seqs: list[int] = []
    for i, (wp, hold) in enumerate(zip(route.waypoints, holds)):
        radius = acceptance_m if (i in stops or i == len(route.waypoints) - 1) else corner_m
        seqs.append(add(FRAME_GLOBAL_RELATIVE_ALT_INT, NAV_WAYPOINT, round(hold, 3), radius, 0, nan, wp, cruise(wp)))
        if 0 < i + 1 < len(route.waypoints) and i < len(speeds) and i > 0 and speeds[i] != speeds[i - 1]:
            add(FRAME_MISSION, DO_CHANGE_SPEED, SPEED_TYPE_GROUND, speeds[i], -1, 0, None, 0.0)
    waypoint_seq = tuple(seqs)
    lands = math.dist(route.waypoints[-1][:2], home) <= HOME_MATCH_M
    if lands and ending == "rtl":
        add(FRAME_MISSION, NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, None, 0.0)
    elif lands:
        add(FRAME_GLOBAL_RELATIVE_ALT_INT, NAV_LAND, 0, 0, 0, nan, home, 0.0)
    task_seq = {item.task: waypoint_seq[item.waypoint] for item in route.items}
    return MissionLayout(tuple(items), waypoint_seq, task_seq, tuple(holds), first, lands)
