"""Routes as MAVLink mission items: layout per flavour, holds, altitudes, speed, the ending."""

from __future__ import annotations

import math

import pytest

from app.domain.execution import RouteUpload, TaskItem
from app.fleet.georef import geodetic_to_map
from app.fleet.mission_items import (
    DO_CHANGE_SPEED,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    hold_times,
    route_items,
)
from tests.fleet.mavlink_support import GEOREF

ROUTE = RouteUpload("A", ((0.0, 0.0, 0.0), (30.0, 0.0, 0.0), (30.0, 40.0, 0.0), (0.0, 0.0, 0.0)),
                    (TaskItem("t1", 1, 5.0, 0.01), TaskItem("t2", 2, 3.0, 0.01)))


def layout(**kw):
    kw = {"georef": GEOREF, "home": (0.0, 0.0), "speed_mps": 2.0, "altitude_m": 4.0, **kw}
    return route_items(ROUTE, **kw)


def test_px4_layout_take_off_speed_waypoints_land():
    out = layout()
    assert [i.command for i in out.items] == [NAV_TAKEOFF, DO_CHANGE_SPEED] + [NAV_WAYPOINT] * 4 + [NAV_LAND]
    assert [i.seq for i in out.items] == list(range(7)) and [i.current for i in out.items] == [1] + [0] * 6
    assert out.items[1].param2 == 2.0  # cruise speed [m/s]
    assert out.task_seq == {"t1": 3, "t2": 4} and out.first_seq == 0 and out.lands
    for seq, (x, y, _) in zip(out.waypoint_seq, ROUTE.waypoints):
        item = out.items[seq]
        assert item.frame == FRAME_GLOBAL_RELATIVE_ALT_INT and item.z == 4.0  # the UAV's altitude above home
        back = geodetic_to_map(item.x / 1e7, item.y / 1e7, GEOREF)
        assert math.dist(back[:2], (x, y)) < 0.02
    assert [out.items[s].param1 for s in out.waypoint_seq] == [0.0, 5.0, 3.0, 0.0]  # hold = service [s]


def test_ardupilot_puts_home_at_item_0():
    out = layout(flavour="ardupilot")
    assert out.items[0].command == NAV_WAYPOINT and out.items[0].frame == 0 and out.items[0].z == GEOREF.alt_m
    assert out.items[1].command == NAV_TAKEOFF and out.first_seq == 1
    assert out.task_seq == {"t1": 4, "t2": 5}


def test_in_flight_there_is_no_take_off_and_rtl_can_end_it():
    out = layout(airborne=True, ending="rtl")
    assert out.items[0].command == DO_CHANGE_SPEED and out.items[0].current == 1
    assert out.items[-1].command == NAV_RETURN_TO_LAUNCH


def test_a_route_that_does_not_end_home_ends_hovering():
    out = layout(home=(100.0, 100.0))
    assert out.items[-1].command == NAV_WAYPOINT and not out.lands


def test_route_altitude_overrides_the_default_when_given():
    """Deconfliction layers give waypoints their own z."""
    route = RouteUpload("A", ((0.0, 0.0, 6.0), (10.0, 0.0, 6.0)))
    out = route_items(route, georef=GEOREF, home=(50.0, 0.0), speed_mps=2.0, altitude_m=4.0)
    assert {out.items[s].z for s in out.waypoint_seq} == {6.0}


@pytest.mark.parametrize(("not_before_s", "hold_s"), [(0.0, 5.0), (15.0, 5.0), (19.0, 9.0), (25.0, 15.0)])
def test_an_early_arrival_waits_for_the_scheduled_start(not_before_s, hold_s):
    """Arrival at t1 is at 15 s (30 m at 2 m/s): the hold is the service plus the wait until the start."""
    route = RouteUpload("A", ROUTE.waypoints, (TaskItem("t1", 1, 5.0, 0.01, not_before_s=not_before_s),))
    assert hold_times(route, speed_mps=2.0, start_s=0.0)[1] == pytest.approx(hold_s)
