"""After a restart every mission is still there; one that was flying is marked interrupted, never lost,
and an emulated one resumes from its last saved state (on request, or at start with resume_interrupted)."""

from __future__ import annotations

import asyncio

import pytest

from app.storage.repository import MissionStatus
from app.storage.sqlite import open_repository
from tests.routers.conftest import service_settings, start, yard_body
from tests.routers.test_execution import wait_status

pytestmark = pytest.mark.anyio


async def test_restart_keeps_missions_and_marks_flying_ones_interrupted(tmp_path):
    settings = service_settings(tmp_path / "data")
    _app, lifespan, client = await start(settings)
    kept = (await client.post("/missions", json=yard_body(name="kept"))).json()
    flying = (await client.post("/missions", json=yard_body(name="flying"))).json()
    assert (await client.post(f"/missions/{flying['id']}/execution", json={"speedup": 1})).status_code == 202
    await asyncio.sleep(1.3)  # at least one progress save
    await client.aclose()
    await lifespan.__aexit__(None, None, None)

    _app, lifespan, client = await start(settings)
    try:
        listed = {m["name"]: m for m in (await client.get("/missions")).json()}
        assert set(listed) == {"kept", "flying"}
        assert listed["kept"]["status"] == "planned"
        again = (await client.get(f"/missions/{flying['id']}")).json()
        assert again["status"] == "interrupted" and "kept" in again["status_detail"]
        assert again["plan"]["routes"] and again["execution"]["live"]["t"] > 0
        report = (await client.get(f"/missions/{flying['id']}/report")).json()
        assert report["status"] == "interrupted" and report["final"] is False
        assert (await client.post(f"/missions/{flying['id']}/execution", json={"backend": "mavsdk"})
                ).status_code == 409  # only emulated missions resume
        saved_t = again["execution"]["live"]["t"]
        resumed = await client.post(f"/missions/{flying['id']}/execution", json={"speedup": 0})
        assert resumed.status_code == 202, resumed.text
        done = await wait_status(client, flying["id"], "completed")
        assert done["execution"]["resumed_from_s"] == pytest.approx(saved_t)
        report = (await client.get(f"/missions/{flying['id']}/report")).json()
        assert report["tasks_completed"] == report["tasks_total"] and report["repeated_work"] == 0
        assert any("resumed" in note for note in report["notes"])
        assert report["operational_uavs_home"] == report["operational_uavs"]
        assert (await client.post(f"/missions/{kept['id']}/execution", json={"speedup": 0})).status_code == 202
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_a_crash_while_executing_is_recovered_as_interrupted(tmp_path):
    settings = service_settings(tmp_path / "data")
    _app, lifespan, client = await start(settings)
    mission = (await client.post("/missions", json=yard_body())).json()
    await client.aclose()
    await lifespan.__aexit__(None, None, None)
    store = open_repository(settings.data_dir)  # what a process killed mid-flight leaves behind
    store.set_status(mission["id"], MissionStatus.executing)
    store.close()

    _app, lifespan, client = await start(settings)
    try:
        assert (await client.get(f"/missions/{mission['id']}")).json()["status"] == "interrupted"
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_resume_interrupted_setting_flies_them_on_at_start(tmp_path):
    settings = service_settings(tmp_path / "data")
    _app, lifespan, client = await start(settings)
    mission = (await client.post("/missions", json=yard_body())).json()
    assert (await client.post(f"/missions/{mission['id']}/execution", json={"speedup": 1})).status_code == 202
    await asyncio.sleep(1.2)
    await client.aclose()
    await lifespan.__aexit__(None, None, None)

    _app, lifespan, client = await start(service_settings(tmp_path / "data", resume_interrupted=True))
    try:
        assert (await client.get(f"/missions/{mission['id']}")).json()["status"] == "executing"
        assert (await client.post(f"/missions/{mission['id']}/abort", json={})).status_code == 200
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)
