"""Fan-out of a mission's live messages to WebSocket subscribers, with bounded memory per client.

Each subscriber owns a bounded queue. Publishing never waits: a subscriber whose queue is full
is dropped (its socket is closed by the stream router) instead of being buffered forever.
Telemetry is coalesced: the newest sample per UAV is kept and flushed at most
``telemetry_hz`` times a second, so a fast emulator cannot flood slow networks.

Subscribers are capped per mission (``max_subscribers``) and per API key (a :class:`StreamQuota` shared by
every channel); a subscription over either cap is refused with :class:`StreamLimitError`.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from app.errors import AgenticSwarmError

Message = dict[str, Any]


class StreamLimitError(AgenticSwarmError):
    """Too many live streams for this mission or this key."""

    status_code = 429


class StreamQuota:
    """Live subscriptions per key (API key id, or the anonymous caller), across all missions."""

    def __init__(self, per_key: int) -> None:
        self.per_key = per_key
        self._open: dict[str, int] = {}

    def check(self, key: str) -> None:
        """Raise StreamLimitError when ``key`` is at its cap (cheap: before anything is loaded for it)."""
        if self._open.get(key, 0) >= self.per_key:
            raise StreamLimitError(f"this key already has {self.per_key} open streams "
                                   "(AGENTICSWARM_STREAM_MAX_PER_KEY); close one first", where="stream")

    def acquire(self, key: str) -> None:
        self.check(key)
        self._open[key] = self._open.get(key, 0) + 1

    def release(self, key: str) -> None:
        left = self._open.get(key, 0) - 1
        if left > 0:
            self._open[key] = left
        else:
            self._open.pop(key, None)

    def open_streams(self, key: str) -> int:
        return self._open.get(key, 0)


@dataclass(eq=False)
class Subscriber:
    queue: asyncio.Queue[Message]
    dropped: bool = False  # fell behind; the socket must be closed
    closed: asyncio.Event = field(default_factory=asyncio.Event)
    key: str | None = None  # whose quota it counts against (released once, on unsubscribe)


class MissionChannel:
    """Live messages of one mission. Must be used from the event loop that owns it."""

    def __init__(self, *, queue_size: int, telemetry_hz: float, snapshot: Callable[[], Message],
                 max_subscribers: int = 1_000_000, quota: StreamQuota | None = None) -> None:
        self._queue_size = queue_size
        self._max_subscribers = max_subscribers
        self._quota = quota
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

    def subscribe(self, key: str | None = None) -> Subscriber:
        """A new subscriber whose queue starts with the current state (late joiners catch up); refused
        (StreamLimitError) over the per-mission or the per-key cap."""
        if len(self._subscribers) >= self._max_subscribers:
            raise StreamLimitError(f"this mission already has {self._max_subscribers} open streams "
                                   "(AGENTICSWARM_STREAM_MAX_PER_MISSION)", where="stream")
        if self._quota is not None and key is not None:
            self._quota.acquire(key)
        sub = Subscriber(asyncio.Queue(self._queue_size), key=key if self._quota is not None else None)
        try:
            sub.queue.put_nowait({"type": "state", **self._snapshot()})
        except BaseException:
            self._release(sub)
            raise
        self._subscribers.add(sub)
        return sub

    def _release(self, sub: Subscriber) -> None:
        if sub.key is not None and self._quota is not None:
            self._quota.release(sub.key)
            sub.key = None

    def unsubscribe(self, sub: Subscriber) -> None:
        self._subscribers.discard(sub)
        self._release(sub)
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
