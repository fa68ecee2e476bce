"""Fan-out of a mission's live messages to WebSocket subscribers, with bounded memory per client.

Each subscriber owns a bounded queue. Publishing never waits: a subscriber whose queue is full
is dropped (its socket is closed by the stream router) instead of being buffered forever.
Telemetry is coalesced: the newest sample per UAV is kept and flushed at most
``telemetry_hz`` times a second, so a fast emulator cannot flood slow networks.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

Message = dict[str, Any]


@dataclass(eq=False)
class Subscriber:
    queue: asyncio.Queue[Message]
    dropped: bool = False  # fell behind; the socket must be closed
    closed: asyncio.Event = field(default_factory=asyncio.Event)


class MissionChannel:
    """Live messages of one mission. Must be used from the event loop that owns it."""

    def __init__(self, *, queue_size: int, telemetry_hz: float, snapshot: Callable[[], Message]) -> None:
        self._queue_size = queue_size
        self._period = 1.0 / telemetry_hz
        self._snapshot = snapshot
        self._subscribers: set[Subscriber] = set()
        self._telemetry: dict[str, Message] = {}
        self._last_flush = 0.0
        self._flush_pending = False
        self.finished = False

    @property
    def subscribers(self) -> int:
        return len(self._subscribers)

    def subscribe(self) -> Subscriber:
        """A new subscriber whose queue starts with the current state (late joiners catch up)."""
        sub = Subscriber(asyncio.Queue(self._queue_size))
        sub.queue.put_nowait({"type": "state", **self._snapshot()})
        self._subscribers.add(sub)
        return sub

    def unsubscribe(self, sub: Subscriber) -> None:
        self._subscribers.discard(sub)
        sub.closed.set()

    def publish(self, message: Message) -> None:
        for sub in list(self._subscribers):
            try:
                sub.queue.put_nowait(message)
            except asyncio.QueueFull:
                sub.dropped = True
                self.unsubscribe(sub)

    def telemetry(self, uav: str, sample: Message) -> None:
        """Keep the newest sample of ``uav``; flush at the bounded rate."""
        self._telemetry[uav] = sample
        if self._flush_pending:
            return
        wait = self._last_flush + self._period - time.monotonic()
        if wait <= 0:
            self.flush_telemetry()
        else:
            self._flush_pending = True
            asyncio.get_running_loop().call_later(wait, self.flush_telemetry)

    def flush_telemetry(self) -> None:
        self._flush_pending = False
        if not self._telemetry:
            return
        self._last_flush = time.monotonic()
        samples, self._telemetry = self._telemetry, {}
        self.publish({"type": "telemetry", "uavs": list(samples.values())})

    def finish(self, message: Message) -> None:
        """Last message (completion or abort): flush telemetry, send it, then end every stream."""
        self.flush_telemetry()
        self.publish(message)
        self.finished = True
        for sub in list(self._subscribers):
            try:
                sub.queue.put_nowait({"type": "end"})
            except asyncio.QueueFull:
                sub.dropped = True
            self._subscribers.discard(sub)
