"""MAVSDK backend benchmark: 8 simulated MAVLink vehicles (PX4 and ArduPilot flavours alternating) fly the
small_city scene through the real MAVSDK client; one vehicle's heartbeat stops mid-mission.

Per run (medians over ``--runs``):
- connect_s: connect and pass every readiness gate (connected, health, global position, home);
- upload_start_s: the first route upload until every vehicle has been armed and its mission started
  (the whole plan uploaded and started);
- failure_detect_s: the heartbeat stops -> the backend's uav_failure alert;
- failure_to_missions_s: that alert -> the residual plan installed, i.e. every survivor whose route
  changed flying its new mission (pause, upload, set current, start);
- request_to_flying_s: connect_s + upload_start_s, what a POST /execution waits for the plan to be live.

    python benchmarks/bench_mavsdk.py [--runs 5] [--speedup 10] [--json]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.config import Settings
from app.domain.execution import AlertKind, VehicleAlert
from app.fleet.mavsdk_backend import MavsdkBackend
from app.fleet.mavsdk_config import mavsdk_config
from app.fleet.sim import SimFleet
from app.services.scenario_run import execute_scenario
from app.services.scenarios import load_scenario

SCENE = ROOT / "scenarios" / "small_city"
FAIL_AT_S = 12.0  # mission time the heartbeat stops [s]


class TimedBackend(MavsdkBackend):
    """The MAVSDK backend with wall-clock marks around the calls the benchmark times."""

    marks: dict[str, float]

    async def upload(self, route):
        self.marks.setdefault("first_upload", time.perf_counter())
        await super().upload(route)
        self.marks["last_upload_end"] = time.perf_counter()

    async def start(self) -> None:
        await super().start()
        self.marks["started"] = time.perf_counter()


async def one_run(speedup: float, settings: Settings) -> dict[str, float]:
    scenario = load_scenario(SCENE).scenario
    victim = scenario.fleet.uavs[2].id
    with SimFleet.for_fleet(scenario.fleet, scenario.georef, flavours=("px4", "ardupilot"), speedup=speedup,
                            hold_energy_per_s=0.001) as sim:
        config = mavsdk_config(settings, fleet=scenario.fleet, georef=scenario.georef, vehicles=sim.connections(),
                               time_scale=speedup)
        backend = TimedBackend(scenario.fleet, config)
        backend.marks = {}
        t0 = time.perf_counter()
        await backend.connect()
        connect_s = time.perf_counter() - t0
        alerts: list[float] = []
        backend.subscribe(lambda m: alerts.append(time.perf_counter())
                          if isinstance(m, VehicleAlert) and m.kind == AlertKind.uav_failure else None)
        run = asyncio.ensure_future(execute_scenario(SCENE, settings=settings, backend=backend, events=[]))
        try:
            while backend.now_s < FAIL_AT_S:
                await asyncio.sleep(0.01)
            stopped = time.perf_counter()
            sim.stop_heartbeats(victim)
            while not alerts:
                await asyncio.sleep(0.005)
            installed = await wait_for_replan(backend, alerts[0])
        finally:
            run.cancel()
            await asyncio.gather(run, return_exceptions=True)
            await backend.close()
    upload_start_s = backend.marks["started"] - backend.marks["first_upload"]
    return {"connect_s": connect_s, "upload_start_s": upload_start_s, "request_to_flying_s": connect_s + upload_start_s,
            "failure_detect_s": alerts[0] - stopped, "failure_to_missions_s": installed - alerts[0]}


async def wait_for_replan(backend: TimedBackend, after: float, limit_s: float = 20.0) -> float:
    """Wall clock when the first upload round after ``after`` was over (no upload for 0.3 s since)."""
    deadline = time.perf_counter() + limit_s
    while time.perf_counter() < deadline:
        await asyncio.sleep(0.01)
        last = backend.marks.get("last_upload_end", 0.0)
        if last > after and time.perf_counter() - last > 0.3:
            return last
    raise TimeoutError("no replan after the failure")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--speedup", type=float, default=10.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    settings = Settings(solver_time_limit_s=1.0)
    runs = [asyncio.run(asyncio.wait_for(one_run(args.speedup, settings), 120)) for _ in range(args.runs)]
    medians = {k: round(statistics.median(r[k] for r in runs), 4) for k in runs[0]}
    result = {"vehicles": 8, "runs": args.runs, "speedup": args.speedup, "median": medians,
              "all": [{k: round(v, 4) for k, v in r.items()} for r in runs]}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for key, value in medians.items():
            print(f"{key:<24} median {value:.3f} s   runs: " + ", ".join(f"{r[key]:.3f}" for r in runs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
