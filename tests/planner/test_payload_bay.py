"""The payload bay (app/domain/load.py): the planner never loads a UAV beyond it, the independent validator rejects
a plan that does, and a delivery of several things is planned as that many units (issue 12, session 9)."""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from app.domain.fleet import UAV, Fleet
from app.domain.load import BayProfile, bay, over_capacity, unit_load
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.plan import DeferReason, Plan, Route
from app.domain.semantic import SemanticMap
from app.domain.tasks import TaskKind
from app.mission.grounding import delivery_lines, ground_mission
from app.planner.planner import fit_payload_bays
from app.planner.problem import PlanningProblem
from app.planner.validator import validate_plan
from app.services.pipeline import plan_semantic, plan_tasks
from tests.factories import MPP, SHAPE, box, open_grids, point_task, settings


def carrier(payload_kg: float = 0.0, uid: str = "C", x: float = 2.0) -> UAV:
    return UAV(id=uid, capabilities=["payload"], position=(x, 2.0), speed_mps=4.0, energy_per_m=0.002,
               payload_kg=payload_kg)


def pair(k: int, weight: float = 0.0, src=(10.0, 10.0), dst=(30.0, 30.0)):
    pick = point_task(f"p{k}", *src, kind="pickup", capabilities=["payload"], payload_kg=weight)
    drop = point_task(f"d{k}", *dst, kind="deliver", capabilities=["payload"], payload_kg=weight, pair=f"p{k}")
    return [pick, drop]


def test_a_unit_of_unknown_weight_fills_the_bay():
    uav = carrier(2.0)
    (pick, _drop) = pair(0)
    assert unit_load(uav, pick) == bay(uav) == 2000
    (light, _) = pair(1, weight=0.5)
    assert unit_load(uav, light) == 500
    assert unit_load(carrier(0.0), light) == bay(carrier(0.0)) == 1  # a UAV stating no capacity: one a trip
    assert unit_load(uav, point_task("look", 5, 5)) == 0


def test_the_route_load_counts_home_loads_and_pairs():
    uav = carrier(2.0)
    tasks = {t.id: t for t in [*pair(0, 1.0), *pair(1, 1.0), *pair(2, 1.0)]}
    partner = {f"p{k}": f"d{k}" for k in range(3)} | {f"d{k}": f"p{k}" for k in range(3)}
    order = lambda ids: [tasks[i] for i in ids]
    assert over_capacity(uav, order(["p0", "p1", "d0", "d1"]), partner) is None  # 2 kg in a 2 kg bay
    assert over_capacity(uav, order(["p0", "p1", "p2", "d0"]), partner) == 2  # the third kilogram
    # deliveries whose pickups this route does not fly are on board from take-off
    assert over_capacity(uav, order(["d0", "d1", "d2"]), {}) == -1


def test_the_validator_rejects_an_overfull_bay():
    """Two units of unknown weight on board at once: a payload_bay violation; one after the other: valid."""
    s = settings()
    fleet = Fleet(uavs=[carrier(2.0)])
    tasks = [*pair(0), *pair(1)]
    outcome, violations = plan_tasks(name="bay", fleet=fleet, tasks=tasks, grids=open_grids(s=s), settings=s)
    assert violations == []
    (route,) = outcome.plan.routes
    for k in range(0, 4, 2):  # the planner flies each pickup straight to its delivery
        assert outcome.plan.routes[0].tasks[k].startswith("p") and route.tasks[k + 1] == "d" + route.tasks[k][1:]
    bad = route.model_copy(update={"tasks": ["p0", "p1", "d0", "d1"]})
    found = _bay_violations(bad, fleet, tasks, s)
    assert found and all(v.uav == "C" for v in found)


def _bay_violations(route: Route, fleet, tasks, s):
    grids = open_grids(s=s)
    return [v for v in validate_plan(Plan(routes=[route]), fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw)
            if v.kind == "payload_bay"]


