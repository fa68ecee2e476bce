"""The allocation's leg times are the flight model's (app/planner/legtime.py): one-corner legs, take-off
and landing, and planned route times that agree with the flown ones among buildings."""

import math

import numpy as np

from app.config import Settings
from app.domain import flight
from app.domain.energy import FlightEnergyModel, LinearEnergyModel
from app.domain.fleet import UAV
from app.planner.legtime import TABLE_CACHE, _table, _table_of, leg_seconds, time_matrix, warm
from app.planner.rebalance import use_idle_uavs
from app.planner.routes import expand_routes
from app.services.pipeline import build_grids, plan_tasks
from benchmarks.city_scene import city_scene

UAV_ = UAV(id="a", capabilities=["camera"], position=(0.0, 0.0), battery=1.0, speed_mps=10.0, energy_per_m=0.0004)


def _one_corner(profile, length, chord):
    h = math.sqrt(max((length / 2) ** 2 - (chord / 2) ** 2, 0.0))
    return flight.leg_time(profile, [(0.0, 0.0), (chord / 2, h), (chord, 0.0)])


def test_leg_times_are_the_flight_models_one_corner_legs():
    profile = FlightEnergyModel().profile(UAV_)
    rng = np.random.default_rng(0)
    for _ in range(200):
        length = float(rng.uniform(0.5, 600.0))
        chord = length * float(rng.uniform(0.2, 1.0))
        assert abs(leg_seconds(profile, length, chord) - _one_corner(profile, length, chord)) < 0.1
    for length in (0.3, 5.0, 40.0, 130.0, 2000.0):  # a straight leg is the rest-to-rest move
        rest = flight.rest_to_rest_time(length, profile.cruise_mps, profile.accel_mps2, profile.jerk_mps3)
        assert abs(leg_seconds(profile, length, length) - rest) < 0.05
    # a detour costs its corner: a 90-degree turn over 100 m is seconds slower than 100 m straight
    assert leg_seconds(profile, 100.0, 100.0 / math.sqrt(2)) > leg_seconds(profile, 100.0, 100.0) + 3.0
    assert np.isinf(leg_seconds(profile, np.array([np.inf]), np.array([1.0]))[0])
    ideal = LinearEnergyModel().profile(UAV_)
    assert leg_seconds(ideal, 50.0, 10.0) == 5.0  # the idealised model has no corners


def test_a_profiles_table_survives_other_missions_profiles():
    # a replan must not rebuild its UAVs' table (0.15 s) because other missions' speeds evicted it
    model = FlightEnergyModel()
    mine = model.profile(UAV_)
    table = _table(mine)
    for k in range(40):  # more than the 32 the cache held before
        _table(model.profile(UAV_.model_copy(update={"speed_mps": 1.0 + k / 100})))
    assert TABLE_CACHE >= 1000 and _table(mine) is table
    # altitude and the vertical phases do not enter a horizontal leg's time: one table for both
    assert _table(model.profile(UAV_.model_copy(update={"altitude_m": 3.0 + UAV_.altitude_m}))) is table
    assert not table[1].flags.writeable


def test_a_mission_about_to_fly_builds_its_tables_before_its_first_replan():
    # the service plans in a worker process and replans in its own: warm() builds the tables there up front
    model = FlightEnergyModel()
    fresh = model.profile(UAV_.model_copy(update={"speed_mps": 7.77}))
    ideal = LinearEnergyModel().profile(UAV_)
    misses = _table_of.cache_info().misses
    warm([fresh, ideal, fresh])
    assert _table_of.cache_info().misses == misses + 1  # one build for the flight profile, none for the ideal one
    hits = _table_of.cache_info().hits
    leg_seconds(fresh, 80.0, 60.0)
    assert _table_of.cache_info().hits == hits + 1


def _city(n_uav, n_task):
    raw, fleet, tasks = city_scene(n_uav, n_task, 0)
    s = Settings()
    outcome, violations = plan_tasks(name="t", fleet=fleet, tasks=tasks, grids=build_grids(raw, s), settings=s)
    assert violations == []
    return outcome, fleet


def test_time_matrix_adds_take_off_out_of_starts_and_landing_into_homes():
    outcome, fleet = _city(2, 6)
    feas = outcome.feasibility
    uav = fleet.uavs[0]
    keys = [("start", uav.id), ("task", feas.plannable[0]), ("task", feas.plannable[1]), ("home", uav.id)]
    dist = feas.distance_matrix(keys)
    bare = time_matrix(feas, uav, keys, dist, overheads=False)
    full = time_matrix(feas, uav, keys, dist)
    p = FlightEnergyModel().profile(uav)
    assert math.isclose(full[0, 1] - bare[0, 1], flight.takeoff_time(p))
    assert math.isclose(full[1, 3] - bare[1, 3], flight.landing_time(p))
    assert math.isclose(full[1, 2], bare[1, 2])


