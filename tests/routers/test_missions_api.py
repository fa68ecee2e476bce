"""POST/GET /missions: the planned mission as DESIGN.md shows it, and bad input that changes nothing."""

from __future__ import annotations

import base64
import json

import cv2
import numpy as np
import pytest

from tests.routers.conftest import yard_body

pytestmark = pytest.mark.anyio


def png_bytes(width: int = 300, height: int = 200) -> bytes:
    image = np.full((height, width, 3), 120, np.uint8)
    return cv2.imencode(".png", image)[1].tobytes()


async def test_post_semantic_map_returns_the_planned_mission(api, planned):
    objects = planned["semantic_map"]["objects"]
    assert {"id", "label", "bbox", "score", "source"} <= set(objects[0])
    task = planned["tasks"][0]
    assert {"id", "parent", "kind", "target", "capabilities", "priority", "required", "after", "pair"} <= set(task)
    route = planned["plan"]["routes"][0]
    assert {"uav", "tasks", "schedule", "waypoints", "distance_m", "energy", "duration_s", "ends_at_home"} <= set(route)
    assert planned["status"] == "planned" and planned["graph"]["nodes"] and "total_s" in planned["timings"]
    assert sorted(t for r in planned["plan"]["routes"] for t in r["tasks"]) == sorted(t["id"] for t in planned["tasks"])

    listed = (await api.get("/missions")).json()
    assert [m["id"] for m in listed] == [planned["id"]]
    again = (await api.get(f"/missions/{planned['id']}")).json()
    assert again["plan"] == planned["plan"] and again["links"]["stream"].endswith("/stream")


async def test_instruction_text_is_interpreted(api):
    body = yard_body(tasks=None, instruction="Photograph every person with camera drones and return home.")
    response = await api.post("/missions", json=body)
    assert response.status_code == 201, response.text
    assert len(response.json()["tasks"]) == 2


async def test_multipart_with_image_and_scene(api):
    body = yard_body()
    scene = {k: body[k] for k in ("name", "meters_per_pixel", "semantic_map", "tasks", "georef")}
    response = await api.post("/missions", files={"image": ("yard.png", png_bytes(), "image/png"),
                                                  "scene": ("scene.json", json.dumps(scene), "application/json")},
                              data={"fleet": json.dumps(body["fleet"])})  # a JSON field as text or as a file part
    assert response.status_code == 201, response.text
    mission_id = response.json()["id"]
    overlay = await api.get(f"/missions/{mission_id}/overlay.png")
    occupancy = await api.get(f"/missions/{mission_id}/occupancy.png")
    for picture in (overlay, occupancy):
        assert picture.status_code == 200 and picture.content[:4] == b"\x89PNG"
    grid = cv2.imdecode(np.frombuffer(occupancy.content, np.uint8), cv2.IMREAD_UNCHANGED)
    assert set(np.unique(grid)) <= {0, 128, 255}


async def test_image_base64_json_body(api):
    response = await api.post("/missions", json=yard_body(image_base64=base64.b64encode(png_bytes()).decode()))
    assert response.status_code == 201, response.text


@pytest.mark.parametrize(
    ("change", "status", "needle"),
    [
        ({"fleet": {"uavs": [{"id": "A", "position": [1, 1], "battery": 1.7}]}}, 422, "fleet.uavs.0.battery"),
        ({"fleet": {"uavs": []}}, 422, "fleet.uavs"),
        ({"image_base64": base64.b64encode(b"GIF89a not a png").decode()}, 422, "not a PNG or JPEG"),
        ({"image_base64": "!!!"}, 422, "base64"),
        ({"tasks": None}, 422, "instruction"),
        ({"semantic_map": None}, 422, "image"),
        ({"meters_per_pixel": None, "semantic_map": {"image_size": [300, 200], "objects": []}}, 422,
         "meters_per_pixel"),
        ({"fleet": {"uavs": [{"id": "A", "position": [500, 1]}]}}, 422, "off the map"),
        ({"surprise": 1}, 422, "surprise"),
    ],
)
async def test_bad_input_is_a_4xx_naming_the_problem_and_stores_nothing(api, change, status, needle):
    """Property: every rejected request says what to fix and leaves the store as it was."""
    response = await api.post("/missions", json=yard_body(**change))
    assert response.status_code == status, response.text
    assert needle in response.text
    assert (await api.get("/missions")).json() == []