def test_the_validator_rejects_two_home_loads_of_unknown_weight():
    s = settings()
    fleet = Fleet(uavs=[carrier(2.0)])
    drops = [point_task(f"d{k}", 20 + k, 20, kind="deliver", capabilities=["payload"]) for k in range(2)]
    outcome, violations = plan_tasks(name="home", fleet=fleet, tasks=drops, grids=open_grids(s=s), settings=s)
    assert violations == []
    assert len(outcome.plan.assignment()) == 1  # one a route: nothing reloads it at home mid-mission
    assert [d.reason for d in outcome.plan.deferred] == [DeferReason.payload_capacity]
    route = outcome.plan.routes[0]
    both = route.model_copy(update={"tasks": ["d0", "d1"]})
    assert _bay_violations(both, fleet, drops, s)


def test_known_weights_share_a_trip():
    """Half-kilogram units in a 2 kg bay: the planner may carry several at once and stays valid."""
    s = settings()
    fleet = Fleet(uavs=[carrier(2.0)])
    tasks = [t for k in range(4) for t in pair(k, 0.5)]
    outcome, violations = plan_tasks(name="light", fleet=fleet, tasks=tasks, grids=open_grids(s=s), settings=s)
    assert violations == [] and not outcome.plan.deferred


def test_fit_payload_bays_removes_an_overload_with_its_pair():
    s = settings()
    grids = open_grids(s=s)
    fleet = Fleet(uavs=[carrier(2.0)])
    tasks = [*pair(0), *pair(1), point_task("d9", 5, 30, kind="deliver", capabilities=["payload"])]
    problem = PlanningProblem(fleet=fleet, tasks=tasks, grid=grids.planning, fine=grids.fine, raw=grids.raw)
    routes = {"C": ["p0", "p1", "d9", "d0", "d1"]}  # d9 is on board from take-off: no room for either pair
    removed = fit_payload_bays(problem, routes)
    assert routes["C"] == ["d9"] and set(removed) == {"p0", "d0", "p1", "d1"}


def sandbag_scene(n_uav: int, payload_kg: float):
    semantic = SemanticMap(image_size=(SHAPE[1], SHAPE[0]), meters_per_pixel=MPP,
                           objects=[box("levee_1", "levee", 40, 20, 44, 24)])
    fleet = Fleet(reserve=0.2, uavs=[carrier(payload_kg, f"U{k}", 2.0 + 2 * k) for k in range(n_uav)])
    return semantic, fleet


def test_five_sandbags_are_planned_as_five():
    semantic, fleet = sandbag_scene(2, 2.0)
    spec = MissionSpec(tasks=[TaskSpec(id="sandbags", kind="deliver", target_class="levee", item="five sandbags",
                                       item_count=5)])
    mission = plan_semantic(name="levee", semantic_map=semantic, spec=spec, fleet=fleet, shape=SHAPE,
                            meters_per_pixel=MPP, settings=settings())
    assert mission.violations == []
    planned = [t for t in mission.plan.assignment() if t.startswith("sandbags.")]
    assert len(planned) == 5
    (line,) = mission.deliveries
    assert line["line"] == "sandbags: 5 of 5 sandbags to levee" and mission.to_json()["grounding"]["deliveries"]


@hsettings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(count=st.integers(1, 40), n_uav=st.integers(1, 3), bay_kg=st.sampled_from([0.0, 1.0, 2.0, 5.0]),
       unit_kg=st.sampled_from([0.0, 0.4, 1.0, 2.0]), battery=st.floats(0.4, 1.0), sources=st.integers(0, 3))
