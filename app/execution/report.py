"""Run metrics (DESIGN.md "Report", paper Table III and §V-D): recorded during execution, summarised at the end.

Definitions:
- affected task: unfinished work assigned to a UAV when a failure or battery event hit it;
  recovered when it is eventually completed (by any UAV).
- repeated_work: services of a task that was already completed (the no-residual ablation does this), of a
  pickup flown again because its payload was lost with its carrier, and services a replan interrupted
  and started again (the supervisor lets services in progress finish, so the full system does not).
- recovery_time_s: per disruptive event, the time from the event to the end of the last task service
  after it; the figure is the mean over events.
- constraint_violations: distinct violations of installed plans (independent validator, full checks)
  plus violations seen in the executed trace (capability, payload, precedence, coupling, landing
  below the reserve).
- replan_latency_s: per event, wall time from taking the event to the installed plan.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel, Field

from app.domain.execution import ExecutionState, TaskStatus, VehicleMode
from app.domain.fleet import Fleet
from app.domain.plan import Plan
from app.domain.tasks import Task

HOME_TOLERANCE_M = 0.5


class ExecutionReport(BaseModel):
    name: str
    variant: str = "full"
    tasks_completed: int
    tasks_total: int
    tasks_cancelled: int = 0
    runtime_events: int
    affected_tasks_recovered: int
    affected_tasks: int
    inserted_tasks_completed: int
    inserted_tasks: int
    mission_time_s: float
    operational_uavs_home: int
    operational_uavs: int
    repeated_work: int
    repeated_work_pct: float
    distance_m: float
    recovery_time_s: float
    constraint_violations: int
    replan_latency_s: list[float]
    replan_latency_median_s: float | None = None
    replan_latency_max_s: float | None = None
    replans_rejected: list[str] = Field(default_factory=list)
    initial_plan_valid: bool = True
    unfinished: dict[str, str] = Field(default_factory=dict, description="task -> status or deferral reason")
    violations: list[str] = Field(default_factory=list)
    notes: list[str] = Field(default_factory=list)
    events: list[dict[str, Any]] = Field(default_factory=list)


@dataclass
class RunRecorder:
    """Everything the supervisor observes that the report needs."""

    affected: set[str] = field(default_factory=set)
    services: list[tuple[str, str, float]] = field(default_factory=list)  # (task, uav, end time)
    repeats: int = 0
    disruptions: list[float] = field(default_factory=list)  # event times [s]
    latencies: list[float] = field(default_factory=list)
    rejected: list[str] = field(default_factory=list)
    violations: dict[tuple[str, str | None, str | None], str] = field(default_factory=dict)
    landings: dict[str, float] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def violation(self, kind: str, uav: str | None, task: str | None, detail: str) -> None:
        self.violations.setdefault((kind, uav, task), f"{kind} [{'/'.join(x for x in (uav, task) if x)}]: {detail}")

    def recovery_time(self) -> float:
        spans = []
        for t_event in self.disruptions:
            after = [end for _, _, end in self.services if end >= t_event]
            spans.append(max(after) - t_event if after else 0.0)
        return round(statistics.fmean(spans), 3) if spans else 0.0


def latency_summary(latencies: list[float]) -> tuple[float | None, float | None]:
    if not latencies:
        return None, None
    return round(statistics.median(latencies), 4), round(max(latencies), 4)


def build_report(
    *, name: str, variant: str, tasks: list[Task], fleet: Fleet, state: ExecutionState, record: RunRecorder,
    plan: Plan | None,
) -> ExecutionReport:
    """The run's figures from S_t, what was recorded and the installed ``plan`` (for deferral reasons)."""
    rec = record
    live = [t for t in tasks if state.status[t.id] != TaskStatus.cancelled]
    done = {t.id for t in live if state.status[t.id] == TaskStatus.done}
    inserted = [t.id for t in live if t.inserted]
    deferred = {d.task: d.reason.value for d in (plan.deferred if plan else [])}
    operational = [u for u in state.uavs.values() if u.operational]
    home = [u for u in operational if u.mode == VehicleMode.landed
            and math.dist(u.position, fleet.get(u.id).home_point) <= HOME_TOLERANCE_M]
    ends = [t for _, _, t in rec.services] + [rec.landings[u.id] for u in operational if u.id in rec.landings]
    median, worst = latency_summary(rec.latencies)
    return ExecutionReport(
        name=name, variant=variant,
        tasks_completed=len(done), tasks_total=len(live),
        tasks_cancelled=len(tasks) - len(live), runtime_events=len(rec.events),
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
