"""Planning in worker processes: a fixed set of processes, a bounded queue in front of them (one more request
is a 429 with ``Retry-After``) and a wall-clock deadline per request that really stops the work.

Why processes: planning (grounding, A*, OR-Tools, PyVRP) is Python code that holds the GIL; on threads of the
server process it delays the event loop, so /healthz and streams stall behind it. A worker process has its
own interpreter: the loop only pickles the request in and the result out.

Each worker is started from a ``forkserver`` (or ``spawn``) context, never by forking the server (which has
threads, sockets and an event loop), builds its backends once (perception, interpreter) and then answers one
job at a time over a pipe. A job is a module-level function ``job(context, deadline, *args)``: picklable by
reference; its arguments and result are plain data (pydantic models, dataclasses, bytes). Past its deadline,
or when its client hangs up, the job's worker is killed and a new one takes its place: the work stops at
once, whatever it was doing. Errors the job raises on purpose (``AgenticSwarmError``) come back as the same
error family with the same message; anything else is logged in the worker and answered as a generic 500.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import json
import logging
import multiprocessing
import os
import signal
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any, TypeVar

from app import errors
from app.config import Settings
from app.errors import AgenticSwarmError
from app.services.admission import Admission, Busy, Deadline, DeadlineExceeded
from app.services.backends import Backends, build_backends

T = TypeVar("T")
log = logging.getLogger("agenticswarm.workers")
#: modules the fork server imports once, so each new worker starts with them loaded (shared pages)
PRELOAD = ["app.services.mission_inputs", "app.services.backends", "app.services.images"]
KILL_GRACE_S = 1.0


@dataclass
class WorkerContext:
    """What every job receives: the service's settings and the backends built in this process."""

    settings: Settings
    backends: Backends


class WorkerCrashed(AgenticSwarmError):
    """A worker process died while working (killed by the OS, out of memory, a crash in native code)."""

    status_code = 500


# --- inside the worker process -----------------------------------------------------------


def _die_with_parent() -> None:
    """Linux: the kernel kills this worker when the server process dies (even by SIGKILL)."""
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def _error_message(exc: BaseException) -> tuple[str, str, str, str | None, dict | None]:
    """An app error as plain data (exceptions with keyword-only arguments do not unpickle reliably)."""
    if isinstance(exc, AgenticSwarmError):
        return ("error", type(exc).__name__, exc.message, exc.where, getattr(exc, "headers", None))
    return ("error", "WorkerError", f"the planning worker failed ({type(exc).__name__}; logged on the server)",
            None, None)


class _JsonLines(logging.Formatter):
    """The server's log shape (one JSON object per line), with the worker's pid."""

    def format(self, record: logging.LogRecord) -> str:
        entry = {"ts": round(record.created, 3), "level": record.levelname, "logger": record.name,
                 "msg": record.getMessage(), "worker_pid": os.getpid()}
        entry.update({k: v for k, v in record.__dict__.items() if k not in _STANDARD})
        if record.exc_info:
            entry["exc"] = self.formatException(record.exc_info)
        return json.dumps(entry, default=str)


_STANDARD = set(logging.makeLogRecord({}).__dict__) | {"message", "asctime"}


