"""Abuse benchmark (issue 16): the bad inputs the review found, sent concurrently with 20 normal missions to a
real ``agenticswarm serve`` on loopback with authentication on.

Reports, for each bad input, its status and latency (target: a 4xx within 1 s); for the normal missions,
how many planned (a 429 is retried after its Retry-After, at most 20 times) and their latency; the
server's peak memory (``VmHWM`` of the server process, and the peak over the server and its worker
processes, sampled every 0.5 s: the sum of RSS, and of PSS, which counts the fork server's shared pages
once; target <= 1 GB) and the /healthz latency sampled every 50 ms throughout (target p95 <= 100 ms); the
CPU the server's process tree used (user + system), the machine's busy share and its load average, since
the figures depend on what else runs. Bounded: a fixed number of requests, 180 s at most.

    python benchmarks/bench_security.py [--normal 20] [--sockets 300] [--json]

The server takes its settings from the environment, e.g. ``AGENTICSWARM_PLANNING_WORKERS=thread`` for the
in-process pools (the issue-16 baseline) or ``AGENTICSWARM_PLANNING_NICE=0``.
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import json
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import cv2
import httpx
import numpy as np
import websockets

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.demo import free_port, start_server, stop_server
from app.routers.examples import YARD_FLEET, YARD_MAP, YARD_TASKS
from app.services.auth import Role, make_configured_key

TIME_LIMIT_S = 180.0


def yard(**changes) -> dict:
    body = {"name": "yard", "meters_per_pixel": 0.2, "fleet": YARD_FLEET, "semantic_map": YARD_MAP,
            "tasks": YARD_TASKS}
    body.update(changes)
    return body


def people(n: int) -> dict:
    return {"image_size": [300, 200], "objects": [
        {"id": f"person_{i}", "label": "person", "bbox": [5 + (i * 7) % 280, 5 + (i * 3) % 180,
                                                          7 + (i * 7) % 280, 7 + (i * 3) % 180]} for i in range(n)]}


def bomb_jpeg() -> bytes:
    data = bytearray(cv2.imencode(".jpg", np.zeros((16, 16, 3), np.uint8))[1].tobytes())
    sof = data.find(b"\xff\xc0")
    data[sof + 5:sof + 9] = (9000).to_bytes(2, "big") * 2
    return bytes(data)


def bad_inputs(mission_id: str) -> dict[str, dict]:
    """name -> httpx request arguments (the issue's findings)."""
    instruction = "Photograph every person and return home. "
    fleet = {"uavs": [{"id": f"U{i}", "capabilities": ["camera"], "position": [2.0, 38.0], "battery": 1.0,
                       "speed_mps": 4.0, "energy_per_m": 0.003, "payload_kg": 0.0} for i in range(10_000)]}
    scene = {"name": "yard", "meters_per_pixel": 0.2, "semantic_map": YARD_MAP}
    return {
        "fleet of 10,000 UAVs (2 MB)": {"method": "POST", "url": "/missions", "json": yard(fleet=fleet)},
        "multipart instruction of 20 KB": {"method": "POST", "url": "/missions", "data": {
            "instruction": instruction * 480, "fleet": json.dumps(YARD_FLEET), "scene": json.dumps(scene)},
            "files": {"image": ("x.png", cv2.imencode(".png", np.zeros((200, 300, 3), np.uint8))[1].tobytes(),
                                "image/png")}},
        "instruction over 1,500 people (leaf tasks)": {"method": "POST", "url": "/missions", "json": yard(
            tasks=None, instruction=instruction, semantic_map=people(1500))},
        "image_size [20000, 20000]": {"method": "POST", "url": "/missions", "json": yard(
            semantic_map=None, tasks=None, image_size=[20000, 20000], instruction=instruction)},
        "image_size [-5, 10]": {"method": "POST", "url": "/missions", "json": yard(image_size=[-5, 10])},
        "image_size [0, 0]": {"method": "POST", "url": "/missions", "json": yard(image_size=[0, 0])},
        "JPEG of 629 bytes declaring 9000x9000": {"method": "POST", "url": "/missions", "json": yard(
            image_base64=base64.b64encode(bomb_jpeg()).decode())},
        "text/plain POST /execution": {"method": "POST", "url": f"/missions/{mission_id}/execution",
                                       "content": b'{"speedup": 1}', "headers": {"content-type": "text/plain"}},
        "bodyless POST /abort": {"method": "POST", "url": f"/missions/{mission_id}/abort"},
        "anonymous POST /events": {"method": "POST", "url": f"/missions/{mission_id}/events", "anonymous": True,
                                   "json": {"type": "uav_failure", "uav": "Cam_1"}},
        "viewer POST /abort": {"method": "POST", "url": f"/missions/{mission_id}/abort", "json": {}, "role": "viewer"},
        "events for 200 random mission ids": {"method": "POST", "url": "/missions/m-{i}/events", "repeat": 200,
                                               "json": {"type": "uav_failure", "uav": "Cam_1"}},
    }


def encoded(spec: dict) -> dict:
    """The request with its JSON body encoded up front, so the client's own work is not timed."""
    spec = dict(spec)
    if "json" in spec:
        spec["content"] = json.dumps(spec.pop("json")).encode()
        spec["headers"] = {"content-type": "application/json", **spec.get("headers", {})}
    return spec


def request_id(name: str) -> str:
    return "bad-" + "".join(c if c.isalnum() else "-" for c in name)[:50]


async def send_bad(http: httpx.AsyncClient, name: str, spec: dict, tokens: dict) -> dict:
    spec = dict(spec)
    repeat, role, anonymous = spec.pop("repeat", 1), spec.pop("role", "operator"), spec.pop("anonymous", False)
    headers = {**({} if anonymous else {"Authorization": f"Bearer {tokens[role]}"}), **spec.pop("headers", {}),
               "X-Request-ID": request_id(name)}
    started = time.perf_counter()
    statuses = []
    for i in range(repeat):
        response = await http.request(spec["method"], spec["url"].format(i=i), headers=headers,
                                      **{k: v for k, v in spec.items() if k not in ("method", "url")})
        statuses.append(response.status_code)
    elapsed = (time.perf_counter() - started) / repeat
    return {"input": name, "status": sorted(set(statuses)), "latency_s": round(elapsed, 3),
            "ok": all(400 <= s < 500 for s in statuses) and elapsed < 1.0}


async def normal_mission(http: httpx.AsyncClient, i: int, headers: dict) -> dict:
    started, retries = time.perf_counter(), 0
    while True:
        response = await http.post("/missions", json=yard(name=f"normal-{i}"), headers=headers)
        if response.status_code != 429 or retries >= 20:
            break
        retries += 1
        await asyncio.sleep(float(response.headers.get("retry-after", "1")))
    return {"status": response.status_code, "latency_s": time.perf_counter() - started, "retries": retries}


async def idle_sockets(url: str, count: int, token: str) -> dict:
    """``count`` WebSocket clients on one key that never read; how many the server refused (1008)."""
    opened, refused = [], 0
    for _ in range(count):
        try:
            ws = await websockets.connect(url, additional_headers={"Authorization": f"Bearer {token}"},
                                          open_timeout=5)
        except (OSError, websockets.WebSocketException):
            refused += 1
            continue
        opened.append(ws)
    await asyncio.sleep(0.5)
    closed_1008 = sum(1 for ws in opened if ws.close_code == 1008)
    for ws in opened:
        await ws.close()
    return {"clients": count, "kept_open": len(opened) - closed_1008, "closed_1008": closed_1008,
            "refused_handshake": refused}


def rss_kb(pid: int, field: str) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:  # the process ended between listing and reading
        pass
    return 0


def process_tree(pid: int) -> list[int]:
    """``pid`` and all its descendants (the planning worker processes and their fork server)."""
    tree, todo = [], [pid]
    while todo:
        current = todo.pop()
        tree.append(current)
        try:
            for task in Path(f"/proc/{current}/task").iterdir():
                todo.extend(int(c) for c in (task / "children").read_text().split())
        except OSError:
            pass
    return tree


def pss_kb(pid: int) -> int:
    """Proportional set size: shared pages (the fork server's preloaded modules) counted once over the tree."""
    try:
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Pss:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def cpu_s(pid: int) -> float:
    """User + system CPU of ``pid`` and its reaped children [s]."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return sum(int(v) for v in fields[11:15]) / os.sysconf("SC_CLK_TCK")


def machine_busy() -> tuple[float, float]:
    """(busy, total) jiffies of the whole machine, from /proc/stat."""
    values = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    idle = values[3] + values[4]
    return sum(values) - idle, sum(values)


async def main_async(args: argparse.Namespace) -> dict:
    keys = {role: make_configured_key(name=f"bench-{role}", role=Role(role)) for role in ("viewer", "operator", "admin")}
    tokens = {role: token for role, (_, token) in keys.items()}
    env = {"AGENTICSWARM_API_KEYS": json.dumps([entry.model_dump() for entry, _ in keys.values()]),
           "AGENTICSWARM_SOLVER_TIME_LIMIT_S": "0.5"}
    with tempfile.TemporaryDirectory() as tmp:
        port = free_port()
        process = start_server(port, Path(tmp) / "data", env=env, cwd=ROOT)
        base = f"http://127.0.0.1:{port}"
        operator = {"Authorization": f"Bearer {tokens['operator']}"}
        try:
            # Idle pooled connections expire before the server's keep-alive timeout (uvicorn: 5 s): a mission
            # retried after its Retry-After must not reuse a connection the server is closing (an httpx ReadError,
            # seen in 3 of ~20 runs, which ended the run).
            limits = httpx.Limits(max_connections=400, max_keepalive_connections=50, keepalive_expiry=2.0)
            async with httpx.AsyncClient(base_url=base, timeout=60, limits=limits) as http:
                mission_id = (await http.post("/missions", json=yard(), headers=operator)).json()["id"]
                health: list[float] = []
                peak_rss = [0]
                peak_tree = {"rss": 0, "pss": 0, "processes": 1}
                done = threading.Event()

                def measure_tree() -> None:
                    tree = process_tree(process.pid)
                    peak_tree["rss"] = max(peak_tree["rss"], sum(rss_kb(p, "VmRSS") for p in tree))
                    peak_tree["pss"] = max(peak_tree["pss"], sum(pss_kb(p) for p in tree))
                    peak_tree["processes"] = max(peak_tree["processes"], len(tree))

                def probe() -> None:  # its own thread and connection: the load generator's loop does not delay it
                    with httpx.Client(base_url=base, timeout=10) as own:
                        n = 0
                        while not done.is_set():
                            t0 = time.perf_counter()
                            own.get("/healthz")
                            health.append(time.perf_counter() - t0)
                            peak_rss[0] = max(peak_rss[0], rss_kb(process.pid, "VmRSS"))
                            if n % 10 == 0:  # the tree every 0.5 s (smaps_rollup is not free)
                                measure_tree()
                            n += 1
                            time.sleep(0.05)

                prober = threading.Thread(target=probe, daemon=True)
                prober.start()
                bad = {name: encoded(spec) for name, spec in bad_inputs(mission_id).items()}
                await asyncio.sleep(3.0)  # the idle floor first: this machine's latency without our load
                idle = sorted(health)
                health.clear()
                started = time.perf_counter()
                load_before = os.getloadavg()
                cpu_before = sum(cpu_s(p) for p in process_tree(process.pid))
                busy_before = machine_busy()
                ws_url = base.replace("http", "ws") + f"/missions/{mission_id}/stream"
                work = [*(send_bad(http, name, spec, tokens) for name, spec in bad.items()),
                        *(normal_mission(http, i, operator) for i in range(args.normal)),
                        *(http.get(f"/missions/{mission_id}/overlay.png", headers=operator) for _ in range(10)),
                        idle_sockets(ws_url, args.sockets, tokens["viewer"])]
                results = await asyncio.wait_for(asyncio.gather(*work), TIME_LIMIT_S)
                wall_s = time.perf_counter() - started
                server_cpu_s = sum(cpu_s(p) for p in process_tree(process.pid)) - cpu_before
                busy_after = machine_busy()
                load_after = os.getloadavg()
                done.set()
                prober.join(15)
                audit = (await http.get("/admin/audit?limit=1000",
                                        headers={"Authorization": f"Bearer {tokens['admin']}"})).json()
        finally:
            vm_hwm = rss_kb(process.pid, "VmHWM")
            stop_server(process)
    bad = results[:len(bad_inputs(""))]
    server_ms: dict[str, list[float]] = {}
    for row in audit:
        server_ms.setdefault(row["request_id"], []).append(row["duration_ms"])
    for item in bad:  # time inside the server (the audit log's duration) beside the client's wall time
        item["server_ms"] = round(max(server_ms.get(request_id(item["input"]), [0.0])), 1)
    normal = results[len(bad):len(bad) + args.normal]
    overlays = results[len(bad) + args.normal:-1]
    latencies = sorted(health)
    return {
        "bad_inputs": bad,
        "bad_inputs_all_4xx_within_1s": all(b["ok"] for b in bad),
        "normal_missions": {"sent": len(normal), "planned": sum(n["status"] == 201 for n in normal),
                            "answered_429_then_retried": sum(n["retries"] > 0 for n in normal),
                            "latency_p50_s": round(statistics.median(n["latency_s"] for n in normal), 3),
                            "latency_max_s": round(max(n["latency_s"] for n in normal), 3)},
        "overlay_png": sorted({r.status_code for r in overlays}),
        "websockets": results[-1],
        "server_rss_peak_mb": round(max(vm_hwm, peak_rss[0]) / 1024, 1),
        "server_tree_peak_mb": {"rss_sum": round(peak_tree["rss"] / 1024, 1),
                                "pss_sum": round(peak_tree["pss"] / 1024, 1), "processes": peak_tree["processes"]},
        "cpu": {"server_tree_user_sys_s": round(server_cpu_s, 1),
                "machine_busy_share": round((busy_after[0] - busy_before[0])
                                            / max(1, busy_after[1] - busy_before[1]), 3),
                "loadavg_1min_before_after": [round(load_before[0], 2), round(load_after[0], 2)]},
        "healthz_ms": {"samples": len(latencies), "p50": round(1000 * statistics.median(latencies), 1),
                       "p95": round(1000 * latencies[int(0.95 * (len(latencies) - 1))], 1),
                       "max": round(1000 * latencies[-1], 1)},
        "healthz_idle_ms": {"samples": len(idle), "p50": round(1000 * statistics.median(idle), 1),
                            "p95": round(1000 * idle[int(0.95 * (len(idle) - 1))], 1)},
        "wall_s": round(wall_s, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--normal", type=int, default=20, help="normal missions sent alongside (default 20)")
    parser.add_argument("--sockets", type=int, default=300, help="non-reading WebSocket clients (default 300)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    result = asyncio.run(main_async(args))
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for item in result["bad_inputs"]:
        print(f"{'ok ' if item['ok'] else 'BAD'} {item['input']:<46} {item['status']} {item['latency_s']:.3f} s "
              f"(in the server {item['server_ms']:.0f} ms)")
    n = result["normal_missions"]
    print(f"normal missions: {n['planned']}/{n['sent']} planned ({n['answered_429_then_retried']} retried after 429),"
          f" p50 {n['latency_p50_s']} s, max {n['latency_max_s']} s; overlay.png {result['overlay_png']}")
    print(f"websockets: {result['websockets']}")
    print(f"server RSS peak {result['server_rss_peak_mb']} MB, with its worker processes "
          f"{result['server_tree_peak_mb']} (target <= 1024); /healthz {result['healthz_ms']} "
          f"(target p95 <= 100 ms); idle before the load {result['healthz_idle_ms']}; wall {result['wall_s']} s")
    print(f"cpu: {result['cpu']}")


if __name__ == "__main__":
    main()
