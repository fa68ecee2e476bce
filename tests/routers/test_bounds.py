"""Bounds on the work one request may cause (issue 16): every oversized input is a 4xx within 1 s naming
its setting, planning has a deadline and a bounded queue (429 + Retry-After), execution starts and
overlay renders do not wait for planning slots, and upstream errors are answered generically."""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
import threading
import time

import cv2
import numpy as np
import pytest

from app.errors import GroundingError
from tests.routers.conftest import service_settings, start, yard_body

pytestmark = pytest.mark.anyio


def person(i: int) -> dict:
    x, y = 5 + (i * 7) % 280, 5 + (i * 3) % 180
    return {"id": f"person_{i}", "label": "person", "bbox": [x, y, x + 2, y + 2]}


def bomb_jpeg(width: int = 9000, height: int = 9000) -> bytes:
    """A few hundred bytes of JPEG whose frame header declares width x height."""
    data = bytearray(cv2.imencode(".jpg", np.zeros((16, 16, 3), np.uint8))[1].tobytes())
    sof = data.find(b"\xff\xc0")
    data[sof + 5:sof + 9] = height.to_bytes(2, "big") + width.to_bytes(2, "big")
    return bytes(data)


def bomb_png(width: int = 30000, height: int = 30000) -> bytes:
    data = bytearray(cv2.imencode(".png", np.zeros((16, 16, 3), np.uint8))[1].tobytes())
    data[16:24] = width.to_bytes(4, "big") + height.to_bytes(4, "big")
    return bytes(data)


def many_uavs(n: int) -> dict:
    return {"uavs": [{"id": f"U{i}", "capabilities": ["camera"], "position": [2.0, 38.0]} for i in range(n)]}


LONG = "Photograph every person and return home. " * 500  # ~21,000 characters
JSON_CASES = {
    "fleet of 200 UAVs": ({"fleet": many_uavs(200)}, "AGENTICSWARM_MAX_FLEET_UAVS"),
    "3,000 map objects": ({"semantic_map": {"image_size": [300, 200], "objects": [person(i) for i in range(3000)]}},
                          "AGENTICSWARM_MAX_MAP_OBJECTS"),
    "polygon of 5,000 vertices": ({"semantic_map": {"image_size": [300, 200], "objects": [
        {"id": "b", "label": "building", "bbox": [0, 0, 10, 10], "polygon": [[i % 10, i % 7] for i in range(5000)]}]}},
        "AGENTICSWARM_MAX_POLYGON_POINTS"),
    "21 KB instruction": ({"tasks": None, "instruction": LONG}, "AGENTICSWARM_MAX_INSTRUCTION_CHARS"),
    "400 structured tasks": ({"tasks": [{"id": f"t{i}", "kind": "photograph", "object_ids": ["person_1"]}
                                        for i in range(400)]}, "AGENTICSWARM_MAX_LEAF_TASKS"),
    "instruction expanding to 400 leaf tasks": (
        {"tasks": None, "instruction": "Photograph every person with camera drones.",
         "semantic_map": {"image_size": [300, 200], "objects": [person(i) for i in range(400)]}},
        "AGENTICSWARM_MAX_LEAF_TASKS"),
    "image_size 20000x20000": ({"semantic_map": None, "image_size": [20000, 20000], "tasks": None,
                                "instruction": "Photograph every person."}, "AGENTICSWARM_MAX_IMAGE_PIXELS"),
    "image_size negative": ({"image_size": [-5, 10]}, "image_size"),
    "image_size zero": ({"image_size": [0, 0]}, "image_size"),
    "semantic_map.image_size 20000x20000": ({"semantic_map": {"image_size": [20000, 20000], "objects": []}},
                                            "AGENTICSWARM_MAX_IMAGE_PIXELS"),
    "mask_rle of 20000x20000": ({"semantic_map": {"image_size": [300, 200], "objects": [
        {"id": "b", "label": "building", "bbox": [0, 0, 10, 10], "mask_rle": {"size": [20000, 20000],
                                                                             "counts": [0, 10]}}]}},
        "AGENTICSWARM_MAX_IMAGE_PIXELS"),
    "JPEG declaring 9000x9000 (base64)": ({"image_base64": base64.b64encode(bomb_jpeg()).decode()},
                                          "AGENTICSWARM_MAX_IMAGE_PIXELS"),
    "PNG declaring 30000x30000 (base64)": ({"image_base64": base64.b64encode(bomb_png()).decode()},
                                           "AGENTICSWARM_MAX_IMAGE_PIXELS"),
}


