"""One mission execution in its own thread and event loop: supervisor + backend + live fan-out.

Why a thread per run: the supervisor replans synchronously (OR-Tools) and the emulator steps
in Python; on a dedicated loop neither can stall the HTTP server's loop. The server talks to
a run only through :meth:`MissionRun.call` (``run_coroutine_threadsafe``), and the run talks
back through ``call_soon_threadsafe`` into the mission's :class:`MissionChannel`.
Progress (execution state S_t and the partial report) is handed to ``on_progress`` about once a
second so a restart loses at most that much.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import asdict
from typing import Any, TypeVar

from app.config import Settings, VehicleConnection
from app.domain.events import Event
from app.domain.execution import ExecutionState, FleetMessage, TaskEvent, Telemetry, VehicleAlert
from app.domain.fleet import Fleet
from app.domain.plan import Plan
from app.domain.scenario import GeoReference
from app.errors import AgenticSwarmError, ConflictError, FleetError, InputError
from app.execution.broadcast import MissionChannel
from app.execution.runtime_events import event_summary
from app.execution.supervisor import ExecutionSupervisor, MissionContext
from app.fleet.emulator import MissionEmulator

log = logging.getLogger("agenticswarm.runs")
T = TypeVar("T")
PROGRESS_PERIOD_S = 1.0


def state_to_json(state: ExecutionState) -> dict[str, Any]:
    """S_t as JSON (sets become sorted lists)."""
    return {
        "t": round(state.t, 3),
        "uavs": {uid: {**asdict(u), "mode": u.mode.value, "position": list(u.position)} for uid, u in state.uavs.items()},
        "status": {k: v.value for k, v in state.status.items()},
        "done_by": dict(state.done_by),
        "done_at": {k: round(v, 3) for k, v in state.done_at.items()},
        "completed_targets": sorted(state.completed_targets),
        "completed_patches": sorted(state.completed_patches),
        "assignment": dict(state.assignment),
    }


def telemetry_json(sample: Telemetry) -> dict[str, Any]:
    return {"uav": sample.uav, "t": round(sample.t, 3), "position": [round(c, 3) for c in sample.position],
            "battery": round(sample.battery, 4), "mode": sample.mode.value, "odometer_m": round(sample.odometer_m, 2)}


def task_event_json(event: TaskEvent) -> dict[str, Any]:
    return {"type": "task", "kind": event.kind.value, "uav": event.uav, "t": round(event.t, 3), "task": event.task,
            "battery": None if event.battery is None else round(event.battery, 4)}


def vehicle_alert_json(alert: VehicleAlert) -> dict[str, Any]:
    return {"type": "vehicle", "kind": alert.kind.value, "uav": alert.uav, "t": round(alert.t, 3),
            "battery": None if alert.battery is None else round(alert.battery, 4), "detail": alert.detail}


def build_backend(name: str, fleet: Fleet, *, settings: Settings, speedup: float, start_s: float = 0.0,
                  georef: GeoReference | None = None, vehicles: dict[str, VehicleConnection] | None = None,
                  clock: str = "wall"):
    """The fleet backend ``name`` names, its vehicles as ``fleet`` says. For ``mavsdk`` the speedup is the
    vehicles' own time scale (1 for real vehicles and real-time SITL), ``vehicles`` say how to reach them
    and ``clock`` where mission time comes from (``wall`` x speedup, or the ``vehicles``' own clock)."""
    if clock not in ("wall", "vehicles"):
        raise InputError(f"clock is 'wall' or 'vehicles', got {clock!r}", where="execution.clock")
    if name == "emulator":
        if clock != "wall":
            raise InputError("the emulator keeps its own mission time: clock 'vehicles' is for the mavsdk backend",
                             where="execution.clock")
        return MissionEmulator(fleet, step_s=settings.emulator_step_s,
                               telemetry_period_s=settings.telemetry_period_s, speedup=speedup, start_s=start_s)
    try:
        from app.fleet.mavsdk_backend import MavsdkBackend
        from app.fleet.mavsdk_config import mavsdk_config
    except ImportError:
        raise FleetError("the mavsdk backend is not installed in this service (pip install 'mavsdk>=4.1,<5'); "
                         "use \"backend\": \"emulator\"", where="execution.backend") from None
    if speedup <= 0:
        raise InputError("with the mavsdk backend, speedup is the vehicles' own time scale (1 for real vehicles "
                         "and SITL at real time); 0 is not possible", where="execution.speedup")
    config = mavsdk_config(settings, fleet=fleet, georef=georef, vehicles=vehicles, time_scale=speedup,
                           vehicle_clock=clock == "vehicles")
    return MavsdkBackend(fleet, config, start_s=start_s)


class MissionRun:
    """Flies one mission; every public method is called from the server's event loop."""

    def __init__(
        self,
        *,
        mission_id: str,
        context: MissionContext,
        plan: Plan,
        backend: Any,
        settings: Settings,
        channel: MissionChannel,
        on_progress: Callable[[dict[str, Any], dict[str, Any], Plan | None], None],
        on_finish: Callable[[dict[str, Any] | None, str | None], None],
        events: list[Event] | None = None,
        resumed: Any = None,
    ) -> None:
        self.mission_id = mission_id
        self.context = context
        self.plan = plan
        self.backend = backend
        self.channel = channel
        self.supervisor = ExecutionSupervisor(context, backend, settings=settings,
                                              on_plan_installed=self._on_plan_installed)
        self._run_fleet, self._run_tasks = context.fleet, list(context.tasks)
        if resumed is not None:  # a :class:`app.execution.resume.Resumption`: continue from S_t
            self.supervisor.restore_state(resumed.state)
            self._run_fleet, self._run_tasks = resumed.fleet, list(resumed.tasks)
        self._events = list(events or [])
        self._on_progress = on_progress
        self._on_finish = on_finish
        self._server_loop = asyncio.get_running_loop()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._ready = threading.Event()
        self._latest: dict[str, dict[str, Any]] = {}
        self._latest_lock = threading.Lock()
        self._delivery_pending = False
        self._unpublished_plan: Plan | None = None  # installed since the last tick
        self._published_events = 0
        self._state_cache: dict[str, Any] = {"t": 0.0, "state": state_to_json(self.supervisor.state), "telemetry": []}
        self._task: asyncio.Task | None = None
        self._run_done = False
        self.wall_s: float | None = None  # wall time of the whole run [s], once it is over
        self.finished = threading.Event()
        self.thread = threading.Thread(target=self._thread_main, name=f"mission-{mission_id}", daemon=True)
        backend.subscribe(self._on_fleet_message)

    # --- server side -----------------------------------------------------------------------

    def start(self) -> None:
        self.thread.start()
        self._ready.wait(5.0)

    async def call(self, make: Callable[[], Awaitable[T]], *, timeout_s: float = 60.0) -> T:
        """Run ``make()`` on the run's loop and await its result from the server's loop."""
        over = ConflictError("the mission finished executing before the request could be applied; "
                             "GET its report", where="mission.status")
        if self._loop is None or self.finished.is_set():
            raise over

        async def guarded() -> T:
            if self._run_done:  # checked on the run's own loop: no race with the end of the run
                raise over
            return await make()

        try:
            future = asyncio.run_coroutine_threadsafe(guarded(), self._loop)
        except RuntimeError:  # the run's loop has closed
            raise over from None
        try:
            return await asyncio.wait_for(asyncio.wrap_future(future), timeout_s)
        except asyncio.CancelledError:
            if future.cancelled():  # the run ended and cancelled our call; the request itself goes on
                raise over from None
            raise

    async def apply_event(self, event: Event) -> dict[str, Any]:
        """Check (raises, nothing changes) and apply one event now; returns the replanning outcome."""

        async def apply() -> dict[str, Any]:
            sup = self.supervisor
            checked = sup.check(event)
            await sup.apply(checked)
            plan = sup.plan
            return {**sup.record.events[-1], "t": round(self.backend.now_s, 3),
                    "routes": {r.uav: r.tasks for r in plan.routes} if plan else {},
                    "deferred": [d.model_dump(mode="json") for d in plan.deferred] if plan else [],
                    "makespan_s": plan.makespan_s if plan else None}

        outcome = await self.call(apply)
        return outcome

    async def report(self) -> dict[str, Any]:
        async def make() -> dict[str, Any]:
            return self.supervisor.report().model_dump(mode="json")

        return await self.call(make)

    def abort(self) -> None:
        if self._loop is not None and self._task is not None and not self.finished.is_set():
            self._loop.call_soon_threadsafe(self._task.cancel)

    def snapshot(self) -> dict[str, Any]:
        """Current state for a late subscriber: the run thread refreshes it every 0.1 s, so reading it
        here never races the supervisor's own updates."""
        return self._state_cache

    # --- run side --------------------------------------------------------------------------

    def _thread_main(self) -> None:
        asyncio.run(self._main())

    async def _main(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._task = asyncio.current_task()
        self._ready.set()
        ticker = asyncio.create_task(self._progress_ticker())
        report: dict[str, Any] | None = None
        error: str | None = None
        started = time.perf_counter()
        try:
            result = await self.supervisor.run(self.plan, fleet=self._run_fleet, tasks=self._run_tasks,
                                               events=self._events)
            report = result.model_dump(mode="json")
        except asyncio.CancelledError:
            error = "aborted on request"
        except AgenticSwarmError as exc:
            error = str(exc)
        except Exception as exc:  # a crashed run must end as aborted, never silently
            log.exception("mission run crashed", extra={"mission_id": self.mission_id})
            error = f"execution failed: {type(exc).__name__}: {exc}"
        finally:
            self.wall_s = time.perf_counter() - started
            self._run_done = True
            ticker.cancel()
            await self._close_backend()
            self._progress()
            self.finished.set()
            self._on_finish(report, error)

    async def _close_backend(self) -> None:
        """A backend holding connections (MAVSDK) releases them on the run's own loop."""
        close = getattr(self.backend, "close", None)
        if close is None:
            return
        try:
            await asyncio.wait_for(close(), 15.0)
        except Exception:  # the run is over either way; the report stands
            log.exception("closing the fleet backend failed", extra={"mission_id": self.mission_id})

    async def _progress_ticker(self) -> None:
        last_save = time.monotonic()
        while True:
            await asyncio.sleep(0.1)
            self._publish_changes()
            if time.monotonic() - last_save >= PROGRESS_PERIOD_S:
                last_save = time.monotonic()
                self._progress()

    def _progress(self) -> None:
        try:
            sup = self.supervisor
            report = sup.report().model_dump(mode="json")  # report() refreshes S_t from the backend first
            self._publish_changes()
            self._on_progress(state_to_json(sup.state), report, sup.plan)
        except Exception:  # progress is best effort; the run goes on
            log.exception("saving mission progress failed", extra={"mission_id": self.mission_id})

    def _on_plan_installed(self, plan: Plan, state: ExecutionState) -> None:
        """Supervisor hook (run's loop). The plan goes out with the next tick, after the record of the
        event that caused it; a plan replaced within one tick is never sent."""
        self._unpublished_plan = plan

    def _publish_changes(self) -> None:
        sup = self.supervisor
        self._state_cache = {"t": round(self.backend.now_s, 3), "state": state_to_json(sup.state),
                             "telemetry": [telemetry_json(s) for s in self.backend.snapshot().values()]}
        records = sup.record.events
        for record in records[self._published_events:]:
            self._to_server(self.channel.publish, {"type": "event", "event": record})
        self._published_events = len(records)
        plan, self._unpublished_plan = self._unpublished_plan, None
        if plan is not None:
            self._to_server(self.channel.publish, {"type": "plan", "t": round(self.backend.now_s, 3),
                                                   "plan": plan.model_dump(mode="json"),
                                                   "status": {k: v.value for k, v in sup.state.status.items()}})

    def _on_fleet_message(self, message: FleetMessage) -> None:
        if isinstance(message, Telemetry):
            with self._latest_lock:
                self._latest[message.uav] = telemetry_json(message)
                if self._delivery_pending:
                    return
                self._delivery_pending = True
            self._to_server(self._deliver_telemetry)
        elif isinstance(message, VehicleAlert):
            self._to_server(self.channel.publish, vehicle_alert_json(message))
        else:
            self._to_server(self.channel.publish, task_event_json(message))

    def _deliver_telemetry(self) -> None:
        with self._latest_lock:
            latest, self._latest = self._latest, {}
            self._delivery_pending = False
        for uav, sample in latest.items():
            self.channel.telemetry(uav, sample)

    def _to_server(self, fn: Callable[..., Any], *args: Any) -> None:
        try:
            self._server_loop.call_soon_threadsafe(fn, *args)
        except RuntimeError:  # the server loop is closing
            pass


__all__ = ["MissionRun", "build_backend", "event_summary", "state_to_json"]