def worker_main(conn: Connection, settings: Settings, with_backends: bool = True) -> None:
    """A worker's whole life: build the backends (if its jobs need them), then run one job per message until
    the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C on the terminal is the server's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()
    with contextlib.suppress(OSError):  # the server's event loop (health, streams) comes first on a busy machine
        os.nice(settings.planning_nice)
    handler = logging.StreamHandler()
    if settings.log_json:
        handler.setFormatter(_JsonLines())
    root = logging.getLogger("agenticswarm")
    root.handlers[:] = [handler]
    root.setLevel(settings.log_level.upper())
    root.propagate = False
    context = WorkerContext(settings=settings, backends=build_backends(settings) if with_backends else Backends())
    while True:
        try:
            job, args, seconds, setting = conn.recv()
        except (EOFError, OSError, KeyboardInterrupt):
            return
        try:
            reply: tuple = ("ok", job(context, Deadline(seconds, setting=setting), *args))
        except Exception as exc:
            if not isinstance(exc, AgenticSwarmError):
                log.exception("planning job failed", extra={"job": getattr(job, "__name__", "?")})
            reply = _error_message(exc)
        try:
            conn.send(reply)
        except (OSError, ValueError):
            return  # the server went away
        except Exception as exc:
            log.exception("planning result could not be sent")
            with contextlib.suppress(OSError, ValueError):
                conn.send(_error_message(exc))


def _rebuild_error(reply: tuple) -> AgenticSwarmError:
    _, family, message, where, headers = reply
    cls = getattr(errors, family, None)
    if not (isinstance(cls, type) and issubclass(cls, AgenticSwarmError)):
        from app.services import admission  # Busy, DeadlineExceeded: defined there

        cls = getattr(admission, family, None)
    if not (isinstance(cls, type) and issubclass(cls, AgenticSwarmError)):
        cls = WorkerCrashed
    error = cls.__new__(cls)
    AgenticSwarmError.__init__(error, message, where=where)
    if headers:
        error.headers = headers
    return error


# --- in the server -----------------------------------------------------------------------


class _Worker:
    def __init__(self, process: multiprocessing.process.BaseProcess, conn: Connection) -> None:
        self.process, self.conn = process, conn


class ProcessPool(Admission):
    """``workers`` processes and up to ``queue`` waiting requests; anything beyond is refused at once."""

    def __init__(self, name: str, *, workers: int, queue: int, deadline_s: float, setting: str,
                 settings: Settings, start_method: str = "forkserver", with_backends: bool = True) -> None:
        super().__init__(name, workers, queue)
        self.deadline_s, self.setting = deadline_s, setting
        self._settings, self._with_backends = settings, with_backends
        self._context = multiprocessing.get_context(start_method)
        if start_method == "forkserver":
            self._context.set_forkserver_preload(PRELOAD)
        # waiter threads block in recv() so the event loop never does (twice the workers: one may still wait
        # for a worker being killed)
        self._waiters = ThreadPoolExecutor(max_workers=2 * workers, thread_name_prefix=f"agenticswarm-{name}-wait")
        self._idle: asyncio.Queue[_Worker] | None = None
        self._all: set[_Worker] = set()
        self._closed = False
        self._starting: asyncio.Task | None = None
        self._background: set[asyncio.Future] = set()

    @property
    def pids(self) -> list[int]:
        """The worker processes' ids (for tests and the benchmark)."""
        with self._lock:
            return [w.process.pid for w in self._all if w.process.pid is not None]

    def _spawn(self) -> _Worker:
        """Start one worker (blocks briefly: the fork server answers with the new pid)."""
        parent, child = self._context.Pipe(duplex=True)
        process = self._context.Process(target=worker_main, args=(child, self._settings, self._with_backends),
                                        name=f"agenticswarm-{self.name}-worker", daemon=True)
        process.start()
        child.close()
        worker = _Worker(process, parent)
        with self._lock:
            self._all.add(worker)
        return worker

    async def start(self) -> None:
        """Start the workers off the event loop (the first start also starts the fork server)."""
        if self._idle is None:
            self._idle = asyncio.Queue()
        if self._starting is None:
            async def start_all() -> None:
                for _ in range(self.workers):
                    if self._closed:
                        return
                    self._idle.put_nowait(await asyncio.to_thread(self._spawn))
            self._starting = asyncio.ensure_future(start_all())

    async def run_job(self, job: Callable[..., T], *args: Any, deadline_s: float | None = None) -> T:
        """``job(context, deadline, *args)`` in a worker process; 429 when the queue is full, 503 past the
        deadline (the worker is killed and replaced), the worker killed as well when this call is cancelled."""
        if self._closed:
            raise Busy(f"the service is stopping: no new {self.name} work", retry_after_s=5, where=self.name)
        self._admit()
        await self.start()
        seconds = deadline_s or self.deadline_s
        ends = time.monotonic() + seconds
        started = time.monotonic()
        worker: _Worker | None = None
        busy = False
        try:
            worker = await self._take_idle(seconds)
            left = ends - time.monotonic()
            if left <= 0:
                raise TimeoutError
            busy = True  # from here a cancellation leaves the worker in an unknown state: it is replaced
            # sending happens off the loop too: a large image, or a worker still building its backends, would
            # otherwise block the loop until the worker reads
            reply = await asyncio.wait_for(asyncio.get_running_loop().run_in_executor(
                self._waiters, _exchange, worker.conn, (job, args, left, self.setting)), left)
            busy = False
        except TimeoutError:
            raise DeadlineExceeded(f"the {self.name} request took longer than its {seconds:g} s deadline "
                                   f"({self.setting}); its worker was stopped and nothing was stored",
                                   where="deadline") from None
        finally:
            self._release(started)
            if worker is not None:
                if busy or not worker.process.is_alive():
                    self._replace(worker)  # deadline, cancellation or a dead worker: stop it for good
                elif not self._closed:
                    self._idle.put_nowait(worker)
        if reply is None:
            raise WorkerCrashed(f"the {self.name} worker process died while working (logged); retry the request",
                                where=self.name)
        if reply[0] == "ok":
            return reply[1]
        raise _rebuild_error(reply)

    async def _take_idle(self, seconds: float) -> _Worker:
        """The next idle worker, waiting at most ``seconds`` (TimeoutError); a worker handed over just as the
        wait ends is put back, never lost."""
        getter = asyncio.ensure_future(self._idle.get())
        try:
            done, _ = await asyncio.wait({getter}, timeout=seconds)
        except asyncio.CancelledError:
            self._give_back(getter)
            raise
        if not done:
            self._give_back(getter)
            raise TimeoutError
        return getter.result()

    def _give_back(self, getter: asyncio.Future) -> None:
        getter.cancel()
        if getter.done() and not getter.cancelled():
            self._idle.put_nowait(getter.result())

    def _replace(self, worker: _Worker) -> None:
        """Kill ``worker`` and start another in its place, off the event loop."""
        def replace() -> None:
            _stop(worker)
            with self._lock:
                self._all.discard(worker)
            if not self._closed:
                fresh = self._spawn()
                loop.call_soon_threadsafe(self._idle.put_nowait, fresh)

        loop = asyncio.get_running_loop()
        with contextlib.suppress(RuntimeError):  # the loop is closing: shutdown() stops the rest
            future = loop.run_in_executor(None, replace)
            self._background.add(future)
            future.add_done_callback(self._background.discard)

    def shutdown(self, *, grace_s: float = 2.0) -> None:
        """Stop every worker: SIGTERM, then SIGKILL what is still alive after ``grace_s`` in all."""
        self._closed = True
        if self._starting is not None:
            self._starting.cancel()
        with self._lock:
            workers = list(self._all)
        for worker in workers:
            with contextlib.suppress(OSError, ValueError, AttributeError):
                worker.process.terminate()
        ends = time.monotonic() + grace_s
        for worker in workers:
            worker.process.join(max(0.0, ends - time.monotonic()))
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join(1.0)
            with contextlib.suppress(OSError):
                worker.conn.close()
        with self._lock:
            self._all.clear()
        self._waiters.shutdown(wait=False, cancel_futures=True)


def _exchange(conn: Connection, message: tuple) -> tuple | None:
    """Send one job to a worker and wait for its reply; None when its process died (the pipe closed)."""
    try:
        conn.send(message)
        return conn.recv()
    except (EOFError, OSError):
        return None


def _stop(worker: _Worker) -> None:
    with contextlib.suppress(OSError, ValueError, AttributeError):
        worker.process.terminate()
    worker.process.join(KILL_GRACE_S)
    if worker.process.is_alive():
        worker.process.kill()
        worker.process.join(KILL_GRACE_S)
    with contextlib.suppress(OSError):
        worker.conn.close()
