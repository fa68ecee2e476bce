"""Execution, events and report over HTTP: the lifecycle, idempotent events, 409s and 4xx that change nothing."""

from __future__ import annotations

import asyncio

import pytest

pytestmark = pytest.mark.anyio


async def wait_status(api, mission_id: str, *statuses: str, timeout_s: float = 30.0) -> dict:
    for _ in range(int(timeout_s / 0.05)):
        mission = (await api.get(f"/missions/{mission_id}")).json()
        if mission["status"] in statuses:
            return mission
        await asyncio.sleep(0.05)
    raise AssertionError(f"mission stayed {mission['status']}")


async def test_execute_event_report(api, planned):
    mid = planned["id"]
    assert (await api.post(f"/missions/{mid}/events", json={"type": "uav_failure", "uav": "Cam_1"})).status_code == 409
    response = await api.post(f"/missions/{mid}/execution", json={"backend": "emulator", "speedup": 20})
    assert response.status_code == 202 and response.json()["status"] == "executing"
    again = await api.post(f"/missions/{mid}/execution", json={"backend": "emulator", "speedup": 20})
    assert again.status_code == 409 and "executing" in again.json()["detail"]

    bad = [({"type": "uav_failure", "uav": "Ghost"}, 404), ({"type": "teleport", "uav": "Cam_1"}, 422),
           ({"type": "battery_update", "uav": "Cam_1", "battery": 3}, 422), ({"type": "task_cancel", "task": "x"}, 404)]
    for event, status in bad:
        response = await api.post(f"/missions/{mid}/events", json=event)
        assert response.status_code == status, (event, response.text)
    assert (await api.get(f"/missions/{mid}/events")).json() == []

    event = {"type": "uav_failure", "uav": "Cam_1", "client_id": "op-1"}
    first = await api.post(f"/missions/{mid}/events", json=event)
    assert first.status_code == 200, first.text
    outcome = first.json()["outcome"]
    assert outcome["installed"] is True and "Cam_1" not in outcome["routes"]
    repeat = (await api.post(f"/missions/{mid}/events", json=event)).json()
    assert repeat["duplicate"] is True and repeat["seq"] == first.json()["seq"]
    battery = {"type": "battery_update", "uav": "Cam_2", "battery": 0.8, "client_id": "op-2"}
    racing = await asyncio.gather(*(api.post(f"/missions/{mid}/events", json=battery) for _ in range(3)))
    assert sorted(r.json()["duplicate"] for r in racing) == [False, True, True]  # at most once, even racing
    assert len((await api.get(f"/missions/{mid}/events")).json()) == 2

    live = (await api.get(f"/missions/{mid}/report")).json()
    assert live["status"] == "executing" and live["final"] is False

    done = await wait_status(api, mid, "completed")
    report = (await api.get(f"/missions/{mid}/report")).json()
    assert report["final"] is True and report["runtime_events"] == 2
    assert report["tasks_completed"] == report["tasks_total"] == 2
    assert report["operational_uavs_home"] == report["operational_uavs"] == 1
    assert done["execution"]["live"]["state"]["status"]
    assert (await api.post(f"/missions/{mid}/execution", json={})).status_code == 409
    assert (await api.post(f"/missions/{mid}/abort", json={})).status_code == 409


async def test_abort_while_flying(api, planned):
    mid = planned["id"]
    assert (await api.post(f"/missions/{mid}/execution", json={"speedup": 1})).status_code == 202
    response = await api.post(f"/missions/{mid}/abort", json={})
    assert response.status_code == 200 and response.json()["status"] == "aborted"
    await asyncio.sleep(0.3)
    assert (await api.get(f"/missions/{mid}")).json()["status"] == "aborted"


async def test_report_before_execution_and_bad_execution_body(api, planned):
    mid = planned["id"]
    assert (await api.get(f"/missions/{mid}/report")).status_code == 404
    for body in ({"backend": "px4"}, {"speedup": -1}, {"speedup": "fast"}, {"clock": "gps"}):
        response = await api.post(f"/missions/{mid}/execution", json=body)
        assert response.status_code == 422, body
    # MAVSDK without a way to reach the vehicles (no vehicles in the request or the settings): an actionable 422
    mavsdk = await api.post(f"/missions/{mid}/execution", json={"backend": "mavsdk"})
    assert mavsdk.status_code == 422 and "no MAVSDK connection" in str(mavsdk.json()["detail"])
    mavsdk = await api.post(f"/missions/{mid}/execution", json={"backend": "mavsdk", "speedup": 0})
    assert mavsdk.status_code == 422
    # the vehicles' clock is the MAVSDK backend's: the emulator keeps its own mission time
    emulated = await api.post(f"/missions/{mid}/execution", json={"backend": "emulator", "clock": "vehicles"})
    assert emulated.status_code == 422 and "clock" in str(emulated.json()["detail"])
    assert (await api.get(f"/missions/{mid}")).json()["status"] == "planned"


async def test_many_missions_at_once(api):
    """Property: concurrent POSTs all plan (off the event loop) and several missions fly side by side."""
    from tests.routers.conftest import yard_body

    responses = await asyncio.gather(*(api.post("/missions", json=yard_body(name=f"m{i}")) for i in range(4)))
    assert [r.status_code for r in responses] == [201] * 4
    ids = [r.json()["id"] for r in responses]
    health = asyncio.create_task(api.get("/healthz"))  # the loop stays responsive while they fly
    started = await asyncio.gather(*(api.post(f"/missions/{i}/execution", json={"speedup": 0}) for i in ids[:3]))
    assert [r.status_code for r in started] == [202] * 3 and (await health).status_code == 200
    for mission_id in ids[:3]:
        assert (await wait_status(api, mission_id, "completed"))["status"] == "completed"
    assert (await api.get(f"/missions/{ids[3]}")).json()["status"] == "planned"
