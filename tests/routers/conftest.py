"""API fixtures: an app on a temporary data directory, driven through httpx + ASGITransport, with
authentication on: one configured key per role (``TOKENS``); the ``api`` client sends the operator's."""

from __future__ import annotations

import copy
import json
from collections.abc import AsyncIterator, Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest

from app.config import Settings
from app.demo import free_port, start_server, stop_server
from app.main import create_app
from app.routers.examples import YARD_FLEET, YARD_MAP, YARD_TASKS
from app.services.auth import sha256_hex

#: a fixed token per role (test-only secrets); settings keep only their SHA-256
TOKENS = {role: f"as_cfg_test-{role}-token-0123456789abcdef" for role in ("viewer", "operator", "admin")}
API_KEYS = [{"name": f"test-{role}", "role": role, "sha256": sha256_hex(token)} for role, token in TOKENS.items()]


def auth(role: str = "operator") -> dict[str, str]:
    """Request headers carrying ``role``'s key."""
    return {"Authorization": f"Bearer {TOKENS[role]}"}


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


def service_settings(data_dir: Path, **overrides) -> Settings:
    """Fast, deterministic settings for API tests (short solver limits, small upload limit)."""
    values = dict(data_dir=data_dir, solver_time_limit_s=0.3, replan_time_limit_s=0.2, solver_deterministic=True,
                  max_upload_bytes=2_000_000, log_json=True, log_level="WARNING", api_keys=API_KEYS,
                  planning_workers="thread")  # in-process: tests may patch the pipeline; process mode has its own
    values.update(overrides)
    return Settings(**values)


def yard_body(**changes) -> dict:
    """The /docs example: a 60 m x 40 m yard, one building, two people, two camera UAVs."""
    body = {"name": "yard", "meters_per_pixel": 0.2, "fleet": copy.deepcopy(YARD_FLEET),
            "semantic_map": copy.deepcopy(YARD_MAP), "tasks": copy.deepcopy(YARD_TASKS),
            "georef": {"lat": 47.3977, "lon": 8.5456, "alt_m": 488.0, "heading_deg": 0}}
    body.update(changes)
    return body


class Service:
    """An app whose lifespan is running, with a client bound to it."""

    def __init__(self, app, client: httpx.AsyncClient) -> None:
        self.app, self.client = app, client


async def start(settings: Settings, role: str | None = "operator") -> tuple:
    """A started app and a client sending ``role``'s key (None: no key)."""
    app = create_app(settings)
    lifespan = app.router.lifespan_context(app)
    await lifespan.__aenter__()
    client = httpx.AsyncClient(transport=httpx.ASGITransport(app=app), base_url="http://test", timeout=30,
                               headers=auth(role) if role else None)
    return app, lifespan, client


@pytest.fixture
async def api(tmp_path: Path) -> AsyncIterator[httpx.AsyncClient]:
    _app, lifespan, client = await start(service_settings(tmp_path / "data"))
    try:
        yield client
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


@pytest.fixture
async def planned(api: httpx.AsyncClient) -> dict:
    """A planned yard mission (POST /missions response)."""
    response = await api.post("/missions", json=yard_body())
    assert response.status_code == 201, response.text
    return response.json()


@contextmanager
def running_server(data_dir: Path, **env: str) -> Iterator[str]:
    """``agenticswarm serve`` in a subprocess on a free loopback port, with the test keys; yields its base URL
    (send ``auth(role)`` headers)."""
    port = free_port()
    process = start_server(port, data_dir, cwd=Path(__file__).resolve().parents[2],
                           env={"AGENTICSWARM_SOLVER_TIME_LIMIT_S": "0.3", "AGENTICSWARM_REPLAN_TIME_LIMIT_S": "0.2",
                                "AGENTICSWARM_API_KEYS": json.dumps(API_KEYS), **env})
    base = f"http://127.0.0.1:{port}"
    try:
        yield base
    finally:
        stop_server(process)
