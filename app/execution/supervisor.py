"""The execution supervisor (paper Algorithm 1, lines 12-20): fly the plan on a fleet backend,
take runtime events, rebuild the residual mission, replan and install only validated plans.

One supervisor per mission run. It owns the execution state S_t, kept in step with the backend's
task events by :mod:`app.execution.trace`, and reports the run's metrics
(:mod:`app.execution.report`). Hooks for its owner: ``on_plan_installed`` hears of every
installed plan; :meth:`ExecutionSupervisor.restore_state` starts it from a saved S_t.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from app.config import Settings
from app.domain.energy import EnergyModel, default_energy_model
from app.domain.events import Event
from app.domain.execution import (
    AlertKind,
    ExecutionState,
    FleetMessage,
    RouteUpload,
    TaskEvent,
    TaskEventKind,
    TaskItem,
    TaskStatus,
    UAVExecution,
    VehicleAlert,
    VehicleMode,
)
from app.domain.fleet import Fleet
from app.domain.plan import DeferReason, Plan
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.errors import AgenticSwarmError, ConflictError
from app.execution.report import ExecutionReport, RunRecorder, build_report
from app.execution.runtime_events import CheckedEvent, check_event, event_summary, vehicle_event
from app.execution.trace import ExecutionTrace
from app.fleet.backend import FaultInjection, FleetBackend
from app.mission.interpreter import MissionInterpreter
from app.planner import legtime
from app.planner.problem import PlannerConfig
from app.planner.residual import InService, affected_tasks, home_leg_energy, residual_mission
from app.planner.session import Grids, plan_and_validate
from app.planner.validator import validate_plan

Ablation = Literal["capability", "path", "residual"]
ABLATION_OVERRIDES: dict[str, dict[str, Any]] = {
    "capability": {"ignore_capabilities": True},
    "path": {"straight_line_costs": True},
    "residual": {},
}
#: [m] a vehicle further than this from where it stood on the ground has left it (its take-off is over)
GROUND_TOLERANCE_M = 1e-3
PlanInstalled = Callable[[Plan, ExecutionState], None]


@dataclass
class MissionContext:
    """The grounded mission a run executes: map, grids, fleet, every leaf task ever added."""

    name: str
    semantic_map: SemanticMap
    shape: tuple[int, int]
    meters_per_pixel: float
    grids: Grids
    fleet: Fleet
    tasks: list[Task]
    planner: PlannerConfig  # built from settings at the composition root
    events: list[Event] = field(default_factory=list)
    interpreter: MissionInterpreter | None = None  # reads the words of a live task_insert

    def task(self, task_id: str) -> Task:
        return next(t for t in self.tasks if t.id == task_id)


class ExecutionSupervisor:
    """Flies one mission run; ``on_plan_installed(plan, state)`` is called, on the supervisor's own
    loop, each time a plan is installed (the initial one and every accepted replan)."""

    def __init__(
        self,
        context: MissionContext,
        backend: FleetBackend,
        *,
        settings: Settings,
        ablation: Ablation | None = None,
        energy_model: EnergyModel | None = None,
        on_plan_installed: PlanInstalled | None = None,
    ) -> None:
        self.ctx = context
        self.backend = backend
        self.settings = settings
        self.ablation = ablation
        self.model = energy_model or default_energy_model()
        self.overrides = dict(ABLATION_OVERRIDES.get(ablation or "", {}))
        self.gated = ablation not in ("capability", "path")  # ablated reasoning has no validator to stop it
        self.record = RunRecorder()
        initial = ExecutionState(uavs={
            u.id: UAVExecution(u.id, u.position, u.battery, operational=u.operational) for u in context.fleet.uavs
        }, status={t.id: TaskStatus.pending for t in context.tasks})
        self.trace = ExecutionTrace(fleet=context.fleet, tasks=context.tasks, state=initial, record=self.record)
        self.plan: Plan | None = None
        self.on_plan_installed = on_plan_installed
        self._live: asyncio.Queue[CheckedEvent] = asyncio.Queue()
        self._plans = 0
        self._vehicle_failed: set[str] = set()  # UAVs a vehicle alert has failed (one failure per outage)
        self._services: dict[tuple[str, str], tuple[float, float]] = {}  # (UAV, task) -> uploaded service [s], energy
        # UAV -> where it last stood on the ground, until it is seen in the air (away from that point, or at
        # a task): a vehicle reported ``flying`` there may still be climbing, and its take-off is not over
        self._ground: dict[str, tuple[float, float]] = {}
        backend.subscribe(self.trace.on_message)
        backend.subscribe(self._on_vehicle_alert)
        backend.subscribe(self._on_task_event)

    @property
    def state(self) -> ExecutionState:
        """S_t: read it freely; replace it only through :meth:`restore_state`."""
        return self.trace.state

    def restore_state(self, state: ExecutionState, *, reason: str = "a restart") -> None:
        """Continue from a saved S_t (done work stays done, positions and batteries as saved) instead of
        the fleet's initial state. Call it before the first plan is installed; its UAVs must be the fleet's."""
        if self.plan is not None:
            raise ConflictError("the execution state can only be restored before the first plan is installed",
                                where="execution.state")
        if set(state.uavs) != set(self.trace.state.uavs):
            raise ConflictError(f"the saved execution state has UAVs {sorted(state.uavs)}, the mission's fleet "
                                f"{sorted(self.trace.state.uavs)}", where="execution.state")
        self.trace.state = state
        self.record.notes.append(f"resumed after {reason} at mission time {state.t:.1f} s")

    # --- plans -----------------------------------------------------------------------------

    async def install(self, plan: Plan, *, fleet: Fleet, tasks: list[Task], violations: list | None = None,
                      committed: Iterable[InService] = ()) -> None:
        """Upload every route; statuses and the state's route views follow the plan. ``violations``
        are the plan's from a full validation; without them the plan is validated here. A
        ``committed`` service is finished first: its remainder heads its UAV's new route."""
        by_id = {t.id: t for t in tasks}
        finishing = {c.uav: c for c in committed}
        self._plans += 1
        if violations is None:
            violations = self._plan_violations(plan, fleet=fleet, tasks=tasks)
        for v in violations:
            self.record.violation(v.kind, v.uav, v.task if v.kind != "collision" else f"plan{self._plans}", v.detail)
        uploads = []
        for route in plan.routes:
            uav = fleet.get(route.uav)
            items = tuple(
                TaskItem(task=e.task, waypoint=route.task_waypoints[e.task], service_s=e.end_s - e.start_s,
                         energy=self.model.task_energy(uav, by_id[e.task]), not_before_s=e.start_s)
                for e in route.schedule
            )
            self._services.update({(route.uav, i.task): (i.service_s, i.energy) for i in items})
            view = self.state.uavs[route.uav]
            view.route, view.active_task = list(route.tasks), None
            if (c := finishing.get(route.uav)) is not None:
                left_s = max(c.end_s - self.state.t, 0.0)
                items = (TaskItem(task=c.task, waypoint=0, service_s=left_s, energy=c.energy_left,
                                  not_before_s=self.state.t), *items)
                view.active_task = c.task
            uploads.append(RouteUpload(route.uav, tuple(route.waypoints), items))
        # all at once: on real vehicles each upload is a few round trips, and the survivors of an event
        # should all be flying their new routes within one of them
        await asyncio.gather(*(self.backend.upload(u) for u in uploads))
        for uav in fleet.uavs:
            view = self.state.uavs[uav.id]
            if view.operational and plan.route_of(uav.id) is None and self._plans > 1:
                # no route in the new plan: the old one must not go on (a service it drops here and
                # that is flown again later counts as repeated work)
                await self.backend.hold(uav.id)
                view.route, view.active_task = [], None
                if not uav.operational:  # the residual mission found it cannot reach home: a forced landing
                    view.operational = False
                    self.record.notes.append(f"t={self.state.t:.1f}s {uav.id} lands where it is: out of the mission")
        finishing_tasks = {c.task for c in finishing.values() if plan.route_of(c.uav) is not None}
        for task_id, status in self.state.status.items():
            if status == TaskStatus.active and task_id not in finishing_tasks:
                self.state.status[task_id] = TaskStatus.pending  # interrupted: served again from the start
        for d in plan.deferred:
            if self.state.status.get(d.task) == TaskStatus.pending:
                self.state.status[d.task] = TaskStatus.deferred
        for task_id in plan.assignment():
            if self.state.status.get(task_id) == TaskStatus.deferred:
                self.state.status[task_id] = TaskStatus.pending
        self.state.assignment = plan.assignment()
        self.plan = plan
        if self.on_plan_installed is not None:
            self.on_plan_installed(plan, self.state)

    def _plan_violations(self, plan: Plan, *, fleet: Fleet, tasks: list[Task]) -> list:
        completed = set() if self.ablation == "residual" else self.state.completed
        return validate_plan(plan, fleet=fleet, tasks=tasks, fine=self.ctx.grids.fine, raw=self.ctx.grids.raw,
                             completed=completed, completed_end_s=self.state.done_at,
                             max_route_duration_s=self.settings.max_route_duration_s,
                             default_standoff_m=self.settings.default_standoff_m)

    async def replan(self, reason: str, *, patient: bool = False) -> bool:
        """Residual replanning from the current state; installs the plan only if it validates.

        A replan stops on ``replan_time_limit_s`` (a live fleet waits for it). If that limit left
        reachable work unplaced (deferred ``over_time_limit`` because the search was cut short), the
        plan is installed and a second, ``patient`` replan follows at once with the planning
        search's own stopping rule; it replaces the first if it validates."""
        self._refresh()
        config = replace(self.ctx.planner, **self.overrides)
        forget = self.ablation == "residual"
        home = home_leg_energy(self._current_fleet(), grid=self.ctx.grids.planning, fine=self.ctx.grids.fine,
                               raw=self.ctx.grids.raw, config=config)
        committed = [] if forget else self._in_service(home)
        grounded = set(self._ground)
        res = residual_mission(tasks=self.ctx.tasks, fleet=self.ctx.fleet, state=self.state,
                               forget_progress=forget, home_energy=home, in_service=committed, grounded=grounded)
        self.trace.on_reserve = {u.id for u in res.fleet.uavs if u.reserve is not None
                                 and u.reserve < self.ctx.fleet.reserve_of(self.ctx.fleet.get(u.id))}
        recalled = {u for u, v in self.state.uavs.items() if v.recalled}
        homebound = [self.state.uavs[u] for u in self.trace.on_reserve | recalled]
        if not forget and any(v.carrying for v in homebound):
            # A UAV flying home on its reserve takes its payload with it: the pickup must be flown again.
            for view in homebound:
                self.trace.payload_lost(view, how="returns home with")
            res = residual_mission(tasks=self.ctx.tasks, fleet=self.ctx.fleet, state=self.state,
                                   forget_progress=forget, home_energy=home, in_service=committed,
                                   grounded=grounded)
        self.record.notes.extend(f"t={self.state.t:.1f}s {n}" for n in res.notes)
        overrides = {"metaheuristic": self.settings.replan_metaheuristic, "stop": self.settings.replan_stop,
                     "time_limit_s": self.settings.replan_time_limit_s}
        if patient:  # the planning search's stop and limits: no reachable task is left out for lack of time
            overrides = {"metaheuristic": self.settings.replan_metaheuristic}
        try:
            outcome, violations = plan_and_validate(
                fleet=res.fleet, tasks=res.tasks, grids=self.ctx.grids, config=replace(config, **overrides),
                completed=res.completed, previous_assignment=res.previous_assignment,
                initial_routes=res.initial_routes, mission_time_s=res.mission_time_s,
                ready_s=res.ready_s, release_s=res.release_s)
        except (RuntimeError, AgenticSwarmError) as exc:  # e.g. cyclic waits once dependencies are ablated
            self.record.rejected.append(f"t={self.state.t:.1f}s {reason}: no plan ({exc})")
            return False
        if violations and self.gated:
            self.record.rejected.append(f"t={self.state.t:.1f}s {reason}: " + "; ".join(str(v) for v in violations[:3]))
            return False
        # plan_tasks validated with every check unless capabilities are ablated: count those, don't redo them
        await self.install(outcome.plan, fleet=res.fleet, tasks=res.tasks,
                           violations=None if self.ablation == "capability" else violations,
                           committed=[c for c in committed if c.task in res.release_s])
        cut_short = [d.task for d in outcome.plan.deferred
                     if outcome.allocation.timed_out and d.reason == DeferReason.over_time_limit]
        if cut_short and not patient and self.settings.replan_stop == "time":
            self.record.notes.append(f"t={self.state.t:.1f}s {reason}: the replan's time limit left {len(cut_short)} "
                                     "task(s) unplaced; replanned with the planning search's stopping rule")
            await self.replan(f"{reason} (patient)", patient=True)
        return True

    def _in_service(self, home_energy: dict[str, float]) -> list[InService]:
        """Services running now that the UAV can afford to finish and still fly home: a replan lets
        them end rather than starting them again (one timeline, no silent repeated work)."""
        out = []
        for uav_id, view in self.state.uavs.items():
            task, started = view.active_task, self.trace.started_at.get(view.active_task or "")
            service = self._services.get((uav_id, task or ""))
            if not view.operational or view.mode != VehicleMode.serving or started is None or service is None:
                continue
            service_s, energy = service
            left_s = max(started + service_s - self.state.t, 0.0)
            energy_left = energy * left_s / service_s if service_s > 0 else 0.0
            if view.battery - energy_left < home_energy.get(uav_id, 0.0):
                self.record.notes.append(f"t={self.state.t:.1f}s {uav_id} cannot afford to finish {task}: abandoned")
                continue
            out.append(InService(task=task, uav=uav_id, end_s=self.state.t + left_s, energy_left=energy_left))
        return out

    def _current_fleet(self) -> Fleet:
        uavs = [u.model_copy(update={"position": self.state.uavs[u.id].position,
                                     "battery": min(max(self.state.uavs[u.id].battery, 0.0), 1.0)})
                for u in self.ctx.fleet.uavs if self.state.uavs[u.id].operational]
        return self.ctx.fleet.model_copy(update={"uavs": uavs or self.ctx.fleet.uavs[:1]})

    # --- events ----------------------------------------------------------------------------

    def check(self, event: Event) -> CheckedEvent:
        self._refresh()
        return check_event(event, fleet=self.ctx.fleet, tasks=self.ctx.tasks, state=self.state,
                           semantic_map=self.ctx.semantic_map, shape=self.ctx.shape,
                           meters_per_pixel=self.ctx.meters_per_pixel, interpreter=self.ctx.interpreter)

    async def inject(self, event: Event) -> None:
        """A live event: validated now (raises, mission untouched), applied at the next step."""
        self._live.put_nowait(self.check(event))

    def _on_vehicle_alert(self, message: FleetMessage) -> None:
        """A real vehicle's own report joins the live events, the same path as a posted event."""
        if not isinstance(message, VehicleAlert) or message.uav not in self.state.uavs:
            return
        if message.kind == AlertKind.uav_failure:
            if message.uav in self._vehicle_failed or not self.state.uavs[message.uav].operational:
                return
            self._vehicle_failed.add(message.uav)
        elif message.kind == AlertKind.uav_restore:
            if message.uav not in self._vehicle_failed:
                return
            self._vehicle_failed.discard(message.uav)
        elif not self.state.uavs[message.uav].operational:
            return  # battery or a failsafe return of a vehicle already out of the mission
        self._live.put_nowait(vehicle_event(message))

    def _on_task_event(self, message: FleetMessage) -> None:
        """A service started: its UAV has finished any take-off (see :meth:`_refresh`)."""
        if isinstance(message, TaskEvent) and message.kind == TaskEventKind.started:
            self._ground.pop(message.uav, None)

    async def apply(self, checked: CheckedEvent) -> None:
        t0 = time.perf_counter()
        event, state, backend = checked.event, self.state, self.backend
        uav = state.uavs.get(getattr(event, "uav", "") or "")
        faults = backend if isinstance(backend, FaultInjection) else None
        if event.type in ("uav_failure", "battery_update"):
            self.record.affected.update(affected_tasks(state, uav.id))
            self.record.disruptions.append(state.t)
        if event.type == "uav_failure":
            self.trace.service_lost(uav.id)
            faults.inject_failure(uav.id) if faults else await backend.hold(uav.id)
            uav.operational, uav.route, uav.active_task = False, [], None
            self.trace.payload_lost(uav)
        elif event.type == "battery_update":
            if faults:
                faults.set_battery(uav.id, event.battery)
            uav.battery = event.battery
        elif event.type == "uav_restore":
            if faults:
                faults.restore(uav.id, event.battery)
            uav.operational, uav.recalled = True, False
            if event.battery is not None:
                uav.battery = event.battery
        elif event.type == "return_home":
            uav.recalled = True
        elif event.type == "task_cancel":
            for task_id in checked.cancel:
                state.status[task_id] = TaskStatus.cancelled
        elif event.type == "task_insert":
            self.ctx.tasks.extend(checked.new_tasks)
            self.trace.index_tasks(self.ctx.tasks)
            for t in checked.new_tasks:
                state.status[t.id] = TaskStatus.pending
            self.record.disruptions.append(state.t)
        installed = await self.replan(event.type)
        if not installed and event.type == "return_home":
            await backend.return_home(uav.id)  # no valid plan: fall back on the vehicle's own RTL
        latency = time.perf_counter() - t0
        self.record.latencies.append(round(latency, 4))
        origin = {"source": checked.source, "detail": checked.detail} if checked.source != "request" else {}
        self.record.events.append({**event_summary(event), **origin, "applied_at_s": round(state.t, 3),
                                   "installed": installed, "latency_s": round(latency, 4)})

    # --- running ---------------------------------------------------------------------------

    async def run(self, plan: Plan, *, fleet: Fleet, tasks: list[Task], events: Iterable[Event] = ()) -> ExecutionReport:
        """Fly ``plan`` with the scheduled ``events`` (mission time ``t``) until every UAV is down."""
        await self.install(plan, fleet=fleet, tasks=tasks)
        legtime.warm(self.model.profile(u) for u in fleet.uavs)  # before the first event, not inside its replan
        scheduled = sorted(events, key=lambda e: e.t or 0.0)
        await self.backend.start()
        chunk = max(self.settings.execution_chunk_s, self.settings.emulator_step_s)
        while True:
            while not self._live.empty():
                await self.apply(self._live.get_nowait())
            now = self.backend.now_s
            if scheduled and (scheduled[0].t or 0.0) <= now + 1e-9:
                event = scheduled.pop(0)
                try:
                    checked = self.check(event)
                except AgenticSwarmError as exc:  # e.g. a task_insert whose words cannot be read: that event only
                    self.reject(event, exc)
                    continue
                await self.apply(checked)
                continue
            self._refresh()
            if not scheduled and self._quiescent():
                break
            if now >= self.settings.max_mission_time_s:
                self.record.notes.append(f"stopped at the mission time limit {now:.0f} s")
                break
            target = min(scheduled[0].t if scheduled else math.inf, now + chunk)
            await self.backend.advance(target)
        return self.report()

    def reject(self, event: Event, error: AgenticSwarmError) -> None:
        """A scheduled event that cannot be applied is rejected as that event; the mission flies on."""
        self.record.events.append({**event_summary(event), "applied_at_s": round(self.state.t, 3),
                                   "installed": False, "rejected": str(error)})
        self.record.notes.append(f"t={self.state.t:.1f}s {event.type} rejected: {error}")

    def _quiescent(self) -> bool:
        return all(not u.operational or u.mode in (VehicleMode.landed, VehicleMode.holding, VehicleMode.failed)
                   for u in self.state.uavs.values())

    def _refresh(self) -> None:
        """Positions, batteries and modes from the backend's latest telemetry."""
        self.state.t = self.backend.now_s
        for uav_id, tel in self.backend.snapshot().items():
            view = self.state.uavs[uav_id]
            view.position, view.battery, view.mode, view.odometer_m = tel.position, tel.battery, tel.mode, tel.odometer_m
            if tel.mode == VehicleMode.failed:
                view.operational = False
            if tel.mode in (VehicleMode.landed, VehicleMode.failed):
                self._ground[uav_id] = tel.position
            elif uav_id in self._ground and (tel.mode in (VehicleMode.serving, VehicleMode.waiting)
                                             or math.dist(tel.position, self._ground[uav_id]) > GROUND_TOLERANCE_M):
                self._ground.pop(uav_id)

    # --- report ----------------------------------------------------------------------------

    def report(self) -> ExecutionReport:
        self._refresh()
        self.trace.flush()
        return build_report(name=self.ctx.name, variant=self.ablation or "full", tasks=self.ctx.tasks,
                            fleet=self.ctx.fleet, state=self.state, record=self.record, plan=self.plan)
