"""Issue 16 against a real ``agenticswarm serve``: refused WebSockets see close code 1008 on the wire, a client
that stops reading is closed by the ping timeout, a bind beyond loopback without a key refuses to start
with one line, and SIGTERM exits within its grace bound, planning worker processes included."""

from __future__ import annotations

import asyncio
import base64
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from app.demo import free_port, start_server
from tests.routers.conftest import API_KEYS, auth, running_server, yard_body

websockets = pytest.importorskip("websockets")
pytestmark = [pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


def test_refused_websockets_close_with_1008_and_a_client_that_stops_reading_is_closed(tmp_path):
    with running_server(tmp_path / "data", AGENTICSWARM_STREAM_PING_INTERVAL_S="0.5",
                        AGENTICSWARM_STREAM_PING_TIMEOUT_S="0.5") as base:
        mid = httpx.post(f"{base}/missions", json=yard_body(), headers=auth(), timeout=30).json()["id"]
        asyncio.run(refused_on_the_wire(base.replace("http", "ws") + f"/missions/{mid}/stream"))
        never_answers_a_ping(int(base.rsplit(":", 1)[1]), mid)


async def refused_on_the_wire(url: str) -> None:
    for kwargs in ({}, {"additional_headers": {"Authorization": "Bearer wrong"}},
                   {"additional_headers": {**auth("viewer"), "Origin": "http://evil.example"}}):
        async with websockets.connect(url, **kwargs) as ws:
            with pytest.raises(websockets.ConnectionClosed) as closed:
                await asyncio.wait_for(ws.recv(), 10)
        assert closed.value.rcvd.code == 1008, kwargs
    async with websockets.connect(f"{url}?token={auth('viewer')['Authorization'][7:]}") as ws:
        assert '"state"' in await asyncio.wait_for(ws.recv(), 10)


def never_answers_a_ping(port: int, mid: str) -> None:
    """A raw socket that completes the handshake and then never answers a ping is dropped by the server."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f"GET /missions/{mid}/stream HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                  f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                  f"Authorization: {auth('viewer')['Authorization']}\r\n\r\n").encode())
    assert b" 101 " in sock.recv(4096)
    started = time.monotonic()
    while time.monotonic() - started < 10:  # read what comes (state, pings) but never answer a ping
        if not sock.recv(65536):
            break
    assert time.monotonic() - started < 5, "the server kept a non-answering client"
    sock.close()


def test_binding_beyond_loopback_without_a_key_refuses_to_start(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "AGENTICSWARM_API_KEYS"}
    env["AGENTICSWARM_DATA_DIR"] = str(tmp_path / "data")
    result = subprocess.run([sys.executable, "-m", "app.cli", "serve", "--host", "0.0.0.0", "--port",
                             str(free_port())], env=env, cwd=ROOT, capture_output=True, text=True, timeout=60,
                            check=False)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "without an API key" in lines[0]


def test_a_cli_key_is_accepted_and_sigterm_drains_within_the_grace_bound(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "AGENTICSWARM_API_KEYS"}
    env["AGENTICSWARM_DATA_DIR"] = str(tmp_path / "data")
    made = subprocess.run([sys.executable, "-m", "app.cli", "keys", "create", "--role", "viewer", "--name", "ci"],
                          env=env, cwd=ROOT, capture_output=True, text=True, timeout=60, check=True)
    token = made.stdout.strip()
    assert token.startswith("as_") and token not in made.stderr
    port = free_port()
    process = start_server(port, tmp_path / "data", cwd=ROOT, env={"AGENTICSWARM_API_KEYS": json.dumps(API_KEYS),
                                                                  "AGENTICSWARM_SHUTDOWN_GRACE_S": "2"})
    base = f"http://127.0.0.1:{port}"
    try:
        assert httpx.get(f"{base}/missions", timeout=10).status_code == 401
        assert httpx.get(f"{base}/missions", headers={"X-API-Key": token}, timeout=10).status_code == 200
        assert httpx.post(f"{base}/missions", json=yard_body(), headers={"X-API-Key": token},
                          timeout=10).status_code == 403
        mid = httpx.post(f"{base}/missions", json=yard_body(), headers=auth(), timeout=30).json()["id"]
        assert httpx.post(f"{base}/missions/{mid}/execution", json={"speedup": 1}, headers=auth(),
                          timeout=30).status_code == 202
        hung = socket.create_connection(("127.0.0.1", port))  # a request whose body never arrives
        hung.sendall(b"POST /missions HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                     b"Content-Length: 100\r\n\r\n")
        started = time.monotonic()
        process.send_signal(signal.SIGTERM)
        process.wait(30)
        assert time.monotonic() - started < 8  # grace 2 s for requests + at most 2 s for the runs, with margin
        hung.close()
    finally:
        if process.poll() is None:
            process.kill()


def _descendants(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        for task in Path(f"/proc/{todo.pop()}/task").iterdir():
            children = [int(c) for c in (task / "children").read_text().split()]
            found.extend(children)
            todo.extend(children)
    return found


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False



def test_sigterm_during_a_plan_stops_its_worker_processes_within_the_bound(tmp_path):
    """The default server plans in worker processes; SIGTERM while one is planning (a 30 s solver limit)
    ends the server and every process it started within the bound, and the plan is never stored."""
    from app.storage.sqlite import open_repository

    port = free_port()
    process = start_server(port, tmp_path / "data", cwd=ROOT, env={
        "AGENTICSWARM_API_KEYS": json.dumps(API_KEYS), "AGENTICSWARM_SHUTDOWN_GRACE_S": "2",
        "AGENTICSWARM_SOLVER_STOP": "time", "AGENTICSWARM_SOLVER_TIME_LIMIT_S": "30",
        "AGENTICSWARM_SOLVER_TIME_PER_TASK_S": "20", "AGENTICSWARM_SOLVER_PYVRP_MIN_TASKS": "0"})
    base = f"http://127.0.0.1:{port}"
    slow = subprocess.Popen([sys.executable, "-c", (
        "import httpx, json, sys\n"
        "try: httpx.post(sys.argv[1], json=json.loads(sys.argv[2]), headers=json.loads(sys.argv[3]), timeout=60)\n"
        "except httpx.TransportError: pass"), f"{base}/missions", json.dumps(yard_body()), json.dumps(auth())])
    try:
        ends = time.monotonic() + 20
        children: list[int] = []
        while time.monotonic() < ends and len(children) < 5:  # the fork server, 2 planners, 2 renderers
            time.sleep(0.2)
            children = _descendants(process.pid)
        assert len(children) >= 5, children
        time.sleep(2.0)  # the plan is in its 30 s solver search by now
        started = time.monotonic()
        process.send_signal(signal.SIGTERM)
        process.wait(30)
        assert time.monotonic() - started < 8  # grace 2 s for the request + 2 s for the workers, with margin
        while [p for p in children if _running(p)] and time.monotonic() - started < 8:
            time.sleep(0.1)  # the fork server exits once the server's end of its pipe is closed
        assert [p for p in children if _running(p)] == []  # 3.9 s after SIGTERM when measured
        slow.wait(30)
    finally:
        if process.poll() is None:
            process.kill()
        if slow.poll() is None:
            slow.kill()
    store = open_repository(tmp_path / "data")
    try:
        assert store.list(limit=10) == []
    finally:
        store.close()
