"""Admission control for CPU work off the event loop: a fixed pool of worker threads, a bounded queue in
front of it (one more request is a 429 with ``Retry-After``) and a wall-clock deadline per request.

Threads cannot be killed, so the deadline is cooperative: the request gets its 503 on time, the work is
handed a :class:`Deadline` it checks between stages (and stops at the next one), and its result is
discarded. A slot is only freed when its thread really ends, so abandoned work still counts against the
pool and the queue stays honest.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

from app.errors import AgenticSwarmError

T = TypeVar("T")
WORKER_NICE = 10


class Busy(AgenticSwarmError):
    """Every worker is busy and the queue is full: try again after ``Retry-After`` seconds."""

    status_code = 429

    def __init__(self, message: str, *, retry_after_s: int, where: str | None = None) -> None:
        super().__init__(message, where=where)
        self.headers = {"Retry-After": str(retry_after_s)}


class DeadlineExceeded(AgenticSwarmError):
    """The work did not finish within its wall-clock deadline; it was told to stop and nothing was stored."""

    status_code = 503

    def __init__(self, message: str, *, where: str | None = None) -> None:
        super().__init__(message, where=where)
        self.headers = {"Retry-After": "5"}


class Deadline:
    """Handed to the work: :meth:`check` raises once the request's deadline passed or it was cancelled."""

    def __init__(self, seconds: float, *, setting: str) -> None:
        self.seconds, self.setting = seconds, setting
        self.ends = time.monotonic() + seconds
        self._cancelled = threading.Event()

    def cancel(self) -> None:
        self._cancelled.set()

    @property
    def expired(self) -> bool:
        return self._cancelled.is_set() or time.monotonic() > self.ends

    def check(self, stage: str = "") -> None:
        if self.expired:
            raise DeadlineExceeded(f"stopped{' at ' + stage if stage else ''}: over the {self.seconds:g} s deadline "
                                   f"({self.setting})", where="deadline")


def _lower_priority() -> None:
    """Worker threads run at a lower CPU priority than the event loop's thread (Linux: per-thread nice), so
    on a busy machine the loop answers /healthz and streams before the planners get the core."""
    with contextlib.suppress(AttributeError, OSError):
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), WORKER_NICE)


class Admission:
    """The admission count both pools share: ``workers`` running and up to ``queue`` waiting; one more is a 429
    whose ``Retry-After`` comes from the recent mean duration."""

    def __init__(self, name: str, workers: int, queue: int) -> None:
        self.name, self.workers, self.queue = name, workers, queue
        self._in_flight = 0  # queued + running (running includes abandoned work that has not stopped yet)
        self._lock = threading.Lock()
        self._mean_s = 1.0

    @property
    def in_flight(self) -> int:
        return self._in_flight

    def _retry_after(self) -> int:
        return max(1, math.ceil(self._mean_s * max(1, self._in_flight - self.workers + 1) / self.workers))

    def _admit(self) -> None:
        """Count one more request in, or refuse it with a 429 when the queue is full."""
        with self._lock:
            if self._in_flight >= self.workers + self.queue:
                raise Busy(f"the service is busy: {self._in_flight} {self.name} requests in progress or queued "
                           f"(limit {self.workers} running + {self.queue} queued); retry later",
                           retry_after_s=self._retry_after(), where=self.name)
            self._in_flight += 1

    def _release(self, started: float) -> None:
        """Count a request out; its duration joins the mean the next ``Retry-After`` is estimated from."""
        with self._lock:
            self._in_flight -= 1
            self._mean_s = 0.8 * self._mean_s + 0.2 * (time.monotonic() - started)


class WorkPool(Admission):
    """``workers`` threads and up to ``queue`` waiting requests; anything beyond is refused at once."""

    def __init__(self, name: str, *, workers: int, queue: int, deadline_s: float, setting: str,
                 context: object = None) -> None:
        super().__init__(name, workers, queue)
        self.context = context  # handed to run_job's jobs (a WorkerContext for planning)
        self.deadline_s, self.setting = deadline_s, setting
        self._executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix=f"agenticswarm-{name}",
                                            initializer=_lower_priority)
        self._deadlines: set[Deadline] = set()

    async def run(self, work: Callable[[Deadline], T], *, deadline_s: float | None = None) -> T:
        """``work(deadline)`` on a worker thread; 429 when the queue is full, 503 past the deadline."""
        self._admit()
        deadline = Deadline(deadline_s or self.deadline_s, setting=self.setting)
        self._deadlines.add(deadline)
        started = time.monotonic()

        def call() -> T:
            deadline.check("start")  # waited in the queue past the deadline: do not start at all
            return work(deadline)

        def release(_future: object) -> None:
            self._release(started)
            self._deadlines.discard(deadline)

        future = self._executor.submit(call)
        future.add_done_callback(release)
        wrapped = asyncio.wrap_future(future)
        # abandoned work still ends with a result or an error nobody awaits: consume it quietly
        wrapped.add_done_callback(lambda done: done.cancelled() or done.exception())
        try:
            return await asyncio.wait_for(asyncio.shield(wrapped), deadline.seconds)
        except TimeoutError:
            deadline.cancel()
            future.cancel()
            raise DeadlineExceeded(f"the {self.name} request took longer than its {deadline.seconds:g} s deadline "
                                   f"({self.setting}); it was stopped and nothing was stored", where="deadline"
                                   ) from None
        except asyncio.CancelledError:  # the client went away or the service is stopping
            deadline.cancel()
            future.cancel()
            raise

    async def start(self) -> None:
        """Nothing to start: threads are made on demand (the same interface as the process pool)."""

    async def run_job(self, job: Callable[..., T], *args: object, deadline_s: float | None = None) -> T:
        """``job(context, deadline, *args)`` on a worker thread of this process, ``context`` being
        :attr:`context` (what :class:`app.services.workers.ProcessPool` builds in each worker process)."""
        return await self.run(lambda deadline: job(self.context, deadline, *args), deadline_s=deadline_s)

    def shutdown(self) -> None:
        """Tell all running work to stop and drop what is queued (never waits for a thread)."""
        for deadline in list(self._deadlines):
            deadline.cancel()
        self._executor.shutdown(wait=False, cancel_futures=True)
