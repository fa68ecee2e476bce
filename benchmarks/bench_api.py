"""Service benchmark over real HTTP and WebSockets (a uvicorn subprocess on a free loopback port).

1. ``POST /missions`` with a ready semantic map and the structured tasks of the largest built-in scene
   (by image area): p50 / p95 latency over ``--requests`` sequential requests.
2. WebSocket fan-out: the same mission flown on the emulator with 1 subscriber, then with 50 (each
   reading everything); the emulator's effective speed is mission seconds per wall second of the run
   (timed in the server: ``execution.run_wall_s``), at a paced speedup and as fast as possible (speedup 0);
   ``delivered_s`` is until the last client got ``completed``.
   Slowdown = 1 - speed_50 / speed_1 (plans may differ run to run; the ratio is robust to that).

    python benchmarks/bench_api.py [--requests 50] [--subscribers 50] [--speedup 50] [--json]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import websockets

ROOT = Path(__file__).resolve().parent.parent


def largest_scene() -> Path:
    scenes = [p for p in (ROOT / "scenarios").iterdir() if (p / "semantic.json").is_file()]

    def pixels(scene: Path) -> int:
        size = json.loads((scene / "semantic.json").read_text())["image_size"]
        return size[0] * size[1]

    return max(scenes, key=pixels)


def mission_body(scene: Path) -> dict:
    scenario = json.loads((scene / "scenario.json").read_text())
    return {"name": scenario["name"], "meters_per_pixel": scenario["meters_per_pixel"],
            "georef": scenario.get("georef"), "fleet": scenario["fleet"], "tasks": scenario["tasks"],
            "avoid": scenario.get("avoid", []), "semantic_map": json.loads((scene / "semantic.json").read_text())}


def start_server(data_dir: Path) -> tuple[subprocess.Popen, str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "AGENTICSWARM_DATA_DIR": str(data_dir), "AGENTICSWARM_LOG_LEVEL": "WARNING"}
    process = subprocess.Popen([sys.executable, "-m", "app.cli", "serve", "--port", str(port)], env=env, cwd=ROOT,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    for _ in range(300):
        try:
            if httpx.get(f"{base}/healthz", timeout=1).status_code == 200:
                return process, base
        except httpx.TransportError:
            time.sleep(0.1)
    process.kill()
    raise SystemExit("server did not start")


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(int(round(q * (len(ordered) - 1))), len(ordered) - 1)]


async def post_latency(base: str, body: dict, n: int) -> dict:
    latencies, planning = [], []
    async with httpx.AsyncClient(base_url=base, timeout=120) as http:
        for _ in range(n):
            t0 = time.perf_counter()
            response = await http.post("/missions", json=body)
            latencies.append(time.perf_counter() - t0)
            response.raise_for_status()
            planning.append(response.json()["timings"]["total_s"])
        planned = response.json()
    return {"requests": n, "p50_s": round(statistics.median(latencies), 3), "p95_s": round(percentile(latencies, 0.95), 3),
            "max_s": round(max(latencies), 3), "tasks": len(planned["tasks"]), "uavs": len(planned["fleet"]["uavs"]),
            "planning_s_p50": round(statistics.median(planning), 3)}


async def flight(base: str, body: dict, subscribers: int, speedup: float) -> dict:
    """Wall time of one execution watched by ``subscribers`` WebSocket clients that read everything."""
    async with httpx.AsyncClient(base_url=base, timeout=120) as http:
        mission_id = (await http.post("/missions", json=body)).json()["id"]
        url = base.replace("http", "ws") + f"/missions/{mission_id}/stream"
        sockets = [await websockets.connect(url, max_size=2**24) for _ in range(subscribers)]
        for ws in sockets:
            assert json.loads(await ws.recv())["type"] == "state"
        counts = [0] * subscribers
        started: list[float] = []
        finished: list[float] = []

        async def read(i: int, ws) -> None:
            async for raw in ws:
                counts[i] += 1
                kind = json.loads(raw)["type"]
                if kind == "status":
                    started.append(time.perf_counter())
                elif kind in ("completed", "aborted"):
                    finished.append(time.perf_counter())

        readers = [asyncio.create_task(read(i, ws)) for i, ws in enumerate(sockets)]
        (await http.post(f"/missions/{mission_id}/execution", json={"backend": "emulator", "speedup": speedup})
         ).raise_for_status()
        await asyncio.wait_for(asyncio.gather(*readers), 600)
        report = (await http.get(f"/missions/{mission_id}/report")).json()
        execution = (await http.get(f"/missions/{mission_id}")).json()["execution"]
    wall = execution["run_wall_s"]  # the emulator's run, timed in the server (not delivery to the clients)
    return {"subscribers": subscribers, "speedup": speedup, "wall_s": round(wall, 3),
            "delivered_s": round(max(finished) - min(started), 3),  # until the last client got 'completed'
            "mission_time_s": report["mission_time_s"],
            "sim_per_wall": round(report["mission_time_s"] / wall, 2),  # the emulator's effective speed
            "messages_per_subscriber": round(statistics.mean(counts), 1)}


async def main_async(args: argparse.Namespace) -> dict:
    scene = largest_scene()
    body = mission_body(scene)
    with tempfile.TemporaryDirectory() as tmp:
        process, base = start_server(Path(tmp) / "data")
        try:
            post = await post_latency(base, body, args.requests)
            fanout = []
            for speedup, repeats in ((args.speedup, 1), (0.0, args.repeats)):
                ones = [await flight(base, body, 1, speedup) for _ in range(repeats)]
                manys = [await flight(base, body, args.subscribers, speedup) for _ in range(repeats)]
                one = statistics.median(r["sim_per_wall"] for r in ones)
                many = statistics.median(r["sim_per_wall"] for r in manys)
                fanout.append({"speedup": speedup, "one": ones, "many": manys, "sim_per_wall_one": one,
                               "sim_per_wall_many": many, "slowdown_pct": round(100 * (1 - many / one), 1)})
        finally:
            process.terminate()
            process.wait(10)
    return {"scene": scene.name, "post_missions": post, "fanout": fanout}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=50)
    parser.add_argument("--subscribers", type=int, default=50)
    parser.add_argument("--speedup", type=float, default=50.0)
    parser.add_argument("--repeats", type=int, default=3, help="runs per configuration at speedup 0 (median)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    result = asyncio.run(main_async(args))
    if args.json:
        print(json.dumps(result, indent=2))
        return
    post = result["post_missions"]
    print(f"scene {result['scene']}: {post['tasks']} tasks, {post['uavs']} UAVs")
    print(f"POST /missions (ready semantic map) x{post['requests']}: p50 {post['p50_s']:.3f} s, "
          f"p95 {post['p95_s']:.3f} s, max {post['max_s']:.3f} s (planning alone p50 {post['planning_s_p50']:.3f} s)")
    for row in result["fanout"]:
        many = row["many"][0]
        print(f"fan-out at speedup {row['speedup']:g}: emulator speed (mission s per wall s) with 1 subscriber "
              f"{row['sim_per_wall_one']:.1f}, with {many['subscribers']} {row['sim_per_wall_many']:.1f} -> slowdown "
              f"{row['slowdown_pct']:+.1f} % ({many['messages_per_subscriber']:.0f} messages each, "
              f"mission time {many['mission_time_s']:.0f} s)")

if __name__ == "__main__":
    main()
