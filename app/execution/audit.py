"""An independent audit of an executed run: what the fleet actually flew, checked against the
mission's rules from the raw backend messages alone.

It shares no bookkeeping with the supervisor or :mod:`app.execution.trace`: it replays the task
events (started, done, landed, failed) and the battery samples a :class:`FlightLog` heard, with the
mission's tasks and fleet and the runtime events as applied, and reports every breach:
precedence by actual start and end times, couplings (same UAV, in order, no drop-out between),
capabilities and payload, no service by a failed UAV, battery never below 0 and no landing under
the reserve unless an event took the reserve away, repeated work (a task served to the end twice,
or a service started again after an interruption that was not a failure). With the plans as they were
installed (``FlightLog.plan_installed`` as the supervisor's ``on_plan_installed``) it also checks the
one timeline: every service starts when the validated plan in force scheduled it, so what the
validator checked is what was flown (a vehicle later than its schedule can make a successor that waits
for the scheduled end start before the real one). The robustness benchmark
(benchmarks/bench_robustness.py) and the execution tests run it after every run.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from app.domain.checks import coupled_pairs
from app.domain.execution import FleetMessage, TaskEvent, TaskEventKind, Telemetry
from app.domain.fleet import Fleet
from app.domain.plan import Plan
from app.domain.tasks import Task

TIME_EPS = 1e-3
BATTERY_EPS = 1e-6


@dataclass
class FlightLog:
    """Subscribe it to a backend (``backend.subscribe(log)``): keeps every task event and the
    lowest battery each UAV reported."""

    events: list[TaskEvent] = field(default_factory=list)
    min_battery: dict[str, float] = field(default_factory=dict)
    # (number of task events heard before the plan was installed, (UAV, task) -> scheduled start [s])
    installs: list[tuple[int, dict[tuple[str, str], float]]] = field(default_factory=list)

    def plan_installed(self, plan: Plan, state: Any = None) -> None:
        """The supervisor's ``on_plan_installed`` hook: the schedule every later service is held to."""
        self.installs.append((len(self.events), {(r.uav, e.task): e.start_s for r in plan.routes for e in r.schedule}))

    def __call__(self, message: FleetMessage) -> None:
        if isinstance(message, TaskEvent):
            self.events.append(message)
        battery = message.battery if isinstance(message, (Telemetry, TaskEvent)) else None
        if battery is not None:
            self.min_battery[message.uav] = min(self.min_battery.get(message.uav, math.inf), battery)


@dataclass
class Service:
    task: str
    uav: str
    start: float
    end: float | None = None  # None: interrupted
    lost: bool = False  # interrupted by its UAV going down


@dataclass
class Audit:
    violations: list[str] = field(default_factory=list)
    repeated_work: int = 0
    services: list[Service] = field(default_factory=list)
    timeline: list[str] = field(default_factory=list)  # services not started when the plan in force said

    def add(self, kind: str, who: str, detail: str) -> None:
        self.violations.append(f"{kind} [{who}]: {detail}")


