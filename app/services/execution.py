"""The execution supervisor (paper Algorithm 1, lines 12-20): fly the plan on a fleet backend,
take runtime events, rebuild the residual mission, replan and install only validated plans.

One supervisor per mission run. It owns the execution state S_t, listens to the backend's
task events, and reports the run's metrics (:mod:`app.services.execution_report`). Hooks for its
owner: ``on_plan_installed`` hears of every installed plan; :meth:`ExecutionSupervisor.restore_state`
starts it from a saved S_t.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

from app.config import Settings
from app.domain.checks import coupled_pairs
from app.domain.events import Event
from app.domain.execution import (
    ExecutionState, FleetMessage, RouteUpload, TaskEvent, TaskEventKind, TaskItem, TaskStatus, UAVExecution,
    VehicleMode,
)
from app.domain.fleet import Fleet
from app.domain.plan import Plan
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.errors import AgenticSwarmError, ConflictError
from app.fleet.backend import FaultInjection, FleetBackend
from app.planner.energy import EnergyModel, LinearEnergyModel
from app.planner.residual import affected_tasks, home_leg_energy, residual_mission
from app.planner.validator import validate_plan
from app.services.execution_report import HOME_TOLERANCE_M, ExecutionReport, RunRecorder, latency_summary
from app.services.pipeline import Grids, planner_config, plan_tasks
from app.services.runtime_events import CheckedEvent, check_event, event_summary

Ablation = Literal["capability", "path", "residual"]
ABLATION_OVERRIDES: dict[str, dict[str, Any]] = {
    "capability": {"ignore_capabilities": True},
    "path": {"straight_line_costs": True},
    "residual": {},
}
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
    events: list[Event] = field(default_factory=list)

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
        self.model = energy_model or LinearEnergyModel()
        self.overrides = dict(ABLATION_OVERRIDES.get(ablation or "", {}))
        self.gated = ablation not in ("capability", "path")  # ablated reasoning has no validator to stop it
        self.state = ExecutionState(uavs={
            u.id: UAVExecution(u.id, u.position, u.battery, operational=u.operational) for u in context.fleet.uavs
        }, status={t.id: TaskStatus.pending for t in context.tasks})
        self.record = RunRecorder()
        self.plan: Plan | None = None
        self.on_plan_installed = on_plan_installed
        self._by_id = {t.id: t for t in context.tasks}
        self._first_of = {b: a for a, b in coupled_pairs(context.tasks)}
        self._live: asyncio.Queue[CheckedEvent] = asyncio.Queue()
        self._plans = 0
        self._on_reserve: set[str] = set()  # UAVs an event left unable to keep their reserve
        backend.subscribe(self._on_message)

    def restore_state(self, state: ExecutionState, *, reason: str = "a restart") -> None:
        """Continue from a saved S_t (done work stays done, positions and batteries as saved) instead of
        the fleet's initial state. Call it before the first plan is installed; its UAVs must be the fleet's."""
        if self.plan is not None:
            raise ConflictError("the execution state can only be restored before the first plan is installed",
                                where="execution.state")
        if set(state.uavs) != set(self.state.uavs):
            raise ConflictError(f"the saved execution state has UAVs {sorted(state.uavs)}, the mission's fleet "
                                f"{sorted(self.state.uavs)}", where="execution.state")
        self.state = state
        self.record.notes.append(f"resumed after {reason} at mission time {state.t:.1f} s")

    # --- plans -----------------------------------------------------------------------------

    async def install(self, plan: Plan, *, fleet: Fleet, tasks: list[Task], violations: list | None = None) -> None:
        """Upload every route; statuses and the state's route views follow the plan. ``violations``
        are the plan's from a full validation; without them the plan is validated here."""
        by_id = {t.id: t for t in tasks}
        self._plans += 1
        if violations is None:
            violations = self._plan_violations(plan, fleet=fleet, tasks=tasks)
        for v in violations:
            self.record.violation(v.kind, v.uav, v.task if v.kind != "collision" else f"plan{self._plans}", v.detail)
        for route in plan.routes:
            uav = fleet.get(route.uav)
            items = tuple(
                TaskItem(task=e.task, waypoint=route.task_waypoints[e.task], service_s=e.end_s - e.start_s,
                         energy=self.model.task_energy(uav, by_id[e.task]), not_before_s=e.start_s)
                for e in route.schedule
            )
            await self.backend.upload(RouteUpload(route.uav, tuple(route.waypoints), items))
            view = self.state.uavs[route.uav]
            view.route, view.active_task = list(route.tasks), None
        for task_id, status in self.state.status.items():
            if status == TaskStatus.active:
                self.state.status[task_id] = TaskStatus.pending  # service restarts on the new route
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

    async def replan(self, reason: str) -> bool:
        """Residual replanning from the current state; installs the plan only if it validates."""
        self._refresh()
        config = planner_config(self.settings, **self.overrides)
        forget = self.ablation == "residual"
        home = home_leg_energy(self._current_fleet(), grid=self.ctx.grids.planning, fine=self.ctx.grids.fine,
                               raw=self.ctx.grids.raw, config=config)
        res = residual_mission(tasks=self.ctx.tasks, fleet=self.ctx.fleet, state=self.state,
                               forget_progress=forget, home_energy=home)
        self._on_reserve = {u.id for u in res.fleet.uavs if u.reserve is not None
                            and u.reserve < self.ctx.fleet.reserve_of(self.ctx.fleet.get(u.id))}
        homebound = [self.state.uavs[u] for u in self._on_reserve | {u for u, v in self.state.uavs.items() if v.recalled}]
        if not forget and any(v.carrying for v in homebound):
            # A UAV flying home on its reserve takes its payload with it: the pickup must be flown again.
            for view in homebound:
                self._payload_lost(view, how="returns home with")
            res = residual_mission(tasks=self.ctx.tasks, fleet=self.ctx.fleet, state=self.state,
                                   forget_progress=forget, home_energy=home)
        self.record.notes.extend(f"t={self.state.t:.1f}s {n}" for n in res.notes)
        overrides = {**self.overrides, "metaheuristic": self.settings.replan_metaheuristic,
                     "time_limit_s": self.settings.replan_time_limit_s}
        try:
            outcome, violations = plan_tasks(
                name=self.ctx.name, fleet=res.fleet, tasks=res.tasks, grids=self.ctx.grids, settings=self.settings,
                completed=res.completed, previous_assignment=res.previous_assignment,
                initial_routes=res.initial_routes, mission_time_s=res.mission_time_s, config_overrides=overrides)
        except (RuntimeError, AgenticSwarmError) as exc:  # e.g. cyclic waits once dependencies are ablated
            self.record.rejected.append(f"t={self.state.t:.1f}s {reason}: no plan ({exc})")
            return False
        if violations and self.gated:
            self.record.rejected.append(f"t={self.state.t:.1f}s {reason}: " + "; ".join(str(v) for v in violations[:3]))
            return False
        # plan_tasks validated with every check unless capabilities are ablated: count those, don't redo them
        await self.install(outcome.plan, fleet=res.fleet, tasks=res.tasks,
                           violations=None if self.ablation == "capability" else violations)
        return True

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
                           meters_per_pixel=self.ctx.meters_per_pixel)

    async def inject(self, event: Event) -> None:
        """A live event: validated now (raises, mission untouched), applied at the next step."""
        self._live.put_nowait(self.check(event))

    async def apply(self, checked: CheckedEvent) -> None:
        t0 = time.perf_counter()
        event, state, backend = checked.event, self.state, self.backend
        uav = state.uavs.get(getattr(event, "uav", "") or "")
        faults = backend if isinstance(backend, FaultInjection) else None
        if event.type in ("uav_failure", "battery_update"):
            self.record.affected.update(affected_tasks(state, uav.id))
            self.record.disruptions.append(state.t)
        if event.type == "uav_failure":
            faults.inject_failure(uav.id) if faults else await backend.hold(uav.id)
            uav.operational, uav.route, uav.active_task = False, [], None
            self._payload_lost(uav)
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
            self._by_id.update({t.id: t for t in checked.new_tasks})
            self._first_of = {b: a for a, b in coupled_pairs(self.ctx.tasks)}
            for t in checked.new_tasks:
                state.status[t.id] = TaskStatus.pending
            self.record.disruptions.append(state.t)
        installed = await self.replan(event.type)
        if not installed and event.type == "return_home":
            await backend.return_home(uav.id)  # no valid plan: fall back on the vehicle's own RTL
        latency = time.perf_counter() - t0
        self.record.latencies.append(round(latency, 4))
        self.record.events.append({**event_summary(event), "applied_at_s": round(state.t, 3),
                                   "installed": installed, "latency_s": round(latency, 4)})

    # --- running ---------------------------------------------------------------------------

    async def run(self, plan: Plan, *, fleet: Fleet, tasks: list[Task], events: Iterable[Event] = ()) -> ExecutionReport:
        """Fly ``plan`` with the scheduled ``events`` (mission time ``t``) until every UAV is down."""
        await self.install(plan, fleet=fleet, tasks=tasks)
        scheduled = sorted(events, key=lambda e: e.t or 0.0)
        await self.backend.start()
        chunk = max(self.settings.execution_chunk_s, self.settings.emulator_step_s)
        while True:
            while not self._live.empty():
                await self.apply(self._live.get_nowait())
            now = self.backend.now_s
            if scheduled and (scheduled[0].t or 0.0) <= now + 1e-9:
                await self.apply(self.check(scheduled.pop(0)))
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

    def _on_message(self, message: FleetMessage) -> None:
        if not isinstance(message, TaskEvent):
            return
        view = self.state.uavs[message.uav]
        if message.kind == TaskEventKind.started and message.task:
            self._check_service(message.uav, message.task, message.t)
            self.state.status[message.task] = TaskStatus.active
            view.active_task = message.task
        elif message.kind == TaskEventKind.done and message.task:
            self._done(message.uav, message.task, message.t)
        elif message.kind == TaskEventKind.landed:
            self.record.landings[message.uav] = message.t
            uav = self.ctx.fleet.get(message.uav)
            if (message.battery or 0.0) < self.ctx.fleet.reserve_of(uav) - 1e-6:
                if message.uav in self._on_reserve:  # the event left no way to keep it: not a planning fault
                    self.record.notes.append(f"{message.uav} landed on its reserve ({message.battery:.3f})")
                else:
                    self.record.violation("energy", message.uav, None, f"landed with {message.battery:.4f}")
        elif message.kind == TaskEventKind.failed:
            view.operational = False
            self._payload_lost(view)
            self.record.notes.append(f"t={message.t:.1f}s {message.uav} dropped out (battery {message.battery:.3f})")

    def _payload_lost(self, uav: UAVExecution, how: str = "lost with") -> None:
        """A pickup's effect is the payload on board: if its carrier goes down (or heads home with it),
        the pickup is undone."""
        for pickup in uav.carrying:
            self.state.status[pickup] = TaskStatus.pending
            self.state.done_by.pop(pickup, None)
            self.state.done_at.pop(pickup, None)
            self.record.notes.append(f"t={self.state.t:.1f}s payload of {pickup} {how} {uav.id}: pickup re-queued")
        uav.carrying = []

    def _done(self, uav_id: str, task_id: str, t: float) -> None:
        state, view, task = self.state, self.state.uavs[uav_id], self._by_id[task_id]
        if state.status.get(task_id) == TaskStatus.done or task_id in state.done_by:
            self.record.repeats += 1
        state.status[task_id] = TaskStatus.done
        state.done_by.setdefault(task_id, uav_id)
        state.done_at[task_id] = t
        self.record.services.append((task_id, uav_id, t))
        if task.target.patch_id:
            state.completed_patches.add(task.target.patch_id)
        elif task.target.object_id:
            state.completed_targets.add(task.target.object_id)
        view.active_task = None
        view.route = [x for x in view.route if x != task_id]
        if task_id in self._first_of:
            view.carrying = [x for x in view.carrying if x != self._first_of[task_id]]
        elif any(a == task_id for a in self._first_of.values()):
            view.carrying.append(task_id)

    def _check_service(self, uav_id: str, task_id: str, t: float) -> None:
        """Trace checks at the start of a service: capability, payload, precedence, coupling."""
        task, uav = self._by_id[task_id], self.ctx.fleet.get(uav_id)
        missing = sorted(set(task.capabilities) - set(uav.capabilities))
        if missing:
            self.record.violation("capability", uav_id, task_id, f"served without {missing}")
        if task.payload_kg > uav.payload_kg + 1e-9:
            self.record.violation("payload", uav_id, task_id, f"needs {task.payload_kg} kg")
        for pred in task.after:
            if self.state.status.get(pred) == TaskStatus.cancelled:
                continue
            if self.state.done_at.get(pred, math.inf) > t + 1e-3:
                self.record.violation("precedence", uav_id, task_id, f"started before {pred} ended")
        first = self._first_of.get(task_id)
        if first and self.state.status.get(first) != TaskStatus.cancelled:
            if self.state.done_by.get(first) != uav_id or first not in self.state.uavs[uav_id].carrying:
                self.record.violation("coupling", uav_id, task_id, f"{first} was not flown by this UAV first")

    # --- report ----------------------------------------------------------------------------

    def report(self) -> ExecutionReport:
        self._refresh()
        state, rec = self.state, self.record
        live = [t for t in self.ctx.tasks if state.status[t.id] != TaskStatus.cancelled]
        done = {t.id for t in live if state.status[t.id] == TaskStatus.done}
        inserted = [t.id for t in live if t.inserted]
        deferred = {d.task: d.reason.value for d in (self.plan.deferred if self.plan else [])}
        operational = [u for u in state.uavs.values() if u.operational]
        home = [u for u in operational if u.mode == VehicleMode.landed
                and math.dist(u.position, self.ctx.fleet.get(u.id).home_point) <= HOME_TOLERANCE_M]
        ends = [t for _, _, t in rec.services] + [rec.landings[u.id] for u in operational if u.id in rec.landings]
        median, worst = latency_summary(rec.latencies)
        return ExecutionReport(
            name=self.ctx.name, variant=self.ablation or "full",
            tasks_completed=len(done), tasks_total=len(live),
            tasks_cancelled=len(self.ctx.tasks) - len(live), runtime_events=len(rec.events),
            affected_tasks_recovered=len(rec.affected & done), affected_tasks=len(rec.affected),
            inserted_tasks_completed=len(set(inserted) & done), inserted_tasks=len(inserted),
            mission_time_s=round(max(ends, default=0.0), 3),
            operational_uavs_home=len(home), operational_uavs=len(operational),
            repeated_work=rec.repeats, repeated_work_pct=round(100.0 * rec.repeats / max(len(done), 1), 1),
            distance_m=round(sum(u.odometer_m for u in state.uavs.values()), 3),
            recovery_time_s=rec.recovery_time(), constraint_violations=len(rec.violations),
            replan_latency_s=rec.latencies, replan_latency_median_s=median, replan_latency_max_s=worst,
            replans_rejected=rec.rejected,
            unfinished={t.id: deferred.get(t.id, state.status[t.id].value) for t in live if t.id not in done},
            violations=sorted(rec.violations.values()), notes=rec.notes, events=rec.events,
        )