@pytest.mark.parametrize("case", sorted(JSON_CASES))
async def test_each_bound_is_a_4xx_within_a_second(api, case):
    """Refused before any heavy work: under a second of this process's CPU (CPU, not wall time, so that a loaded
    machine does not fail it; a decoded bomb or a planned oversized mission costs far more)."""
    change, needle = JSON_CASES[case]
    started = time.process_time()
    response = await api.post("/missions", json=yard_body(**change))
    elapsed = time.process_time() - started
    assert 400 <= response.status_code < 500 and needle in response.text, (case, response.text[:300])
    assert elapsed < 1.0, (case, elapsed)
    assert (await api.get("/missions")).json() == []


@pytest.mark.parametrize("part", ["instruction", "jpeg", "png"])
async def test_multipart_inputs_have_the_same_bounds(api, part):
    body = yard_body()
    scene = {k: body[k] for k in ("name", "meters_per_pixel", "semantic_map", "georef")}
    data = {"fleet": json.dumps(body["fleet"]), "scene": json.dumps(scene),
            "instruction": LONG if part == "instruction" else "Photograph every person."}
    files = {"image": ("x.jpg", bomb_jpeg(), "image/jpeg") if part == "jpeg" else ("x.png", bomb_png(), "image/png")}
    started = time.process_time()  # CPU, as above
    response = await api.post("/missions", data=data, files=files)
    assert response.status_code == 422 and time.process_time() - started < 1.0, response.text
    setting = "INSTRUCTION_CHARS" if part == "instruction" else "IMAGE_PIXELS"
    assert setting in response.json()["detail"]


async def test_event_instructions_are_bounded(tmp_path):
    _app, lifespan, client = await start(service_settings(tmp_path / "data", max_instruction_chars=100))
    try:
        mid = (await client.post("/missions", json=yard_body())).json()["id"]
        assert (await client.post(f"/missions/{mid}/execution", json={"speedup": 1})).status_code == 202
        event = {"type": "task_insert", "instruction": "Photograph every person. " * 10}
        response = await client.post(f"/missions/{mid}/events", json=event)
        assert response.status_code == 422 and "MAX_INSTRUCTION_CHARS" in response.text
        assert (await client.post(f"/missions/{mid}/abort", json={})).status_code == 200
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


class SlowInterpreter:
    """Wraps the real interpreter; each call sleeps first (a slow language model)."""

    def __init__(self, inner, seconds: float) -> None:
        self.inner, self.seconds, self.calls = inner, seconds, 0
        self.finished = threading.Event()

    def interpret(self, instruction, **kwargs):
        self.calls += 1
        time.sleep(self.seconds)
        self.finished.set()
        return self.inner.interpret(instruction, **kwargs)


def by_instruction(**changes) -> dict:
    return yard_body(tasks=None, instruction="Photograph every person with camera drones.", **changes)


