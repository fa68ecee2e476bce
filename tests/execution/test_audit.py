"""The independent trace audit catches what it is meant to: precedence by flown times, a service
restarted after a replan, a coupling split across UAVs, service by a failed UAV, a depleted battery."""

from __future__ import annotations

from app.domain.execution import TaskEvent, TaskEventKind
from app.execution.audit import FlightLog, audit_run
from tests.execution.factories import field_fleet, field_tasks


def flown(*events) -> FlightLog:
    log = FlightLog()
    for kind, uav, t, task, battery in events:
        log(TaskEvent(TaskEventKind(kind), uav, t, task, None, battery))
    return log


def tasks_with_order():
    tasks = field_tasks()
    return [t.model_copy(update={"after": ["look.1"]}) if t.id == "look.2" else t for t in tasks]


def test_clean_trace_has_nothing_to_report():
    log = flown(("started", "A", 1.0, "look.1", 0.9), ("done", "A", 3.0, "look.1", 0.9),
                ("started", "B", 3.0, "look.2", 0.9), ("done", "B", 5.0, "look.2", 0.9),
                ("landed", "A", 9.0, None, 0.8), ("landed", "B", 9.0, None, 0.8))
    audit = audit_run(log, tasks=tasks_with_order(), fleet=field_fleet(), applied_events=[])
    assert audit.violations == [] and audit.repeated_work == 0


def test_breaches_are_found():
    log = flown(("started", "A", 1.0, "look.1", 0.9),
                ("started", "B", 2.0, "look.2", 0.9),  # before look.1 ended
                ("started", "A", 2.5, "look.5", 0.9),  # look.1 abandoned by a new route ...
                ("done", "A", 4.5, "look.5", 0.9),
                ("started", "C", 5.0, "look.1", 0.9), ("done", "C", 7.0, "look.1", 0.9),  # ... and flown again
                ("started", "C", 8.0, "pick.1", 0.9), ("done", "C", 10.0, "pick.1", 0.9),
                ("started", "A", 11.0, "drop.1", 0.9),  # A lacks payload and never picked up
                ("failed", "B", 12.0, None, 0.0),  # not an injected failure: ran dry
                ("started", "B", 13.0, "look.3", 0.0),  # ... and serves while down
                ("landed", "A", 20.0, None, 0.05))  # under the reserve with no battery event
    audit = audit_run(log, tasks=tasks_with_order(), fleet=field_fleet(),
                      applied_events=[{"type": "uav_failure", "uav": "C", "applied_at_s": 30.0}])
    kinds = sorted({v.split(" ")[0] for v in audit.violations})
    assert kinds == ["capability", "coupling", "energy", "failed_uav", "payload", "precedence"]
    assert audit.repeated_work == 1
