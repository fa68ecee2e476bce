"""``agenticswarm demo``: the whole product once, end to end, as a user would drive it.

Makes an operator API key for its run, starts the HTTP service on a free loopback port, posts a
built-in scene (image, the instruction in words, the fleet, the ready semantic map), flies it on
the emulator while watching the WebSocket stream, injects the scenario's runtime events over HTTP at
their mission times, prints the report and stops the service (or leaves it running). With ``--backend mavsdk`` the
scene flies on simulated MAVLink vehicles in this process (PX4 and ArduPilot flavours) that the service
reaches through MAVSDK; the scene's failures and battery drops then happen to the vehicles themselves.
"""

from __future__ import annotations

import asyncio
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

from app.domain.scenario import GeoReference
from app.errors import AgenticSwarmError
from app.services.scenarios import LoadedScenario, load_scenario

SITL_HOME = GeoReference(lat=47.397742, lon=8.545594, alt_m=488.0, heading_deg=0.0)
REPORT_FIELDS = (
    ("tasks completed", lambda r: f"{r['tasks_completed']}/{r['tasks_total']}"),
    ("runtime events", lambda r: str(r["runtime_events"])),
    ("affected tasks recovered", lambda r: f"{r['affected_tasks_recovered']}/{r['affected_tasks']}"),
    ("inserted tasks completed", lambda r: f"{r['inserted_tasks_completed']}/{r['inserted_tasks']}"),
    ("mission time", lambda r: f"{r['mission_time_s']:.1f} s"),
    ("operational UAVs home", lambda r: f"{r['operational_uavs_home']}/{r['operational_uavs']}"),
    ("repeated work", lambda r: str(r["repeated_work"])),
    ("constraint violations", lambda r: str(r["constraint_violations"])),
    ("replan latency", lambda r: ", ".join(f"{x:.3f} s" for x in r["replan_latency_s"]) or "-"),
)


