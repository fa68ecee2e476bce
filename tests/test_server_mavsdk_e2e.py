"""The warehouse over HTTP on simulated MAVLink vehicles: `agenticswarm serve` in a subprocess reaches the
vehicles (simulated here, PX4 and ArduPilot flavours) through MAVSDK; the WebSocket shows their telemetry;
one vehicle's heartbeat stops and another's battery drops, the service notices both by itself.

Lock-step, as the in-process warehouse test (tests/execution/test_mavsdk_mission.py) but across processes:
the service keeps mission time on the vehicles' own clock (``"clock": "vehicles"``), each fault happens at
an exact simulated time (``SimFleet.at``), and simulated time stands still from the fault until the stream
shows the service's replan for it. How long the service takes to notice, plan and install on a loaded
machine then changes nothing the vehicles fly."""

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
LOST_AT_S, DROP_AT_S, DROP = 8.0, 40.0, 0.1  # SmallDrone_2 goes silent, BigDrone_1 loses charge [s, fraction]
HANG_S = 300.0  # wall seconds without an answer that mean the service hangs (no speed is asserted)


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


async def test_warehouse_over_http_on_mavlink_vehicles(tmp_path: Path):
    before = resources()
    loaded = load_scenario(WAREHOUSE)
    loaded.scenario.events.clear()  # the faults below are the vehicles' own; the task insert is left out
    # the planner settings of the in-process warehouse test (tests/execution/test_mavsdk_mission.py); replans
    # end on their solution count, not on wall time, so what they find does not depend on the load either;
    # the timeouts (the planning deadline, the client's, the stream's) guard against a hang only: on a
    # loaded machine planning the mission alone took more than the default 60 s
    with running_server(tmp_path / "data", AGENTICSWARM_SOLVER_TIME_LIMIT_S="1.0",
                        AGENTICSWARM_SOLVER_DETERMINISTIC="true", AGENTICSWARM_PLANNING_CELL_M="0.4",
                        AGENTICSWARM_REPLAN_STOP="count", AGENTICSWARM_PLANNING_DEADLINE_S=str(HANG_S)) as base:
        async with httpx.AsyncClient(base_url=base, timeout=HANG_S, headers=auth("operator")) as http:
            data, files = mission_request(loaded)
            reply = await http.post("/missions", data=data, files=files)
            assert reply.status_code == 201, reply.text
            mission = reply.json()
            mid = mission["id"]
            assert hold_energy_rate(mission["tasks"]) == pytest.approx(0.001)
            with simulated_vehicles(loaded, mission["tasks"], SPEEDUP) as sim:
                while sim.clock() < 1.0:  # booted (health, position, home), then held: the service starts its
                    await asyncio.sleep(0.02)  # mission clock on this simulated instant, whenever that is
                sim.hold()
                zero = sim.clock()
                # each fault at its simulated time, the world held still until the service has replanned
                sim.at(zero + LOST_AT_S, lambda: sim.stop_heartbeats("SmallDrone_2"), hold=True)
                sim.at(zero + DROP_AT_S, lambda: sim.drop_battery("BigDrone_1", sim.state("BigDrone_1")["battery"]
                                                                  - DROP), hold=True)
                started = False
                seen: dict[str, list] = {}
                async with websockets.connect(base.replace("http", "ws") + f"/missions/{mid}/stream",
                                              max_size=None, additional_headers=auth("viewer")) as ws:
                    await ws.recv()
                    vehicles = {u: c.model_dump(mode="json") for u, c in sim.connections().items()}
                    reply = await http.post(f"/missions/{mid}/execution", json={
                        "backend": "mavsdk", "speedup": SPEEDUP, "vehicles": vehicles, "clock": "vehicles"})
                    assert reply.status_code == 202, reply.text
                    while True:
                        message = json.loads(await asyncio.wait_for(ws.recv(), HANG_S))
                        seen.setdefault(message["type"], []).append(message)
                        if message["type"] == "telemetry" and not started:
                            started = True
                            sim.release()  # the service's mission clock runs (it publishes telemetry): fly
                        if message["type"] == "event" and message["event"].get("source") == "vehicle":
                            sim.release()  # the fault's replan is in: the vehicles fly on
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
    # in lock-step each fault is noticed and replanned at the simulated time it happened, however loaded
    # the machine: every affected task is recovered (before, a slow replan could defer one for energy)
    applied = [(e["type"], e["applied_at_s"]) for e in report["events"]]
    assert applied == [("uav_failure", pytest.approx(LOST_AT_S, abs=0.01)),
                       ("battery_update", pytest.approx(DROP_AT_S, abs=0.01))], applied
    assert report["affected_tasks"] > 0, report["events"]
    assert report["affected_tasks_recovered"] == report["affected_tasks"], (report["unfinished"], report["events"])
    assert all(why in ("insufficient_energy", "unreachable") for why in report["unfinished"].values())
    assert report["operational_uavs"] == 2 and report["operational_uavs_home"] == 2
    assert report["repeated_work"] == 0 and report["constraint_violations"] == 0, report["violations"]
    for uid in ("BigDrone_1", "SmallDrone_1"):
        assert math.hypot(*truth[uid]["enu"][:2]) < 1.0 and not truth[uid]["armed"]
    assert_released(before)
