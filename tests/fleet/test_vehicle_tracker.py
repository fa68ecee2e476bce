"""Telemetry -> task events and runtime events, without MAVSDK: the rules the backend applies."""

from __future__ import annotations

from app.domain.execution import AlertKind, RouteUpload, TaskEvent, TaskEventKind, TaskItem, VehicleAlert, VehicleMode
from app.domain.fleet import UAV
from app.fleet.mission_items import route_items
from app.fleet.vehicle_tracker import TrackerConfig, VehicleTracker
from tests.fleet.mavlink_support import GEOREF

UAV_A = UAV(id="A", position=(0.0, 0.0), speed_mps=2.0, altitude_m=3.0)
ROUTE = RouteUpload("A", ((0.0, 0.0, 3.0), (10.0, 0.0, 3.0), (0.0, 0.0, 3.0)), (TaskItem("t1", 1, 4.0, 0.01),))


def flying() -> VehicleTracker:
    tracker = VehicleTracker(UAV_A, TrackerConfig(battery_low=0.3, battery_drop=0.1))
    layout = route_items(ROUTE, georef=GEOREF, home=(0.0, 0.0), speed_mps=2.0, altitude_m=3.0)
    tracker.install(layout, ROUTE.items, [(0.0, 0.0), (10.0, 0.0), (0.0, 0.0)])
    tracker.on_progress(0.1, layout.first_seq)  # the vehicle reports the new mission: in sync
    tracker.launched()
    tracker.on_landed(0.5, True, True)
    return tracker


def kinds(messages) -> list[tuple[str, str | None]]:
    return [(m.kind.value, getattr(m, "task", None)) for m in messages]


def test_a_task_starts_at_its_waypoint_and_is_done_when_the_mission_moves_on():
    tr = flying()
    seq = tr.layout.task_seq["t1"]
    assert tr.on_progress(1.0, seq) == []
    assert tr.on_position(4.0, (5.0, 0.0), 3.0) == []  # on the way
    assert kinds(tr.on_position(6.0, (9.9, 0.0), 3.0)) == [("started", "t1")]
    assert tr.mode == VehicleMode.serving
    assert kinds(tr.on_progress(10.0, seq + 1)) == [("done", "t1")]
    assert tr.mode == VehicleMode.flying


def test_stale_progress_of_the_previous_mission_is_ignored():
    tr = flying()
    layout = route_items(ROUTE, georef=GEOREF, home=(0.0, 0.0), speed_mps=2.0, altitude_m=3.0, airborne=True)
    tr.install(layout, ROUTE.items, [(0.0, 0.0), (10.0, 0.0), (0.0, 0.0)])
    assert tr.on_progress(5.0, 5) == []  # old numbering: not the new mission's end
    assert not tr.synced
    tr.on_progress(5.1, layout.first_seq)
    assert tr.synced


def test_skipping_past_a_task_still_reports_it_started_then_done():
    tr = flying()
    assert kinds(tr.on_progress(3.0, tr.layout.task_seq["t1"] + 1)) == [("started", "t1"), ("done", "t1")]


def test_landing_after_flying_is_reported_once():
    tr = flying()
    first = tr.on_landed(20.0, False, False)
    assert [m.kind for m in first] == [TaskEventKind.landed] and tr.mode == VehicleMode.landed
    assert tr.on_landed(21.0, False, False) == []


def test_just_launched_on_the_ground_is_not_a_landing():
    tr = VehicleTracker(UAV_A)
    tr.install(route_items(ROUTE, georef=GEOREF, home=(0.0, 0.0), speed_mps=2.0, altitude_m=3.0), ROUTE.items,
               [(0.0, 0.0), (10.0, 0.0), (0.0, 0.0)])
    tr.launched()
    assert tr.on_landed(0.1, False, False) == [] and tr.mode == VehicleMode.flying


def test_battery_low_once_and_every_sudden_drop():
    tr = flying()
    assert tr.on_battery(1.0, 0.9) == []
    assert tr.on_battery(2.0, 0.85) == []  # normal drain
    [drop] = tr.on_battery(3.0, 0.6)
    assert isinstance(drop, VehicleAlert) and drop.kind == AlertKind.battery_update and drop.battery == 0.6
    assert tr.on_battery(3.2, 0.52) == [] and tr.on_battery(3.4, 0.44) == [] and tr.on_battery(3.6, 0.36) == []
    [low] = tr.on_battery(4.0, 0.29)
    assert low.kind == AlertKind.battery_update and "below" in low.detail
    assert tr.on_battery(5.0, 0.25) == []  # already reported low


def test_link_loss_fails_the_vehicle_and_its_return_restores_it():
    tr = flying()
    [lost] = tr.on_link(5.0, False, "no message for 2.1 s")
    assert lost.kind == AlertKind.uav_failure and tr.mode == VehicleMode.failed and tr.tasks == []
    assert tr.on_link(5.5, False) == []
    [back] = tr.on_link(9.0, True)
    assert back.kind == AlertKind.uav_restore and tr.mode == VehicleMode.holding


def test_a_failsafe_return_is_reported_but_a_commanded_one_is_not():
    tr = flying()
    [alert] = tr.on_flight_mode(5.0, "RETURN_TO_LAUNCH")
    assert alert.kind == AlertKind.return_home and tr.self_return
    other = flying()
    other.commanded("rtl")
    assert other.on_flight_mode(5.0, "RETURN_TO_LAUNCH") == []


def test_waiting_for_a_scheduled_start():
    tr = VehicleTracker(UAV_A)
    route = RouteUpload("A", ROUTE.waypoints, (TaskItem("t1", 1, 4.0, 0.01, not_before_s=12.0),))
    tr.install(route_items(route, georef=GEOREF, home=(0.0, 0.0), speed_mps=2.0, altitude_m=3.0), route.items,
               [(0.0, 0.0), (10.0, 0.0), (0.0, 0.0)])
    tr.on_progress(0.1, tr.layout.first_seq)
    tr.launched()
    tr.on_progress(1.0, tr.layout.task_seq["t1"])
    assert tr.on_position(6.0, (10.0, 0.0), 3.0) == [] and tr.mode == VehicleMode.waiting
    [started] = tr.tick(12.0)
    assert isinstance(started, TaskEvent) and started.kind == TaskEventKind.started and started.t == 12.0
