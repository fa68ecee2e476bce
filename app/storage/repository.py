"""The mission repository: what the service persists and the Protocol any store implements.

SQLite (:mod:`app.storage.sqlite`) is the default; PostgreSQL can implement the same
Protocol (JSON columns, ``UNIQUE (mission_id, client_id)`` for idempotent events,
compare-and-set status updates). Records carry plain JSON-able dicts: the store never
imports planning code, and the service converts at the boundary.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Protocol, runtime_checkable


class MissionStatus(StrEnum):
    """Lifecycle: planned -> executing -> completed | aborted; a restart turns executing into interrupted."""

    planned = "planned"
    executing = "executing"
    completed = "completed"
    aborted = "aborted"
    interrupted = "interrupted"


#: status -> statuses it may move to (anything else is a 409)
TRANSITIONS: dict[MissionStatus, frozenset[MissionStatus]] = {
    MissionStatus.planned: frozenset({MissionStatus.executing, MissionStatus.aborted}),
    MissionStatus.executing: frozenset({MissionStatus.completed, MissionStatus.aborted, MissionStatus.interrupted}),
    MissionStatus.interrupted: frozenset({MissionStatus.executing, MissionStatus.aborted}),
    MissionStatus.completed: frozenset(),
    MissionStatus.aborted: frozenset(),
}


@dataclass
class MissionRecord:
    """One mission as stored: its inputs, the planned mission JSON and the execution so far."""

    id: str
    name: str
    status: MissionStatus
    created_at: float  # unix time [s]
    updated_at: float
    inputs: dict[str, Any]  # fleet, scene parameters, spec or instruction, semantic map, image file name
    planned: dict[str, Any]  # the planned mission (DESIGN.md "Outputs users see") + graph
    status_detail: str = ""
    execution: dict[str, Any] | None = None  # backend, speedup, latest state snapshot
    report: dict[str, Any] | None = None
    owner: str | None = None  # the principal (API key name) that created it; None when auth is off


@dataclass
class MissionSummary:
    id: str
    name: str
    status: MissionStatus
    created_at: float
    updated_at: float
    status_detail: str = ""
    owner: str | None = None


@dataclass
class EventRecord:
    """A runtime event as applied: its order, its optional idempotency key and the replanning outcome."""

    mission_id: str
    seq: int
    event: dict[str, Any]
    outcome: dict[str, Any] = field(default_factory=dict)
    client_id: str | None = None
    created_at: float = 0.0
    principal: str | None = None  # who posted it (API key name); None when auth is off


@runtime_checkable
class MissionRepository(Protocol):
    """Persistence of missions and their events. Unknown ids raise NotFoundError; an illegal
    status change raises ConflictError and changes nothing."""

    def add(self, record: MissionRecord) -> None:
        """Store a new mission (its id must be new)."""
        ...

    def get(self, mission_id: str) -> MissionRecord: ...

    def list(self, *, limit: int = 100, offset: int = 0, status: MissionStatus | None = None,
             owner: str | None = None) -> list[MissionSummary]:
        """Newest first (only ``owner``'s missions when given)."""
        ...

    def set_status(
        self, mission_id: str, status: MissionStatus, *, detail: str = "", expected: frozenset[MissionStatus] | None = None
    ) -> MissionRecord:
        """Move to ``status`` if the transition is legal (and the current status is in ``expected``)."""
        ...

    def save_execution(self, mission_id: str, execution: dict[str, Any] | None = None,
                       report: dict[str, Any] | None = None) -> None:
        """Replace the execution snapshot and/or the report (None leaves a field as it is)."""
        ...

    def save_planned(self, mission_id: str, planned: dict[str, Any]) -> None:
        """Replace the planned mission (a residual replan installed a new plan)."""
        ...

    def add_event(self, record: EventRecord) -> EventRecord:
        """Append an event (``seq`` is assigned); a repeated ``client_id`` returns the stored one unchanged."""
        ...

    def find_event(self, mission_id: str, client_id: str) -> EventRecord | None: ...

    def events(self, mission_id: str) -> list[EventRecord]: ...

    def ping(self) -> bool:
        """True when the store answers (health check)."""
        ...

    def close(self) -> None: ...
