"""The WebSocket stream authenticates at connect and checks the browser's Origin (issue 16): a refused
connection is closed with 1008 (policy violation) before any data; streams are capped per mission and
per key."""

from __future__ import annotations

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.main import create_app
from tests.routers.conftest import TOKENS, auth, service_settings, yard_body

POLICY = 1008


@pytest.fixture
def client(tmp_path):
    app = create_app(service_settings(tmp_path / "data", cors_origins=["http://console.example"],
                                      stream_max_per_mission=3, stream_max_per_key=2))
    with TestClient(app, base_url="http://testserver") as test_client:
        yield test_client


@pytest.fixture
def mission_id(client) -> str:
    response = client.post("/missions", json=yard_body(), headers=auth("operator"))
    assert response.status_code == 201, response.text
    return response.json()["id"]


def closed_with(client: TestClient, path: str, **kwargs) -> int:
    with pytest.raises(WebSocketDisconnect) as closed, client.websocket_connect(path, **kwargs) as ws:
        ws.receive_json()
    return closed.value.code


@pytest.mark.parametrize(("how", "kwargs"), [
    ("no token", {}),
    ("wrong token", {"headers": {"Authorization": "Bearer as_x_wrong"}}),
    ("wrong query token", {"params": {"token": "nope"}}),
    ("foreign origin", {"headers": {**auth("viewer"), "Origin": "http://evil.example"}}),
])
def test_refused_connections_close_with_1008(client, mission_id, how, kwargs):
    path = f"/missions/{mission_id}/stream"
    if "params" in kwargs:
        path += f"?token={kwargs.pop('params')['token']}"
    assert closed_with(client, path, **kwargs) == POLICY, how


@pytest.mark.parametrize(("how", "path_suffix", "kwargs"), [
    ("bearer header", "", {"headers": auth("viewer")}),
    ("x-api-key header", "", {"headers": {"X-API-Key": TOKENS["viewer"]}}),
    ("query token", f"?token={TOKENS['viewer']}", {}),
    ("subprotocol, allowed origin", "", {"subprotocols": ["agenticswarm", f"bearer.{TOKENS['viewer']}"],
                                         "headers": {"Origin": "http://console.example"}}),
])
def test_a_valid_token_streams_the_state(client, mission_id, how, path_suffix, kwargs):
    with client.websocket_connect(f"/missions/{mission_id}/stream{path_suffix}", **kwargs) as ws:
        assert ws.receive_json()["type"] == "state", how
        if "subprotocols" in kwargs:
            assert ws.accepted_subprotocol == "agenticswarm"  # never the token


def test_streams_are_capped_per_key_and_per_mission(client, mission_id):
    path = f"/missions/{mission_id}/stream"
    with client.websocket_connect(path, headers=auth("viewer")) as a, \
            client.websocket_connect(path, headers=auth("viewer")) as b:
        a.receive_json(), b.receive_json()
        assert closed_with(client, path, headers=auth("viewer")) == POLICY  # a third for the same key
        with client.websocket_connect(path, headers=auth("operator")) as c:  # another key: within the mission cap
            c.receive_json()
            assert closed_with(client, path, headers=auth("admin")) == POLICY  # a fourth on the mission
    with client.websocket_connect(path, headers=auth("viewer")) as again:  # closing frees the slots
        assert again.receive_json()["type"] == "state"
