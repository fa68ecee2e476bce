"""The api_docs policy for /openapi.json, /docs and /redoc: viewer (default), public, off."""

from __future__ import annotations

import pytest

from tests.routers.conftest import auth, service_settings, start

pytestmark = pytest.mark.anyio
DOCS = ("/openapi.json", "/docs", "/redoc")


async def statuses(tmp_path, policy: str | None, headers: dict | None, **overrides) -> list[int]:
    values = {"api_docs": policy} if policy else {}
    _app, lifespan, client = await start(service_settings(tmp_path / "data", **values, **overrides), role=None)
    try:
        return [(await client.get(path, headers=headers)).status_code for path in DOCS]
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)


async def test_by_default_the_docs_need_a_key_when_keys_are_configured(tmp_path):
    """No key: 401 like every other read; any role's key (viewer included) opens all three."""
    assert await statuses(tmp_path, None, None) == [401, 401, 401]
    assert await statuses(tmp_path, None, {"Authorization": "Bearer as_nope_nope"}) == [401, 401, 401]
    assert await statuses(tmp_path, None, auth("viewer")) == [200, 200, 200]


async def test_without_keys_the_loopback_only_service_serves_them(tmp_path):
    """(A loopback client addressed to a loopback host, as the open mode requires.)"""
    assert await statuses(tmp_path, "viewer", {"Host": "127.0.0.1"}, api_keys=[]) == [200, 200, 200]


async def test_public_and_off(tmp_path):
    assert await statuses(tmp_path, "public", None) == [200, 200, 200]
    assert await statuses(tmp_path, "off", auth("admin")) == [404, 404, 404]


async def test_the_served_schema_is_the_apps_own(tmp_path):
    app, lifespan, client = await start(service_settings(tmp_path / "data"), role="viewer")
    try:
        served = (await client.get("/openapi.json")).json()
        assert served == app.openapi() and "/missions" in served["paths"]
        assert "/openapi.json" not in served["paths"] and "/docs" not in served["paths"]
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)