async def test_planning_deadline_answers_503_and_stops_the_work(tmp_path):
    app, lifespan, client = await start(service_settings(tmp_path / "data", planning_deadline_s=0.3))
    service = app.state.missions
    slow = service.backends.interpreter = SlowInterpreter(service.backends.interpreter, 2.0)
    try:
        response = await client.post("/missions", json=by_instruction())
        # answered at the deadline, before the slow interpreter returned (not a wall-time bound: load-proof)
        assert response.status_code == 503 and not slow.finished.is_set(), response.text
        assert "deadline" in response.json()["detail"] and response.headers["retry-after"]
        await asyncio.to_thread(slow.finished.wait, 5)
        for _ in range(100):  # the worker stopped at its next check: the slot is free, nothing was stored
            if service.planning.in_flight == 0:
                break
            await asyncio.sleep(0.02)
        assert service.planning.in_flight == 0 and (await client.get("/missions")).json() == []
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_a_full_planning_queue_is_429_and_execution_and_rendering_do_not_wait(tmp_path):
    app, lifespan, client = await start(service_settings(tmp_path / "data", max_concurrent_plans=1,
                                                         max_queued_plans=1))
    service = app.state.missions
    ready = (await client.post("/missions", json=yard_body())).json()["id"]
    service.backends.interpreter = SlowInterpreter(service.backends.interpreter, 3.0)
    try:
        slow = [asyncio.create_task(client.post("/missions", json=by_instruction())) for _ in range(2)]
        await asyncio.sleep(0.2)  # one planning, one queued
        refused = await client.post("/missions", json=by_instruction())
        assert refused.status_code == 429 and int(refused.headers["retry-after"]) >= 1, refused.text
        assert not any(task.done() for task in slow)  # refused at once, not after the queue drained
        overlay = await client.get(f"/missions/{ready}/overlay.png")
        flying = await client.post(f"/missions/{ready}/execution", json={"speedup": 0})
        assert overlay.status_code == 200 and flying.status_code == 202
        assert not any(task.done() for task in slow)  # neither waited for the planning slot
        assert [r.status_code for r in await asyncio.gather(*slow)] == [201, 201]
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_overlay_renders_off_the_event_loop(tmp_path, monkeypatch):
    from app.services import images

    real = images.overlay_png

    def slow_overlay(*args, **kwargs):
        time.sleep(0.8)
        return real(*args, **kwargs)

    monkeypatch.setattr(images, "overlay_png", slow_overlay)
    _app, lifespan, client = await start(service_settings(tmp_path / "data"))
    try:
        mid = (await client.post("/missions", json=yard_body())).json()["id"]
        render = asyncio.create_task(client.get(f"/missions/{mid}/overlay.png"))
        await asyncio.sleep(0.1)
        started = time.perf_counter()
        assert (await client.get("/healthz")).status_code == 200
        assert time.perf_counter() - started < 0.5  # the render takes 0.8 s: the loop did not wait for it
        assert (await render).status_code == 200
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


class FailingInterpreter:
    def interpret(self, instruction, **kwargs):
        raise GroundingError("the language model endpoint refused the request: HTTP 401: {'error': "
                             "'invalid key sk-live-SECRET for org acme-internal'}", where="interpreter")


async def test_upstream_errors_are_logged_and_answered_generically(tmp_path, caplog):
    app, lifespan, client = await start(service_settings(tmp_path / "data"))
    app.state.missions.backends.interpreter = FailingInterpreter()
    try:
        response = await client.post("/missions", json=by_instruction())
        assert response.status_code == 422 and "logged" in response.json()["detail"]
        assert "SECRET" not in response.text and "acme" not in response.text
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_a_client_that_hangs_up_stops_its_plan(tmp_path, monkeypatch):
    """The planning work of a request whose client disconnected stops at its next stage and frees its slot."""
    from app.services import mission_inputs

    planned = []
    monkeypatch.setattr(mission_inputs, "plan_semantic", lambda **kwargs: planned.append(kwargs))
    app, lifespan, client = await start(service_settings(tmp_path / "data"))
    service = app.state.missions
    slow = service.backends.interpreter = SlowInterpreter(service.backends.interpreter, 1.0)
    try:
        request = asyncio.create_task(client.post("/missions", json=by_instruction()))
        for _ in range(250):
            if service.planning.in_flight == 1:
                break
            await asyncio.sleep(0.02)
        assert service.planning.in_flight == 1 and not slow.finished.is_set()
        request.cancel()  # httpx over ASGI: the app now sees http.disconnect
        with contextlib.suppress(asyncio.CancelledError):
            await request
        await asyncio.to_thread(slow.finished.wait, 5)
        for _ in range(100):
            if service.planning.in_flight == 0:
                break
            await asyncio.sleep(0.02)
        assert service.planning.in_flight == 0 and (await client.get("/missions")).json() == []
        assert planned == []  # stopped after interpretation: paths and allocation were never computed
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)