def test_every_plan_of_a_delivery_of_several_things_passes_the_validator(count, n_uav, bay_kg, unit_kg, battery,
                                                                         sources):
    """Random counts and fleets: every plan validates, every unit expanded is planned or deferred with a reason,
    and the delivery line counts what the routes carry."""
    semantic, fleet = sandbag_scene(n_uav, bay_kg)
    fleet = fleet.model_copy(update={"uavs": [u.model_copy(update={"battery": battery}) for u in fleet.uavs]})
    bags = [box(f"bag_{k}", "sandbag", 10 + 8 * k, 30, 11 + 8 * k, 31) for k in range(sources)]
    semantic = semantic.model_copy(update={"objects": [*semantic.objects, *bags]})
    spec = MissionSpec(tasks=[TaskSpec(id="bags", kind="deliver", target_class="levee", item="sandbags",
                                       item_count=count, payload_kg=unit_kg)])
    s = settings(solver_time_limit_s=0.5)
    grounded = ground_mission(spec, semantic, fleet=fleet, shape=SHAPE, meters_per_pixel=MPP,
                              max_leaves=s.max_leaf_tasks)
    outcome, violations = plan_tasks(name="prop", fleet=fleet, tasks=grounded.tasks, grids=_GRIDS, settings=s)
    assert violations == []
    planned = outcome.plan.assignment()
    deferred = {d.task for d in outcome.plan.deferred}
    assert all((t.id in planned) != (t.id in deferred) for t in grounded.tasks)
    for t in grounded.tasks:  # a unit is flown whole: both halves of each pair, on one UAV
        if t.kind == TaskKind.deliver and t.pair:
            assert (t.id in planned) == (t.pair in planned)
    if grounded.deliveries:
        (line,) = delivery_lines(grounded.deliveries, outcome.plan)
        assert line["planned"] == sum(1 for t in grounded.deliveries[0].leaves if t in planned) <= count
        assert line["expanded"] <= count


_GRIDS = open_grids(width_m=60.0, height_m=40.0, s=settings())


@hsettings(max_examples=200, deadline=None)
@given(weights=st.lists(st.sampled_from([0.0, 0.5, 1.0, 1.5]), min_size=1, max_size=6),
       home=st.lists(st.sampled_from([0.0, 0.5, 1.0]), max_size=3), bay_kg=st.sampled_from([0.0, 1.0, 2.0, 3.0]),
       seed=st.integers(0, 10**6), new_weight=st.sampled_from([0.0, 0.5, 1.0]), lone=st.booleans())
def test_the_bay_profile_agrees_with_flying_the_route(weights, home, bay_kg, seed, new_weight, lone):
    """Where a block fits (BayProfile, O(1) a position) is where the route with it inserted never overfills."""
    rng = random.Random(seed)
    uav = carrier(bay_kg)
    tasks = [t for k, w in enumerate(weights) for t in pair(k, w)]
    tasks += [point_task(f"h{k}", 5, 5, kind="deliver", payload_kg=w) for k, w in enumerate(home)]
    partner = {f"p{k}": f"d{k}" for k in range(len(weights))} | {f"d{k}": f"p{k}" for k in range(len(weights))}
    order = [f"h{k}" for k in range(len(home))]
    for k in range(len(weights)):  # each pair's halves in order, anywhere
        i = rng.randint(0, len(order))
        order.insert(i, f"p{k}")
        order.insert(rng.randint(i + 1, len(order)), f"d{k}")
    by_id = {t.id: t for t in tasks}
    new = pair(99, new_weight)
    if lone:
        block = [new[1].model_copy(update={"pair": None})]
        block_partner = partner
    else:
        block = new
        block_partner = partner | {"p99": "d99", "d99": "p99"}
    route = [by_id[t] for t in order]
    profile = BayProfile(uav, route, block_partner)
    for k in range(len(order) + 1):
        flown = over_capacity(uav, route[:k] + block + route[k:], block_partner) is None
        assert profile.fits(block, k, block_partner) == flown, (order, k)


def test_a_unit_dropped_in_silence_is_a_violation():
    """The validator (as plan_and_validate runs it) rejects a plan that neither flies nor defers a unit."""
    s = settings()
    fleet = Fleet(uavs=[carrier(2.0)])
    tasks = [*pair(0), *pair(1)]
    outcome, violations = plan_tasks(name="all", fleet=fleet, tasks=tasks, grids=open_grids(s=s), settings=s)
    assert violations == []
    (route,) = outcome.plan.routes
    grids = open_grids(s=s)
    short = outcome.plan.model_copy(update={"routes": [route.model_copy(update={"tasks": route.tasks[:2]})]})
    found = validate_plan(short, fleet=fleet, tasks=tasks, fine=grids.fine, raw=grids.raw, accounted=True)
    assert sorted(v.task for v in found if v.kind == "unaccounted") == sorted(route.tasks[2:])