def free_port() -> int:
    """A loopback TCP port free right now (the OS picks it)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def start_server(
    port: int, data_dir: Path, *, env: dict[str, str] | None = None, cwd: Path | None = None
) -> subprocess.Popen:
    """``agenticswarm serve`` in a subprocess on loopback ``port``, returned once /healthz answers."""
    env = {**os.environ, "AGENTICSWARM_DATA_DIR": str(data_dir), "AGENTICSWARM_LOG_LEVEL": "WARNING", **(env or {})}
    process = subprocess.Popen([sys.executable, "-m", "app.cli", "serve", "--host", "127.0.0.1", "--port", str(port)],
                               env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            if httpx.get(f"{base}/healthz", timeout=1).status_code == 200:
                return process
        except httpx.TransportError:
            time.sleep(0.1)
        if process.poll() is not None:
            raise AgenticSwarmError("the service did not start: " + (process.stderr.read().decode()[-500:]))
        if time.monotonic() > deadline:
            process.terminate()
            raise AgenticSwarmError("the service did not answer /healthz within 60 s")


def stop_server(process: subprocess.Popen, *, grace_s: float = 10.0) -> None:
    """Stop a :func:`start_server` process: terminate, and kill it if it has not exited after ``grace_s``."""
    process.terminate()
    try:
        process.wait(grace_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(grace_s)
    if process.stderr is not None:
        process.stderr.close()


def mission_request(loaded: LoadedScenario) -> tuple[dict, dict]:
    scenario = loaded.scenario
    if loaded.image_path is None or not scenario.instruction:
        raise AgenticSwarmError(f"scenario {scenario.name!r} needs image.png and an instruction for the demo")
    scene = {"name": scenario.name, "meters_per_pixel": scenario.meters_per_pixel}
    if scenario.georef is not None:
        scene["georef"] = scenario.georef.model_dump(mode="json")
    if loaded.semantic_map is not None:
        scene["semantic_map"] = loaded.semantic_map.model_dump(mode="json")
    data = {"instruction": scenario.instruction, "fleet": scenario.fleet.model_dump_json(),
            "scene": json.dumps(scene)}
    files = {"image": (loaded.image_path.name, loaded.image_path.read_bytes(), "image/png")}
    return data, files


def demo_key(data_dir: Path) -> str:
    """An operator key stored in ``data_dir`` for one demo run; returns its token."""
    from app.services.auth import AccessControl, Role
    from app.storage.security import open_security_store

    store = open_security_store(data_dir)
    try:
        _, token = AccessControl(store=store, configured=[]).create(
            name="demo", role=Role.operator, created_by="agenticswarm demo")
    finally:
        store.close()
    return token


def hold_energy_rate(tasks: list[dict]) -> float:
    """Battery fraction per second a simulated vehicle spends holding at a task: the scene's median
    service energy over service time (the energy model's task energy, spread over the hold)."""
    rates = sorted(t["service_energy"] / t["service_time_s"] for t in tasks if t.get("service_time_s"))
    return rates[len(rates) // 2] if rates else 0.0


def simulated_vehicles(loaded: LoadedScenario, tasks: list[dict], speedup: float):
    """One simulated MAVLink vehicle per UAV of the scene, PX4 and ArduPilot flavours alternating."""
    from app.fleet.sim import SimFleet

    if loaded.scenario.georef is None:
        raise AgenticSwarmError(f"scenario {loaded.scenario.name!r} has no georef: MAVSDK vehicles need one")
    return SimFleet.for_fleet(loaded.scenario.fleet, loaded.scenario.georef, flavours=("px4", "ardupilot"),
                              speedup=speedup, hold_energy_per_s=hold_energy_rate(tasks))


def _mission_time(message: dict) -> float:
    """Mission time [s] a stream message carries (telemetry frames carry it per UAV)."""
    times = [message.get("t") or 0.0, *(u.get("t") or 0.0 for u in message.get("uavs", []))]
    return max(t for t in times if isinstance(t, (int, float)))


def _physical_fault(sim, event) -> str | None:
    """On simulated vehicles a failure or a battery change is made to happen to the vehicle itself; the
    backend then notices it (no posted event)."""
    if sim is None or event.type not in ("uav_failure", "battery_update"):
        return None
    if event.type == "uav_failure":
        sim.stop_heartbeats(event.uav)
        return f"{event.uav}: heartbeat stopped (simulated radio loss)"
    sim.drop_battery(event.uav, event.battery)
    return f"{event.uav}: battery dropped to {event.battery:.2f} (simulated)"


async def _fly(base: str, mission_id: str, loaded: LoadedScenario, speedup: float, out, headers: dict,
               sim=None) -> dict:
    import websockets

    events = sorted(loaded.scenario.events, key=lambda e: e.t or 0.0)
    body: dict = {"backend": "emulator", "speedup": speedup}
    if sim is not None:
        body = {"backend": "mavsdk", "speedup": speedup,
                "vehicles": {u: c.model_dump(mode="json") for u, c in sim.connections().items()}}
    async with httpx.AsyncClient(base_url=base, timeout=60, headers=headers) as http:
        ws_url = base.replace("http", "ws") + f"/missions/{mission_id}/stream"
        async with websockets.connect(ws_url, max_size=None, additional_headers=headers) as ws:
            await ws.recv()  # the current state comes first
            started = time.monotonic()
            reply = await http.post(f"/missions/{mission_id}/execution", json=body)
            if reply.status_code != 202:
                raise AgenticSwarmError(f"POST /execution answered {reply.status_code}: {reply.text[:300]}")
            where = "the emulator" if sim is None else f"{len(sim.vehicles)} simulated MAVLink vehicles via MAVSDK"
            print(f"flying on {where} at {speedup:g}x; {len(events)} runtime events to inject", file=out)
            clock = 0.0  # on vehicles, mission time is what the service reports (it starts once they fly)
            while True:
                mission_t = (time.monotonic() - started) * speedup if sim is None else clock
                while events and (events[0].t or 0.0) <= mission_t:
                    fault = _physical_fault(sim, events[0])
                    if fault:
                        events.pop(0)
                        print(f"  t={mission_t:6.1f}s {fault}", file=out)
                        continue
                    event = events.pop(0).model_dump(mode="json", exclude_none=True, exclude={"t"})
                    answer = await http.post(f"/missions/{mission_id}/events", json=event)
                    outcome = answer.json().get("outcome", {}) if answer.status_code == 200 else {}
                    print(f"  t={mission_t:6.1f}s injected {event['type']} {event.get('uav', '')}".rstrip()
                          + (f": replanned in {outcome['latency_s']:.3f} s" if outcome.get("installed") else
                             f": {answer.status_code} {answer.text[:200]}"), file=out)
                try:
                    raw = await asyncio.wait_for(ws.recv(), 0.05)
                except TimeoutError:
                    continue
                message = json.loads(raw)
                clock = max(clock, _mission_time(message))
                if message["type"] == "task" and message["kind"] == "done":
                    print(f"  t={message['t']:6.1f}s {message['uav']} done {message['task']}", file=out)
                elif message["type"] == "vehicle":
                    print(f"  t={message['t']:6.1f}s vehicle {message['uav']} reports {message['kind']} "
                          f"({message['detail']})", file=out)
                elif message["type"] == "event" and message["event"].get("source") == "vehicle":
                    e = message["event"]
                    print(f"  t={e['applied_at_s']:6.1f}s replanned after {e['type']} {e['uav']} in "
                          f"{e['latency_s']:.3f} s", file=out)
                elif message["type"] in ("completed", "aborted", "end"):
                    break
        report = await http.get(f"/missions/{mission_id}/report")
        report.raise_for_status()
        return report.json()


def run_demo(name: str, *, speedup: float | None = None, keep_serving: bool = False, out=None,
             backend: str = "emulator") -> int:
    """Drive one built-in scene through the real service, on the emulator or (``backend="mavsdk"``) on
    simulated MAVLink vehicles the service reaches through MAVSDK; returns a process exit status."""
    out = out or sys.stdout  # looked up per call: a default bound at import would miss redirection
    speedup = speedup or (50.0 if backend == "emulator" else 10.0)
    root = next((p for p in (Path.cwd() / "scenarios", Path(__file__).resolve().parent.parent / "scenarios")
                 if p.is_dir()), Path.cwd() / "scenarios")
    if not (root / name / "scenario.json").is_file():
        available = sorted(p.name for p in root.iterdir() if (p / "scenario.json").is_file()) if root.is_dir() else []
        raise AgenticSwarmError(f"no built-in scenario {name!r}; available: {', '.join(available) or 'none'}")
    loaded = load_scenario(root / name)
    if backend == "mavsdk" and loaded.scenario.georef is None:  # vehicles need one: PX4 SITL's default home
        loaded.scenario.georef = SITL_HOME
        print(f"{name} has no georef: its origin is put at PX4 SITL's default home", file=out)
    data_dir = Path(tempfile.mkdtemp(prefix="agenticswarm-demo-"))
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    data_dir.mkdir(parents=True, exist_ok=True)
    token = demo_key(data_dir)
    headers = {"Authorization": f"Bearer {token}"}
    process = start_server(port, data_dir)
    try:
        print(f"service up at {base} (OpenAPI at {base}/docs), data in {data_dir}", file=out)
        print(f"operator key for this run: export AGENTICSWARM_TOKEN={token}", file=out)
        data, files = mission_request(loaded)
        print(f"POST /missions: {loaded.scenario.name}: {loaded.scenario.instruction!r}", file=out)
        reply = httpx.post(f"{base}/missions", data=data, files=files, timeout=120, headers=headers)
        if reply.status_code != 201:
            raise AgenticSwarmError(f"POST /missions answered {reply.status_code}: {reply.text[:300]}")
        mission = reply.json()
        plan = mission["plan"]
        print(f"planned {sum(len(r['tasks']) for r in plan['routes'])} of {len(mission['tasks'])} tasks on "
              f"{sum(1 for r in plan['routes'] if r['tasks'])} UAVs, makespan {plan['makespan_s']:.1f} s", file=out)
        for item in plan["deferred"]:
            print(f"  deferred {item['task']}: {item['reason']}", file=out)
        if backend == "mavsdk":
            with simulated_vehicles(loaded, mission["tasks"], speedup) as sim:
                report = asyncio.run(_fly(base, mission["id"], loaded, speedup, out, headers, sim))
        else:
            report = asyncio.run(_fly(base, mission["id"], loaded, speedup, out, headers))
        print(f"GET /missions/{mission['id']}/report:", file=out)
        for label, fmt in REPORT_FIELDS:
            print(f"  {label:<26} {fmt(report)}", file=out)
        if keep_serving:
            print(f"the service keeps running at {base}; Ctrl-C stops it", file=out)
            process.wait()
        return 0 if report.get("constraint_violations", 1) == 0 else 1
    finally:
        stop_server(process)
