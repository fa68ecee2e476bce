"""Routes as MAVLink mission items: layout per flavour, holds, altitudes, speed, the ending."""

from __future__ import annotations

import math

import pytest

from app.domain.execution import RouteUpload, TaskItem
from app.domain.scenario import GeoReference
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

GEOREF = GeoReference(lat=47.3977, lon=8.5456, alt_m=488.0, heading_deg=0.0)  # as in issue15 tests/fleet/mavlink_support.py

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


def test_with_the_flight_model_holds_reproduce_the_planned_waits():
    """Arrivals follow the flight model (take-off, stop-to-stop legs): a task scheduled later than the
    model's arrival holds for the difference plus its service."""
    from app.domain import flight
    from app.domain.energy import FlightEnergyModel
    from app.domain.fleet import UAV

    profile = FlightEnergyModel().profile(UAV(id="A", position=(0, 0), speed_mps=2.0, altitude_m=4.0))
    arrive = flight.takeoff_time(profile) + flight.leg_time(profile, ROUTE.waypoints[:2])
    route = RouteUpload("A", ROUTE.waypoints, (TaskItem("t1", 1, 5.0, 0.01, not_before_s=arrive + 7.0),))
    out = route_items(route, georef=GEOREF, home=(0.0, 0.0), speed_mps=2.0, altitude_m=4.0, profile=profile)
    assert out.items[out.waypoint_seq[1]].param1 == pytest.approx(12.0, abs=1e-3)


def test_acceptance_is_tight_at_tasks_and_the_corner_radius_elsewhere():
    from app.domain.energy import FlightEnergyModel
    from app.domain.fleet import UAV

    profile = FlightEnergyModel().profile(UAV(id="A", position=(0, 0), speed_mps=2.0, acceptance_m=3.0))
    route = RouteUpload("A", ((0, 0, 0), (10, 0, 0), (10, 10, 0), (0, 0, 0)), (TaskItem("t1", 2, 1.0, 0.0),))
    out = route_items(route, georef=GEOREF, home=(0.0, 0.0), speed_mps=2.0, altitude_m=4.0, profile=profile,
                      acceptance_m=0.3)
    assert [out.items[s].param2 for s in out.waypoint_seq] == [3.0, 3.0, 0.3, 0.3]


def test_a_speed_change_goes_in_wherever_the_segment_speed_changes():
    out = layout(segment_speeds_mps=[2.0, 5.0, 5.0])
    speeds = [(k, i.param2) for k, i in enumerate(out.items) if i.command == DO_CHANGE_SPEED]
    assert [v for _, v in speeds] == [2.0, 5.0]
    assert speeds[1][0] == out.waypoint_seq[1] + 1  # right after waypoint 1, before the segment it governs
