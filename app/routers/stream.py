"""``WS /missions/{id}/stream``: current state first, then telemetry (bounded rate), task and plan updates,
events and completion. A client that stops reading is disconnected (code 1013), never buffered forever."""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from app.errors import NotFoundError
from app.routers.deps import MissionId

router = APIRouter(tags=["stream"])
SEND_TIMEOUT_S = 10.0
TOO_SLOW = 1013  # "try again later": the client fell too far behind


@router.websocket("/missions/{mission_id}/stream")
async def mission_stream(websocket: WebSocket, mission_id: MissionId) -> None:
    service = websocket.app.state.missions
    try:
        channel, sub = service.subscribe(mission_id)
    except NotFoundError as exc:
        await websocket.close(code=4404, reason=exc.message[:120])
        return
    await websocket.accept()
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
