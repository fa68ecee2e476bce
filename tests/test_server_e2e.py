"""The whole flow against a real server: `agenticswarm serve` on a free loopback port, HTTP with httpx,
the stream over a real WebSocket (websockets), a failure injected with an HTTP POST, the report."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import httpx
import pytest

from tests.routers.conftest import auth, running_server, yard_body

websockets = pytest.importorskip("websockets")
pytestmark = [pytest.mark.anyio, pytest.mark.slow]


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
def server(tmp_path: Path):
    with running_server(tmp_path / "data") as base:
        yield base


async def test_post_execute_stream_fail_report(server):
    async with httpx.AsyncClient(base_url=server, timeout=30, headers=auth("operator")) as http:
        mission = (await http.post("/missions", json=yard_body())).json()
        mid = mission["id"]
        ws_url = server.replace("http", "ws") + f"/missions/{mid}/stream"
        async with websockets.connect(ws_url, additional_headers=auth("viewer")) as ws:
            first = json.loads(await asyncio.wait_for(ws.recv(), 10))
            assert first["type"] == "state" and first["status"] == "planned"
            assert (await http.post(f"/missions/{mid}/execution", json={"backend": "emulator", "speedup": 10})
                    ).status_code == 202
            failure = await http.post(f"/missions/{mid}/events",
                                      json={"type": "uav_failure", "uav": "Cam_1", "client_id": "e2e-1"})
            assert failure.status_code == 200, failure.text
            assert failure.json()["outcome"]["installed"] is True
            seen: dict[str, list] = {}
            while True:
                message = json.loads(await asyncio.wait_for(ws.recv(), 30))
                seen.setdefault(message["type"], []).append(message)
                if message["type"] in ("completed", "aborted"):
                    break
            with pytest.raises(websockets.ConnectionClosedOK):
                await asyncio.wait_for(ws.recv(), 10)
        assert "completed" in seen, list(seen)
        assert seen["telemetry"] and {"uav", "position", "battery", "mode"} <= set(seen["telemetry"][0]["uavs"][0])
        assert any(m["kind"] == "done" for m in seen["task"])
        assert seen["event"][0]["event"]["type"] == "uav_failure" and seen["plan"]
        report = (await http.get(f"/missions/{mid}/report")).json()
        assert report["status"] == "completed" and report["runtime_events"] == 1
        assert report["tasks_completed"] == report["tasks_total"] and report["affected_tasks_recovered"] >= 1

        async with websockets.connect(ws_url, additional_headers=auth("viewer")) as late:  # a late subscriber gets the final state, then the end
            state = json.loads(await asyncio.wait_for(late.recv(), 10))
            assert state["type"] == "state" and state["status"] == "completed"
            with pytest.raises(websockets.ConnectionClosedOK):
                await asyncio.wait_for(late.recv(), 10)
        with pytest.raises(websockets.InvalidStatus):  # unknown mission: refused before the handshake completes
            async with websockets.connect(server.replace("http", "ws") + "/missions/nope/stream",
                                          additional_headers=auth("viewer")):
                pass
