"""After a restart every mission is still there; one that was flying is marked interrupted, never lost."""

from __future__ import annotations

import asyncio

import pytest

from app.storage.repository import MissionStatus
from app.storage.sqlite import open_repository
from tests.routers.conftest import service_settings, start, yard_body

pytestmark = pytest.mark.anyio


async def test_restart_keeps_missions_and_marks_flying_ones_interrupted(tmp_path):
    settings = service_settings(tmp_path / "data")
    app, lifespan, client = await start(settings)
    kept = (await client.post("/missions", json=yard_body(name="kept"))).json()
    flying = (await client.post("/missions", json=yard_body(name="flying"))).json()
    assert (await client.post(f"/missions/{flying['id']}/execution", json={"speedup": 1})).status_code == 202
    await asyncio.sleep(1.3)  # at least one progress save
    await client.aclose()
    await lifespan.__aexit__(None, None, None)

    app, lifespan, client = await start(settings)
    try:
        listed = {m["name"]: m for m in (await client.get("/missions")).json()}
        assert set(listed) == {"kept", "flying"}
        assert listed["kept"]["status"] == "planned"
        again = (await client.get(f"/missions/{flying['id']}")).json()
        assert again["status"] == "interrupted" and "kept" in again["status_detail"]
        assert again["plan"]["routes"] and again["execution"]["live"]["t"] > 0
        report = (await client.get(f"/missions/{flying['id']}/report")).json()
        assert report["status"] == "interrupted" and report["final"] is False
        refused = await client.post(f"/missions/{flying['id']}/execution", json={})
        assert refused.status_code == 409 and "interrupted" in refused.json()["detail"]
        assert (await client.post(f"/missions/{kept['id']}/execution", json={"speedup": 0})).status_code == 202
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_a_crash_while_executing_is_recovered_as_interrupted(tmp_path):
    settings = service_settings(tmp_path / "data")
    app, lifespan, client = await start(settings)
    mission = (await client.post("/missions", json=yard_body())).json()
    await client.aclose()
    await lifespan.__aexit__(None, None, None)
    store = open_repository(settings.data_dir)  # what a process killed mid-flight leaves behind
    store.set_status(mission["id"], MissionStatus.executing)
    store.close()

    app, lifespan, client = await start(settings)
    try:
        assert (await client.get(f"/missions/{mission['id']}")).json()["status"] == "interrupted"
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)
