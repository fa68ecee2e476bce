"""``WS /missions/{id}/stream``: current state first, then telemetry (bounded rate), task and plan updates,
events and completion. A client that stops reading is disconnected (code 1013), never buffered forever.

The client authenticates at connect (viewer role): ``?token=``, ``Authorization: Bearer``, ``X-API-Key``,
or a ``bearer.<token>`` subprotocol offered beside ``agenticswarm`` (what a browser can send). A browser's
``Origin`` must be the service's own or one of CORS_ORIGINS. A refused connection (no or bad token, wrong
role, foreign origin, over the per-mission or per-key stream cap) is closed with 1008 (policy violation).
"""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from app.errors import AgenticSwarmError, NotFoundError
from app.routers.deps import MissionId
from app.services.auth import WS_SUBPROTOCOL, Principal, Role, origin_allowed, stream_token

router = APIRouter(tags=["stream"])
SEND_TIMEOUT_S = 10.0
TOO_SLOW = 1013  # "try again later": the client fell too far behind
POLICY = 1008  # policy violation: authentication, origin or a stream cap


def _principal(websocket: WebSocket) -> Principal:
    settings, access = websocket.app.state.settings, websocket.app.state.access
    headers = websocket.headers
    if not origin_allowed(headers.get("origin"), allowed=settings.cors_origins, host=headers.get("host")):
        raise PermissionError(f"origin {headers.get('origin')!r} is not allowed (AGENTICSWARM_CORS_ORIGINS)")
    token = stream_token(query=websocket.query_params.get("token"), subprotocols=websocket.scope.get("subprotocols", []),
                         authorization=headers.get("authorization"), api_key=headers.get("x-api-key"))
    client = websocket.client.host if websocket.client else None
    return access.authenticate(token, client_host=client, host_header=headers.get("host")).require(Role.viewer)


async def _refuse(websocket: WebSocket, code: int, reason: str) -> None:
    """Accept, then close with ``code``: the client sees the close code and reason, never any data."""
    subprotocol = WS_SUBPROTOCOL if WS_SUBPROTOCOL in websocket.scope.get("subprotocols", []) else None
    await websocket.accept(subprotocol=subprotocol)
    await websocket.close(code=code, reason=reason[:120])


@router.websocket("/missions/{mission_id}/stream")
async def mission_stream(websocket: WebSocket, mission_id: MissionId) -> None:
    service = websocket.app.state.missions
    try:
        principal = _principal(websocket)
        if principal.own_missions and not principal.may_see(service.owner_of(mission_id)):
            raise NotFoundError(f"no mission {mission_id!r} (GET /missions lists them)", where="mission_id")
        channel, sub = service.subscribe(mission_id, key=principal.key_id or principal.name)
    except NotFoundError as exc:
        await websocket.close(code=4404, reason=exc.message[:120])
        return
    except (AgenticSwarmError, PermissionError) as exc:
        await _refuse(websocket, POLICY, getattr(exc, "message", str(exc)))
        return
    await websocket.accept(
        subprotocol=WS_SUBPROTOCOL if WS_SUBPROTOCOL in websocket.scope.get("subprotocols", []) else None)
    gone = asyncio.Event()

    async def watch_client() -> None:  # notice a client that goes away while the mission is quiet
        with contextlib.suppress(WebSocketDisconnect, RuntimeError):
            while True:
                if (await websocket.receive())["type"] == "websocket.disconnect":
                    break
        gone.set()

    watcher = asyncio.create_task(watch_client())
    try:
        while not gone.is_set():
            getter = asyncio.ensure_future(sub.queue.get())
            closed = asyncio.ensure_future(sub.closed.wait())
            left = asyncio.ensure_future(gone.wait())
            done, pending = await asyncio.wait({getter, closed, left}, return_when=asyncio.FIRST_COMPLETED)
            for task in pending:
                task.cancel()
            if getter not in done:
                if sub.dropped:
                    await websocket.close(code=TOO_SLOW, reason="client too slow: stopped reading the stream")
                    return
                if gone.is_set():
                    return
                continue
            message = getter.result()
            if message.get("type") == "end":
                await websocket.close(code=1000, reason="mission finished")
                return
            await asyncio.wait_for(websocket.send_json(message), SEND_TIMEOUT_S)
            if sub.dropped:
                await websocket.close(code=TOO_SLOW, reason="client too slow: stopped reading the stream")
                return
    except TimeoutError:
        with contextlib.suppress(Exception):
            await websocket.close(code=TOO_SLOW, reason="client too slow: a send did not complete in time")
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        channel.unsubscribe(sub)
        watcher.cancel()