def audit_run(
    log: FlightLog, *, tasks: Iterable[Task], fleet: Fleet, applied_events: Iterable[dict[str, Any]],
    cancelled: Iterable[str] = (),
) -> Audit:
    """Audit the flown trace. ``applied_events`` are the report's ``events`` (type, uav, battery,
    ``applied_at_s``); ``cancelled`` the tasks a cancellation removed (their dependants are free)."""
    tasks = list(tasks)
    by_id = {t.id: t for t in tasks}
    cancelled = set(cancelled)
    applied = sorted(applied_events, key=lambda e: e.get("applied_at_s", 0.0))
    audit = Audit()
    open_service: dict[str, Service] = {}  # uav -> service in progress
    down: dict[str, bool] = {u.id: not u.operational for u in fleet.uavs}
    restores = [(e["applied_at_s"], e["uav"]) for e in applied if e.get("type") == "uav_restore"]
    injected = [(e["uav"], e["applied_at_s"]) for e in applied if e.get("type") == "uav_failure"]
    battery_hit = {e["uav"] for e in applied if e.get("type") in ("battery_update", "uav_restore")}

    def restore_until(t: float, *, hold: str | None = None) -> None:
        # a restore always follows its UAV's drop-out: one in the same instant as ``hold``'s failure
        # message is that outage's restore and comes after it
        for r in [r for r in restores if r[0] <= t + TIME_EPS and not (r[1] == hold and r[0] >= t - TIME_EPS)]:
            restores.remove(r)
            down[r[1]] = False

    for ev in sorted(log.events, key=lambda e: e.t):
        restore_until(ev.t, hold=ev.uav if ev.kind == TaskEventKind.failed else None)
        uav = fleet.get(ev.uav)
        if ev.kind == TaskEventKind.started and ev.task:
            if down[ev.uav]:
                audit.add("failed_uav", f"{ev.uav}/{ev.task}", f"service started at {ev.t:.2f} s by a failed UAV")
            open_service.pop(ev.uav, None)  # a new route replaced the service in progress
            task = by_id[ev.task]
            missing = sorted(set(task.capabilities) - set(uav.capabilities))
            if missing:
                audit.add("capability", f"{ev.uav}/{ev.task}", f"served without {missing}")
            if task.payload_kg > uav.payload_kg + 1e-9:
                audit.add("payload", f"{ev.uav}/{ev.task}", f"needs {task.payload_kg} kg, carries {uav.payload_kg}")
            service = Service(ev.task, ev.uav, ev.t)
            open_service[ev.uav] = service
            audit.services.append(service)
        elif ev.kind == TaskEventKind.done and ev.task:
            service = open_service.pop(ev.uav, None)
            if service is None or service.task != ev.task:
                audit.add("trace", f"{ev.uav}/{ev.task}", f"done at {ev.t:.2f} s without a start")
                continue
            if down[ev.uav]:
                audit.add("failed_uav", f"{ev.uav}/{ev.task}", f"service ended at {ev.t:.2f} s by a failed UAV")
            service.end = ev.t
        elif ev.kind == TaskEventKind.failed:
            if (service := open_service.pop(ev.uav, None)) is not None:
                service.lost = True
            down[ev.uav] = True
            restore_until(ev.t)
            if not any(u == ev.uav and abs(t - ev.t) <= 2 * TIME_EPS for u, t in injected):
                audit.add("energy", ev.uav, f"dropped out at {ev.t:.2f} s (battery {ev.battery or 0.0:.4f})")
        elif ev.kind == TaskEventKind.landed:
            open_service.pop(ev.uav, None)
            if (ev.battery or 0.0) < fleet.reserve_of(uav) - BATTERY_EPS and ev.uav not in battery_hit:
                audit.add("energy", ev.uav, f"landed with {ev.battery:.4f}, reserve {fleet.reserve_of(uav):.4f}")
    for uav_id, low in log.min_battery.items():
        if low < -BATTERY_EPS:
            audit.add("energy", uav_id, f"battery fell to {low:.4f}")

    done = [s for s in audit.services if s.end is not None]
    ends: dict[str, list[float]] = {}
    for s in done:
        ends.setdefault(s.task, []).append(s.end)
    # every service of a task beyond the first is repeated work, unless the one before it was lost
    # with its UAV (a failure, not a replan, ended it)
    for task_id in {s.task for s in audit.services}:
        mine = [s for s in audit.services if s.task == task_id]
        audit.repeated_work += max(len(mine) - 1 - sum(s.lost for s in mine), 0)
    for s in audit.services:
        for pred in by_id[s.task].after:
            if pred in cancelled:
                continue
            if not any(end <= s.start + TIME_EPS for end in ends.get(pred, [])):
                first = min(ends.get(pred, [math.inf]))
                audit.add("precedence", f"{s.uav}/{s.task}",
                          f"started at {s.start:.2f} s, {pred} ended {'never' if math.isinf(first) else f'at {first:.2f} s'}")
    failures = {u: [e.t for e in log.events if e.kind == TaskEventKind.failed and e.uav == u] for u in down}
    for first, second in coupled_pairs(tasks):
        if first in cancelled:
            continue
        for s in (x for x in audit.services if x.task == second):
            mine = [x.end for x in done if x.task == first and x.uav == s.uav and x.end <= s.start + TIME_EPS]
            if not mine:
                audit.add("coupling", f"{s.uav}/{second}", f"{first} was not served by {s.uav} before it")
            elif any(max(mine) < t < s.start for t in failures[s.uav]):
                audit.add("coupling", f"{s.uav}/{second}", f"{s.uav} dropped out between {first} and {second}")
    audit.timeline = _timeline(log)
    return audit


def _timeline(log: FlightLog) -> list[str]:
    """Each service start against the plan installed last before it was heard (empty without plans)."""
    out: list[str] = []
    if not log.installs:
        return out
    k = 0
    for index, ev in enumerate(log.events):
        while k + 1 < len(log.installs) and log.installs[k + 1][0] <= index:
            k += 1
        if ev.kind != TaskEventKind.started or not ev.task:
            continue
        scheduled = log.installs[k][1].get((ev.uav, ev.task))
        if scheduled is None:
            out.append(f"timeline [{ev.uav}/{ev.task}]: started at {ev.t:.3f} s, not in the plan in force")
        elif abs(ev.t - scheduled) > TIME_EPS:
            out.append(f"timeline [{ev.uav}/{ev.task}]: started at {ev.t:.3f} s, scheduled at {scheduled:.3f} s")
    return out
