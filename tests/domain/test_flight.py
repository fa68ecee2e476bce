"""The flight model (app/domain/flight.py): speed profiles, corners, vertical phases, the reference figures."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from app.domain import flight
from app.domain.energy import FlightEnergyModel, LinearEnergyModel
from app.domain.fleet import UAV


def reference_uav(**kw) -> UAV:
    """small_city's SmallDrone_1: 10 m/s at 30 m, the vehicle flown on ArduCopter SITL in issue 17."""
    return UAV(id="SmallDrone_1", position=(0.0, 0.0), speed_mps=10.0, energy_per_m=0.0011, altitude_m=30.0, **kw)


def test_reference_take_off_and_landing_match_sitl():
    """Take-off to 30 m about 18 s and landing about 37 s, as ArduCopter 4.6.2 SITL flew them."""
    p = FlightEnergyModel().profile(reference_uav())
    assert flight.takeoff_time(p) == pytest.approx(18.0, abs=0.5)
    assert flight.landing_time(p) == pytest.approx(37.0, abs=0.5)


@pytest.mark.parametrize("seed", range(5))
def test_closed_form_stop_to_stop_time_equals_the_profile(seed):
    """The allocator's vectorised stop-to-stop time is the speed profile's duration, for any length and limits."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0, 200, 50)
    vmax, accel, jerk = rng.uniform(1, 15), rng.uniform(0.5, 5), rng.uniform(0.3, 5)
    closed = flight.rest_to_rest_time(lengths, vmax, accel, jerk)
    for d, t in zip(lengths, closed):
        assert t == pytest.approx(flight.straight_move(d, 0, 0, vmax, accel, jerk).duration, rel=1e-6, abs=1e-6)


def test_a_move_covers_its_length_monotonically():
    move = flight.straight_move(37.0, 2.0, 1.0, 8.0, 2.5, 1.0)
    samples = [move.distance_at(t) for t in np.linspace(0, move.duration, 200)]
    assert samples[0] == 0 and samples[-1] == pytest.approx(37.0)
    assert all(b >= a - 1e-9 for a, b in zip(samples, samples[1:]))


def test_corner_speed_follows_the_turn_angle():
    """Straight on keeps cruise, sharper turns are slower, a U-turn stops."""
    p = FlightEnergyModel().profile(reference_uav())
    speeds = [flight.corner_speed(p, math.radians(a), 2.0) for a in (0, 30, 60, 90, 150, 180)]
    assert speeds[0] == p.cruise_mps and speeds[-1] == 0.0
    assert all(b <= a for a, b in zip(speeds, speeds[1:]))


def test_corners_cost_time_a_straight_line_does_not():
    p = FlightEnergyModel().profile(reference_uav())
    straight = flight.leg_time(p, [(0, 0), (50, 0), (100, 0)])
    assert straight == pytest.approx(flight.leg_time(p, [(0, 0), (100, 0)]))
    assert flight.leg_time(p, [(0, 0), (50, 0), (50, 50)]) > straight
    assert flight.leg_time(replace(p, acceptance_m=10.0), [(0, 0), (50, 0), (50, 50)]) < flight.leg_time(
        p, [(0, 0), (50, 0), (50, 50)])


def test_the_linear_model_is_the_ideal_profile():
    """Instant acceleration, no take-off, no landing: length / speed, as in the paper."""
    uav = reference_uav()
    p = LinearEnergyModel().profile(uav)
    assert flight.leg_time(p, [(0, 0), (30, 0), (30, 40)]) == pytest.approx(7.0)
    assert flight.takeoff_time(p) == flight.landing_time(p) == 0.0


def test_hover_and_climb_energy_come_from_the_fleet_entry():
    uav = reference_uav(hover_energy_per_s=0.001, climb_energy_per_m=0.0005)
    p = FlightEnergyModel().profile(uav)
    assert flight.takeoff_energy(p) == pytest.approx(0.001 * flight.takeoff_time(p) + 0.0005 * 30)
    assert flight.landing_energy(p) == pytest.approx(0.001 * flight.landing_time(p))
    assert FlightEnergyModel().profile(reference_uav()).hover_energy_per_s == 0.0


def test_old_fleet_entries_stay_valid():
    """A scenario.json UAV without any flight field loads and gets the multirotor defaults."""
    uav = UAV.model_validate({"id": "A", "position": [1, 2], "speed_mps": 5})
    p = FlightEnergyModel().profile(uav)
    assert p.climb_mps == flight.MULTIROTOR["climb_mps"] and uav.firmware == "px4"


@pytest.mark.parametrize("seed", range(3))
def test_closed_form_reachable_speed_inverts_the_ramp(seed):
    """reachable_speed (quadratic / Cardano) gives the speed whose ramp covers exactly the length, or vmax."""
    rng = np.random.default_rng(seed)
    for _ in range(500):
        length, v0, vmax = rng.uniform(0, 60), rng.uniform(0, 10), rng.uniform(1, 15)
        accel, jerk = rng.uniform(0.3, 5), rng.uniform(0.2, 5)
        v = flight.reachable_speed(length, v0, vmax, accel, jerk)
        if v0 < v < vmax:
            assert flight.ramp_distance(v0, v, accel, jerk) == pytest.approx(length, abs=1e-7)
        elif v == vmax and v0 < vmax:
            assert flight.ramp_distance(v0, vmax, accel, jerk) <= length + 1e-9


def test_moves_between_corner_speeds_cover_their_length():
    rng = np.random.default_rng(7)
    for _ in range(500):
        length, vmax, accel, jerk = rng.uniform(0.1, 60), rng.uniform(3, 12), rng.uniform(0.3, 5), rng.uniform(0.2, 5)
        v_in = flight.reachable_speed(length, 0.0, vmax, accel, jerk) * rng.uniform(0, 1)
        v_out = min(rng.uniform(0, vmax), flight.reachable_speed(length, v_in, vmax, accel, jerk))
        move = flight.straight_move(length, v_in, v_out, vmax, accel, jerk)
        covered = (flight.ramp_distance(v_in, move.v_peak, accel, jerk) + move.v_peak * move.t_cruise
                   + flight.ramp_distance(move.v_peak, v_out, accel, jerk))
        if covered > length + 1e-6:  # v_in cannot be shed to v_out here: leg_moves' backward pass prevents it
            assert flight.ramp_distance(v_out, v_in, accel, jerk) > length
            continue
        assert covered == pytest.approx(length, abs=1e-6)
        assert move.v_peak <= vmax + 1e-9 and move.duration > 0


def test_the_reference_route_is_planned_within_10_percent_of_the_sitl_flight():
    """Issue 17's SmallDrone_1 route (benchmarks/data): take-off to disarm flown in 199.5 s on ArduCopter 4.6.2
    SITL; the flight model with its defaults plans it within 10 % (benchmarks/bench_flight.py prints -4.5 %)."""
    import json
    from pathlib import Path

    data = json.loads((Path(__file__).resolve().parents[2] / "benchmarks/data/small_city_smalldrone1.json").read_text())
    route, flown = data["route"], data["flown"]
    p = FlightEnergyModel().profile(UAV.model_validate(data["uav"]))
    wps, stops = route["waypoints"], sorted(route["task_waypoints"].values())
    cuts = [0, *stops, len(wps) - 1]
    planned = (flight.takeoff_time(p) + sum(flight.leg_time(p, wps[a : b + 1]) for a, b in zip(cuts, cuts[1:]))
               + 3.0 * len(stops) + flight.landing_time(p))
    assert planned == pytest.approx(flown["takeoff_s"] + flown["route_s"] + flown["landing_s"], rel=0.10)
