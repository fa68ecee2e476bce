"""The mission lifecycle behind the HTTP API: plan a new mission, store it, fly it, take events, report.

Lifecycle (a state machine, :data:`app.storage.repository.TRANSITIONS`): planned -> executing ->
completed | aborted; a restart turns executing into interrupted. Planning and perception run on a
worker pool (``max_concurrent_plans`` threads, ``max_queued_plans`` waiting, a deadline per request:
:mod:`app.services.admission`); execution starts and overlay renders have pools of their own, so a slow
plan never blocks them. Each execution runs on its own thread (:mod:`app.execution.runs`). Every input
is checked (bounds first) before anything is stored, so a rejected request changes nothing.
"""

from __future__ import annotations

import asyncio
import logging
import time
import uuid
from typing import Any

from app.config import Settings, VehicleConnection
from app.domain.events import EVENT_ADAPTER, Event
from app.domain.plan import Plan
from app.domain.scenario import GeoReference
from app.errors import AgenticSwarmError, ConflictError, NotFoundError
from app.execution import resume as mission_resume
from app.execution.broadcast import MissionChannel, StreamQuota, Subscriber
from app.execution.runs import MissionRun, build_backend
from app.services import exports
from app.services.admission import WorkPool
from app.services.backends import Backends
from app.services.images import overlay_job
from app.services.mission_inputs import NewMission, check_bounds, check_event, execution_context, plan_job
from app.services.workers import ProcessPool, WorkerContext
from app.storage.files import MissionFiles
from app.storage.repository import EventRecord, MissionRecord, MissionRepository, MissionStatus, MissionSummary

__all__ = ["EventRecord", "MissionRecord", "MissionService", "MissionStatus", "MissionSummary", "NewMission"]

log = logging.getLogger("agenticswarm.missions")
EXECUTABLE = frozenset({MissionStatus.planned, MissionStatus.interrupted})


def planning_pool(settings: Settings, backends: Backends) -> ProcessPool | WorkPool:
    """The planning pool the settings ask for: worker processes (the default) or threads of this process."""
    size = dict(workers=settings.max_concurrent_plans, queue=settings.max_queued_plans,
                deadline_s=settings.planning_deadline_s, setting="AGENTICSWARM_PLANNING_DEADLINE_S")
    if settings.planning_workers == "process":
        return ProcessPool("planning", **size, settings=settings, start_method=settings.worker_start_method)
    return WorkPool("planning", **size, context=WorkerContext(settings=settings, backends=backends))


def rendering_pool(settings: Settings) -> ProcessPool | WorkPool:
    """overlay.png renders: processes of their own (no backends built in them) or threads, like planning."""
    size = dict(workers=settings.max_concurrent_renders, queue=4 * settings.max_concurrent_renders,
                deadline_s=settings.planning_deadline_s, setting="AGENTICSWARM_PLANNING_DEADLINE_S")
    if settings.planning_workers == "process":
        return ProcessPool("rendering", **size, settings=settings, start_method=settings.worker_start_method,
                           with_backends=False)
    return WorkPool("rendering", **size)