async def test_oversized_upload_is_413(api):
    big = b"\x89PNG\r\n\x1a\n" + b"\0" * 2_100_000
    response = await api.post("/missions", files={"image": ("big.png", big, "image/png")},
                              data={"fleet": json.dumps(yard_body()["fleet"])})
    assert response.status_code == 413 and "upload limit" in response.json()["detail"]
    assert (await api.get("/missions")).json() == []


async def test_corrupt_png_and_wrong_content_type(api):
    fleet = json.dumps(yard_body()["fleet"])
    response = await api.post("/missions", files={"image": ("x.png", png_bytes()[:60], "image/png")},
                              data={"fleet": fleet})
    assert response.status_code == 422 and "decoded" in response.json()["detail"]
    response = await api.post("/missions", content=b"hello", headers={"content-type": "text/plain"})
    assert response.status_code == 415 and "content type" in response.json()["detail"]  # issue 16: not 422
    response = await api.post("/missions", files={"image": ("x.png", png_bytes(), "image/png")},
                              data={"fleet": "{not json"})
    assert response.status_code == 422 and response.json()["where"] == "fleet"


async def test_unknown_ids_are_404(api):
    for path in ("/missions/nope", "/missions/nope/report", "/missions/nope/overlay.png",
                 "/missions/nope/occupancy.png", "/missions/nope/events"):
        response = await api.get(path)
        assert response.status_code == 404, path
        assert "GET /missions" in response.json()["detail"]


async def test_healthz_and_openapi(api):
    health = (await api.get("/healthz")).json()
    assert health["status"] == "ok" and health["store"] is True
    schema = (await api.get("/openapi.json")).json()
    create = schema["paths"]["/missions"]["post"]["requestBody"]["content"]
    assert {"application/json", "multipart/form-data"} <= set(create)
    assert create["application/json"]["examples"]
    assert "MissionCreate" in schema["components"]["schemas"]
    assert (await api.get("/docs")).status_code == 200


async def test_a_delivery_of_five_things_is_planned_as_five(api):
    """Issue 12: 'five sandbags' reach the building as five units (one a trip for a bay of unknown weight) and the
    response counts them; a count past what the fleet can carry is cut, and said."""
    fleet = {"reserve": 0.2, "uavs": [{"id": f"Lift_{k}", "capabilities": ["payload"], "position": [2.0 + 2 * k, 38.0],
                                       "battery": 1.0, "speed_mps": 4.0, "energy_per_m": 0.003, "payload_kg": 2.0}
                                      for k in range(2)]}
    body = yard_body(tasks=None, fleet=fleet, instruction="Deliver five sandbags to the building.")
    response = await api.post("/missions", json=body)
    assert response.status_code == 201, response.text
    planned = response.json()
    drops = [t["id"] for t in planned["tasks"] if t["kind"] == "deliver"]
    assert len(drops) == 5 and all(t in {x for r in planned["plan"]["routes"] for x in r["tasks"]} for t in drops)
    (line,) = planned["grounding"]["deliveries"]
    assert line["line"].endswith("5 of 5 sandbags to building") and line["planned"] == 5

    huge = await api.post("/missions", json=yard_body(tasks=None, fleet=fleet,
                                                      instruction="Deliver 9000 sandbags to the building."))
    assert huge.status_code == 201, huge.text
    (line,) = huge.json()["grounding"]["deliveries"]
    assert line["asked"] == 9000 and 0 < line["expanded"] < 9000 and "not expanded" in line["line"]
    assert any("of 9000 sandbags" in w for w in huge.json()["plan"]["warnings"])
