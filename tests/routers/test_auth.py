"""Authentication and authorization (issue 16): every operation in the OpenAPI schema (read from
``app.openapi()``, never listed by hand) refuses a missing key (401) and a lower role (403); stored keys
rotate and revoke; a key limited to its own missions sees no other; every state-changing request is in
the audit log; a browser's simple cross-site request never changes anything."""

from __future__ import annotations

import httpx
import pytest

from app.services.auth import Role
from tests.routers.conftest import auth, service_settings, start, yard_body

pytestmark = pytest.mark.anyio
OPEN = {("get", "/healthz")}  # liveness stays open (and says nothing sensitive)


def operations(schema: dict) -> list[tuple[str, str, Role | None]]:
    """(method, path, role the operation needs or None) for every operation in the schema."""
    found = []
    for path, item in schema["paths"].items():
        for method, operation in item.items():
            scopes = {scope for requirement in operation.get("security", []) for values in requirement.values()
                      for scope in values}
            found.append((method, path, max((Role(s) for s in scopes), key=lambda r: r.rank) if scopes else None))
    return found


def url(path: str, mission_id: str) -> str:
    return path.replace("{mission_id}", mission_id).replace("{uav}", "Cam_1").replace("{key_id}", "0123abcd")


async def call(client: httpx.AsyncClient, method: str, path: str, headers: dict | None = None) -> httpx.Response:
    body = {"json": {}} if method in ("post", "put", "patch") else {}
    return await client.request(method.upper(), path, headers=headers, **body)


async def test_every_operation_needs_a_key_and_its_role(api, planned):
    """Property: no operation but /healthz answers without a key; none answers a lower role; each answers its
    own role (the role is the security scope the schema declares)."""
    schema = api._transport.app.openapi()  # the app's own schema, as served at /openapi.json
    ops = operations(schema)
    assert len(ops) >= 15 and {(m, p) for m, p, role in ops if role is None} == OPEN
    anonymous = httpx.AsyncClient(transport=api._transport, base_url="http://test")
    for method, path, role in ops:
        if role is None:
            continue
        target = url(path, planned["id"])
        for headers in (None, {"Authorization": "Bearer as_nope_wrong"}, {"X-API-Key": "wrong"}):
            response = await call(anonymous, method, target, headers)
            assert response.status_code == 401, (method, path, headers, response.text)
            assert response.headers["www-authenticate"].startswith("Bearer")
        for lower in (r for r in Role if r.rank < role.rank):
            response = await call(anonymous, method, target, auth(lower.value))
            assert response.status_code == 403, (method, path, lower, response.text)
            assert role.value in response.json()["detail"]
    for method, path, role in ops:  # last: some of these change state (abort, revoke)
        if role is not None:
            response = await call(anonymous, method, url(path, planned["id"]), {"X-API-Key": auth_token(role)})
            assert response.status_code not in (401, 403), (method, path, response.text)
    await anonymous.aclose()


def auth_token(role: Role) -> str:
    return auth(role.value)["Authorization"].removeprefix("Bearer ")


async def test_healthz_is_open_and_reveals_nothing(api):
    response = await httpx.AsyncClient(transport=api._transport, base_url="http://test").get("/healthz")
    assert response.status_code == 200
    assert set(response.json()) == {"status", "version", "store", "perception", "interpreter"}


async def test_stored_keys_rotate_and_revoke(api):
    admin = auth("admin")
    first = await api.post("/admin/keys", json={"name": "ops", "role": "operator"}, headers=admin)
    assert first.status_code == 201, first.text
    second = (await api.post("/admin/keys", json={"name": "ops", "role": "operator"}, headers=admin)).json()
    listed = (await api.get("/admin/keys", headers=admin)).json()
    assert {k["id"] for k in listed} == {first.json()["id"], second["id"]} and "token" not in listed[0]
    for token in (first.json()["token"], second["token"]):
        created = await api.post("/missions", json=yard_body(), headers={"Authorization": f"Bearer {token}"})
        assert created.status_code == 201 and created.json()["owner"] == "ops"
    assert (await api.delete(f"/admin/keys/{first.json()['id']}", headers=admin)).json()["revoked_at"]
    revoked = await api.get("/missions", headers={"X-API-Key": first.json()["token"]})
    assert revoked.status_code == 401
    assert (await api.get("/missions", headers={"X-API-Key": second["token"]})).status_code == 200
    tampered = second["token"][:-2] + ("AA" if not second["token"].endswith("AA") else "BB")
    assert (await api.get("/missions", headers={"X-API-Key": tampered})).status_code == 401