class MissionService:
    """One per app (built in the lifespan); routers call exactly one method per request."""

    def __init__(self, *, store: MissionRepository, files: MissionFiles, settings: Settings, backends: Backends) -> None:
        self.store = store
        self.files = files
        self.settings = settings
        self.backends = backends
        self.runs: dict[str, MissionRun] = {}
        self.channels: dict[str, MissionChannel] = {}
        self.planning = planning_pool(settings, backends)
        self.execution = WorkPool("execution", workers=settings.max_concurrent_executions,
                                  queue=4 * settings.max_concurrent_executions, deadline_s=settings.planning_deadline_s,
                                  setting="AGENTICSWARM_PLANNING_DEADLINE_S")
        self.rendering = rendering_pool(settings)
        self.stream_quota = StreamQuota(settings.stream_max_per_key)
        self._event_locks: dict[str, asyncio.Lock] = {}

    # --- create / read ---------------------------------------------------------------------

    async def create(self, new: NewMission, *, owner: str | None = None) -> MissionRecord:
        """Check the bounds, then perceive (if needed), interpret (if needed), plan, validate within the planning
        deadline; store only a valid mission, owned by ``owner`` (the principal that created it)."""
        check_bounds(new, settings=self.settings)  # before queueing: an oversized request never takes a slot
        mission_id = f"m-{uuid.uuid4().hex[:12]}"
        record, image_name, occupancy = await self.planning.run_job(plan_job, mission_id, new)
        record.owner = owner
        try:
            if new.image is not None:
                self.files.write(mission_id, image_name, new.image)
            self.files.write(mission_id, "occupancy.png", occupancy)
            self.store.add(record)
        except BaseException:
            self.files.remove_mission(mission_id)
            raise
        log.info("mission planned", extra={"mission_id": mission_id, "tasks": len(record.planned["tasks"]),
                                           "planning_s": record.planned["timings"].get("total_s")})
        return record

    def get(self, mission_id: str) -> MissionRecord:
        return self.store.get(mission_id)

    def list(self, *, limit: int, offset: int, status: MissionStatus | None,
             owner: str | None = None) -> list[MissionSummary]:
        return self.store.list(limit=limit, offset=offset, status=status, owner=owner)

    def owner_of(self, mission_id: str) -> str | None:
        """The principal that created the mission (NotFoundError for an unknown id)."""
        return self.store.get(mission_id).owner

    def live(self, mission_id: str) -> dict[str, Any] | None:
        """Execution state of a mission: live if it is flying, else the last saved snapshot."""
        run = self.runs.get(mission_id)
        if run is not None and not run.finished.is_set():
            return run.snapshot()
        execution = self.store.get(mission_id).execution
        return execution.get("snapshot") if execution else None

    async def image(self, mission_id: str, kind: str) -> bytes:
        """``occupancy`` (stored at planning) or ``overlay`` (scene, objects and current routes), rendered on
        the rendering pool: a large scene never stalls the event loop."""
        record = self.store.get(mission_id)
        if kind == "occupancy":
            return self.files.read(mission_id, "occupancy.png")
        name = record.inputs.get("image")
        return await self.rendering.run_job(overlay_job, record, self.files.read(mission_id, name) if name else None)

    def export(self, mission_id: str, fmt: str, *, uav: str | None = None, firmware: str | None = None) -> dict[str, Any]:
        """The stored plan as a QGroundControl plan of ``uav`` (``qgc``, PX4 or ArduPilot flavour) or as GeoJSON."""
        record = self.store.get(mission_id)
        if fmt == "qgc":
            return exports.qgc_plan(record.planned, record.inputs, uav or "", firmware=firmware)
        return exports.geojson(record.planned, record.inputs)

    # --- execution -------------------------------------------------------------------------

    async def start_execution(self, mission_id: str, *, backend: str, speedup: float | None = None,
                              vehicles: dict[str, VehicleConnection] | None = None,
                              clock: str = "wall") -> MissionRecord:
        """planned -> executing; the mission flies on ``backend`` at ``speedup`` (emulator: 0 = as fast as
        possible, default 20; mavsdk: the vehicles' own time scale, default 1), reaching MAVSDK ``vehicles``
        as given (else as settings say), on mission time from ``clock`` (mavsdk: ``wall`` x speedup or the
        ``vehicles``' own)."""
        if speedup is None:
            speedup = 20.0 if backend == "emulator" else 1.0
        record = self.store.get(mission_id)
        if record.status not in EXECUTABLE:
            raise ConflictError(f"mission {mission_id!r} is {record.status.value}; only a planned (or interrupted) "
                                "mission can be executed (POST a new mission to fly it again)", where="mission.status")
        context, plan = await self.execution.run(
            lambda _deadline: execution_context(record, settings=self.settings, interpreter=self.backends.interpreter))
        fleet, start_s, resumed = context.fleet, 0.0, None
        events = [EVENT_ADAPTER.validate_python(e) for e in record.inputs.get("events", [])]
        if record.status == MissionStatus.interrupted:
            if backend != "emulator":
                raise ConflictError("only emulated missions resume after a restart; real vehicles must be "
                                    "re-planned from their actual state: POST a new mission", where="execution.backend")
            snapshot = (record.execution or {}).get("snapshot")
            resumed = await self.execution.run(
                lambda _deadline: mission_resume.resume(context, snapshot, settings=self.settings))
            plan, fleet, start_s = resumed.plan, resumed.vehicles, resumed.state.t
            events = [e for e in events if (e.t or 0.0) > start_s]  # earlier ones were applied before the restart
        georef = GeoReference.model_validate(record.inputs["georef"]) if record.inputs.get("georef") else None
        fleet_backend = build_backend(backend, fleet, settings=self.settings, speedup=speedup, start_s=start_s,
                                      georef=georef, vehicles=vehicles, clock=clock)
        channel = self.channel(mission_id)
        run = MissionRun(mission_id=mission_id, context=context, plan=plan, backend=fleet_backend,
                         settings=self.settings, channel=channel, events=events, resumed=resumed,
                         on_progress=lambda s, r, p: self._save_progress(mission_id, s, r, p),
                         on_finish=lambda report, error: self._finished_from_thread(mission_id, report, error))
        record = self.store.set_status(mission_id, MissionStatus.executing, expected=EXECUTABLE,
                                       detail=f"flying on the {backend} at speedup {speedup:g}")
        self.store.save_execution(mission_id, {"backend": backend, "speedup": speedup, "started_at": time.time(),
                                               "resumed_from_s": start_s if resumed else None,
                                               "snapshot": run.snapshot()})
        self.runs[mission_id] = run
        channel.publish({"type": "status", "status": "executing", "backend": backend, "speedup": speedup})
        run.start()
        log.info("mission executing", extra={"mission_id": mission_id, "backend": backend, "speedup": speedup})
        return record

    def _save_progress(self, mission_id: str, state: dict, report: dict, plan: Plan | None) -> None:
        """Runs on the mission's thread: the store is thread-safe."""
        record = self.store.get(mission_id)
        execution = {**(record.execution or {}), "snapshot": {"t": state["t"], "state": state}}
        self.store.save_execution(mission_id, execution, report)
        run = self.runs.get(mission_id)
        if plan is not None and run is not None:
            planned = dict(record.planned)
            planned["plan"] = plan.model_dump(mode="json")
            planned["tasks"] = [t.model_dump(mode="json") for t in run.context.tasks]
            self.store.save_planned(mission_id, planned)

    def _finished_from_thread(self, mission_id: str, report: dict | None, error: str | None) -> None:
        run = self.runs.get(mission_id)
        if run is not None:
            run._to_server(self._finished, mission_id, report, error)  # private, but the same package

    def _finished(self, mission_id: str, report: dict | None, error: str | None) -> None:
        status = MissionStatus.completed if error is None else MissionStatus.aborted
        detail = "every UAV is down" if error is None else error
        run = self.runs.get(mission_id)
        try:
            execution = dict(self.store.get(mission_id).execution or {})
            execution.update(finished_at=time.time(), run_wall_s=round(run.wall_s, 4) if run and run.wall_s else None)
            self.store.save_execution(mission_id, execution, report)
            self.store.set_status(mission_id, status, detail=detail, expected=frozenset({MissionStatus.executing}))
        except ConflictError:
            pass  # already aborted or interrupted: that status stands
        final = self.store.get(mission_id)
        self.runs.pop(mission_id, None)  # a finished run keeps nothing in memory: the store has it all
        self._event_locks.pop(mission_id, None)
        channel = self.channels.pop(mission_id, None)
        if channel is not None:
            channel.finish({"type": final.status.value, "detail": final.status_detail, "report": report})
        log.info("mission finished", extra={"mission_id": mission_id, "status": final.status.value})

    async def abort(self, mission_id: str) -> MissionRecord:
        """planned | executing | interrupted -> aborted; a flying mission stops where it is."""
        record = self.store.set_status(mission_id, MissionStatus.aborted, detail="aborted on request")
        run = self.runs.get(mission_id)
        if run is not None:
            run.abort()
        return record

    # --- events and report -----------------------------------------------------------------

    async def post_event(self, mission_id: str, event: Event, *, principal: str | None = None
                         ) -> tuple[EventRecord, bool]:
        """Apply one runtime event now (at most once per ``client_id``); returns it and whether it is a repeat.
        ``principal`` (who posted it) is stored with it."""
        check_event(event, settings=self.settings)
        if mission_id not in self.runs:  # a lock only for a mission that is flying: random ids allocate nothing
            return await self._post_event(mission_id, event, principal)  # 404, 409 or a stored duplicate
        # One event at a time per mission: a repeated client_id racing its first copy is still applied once.
        async with self._event_locks.setdefault(mission_id, asyncio.Lock()):
            return await self._post_event(mission_id, event, principal)

    async def _post_event(self, mission_id: str, event: Event, principal: str | None
                          ) -> tuple[EventRecord, bool]:
        record = self.store.get(mission_id)
        if event.client_id is not None:
            seen = self.store.find_event(mission_id, event.client_id)
            if seen is not None:
                return seen, True
        run = self.runs.get(mission_id)
        if record.status != MissionStatus.executing or run is None or run.finished.is_set():
            raise ConflictError(f"mission {mission_id!r} is {record.status.value}; events apply to an executing "
                                f"mission (POST /missions/{mission_id}/execution first)", where="mission.status")
        outcome = await run.apply_event(event.model_copy(update={"t": None}))
        stored = self.store.add_event(EventRecord(mission_id=mission_id, seq=0,
                                                  event=event.model_dump(mode="json", exclude_none=True),
                                                  outcome=outcome, client_id=event.client_id,
                                                  principal=principal))
        return stored, False

    def events(self, mission_id: str) -> list[EventRecord]:
        self.store.get(mission_id)
        return self.store.events(mission_id)

    async def report(self, mission_id: str) -> dict[str, Any]:
        """The run's figures: final when completed, live while executing, partial when interrupted."""
        record = self.store.get(mission_id)
        run = self.runs.get(mission_id)
        if record.status == MissionStatus.executing and run is not None and not run.finished.is_set():
            return {"status": record.status.value, "final": False, **(await run.report())}
        if record.report is None:
            raise NotFoundError(f"mission {mission_id!r} is {record.status.value} and has no report yet "
                                f"(POST /missions/{mission_id}/execution flies it)", where="report")
        return {"status": record.status.value, "final": record.status == MissionStatus.completed, **record.report}

    # --- stream ----------------------------------------------------------------------------

    def channel(self, mission_id: str) -> MissionChannel:
        channel = self.channels.get(mission_id)
        if channel is None or channel.finished:
            channel = MissionChannel(queue_size=self.settings.stream_queue_size,
                                     telemetry_hz=self.settings.stream_telemetry_hz,
                                     snapshot=lambda: self._stream_state(mission_id),
                                     max_subscribers=self.settings.stream_max_per_mission, quota=self.stream_quota)
            self.channels[mission_id] = channel
        return channel

    def subscribe(self, mission_id: str, *, key: str | None = None) -> tuple[MissionChannel, Subscriber]:
        """A stream subscriber (counted against ``key``'s stream quota): the current state first; a mission
        that is over ends right after it."""
        if key is not None:
            self.stream_quota.check(key)  # a key at its cap is refused before the mission is even loaded
        record = self.store.get(mission_id)
        channel = self.channel(mission_id)
        sub = channel.subscribe(key)
        over = record.status in (MissionStatus.completed, MissionStatus.aborted, MissionStatus.interrupted)
        if over and (mission_id not in self.runs or self.runs[mission_id].finished.is_set()):
            sub.queue.put_nowait({"type": "end"})
        return channel, sub

    def health(self) -> dict[str, Any]:
        ok = self.store.ping()
        return {"status": "ok" if ok else "degraded", "store": ok,
                "perception": "ready" if self.backends.perception is not None else "unavailable",
                "interpreter": "ready" if self.backends.interpreter is not None else "unavailable"}

    def _stream_state(self, mission_id: str) -> dict[str, Any]:
        record = self.store.get(mission_id)
        return {"mission_id": mission_id, "status": record.status.value, "status_detail": record.status_detail,
                "plan": record.planned["plan"], "live": self.live(mission_id),
                "events": [e.outcome for e in self.store.events(mission_id)]}

    # --- service lifetime ------------------------------------------------------------------

    async def start(self) -> None:
        """Start the planning and rendering workers (off the event loop; requests that come first wait)."""
        await self.planning.start()
        await self.rendering.start()

    def recover_after_restart(self) -> list[str]:
        """Missions that were executing when the service stopped are marked interrupted (never lost)."""
        marked = []
        for summary in self.store.list(limit=1_000_000, status=MissionStatus.executing):
            t = ((self.store.get(summary.id).execution or {}).get("snapshot") or {}).get("t", 0.0)
            self.store.set_status(summary.id, MissionStatus.interrupted,
                                  detail=f"the service restarted while this mission was executing (last saved at "
                                         f"mission time {t} s); progress and partial report are kept")
            marked.append(summary.id)
        if marked:
            log.warning("missions interrupted by a restart", extra={"missions": marked})
        return marked

    async def resume_interrupted(self) -> list[str]:
        """``resume_interrupted`` setting: fly every interrupted emulated mission on from its last snapshot."""
        resumed = []
        for summary in self.store.list(limit=1_000_000, status=MissionStatus.interrupted):
            execution = self.store.get(summary.id).execution or {}
            if execution.get("backend", "emulator") != "emulator":
                continue
            try:
                await self.start_execution(summary.id, backend="emulator", speedup=execution.get("speedup", 0.0))
                resumed.append(summary.id)
            except AgenticSwarmError as exc:
                log.warning("could not resume mission", extra={"mission_id": summary.id, "reason": str(exc)})
        return resumed

    async def shutdown(self, *, grace_s: float = 10.0) -> None:
        """Stop every run; a mission still flying is marked interrupted with its last progress saved. Waits at
        most ``grace_s`` in all for the run threads; planning work still running is told to stop."""
        for pool in (self.planning, self.execution, self.rendering):
            pool.shutdown()
        runs = list(self.runs.items())
        for mission_id, run in runs:
            if not run.finished.is_set():
                try:
                    self.store.set_status(mission_id, MissionStatus.interrupted, detail="the service stopped while "
                                          "this mission was executing; progress and partial report are kept",
                                          expected=frozenset({MissionStatus.executing}))
                except ConflictError:
                    pass
                run.abort()
        ends = time.monotonic() + grace_s
        for _, run in runs:
            left = ends - time.monotonic()
            if left <= 0:
                log.warning("shutdown grace over: mission threads still running", extra={"missions": len(runs)})
                break
            await asyncio.to_thread(run.thread.join, left)


