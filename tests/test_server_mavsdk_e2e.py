"""The warehouse over HTTP on simulated MAVLink vehicles: `agenticswarm serve` in a subprocess reaches the
vehicles (simulated here, PX4 and ArduPilot flavours) through MAVSDK; the WebSocket shows their telemetry;
one vehicle's heartbeat stops and another's battery drops, the service notices both by itself."""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path

import httpx
import pytest

from app.demo import hold_energy_rate, mission_request, simulated_vehicles
from app.services.scenarios import load_scenario
from tests.fleet.mavlink_support import assert_released, resources
from tests.routers.conftest import auth, running_server

websockets = pytest.importorskip("websockets")
pytestmark = [pytest.mark.anyio, pytest.mark.slow]
WAREHOUSE = Path(__file__).resolve().parent.parent / "scenarios" / "warehouse"
SPEEDUP = 5.0


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


async def test_warehouse_over_http_on_mavlink_vehicles(tmp_path: Path):
    before = resources()
    loaded = load_scenario(WAREHOUSE)
    loaded.scenario.events.clear()  # the faults below are the vehicles' own; the task insert is left out
    # the planner settings of the in-process warehouse test (tests/execution/test_mavsdk_mission.py)
    with running_server(tmp_path / "data", AGENTICSWARM_SOLVER_TIME_LIMIT_S="1.0",
                        AGENTICSWARM_SOLVER_DETERMINISTIC="true", AGENTICSWARM_PLANNING_CELL_M="0.4") as base:
        async with httpx.AsyncClient(base_url=base, timeout=60, headers=auth("operator")) as http:
            data, files = mission_request(loaded)
            mission = (await http.post("/missions", data=data, files=files)).json()
            mid = mission["id"]
            assert hold_energy_rate(mission["tasks"]) == pytest.approx(0.001)
            with simulated_vehicles(loaded, mission["tasks"], SPEEDUP) as sim:
                seen: dict[str, list] = {}
                async with websockets.connect(base.replace("http", "ws") + f"/missions/{mid}/stream",
                                              max_size=None, additional_headers=auth("viewer")) as ws:
                    await ws.recv()
                    vehicles = {u: c.model_dump(mode="json") for u, c in sim.connections().items()}
                    reply = await http.post(f"/missions/{mid}/execution",
                                            json={"backend": "mavsdk", "speedup": SPEEDUP, "vehicles": vehicles})
                    assert reply.status_code == 202, reply.text
                    faults = {"lost": False, "drop": False}
                    while True:
                        message = json.loads(await asyncio.wait_for(ws.recv(), 30))
                        seen.setdefault(message["type"], []).append(message)
                        t = max([u["t"] for u in message.get("uavs", [])] or [message.get("t") or 0.0])
                        if t >= 8.0 and not faults["lost"]:
                            faults["lost"] = True
                            sim.stop_heartbeats("SmallDrone_2")
                        if t >= 40.0 and not faults["drop"]:
                            faults["drop"] = True
                            sim.drop_battery("BigDrone_1", sim.state("BigDrone_1")["battery"] - 0.1)
                        if message["type"] in ("completed", "aborted"):
                            break
                truth = {u.id: sim.state(u.id) for u in loaded.scenario.fleet.uavs}
            report = (await http.get(f"/missions/{mid}/report")).json()
    assert seen["completed"], seen.get("aborted")
    frames = [u for m in seen["telemetry"] for u in m["uavs"]]
    flying = {u["uav"] for u in frames if u["mode"] in ("flying", "serving")}
    assert flying == {"BigDrone_1", "SmallDrone_1", "SmallDrone_2"}
    moved = [u for u in frames if u["uav"] == "SmallDrone_1" and math.dist(u["position"], (2.0, 14.0)) > 3.0]
    assert moved, "the WebSocket shows the vehicle's telemetry moving"
    alerts = [(m["kind"], m["uav"]) for m in seen["vehicle"]]
    assert alerts == [("uav_failure", "SmallDrone_2"), ("battery_update", "BigDrone_1")]
    # The warehouse fleet is energy-tight: the strict "all recovered" figure is the in-process test's
    # (tests/execution/test_mavsdk_mission.py). Over HTTP, on a loaded machine, a replan may instead defer
    # one affected task for energy: accounted for, never lost.
    lost = report["affected_tasks"] - report["affected_tasks_recovered"]
    assert report["affected_tasks"] > 0 and lost <= 1, (report["unfinished"], report["events"])
    assert all(why in ("insufficient_energy", "unreachable") for why in report["unfinished"].values())
    assert report["operational_uavs"] == 2 and report["operational_uavs_home"] == 2
    assert report["repeated_work"] == 0 and report["constraint_violations"] == 0, report["violations"]
    for uid in ("BigDrone_1", "SmallDrone_1"):
        assert math.hypot(*truth[uid]["enu"][:2]) < 1.0 and not truth[uid]["armed"]
    assert_released(before)
