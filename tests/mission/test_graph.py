"""The mission graph G: node types, eligibility (eq. 10), association, precedence, pairs, reachability."""

from __future__ import annotations

import json

from app.domain.fleet import UAV, Fleet
from app.mission.graph import build_mission_graph
from app.mission.rules import RulesInterpreter
from tests.mission.test_grounding import ground, tiny_map

FLEET = Fleet(uavs=[
    UAV(id="Cam", position=(1.0, 1.0), capabilities=["camera"]),
    UAV(id="Water", position=(2.0, 1.0), capabilities=["camera", "water_tank"]),
    UAV(id="Dead", position=(3.0, 1.0), capabilities=["camera", "water_tank"], state="failed"),
])


def test_graph_of_a_coupled_mission():
    spec = RulesInterpreter().interpret("Collect water before suppressing the fires, then photograph the hall.")
    result = ground(spec)
    table = {("Water", t.id): None for t in result.tasks}
    table[("Water", "suppress_fire.fire_2")] = "unreachable"
    graph = build_mission_graph(result.tasks, FLEET, semantic_map=tiny_map(), feasibility=table)
    types = {n.type for n in graph.nodes}
    assert types == {"uav", "home", "task", "object"}
    assert graph.eligible_uavs("suppress_fire.fire_1") == ["Water"]  # the failed UAV is not eligible
    assert set(graph.eligible_uavs("photograph_hall.hall")) == {"Cam", "Water"}
    assert {(e.source, e.target) for e in graph.edges_of("pair")} == {
        ("task:collect_water.pond", "task:suppress_fire.fire_1"), ("task:collect_water.lake_2", "task:suppress_fire.fire_2")}
    assert ("task:suppress_fire.fire_1", "task:photograph_hall.hall") in {
        (e.source, e.target) for e in graph.edges_of("precedence")}
    reach = {e.target: e.attrs["reason"] for e in graph.edges_of("reachability")}
    assert reach["task:suppress_fire.fire_2"] == "unreachable" and reach["task:suppress_fire.fire_1"] is None
    assert {e.target for e in graph.edges_of("association")} >= {"object:fire_1", "object:pond", "object:hall"}
    json.dumps(graph.to_json())  # serialisable as is


def test_ineligible_edges_name_what_is_missing():
    result = ground(RulesInterpreter().interpret("Suppress the fires."))
    graph = build_mission_graph(result.tasks, FLEET, include_ineligible=True)
    cam = [e for e in graph.edges_of("capability") if e.source == "uav:Cam"]
    assert cam and all(e.attrs["missing"] == ["water_tank"] and not e.attrs["eligible"] for e in cam)
