"""SQLite implementation of :class:`app.storage.repository.MissionRepository` (the default store).

One connection guarded by a lock (calls come from the event loop and from planning threads);
WAL journal so readers never wait for a writer; JSON documents in TEXT columns. Status
changes are compare-and-set inside one transaction, so an illegal transition changes nothing.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

from app.errors import ConflictError, NotFoundError, StorageError
from app.storage.repository import TRANSITIONS, EventRecord, MissionRecord, MissionStatus, MissionSummary

SCHEMA = """
CREATE TABLE IF NOT EXISTS missions (
    id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    status TEXT NOT NULL,
    status_detail TEXT NOT NULL DEFAULT '',
    created_at REAL NOT NULL,
    updated_at REAL NOT NULL,
    inputs TEXT NOT NULL,
    planned TEXT NOT NULL,
    execution TEXT,
    report TEXT,
    owner TEXT
);
CREATE INDEX IF NOT EXISTS missions_created ON missions (created_at DESC);
CREATE TABLE IF NOT EXISTS events (
    mission_id TEXT NOT NULL REFERENCES missions (id),
    seq INTEGER NOT NULL,
    client_id TEXT,
    event TEXT NOT NULL,
    outcome TEXT NOT NULL,
    created_at REAL NOT NULL,
    principal TEXT,
    PRIMARY KEY (mission_id, seq)
);
CREATE UNIQUE INDEX IF NOT EXISTS events_client ON events (mission_id, client_id) WHERE client_id IS NOT NULL;
"""


#: columns added after the first release: (table, column, type); added in place to an older file
ADDED_COLUMNS = (("missions", "owner", "TEXT"), ("events", "principal", "TEXT"))
_MISSION_COLUMNS = "id, name, status, status_detail, created_at, updated_at, inputs, planned, execution, report, owner"
_EVENT_COLUMNS = "mission_id, seq, event, outcome, client_id, created_at, principal"


def _migrate(db: sqlite3.Connection) -> None:
    for table, column, kind in ADDED_COLUMNS:
        if column not in {row[1] for row in db.execute(f"PRAGMA table_info({table})")}:
            db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {kind}")


def _event(row: tuple) -> EventRecord:
    return EventRecord(row[0], row[1], _load(row[2]), _load(row[3]), row[4], row[5], row[6])


def _dump(value: Any) -> str | None:
    return None if value is None else json.dumps(value, separators=(",", ":"))


def _load(text: str | None) -> Any:
    return None if text is None else json.loads(text)


class SQLiteMissionRepository:
    """Missions and events in one SQLite file (``<data_dir>/agenticswarm.sqlite3``)."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        if str(path) != ":memory:":
            self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._db = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(SCHEMA)
            _migrate(self._db)
        except sqlite3.Error as exc:
            raise StorageError(f"cannot open the mission store {self.path}: {exc}") from None
        self._lock = threading.Lock()

    # --- helpers ---------------------------------------------------------------------------

    def _run(self, sql: str, params: tuple = ()) -> sqlite3.Cursor:
        try:
            return self._db.execute(sql, params)
        except sqlite3.IntegrityError:
            raise
        except sqlite3.Error as exc:
            raise StorageError(f"mission store error: {exc}") from None

    @staticmethod
    def _record(row: sqlite3.Row | tuple) -> MissionRecord:
        (mid, name, status, detail, created, updated, inputs, planned, execution, report, owner) = row
        return MissionRecord(
            id=mid, name=name, status=MissionStatus(status), status_detail=detail, created_at=created,
            updated_at=updated, inputs=_load(inputs), planned=_load(planned), execution=_load(execution),
            report=_load(report), owner=owner,
        )

    def _get_row(self, mission_id: str) -> tuple:
        row = self._run(f"SELECT {_MISSION_COLUMNS} FROM missions WHERE id = ?", (mission_id,)).fetchone()
        if row is None:
            raise NotFoundError(f"no mission {mission_id!r} (GET /missions lists them)", where="mission_id")
        return row

    # --- MissionRepository -----------------------------------------------------------------

    def add(self, record: MissionRecord) -> None:
        with self._lock:
            try:
                self._run(
                    f"INSERT INTO missions ({_MISSION_COLUMNS}) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (record.id, record.name, record.status.value, record.status_detail, record.created_at,
                     record.updated_at, _dump(record.inputs), _dump(record.planned), _dump(record.execution),
                     _dump(record.report), record.owner),
                )
            except sqlite3.IntegrityError:
                raise ConflictError(f"mission {record.id!r} already exists") from None

    def get(self, mission_id: str) -> MissionRecord:
        with self._lock:
            return self._record(self._get_row(mission_id))

    def list(self, *, limit: int = 100, offset: int = 0, status: MissionStatus | None = None,
             owner: str | None = None) -> list[MissionSummary]:
        clauses = [(c, v) for c, v in (("status = ?", status.value if status else None), ("owner = ?", owner))
                   if v is not None]
        where = ("WHERE " + " AND ".join(c for c, _ in clauses)) if clauses else ""
        with self._lock:
            rows = self._run(
                f"SELECT id, name, status, created_at, updated_at, status_detail, owner FROM missions {where} "
                "ORDER BY created_at DESC, id LIMIT ? OFFSET ?", (*(v for _, v in clauses), limit, offset)).fetchall()
        return [MissionSummary(r[0], r[1], MissionStatus(r[2]), r[3], r[4], r[5], r[6]) for r in rows]

    def set_status(
        self, mission_id: str, status: MissionStatus, *, detail: str = "", expected: frozenset[MissionStatus] | None = None
    ) -> MissionRecord:
        with self._lock:
            self._run("BEGIN IMMEDIATE")
            try:
                current = MissionStatus(self._get_row(mission_id)[2])
                if status not in TRANSITIONS[current] or (expected is not None and current not in expected):
                    raise ConflictError(
                        f"mission {mission_id!r} is {current.value}; it cannot become {status.value}",
                        where="status")
                self._run("UPDATE missions SET status = ?, status_detail = ?, updated_at = ? WHERE id = ?",
                          (status.value, detail, time.time(), mission_id))
                self._run("COMMIT")
            except BaseException:
                self._run("ROLLBACK")
                raise
            return self._record(self._get_row(mission_id))

    def save_execution(self, mission_id: str, execution: dict[str, Any] | None = None,
                       report: dict[str, Any] | None = None) -> None:
        with self._lock:
            self._get_row(mission_id)
            if execution is not None:
                self._run("UPDATE missions SET execution = ?, updated_at = ? WHERE id = ?",
                          (_dump(execution), time.time(), mission_id))
            if report is not None:
                self._run("UPDATE missions SET report = ?, updated_at = ? WHERE id = ?",
                          (_dump(report), time.time(), mission_id))

    def save_planned(self, mission_id: str, planned: dict[str, Any]) -> None:
        with self._lock:
            self._get_row(mission_id)
            self._run("UPDATE missions SET planned = ?, updated_at = ? WHERE id = ?",
                      (_dump(planned), time.time(), mission_id))

    def add_event(self, record: EventRecord) -> EventRecord:
        with self._lock:
            self._get_row(record.mission_id)
            if record.client_id is not None:
                existing = self._find_event(record.mission_id, record.client_id)
                if existing is not None:
                    return existing
            self._run("BEGIN IMMEDIATE")
            try:
                seq = self._run("SELECT COALESCE(MAX(seq), 0) + 1 FROM events WHERE mission_id = ?",
                                (record.mission_id,)).fetchone()[0]
                created = record.created_at or time.time()
                self._run("INSERT INTO events (mission_id, seq, client_id, event, outcome, created_at, principal) "
                          "VALUES (?, ?, ?, ?, ?, ?, ?)",
                          (record.mission_id, seq, record.client_id, _dump(record.event), _dump(record.outcome),
                           created, record.principal))
                self._run("COMMIT")
            except BaseException:
                self._run("ROLLBACK")
                raise
            return EventRecord(record.mission_id, seq, record.event, record.outcome, record.client_id, created,
                               record.principal)

    def _find_event(self, mission_id: str, client_id: str) -> EventRecord | None:
        row = self._run(f"SELECT {_EVENT_COLUMNS} FROM events WHERE mission_id = ? AND client_id = ?",
                        (mission_id, client_id)).fetchone()
        return None if row is None else _event(row)

    def find_event(self, mission_id: str, client_id: str) -> EventRecord | None:
        with self._lock:
            return self._find_event(mission_id, client_id)

    def events(self, mission_id: str) -> list[EventRecord]:
        with self._lock:
            rows = self._run(f"SELECT {_EVENT_COLUMNS} FROM events WHERE mission_id = ? ORDER BY seq",
                             (mission_id,)).fetchall()
        return [_event(r) for r in rows]

    def ping(self) -> bool:
        with self._lock:
            try:
                return self._db.execute("SELECT 1").fetchone() == (1,)
            except sqlite3.Error:
                return False

    def close(self) -> None:
        with self._lock:
            self._db.close()


def open_repository(data_dir: Path) -> SQLiteMissionRepository:
    """The default store in ``data_dir``."""
    return SQLiteMissionRepository(Path(data_dir) / "agenticswarm.sqlite3")