async def test_a_key_limited_to_its_own_missions_sees_no_other(api, planned):
    admin = auth("admin")
    key = (await api.post("/admin/keys", json={"name": "contractor", "role": "operator", "own_missions": True},
                          headers=admin)).json()
    mine = {"Authorization": f"Bearer {key['token']}"}
    own = (await api.post("/missions", json=yard_body(), headers=mine)).json()
    assert [m["id"] for m in (await api.get("/missions", headers=mine)).json()] == [own["id"]]
    for path in ("", "/report", "/events", "/overlay.png", "/export/geojson"):
        assert (await api.get(f"/missions/{planned['id']}{path}", headers=mine)).status_code == 404, path
    assert (await api.post(f"/missions/{planned['id']}/abort", json={}, headers=mine)).status_code == 404
    assert (await api.get(f"/missions/{own['id']}", headers=mine)).status_code == 200
    assert len((await api.get("/missions")).json()) == 2  # an unlimited key sees both


async def test_audit_log_and_who_posted_each_event(api, planned):
    mid = planned["id"]
    assert (await api.post(f"/missions/{mid}/execution", json={"speedup": 1})).status_code == 202
    event = await api.post(f"/missions/{mid}/events", json={"type": "uav_failure", "uav": "Cam_1"},
                           headers={**auth("operator"), "X-Request-ID": "req-42"})
    assert event.status_code == 200 and event.headers["x-request-id"] == "req-42"
    assert (await api.post(f"/missions/{mid}/abort", json={}, headers={"Authorization": "Bearer bad"})
            ).status_code == 401
    assert (await api.post(f"/missions/{mid}/abort", json={})).status_code == 200
    events = (await api.get(f"/missions/{mid}/events")).json()
    assert [(e["event"]["type"], e["principal"]) for e in events] == [("uav_failure", "test-operator")]
    audit = (await api.get(f"/admin/audit?mission_id={mid}", headers=auth("admin"))).json()
    rows = [(a["method"], a["path"].rsplit("/", 1)[-1], a["principal"], a["status"]) for a in reversed(audit)]
    assert rows == [("POST", "execution", "test-operator", 202), ("POST", "events", "test-operator", 200),
                    ("POST", "abort", None, 401), ("POST", "abort", "test-operator", 200)]
    assert audit[2]["request_id"] == "req-42" and audit[0]["client"].startswith("127.0.0.1")
    assert (await api.get("/admin/audit", headers=auth("admin"))).json()[-1]["path"] == "/missions"


async def test_simple_cross_site_requests_change_nothing(api, planned):
    """A web page can make a browser send text/plain, form or bodyless POSTs without a preflight: all refused."""
    mid = planned["id"]
    for kwargs in ({"content": b'{"speedup": 1}', "headers": {"content-type": "text/plain"}},
                   {"data": {"speedup": "1"}}, {}):
        response = await api.post(f"/missions/{mid}/execution", **kwargs)
        assert response.status_code == 415, (kwargs, response.text)
    assert (await api.post(f"/missions/{mid}/abort")).status_code == 415
    foreign = await api.post(f"/missions/{mid}/abort", json={}, headers={"Origin": "http://evil.example"})
    assert foreign.status_code == 403
    assert (await api.get(f"/missions/{mid}")).json()["status"] == "planned"
    own_page = await api.post(f"/missions/{mid}/abort", json={}, headers={"Origin": "http://test"})
    assert own_page.status_code == 200  # the service's own /docs page


async def test_without_keys_only_loopback_clients_are_served(tmp_path):
    app, lifespan, client = await start(service_settings(tmp_path / "data", api_keys=[]), role=None)
    client.base_url = "http://127.0.0.1:8000"
    try:
        assert (await client.post("/missions", json=yard_body())).status_code == 201  # loopback: anonymous admin
        rebound = await client.get("/missions", headers={"Host": "evil.example:8000"})  # DNS rebinding
        assert rebound.status_code == 401 and "Host" in rebound.json()["detail"]
        remote = httpx.AsyncClient(transport=httpx.ASGITransport(app=app, client=("203.0.113.7", 5000)),
                                   base_url="http://127.0.0.1:8000")
        response = await remote.get("/missions")
        assert response.status_code == 401 and "loopback" in response.json()["detail"]
        await remote.aclose()
        key = (await client.post("/admin/keys", json={"name": "first", "role": "admin"})).json()
        assert (await client.get("/missions")).status_code == 401  # the first key turns authentication on
        assert (await client.get("/missions", headers={"X-API-Key": key["token"]})).status_code == 200
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)