def test_planned_route_times_agree_with_the_flown_ones_among_buildings():
    outcome, fleet = _city(4, 40)
    feas, plan = outcome.feasibility, outcome.plan
    model = feas.problem.energy_model
    planned = rest_to_rest = flown = 0.0
    for route in plan.routes:
        if not route.tasks:
            continue
        uav = fleet.get(route.uav)
        keys = [("start", uav.id), *(("task", t) for t in route.tasks), ("home", uav.id)]
        dist = feas.distance_matrix(keys)
        k = np.arange(len(keys) - 1)
        service = sum(feas.problem.task(t).service_time_s for t in route.tasks)
        planned += float(time_matrix(feas, uav, keys, dist)[k, k + 1].sum()) + service
        overhead = flight.takeoff_time(model.profile(uav)) + flight.landing_time(model.profile(uav))
        rest_to_rest += float(np.sum(model.travel_time(uav, dist[k, k + 1]))) + service + overhead
        flown += route.duration_s
    assert abs(planned / flown - 1) < 0.1, (planned, flown)
    assert rest_to_rest < 0.9 * flown  # the old metric: no corner slowed it


def test_idle_uavs_take_work_only_where_the_flown_makespan_falls():
    outcome, fleet = _city(4, 40)
    feas = outcome.feasibility
    routes = {r.uav: list(r.tasks) for r in outcome.plan.routes}
    ids = [u.id for u in fleet.uavs]
    merged = {ids[0]: routes[ids[0]] + routes[ids[1]], ids[1]: [], ids[2]: routes[ids[2]], ids[3]: routes[ids[3]]}

    def flown_makespan(state):
        return max(r.start_s + r.duration_s for r in expand_routes(feas, state))

    moved, moves = use_idle_uavs(feas, merged, mode="makespan", weight_makespan=20.0, weight_route=1.0,
                                 max_route_duration_s=3600.0)
    assert moves >= 1 and moved[ids[1]]
    assert flown_makespan(moved) < flown_makespan(merged) - 10.0


def test_after_the_idle_uavs_relocations_shorten_the_route_but_not_the_flown_makespan(monkeypatch):
    from app.planner import rebalance
    from app.planner.validator import validate_plan

    outcome, fleet = _city(4, 40)
    feas = outcome.feasibility
    routes = {r.uav: list(r.tasks) for r in outcome.plan.routes}
    ids = [u.id for u in fleet.uavs]
    merged = {ids[0]: routes[ids[0]] + routes[ids[1]], ids[1]: [], ids[2]: routes[ids[2]], ids[3]: routes[ids[3]]}
    kwargs = dict(mode="makespan", weight_makespan=20.0, weight_route=1.0, max_route_duration_s=3600.0)

    def flown(state):
        expanded = expand_routes(feas, state)
        return max(r.start_s + r.duration_s for r in expanded), sum(r.distance_m for r in expanded), expanded

    def planned_m(state):
        total = 0.0
        for u, order in state.items():
            if order:
                keys = [("start", u), *(("task", t) for t in order), ("home", u)]
                d = feas.distance_matrix(keys)
                total += float(sum(d[k, k + 1] for k in range(len(keys) - 1)))
        return total

    shortened, _ = use_idle_uavs(feas, merged, **kwargs)
    with monkeypatch.context() as m:
        m.setattr(rebalance, "shorten_routes", lambda ctx, r, vehicles, fly: r)
        idle_only, _ = use_idle_uavs(feas, merged, **kwargs)
    assert sorted(t for r in shortened.values() for t in r) == sorted(t for r in merged.values() for t in r)
    assert planned_m(shortened) < planned_m(idle_only) - 1.0
    span_short, _, expanded = flown(shortened)
    assert span_short <= flown(idle_only)[0] + 1e-6
    assert sum(1 for r in shortened.values() if r) == sum(1 for r in idle_only.values() if r)
    # the independent validator passes the shortened plan (energy with reserve, capabilities, home)
    from app.domain.plan import Plan

    plan = Plan(routes=expanded, deferred=[], makespan_s=span_short, objective=0.0, objective_terms={},
                timings={}, warnings=[], solver_status="test")
    problem = feas.problem
    assert validate_plan(plan, fleet=fleet, tasks=problem.tasks, fine=problem.fine, raw=problem.raw,
                         max_route_duration_s=3600.0, energy_model=problem.energy_model) == []
