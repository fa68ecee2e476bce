"""Exports over HTTP: QGroundControl plans per UAV and GeoJSON of the whole plan."""

from __future__ import annotations

import pytest

from tests.routers.conftest import yard_body

pytestmark = pytest.mark.anyio


async def test_qgc_plan_per_uav(api, planned):
    route = planned["plan"]["routes"][0]
    response = await api.get(f"/missions/{planned['id']}/export/qgc/{route['uav']}")
    assert response.status_code == 200 and ".plan" in response.headers["content-disposition"]
    plan = response.json()
    assert plan["fileType"] == "Plan" and plan["mission"]["version"] == 2
    items = plan["mission"]["items"]
    assert items[0]["command"] == 22 and items[-1]["command"] == 21  # take off ... land at home
    assert items[1]["command"] == 178 and items[1]["params"][1] > 0  # the planned speed reaches the vehicle
    assert [i["command"] for i in items].count(16) == len(route["waypoints"])
    assert plan["mission"]["firmwareType"] == 12
    home = plan["mission"]["plannedHomePosition"]
    assert home[0] < 47.3977 and home[1] > 8.5456  # the start is south-east of the image origin
    holds = [item["params"][0] for item in items if item["command"] == 16 and item["params"][0] > 0]
    assert len(holds) == len(route["tasks"])  # each task waypoint holds for its service time


async def test_qgc_plan_in_the_ardupilot_flavour(api, planned):
    route = next(r for r in planned["plan"]["routes"] if r["tasks"])
    response = await api.get(f"/missions/{planned['id']}/export/qgc/{route['uav']}", params={"firmware": "ardupilot"})
    assert response.status_code == 200 and response.json()["mission"]["firmwareType"] == 3
    bad = await api.get(f"/missions/{planned['id']}/export/qgc/{route['uav']}", params={"firmware": "inav"})
    assert bad.status_code == 422


async def test_geojson_has_routes_targets_deferred_and_no_fly(api):
    body = yard_body()
    body["semantic_map"]["objects"].append({"id": "fire_1", "label": "fire", "bbox": [200, 100, 220, 120]})
    body["tasks"].append({"id": "spray", "kind": "inspect", "object_ids": ["building_1"],
                          "capabilities": ["sprayer"], "required": False})  # nobody can: deferred
    response = await api.post("/missions", json=body)
    assert response.status_code == 201, response.text
    mission = response.json()
    assert mission["plan"]["deferred"][0]["reason"] == "no_capable_uav"
    response = await api.get(f"/missions/{mission['id']}/export/geojson")
    assert response.status_code == 200 and response.headers["content-type"].startswith("application/geo+json")
    features = response.json()["features"]
    kinds = {f["properties"]["kind"] for f in features}
    assert {"route", "target", "deferred", "no_fly"} <= kinds
    for feature in features:
        coords = feature["geometry"]["coordinates"]
        first = coords[0] if feature["geometry"]["type"] == "LineString" else (
            coords[0][0] if feature["geometry"]["type"] == "Polygon" else coords)
        assert 8.5 < first[0] < 8.6 and 47.3 < first[1] < 47.4  # [lon, lat]


async def test_export_errors(api, planned):
    assert (await api.get(f"/missions/{planned['id']}/export/qgc/Ghost")).status_code == 404
    plain = (await api.post("/missions", json=yard_body(georef=None))).json()
    response = await api.get(f"/missions/{plain['id']}/export/geojson")
    assert response.status_code == 422 and "georef" in response.json()["detail"]
