"""API keys and the audit log in the service's SQLite file (tables ``api_keys`` and ``audit``).

Only a salted SHA-256 of each key's secret is stored; the secret itself is shown once, when the key is
made. The audit log keeps one row per state-changing request (who, when, from where, what, outcome).
Its own connection to the same file as the missions (WAL: writers never block readers).
"""

from __future__ import annotations

import sqlite3
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from app.errors import NotFoundError, StorageError

SCHEMA = """
CREATE TABLE IF NOT EXISTS api_keys (
    id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    role TEXT NOT NULL,
    salt TEXT NOT NULL,
    hash TEXT NOT NULL,
    own_missions INTEGER NOT NULL DEFAULT 0,
    created_at REAL NOT NULL,
    created_by TEXT,
    revoked_at REAL
);
CREATE TABLE IF NOT EXISTS audit (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    at REAL NOT NULL,
    request_id TEXT NOT NULL,
    principal TEXT,
    key_id TEXT,
    client TEXT,
    method TEXT NOT NULL,
    path TEXT NOT NULL,
    mission_id TEXT,
    status INTEGER NOT NULL,
    duration_ms REAL
);
CREATE INDEX IF NOT EXISTS audit_mission ON audit (mission_id, seq);
"""


@dataclass
class KeyRecord:
    id: str
    name: str
    role: str
    salt: str
    hash: str  # hex sha256(salt + secret)
    own_missions: bool = False
    created_at: float = 0.0
    created_by: str | None = None
    revoked_at: float | None = None


@dataclass
class AuditRecord:
    at: float
    request_id: str
    principal: str | None
    key_id: str | None
    client: str | None
    method: str
    path: str
    mission_id: str | None
    status: int
    duration_ms: float | None = None
    seq: int = 0


_KEY_COLUMNS = "id, name, role, salt, hash, own_missions, created_at, created_by, revoked_at"
_AUDIT_COLUMNS = "at, request_id, principal, key_id, client, method, path, mission_id, status, duration_ms, seq"


class SQLiteSecurityStore:
    """Keys and audit rows in ``<data_dir>/agenticswarm.sqlite3`` (the missions' file)."""

    def __init__(self, path: Path | str, *, audit_max_rows: int = 200_000) -> None:
        self.audit_max_rows = audit_max_rows
        try:
            self._db = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None, timeout=10)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")  # WAL: durable at checkpoints, no fsync per audit row
            self._db.executescript(SCHEMA)
        except sqlite3.Error as exc:
            raise StorageError(f"cannot open the key and audit store {path}: {exc}") from None
        self._lock = threading.Lock()
        self._writes = 0

    def _run(self, sql: str, params: tuple = ()) -> sqlite3.Cursor:
        try:
            return self._db.execute(sql, params)
        except sqlite3.Error as exc:
            raise StorageError(f"key and audit store error: {exc}") from None

    # --- keys ------------------------------------------------------------------------------

    def add_key(self, key: KeyRecord) -> None:
        with self._lock:
            self._run(f"INSERT INTO api_keys ({_KEY_COLUMNS}) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                      (key.id, key.name, key.role, key.salt, key.hash, int(key.own_missions),
                       key.created_at or time.time(), key.created_by, key.revoked_at))

    def get_key(self, key_id: str) -> KeyRecord | None:
        with self._lock:
            row = self._run(f"SELECT {_KEY_COLUMNS} FROM api_keys WHERE id = ?", (key_id,)).fetchone()
        return None if row is None else KeyRecord(*row[:5], bool(row[5]), *row[6:])

    def keys(self, *, include_revoked: bool = True) -> list[KeyRecord]:
        where = "" if include_revoked else "WHERE revoked_at IS NULL"
        with self._lock:
            rows = self._run(f"SELECT {_KEY_COLUMNS} FROM api_keys {where} ORDER BY created_at").fetchall()
        return [KeyRecord(*r[:5], bool(r[5]), *r[6:]) for r in rows]

    def active_keys(self) -> int:
        with self._lock:
            return self._run("SELECT COUNT(*) FROM api_keys WHERE revoked_at IS NULL").fetchone()[0]

    def revoke_key(self, key_id: str) -> KeyRecord:
        with self._lock:
            self._run("UPDATE api_keys SET revoked_at = COALESCE(revoked_at, ?) WHERE id = ?", (time.time(), key_id))
        key = self.get_key(key_id)
        if key is None:
            raise NotFoundError(f"no API key {key_id!r} (GET /admin/keys lists them)", where="key_id")
        return key

    # --- audit -----------------------------------------------------------------------------

    def add_audit(self, record: AuditRecord) -> None:
        with self._lock:
            self._run(f"INSERT INTO audit ({_AUDIT_COLUMNS[:-5]}) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                      (record.at, record.request_id, record.principal, record.key_id, record.client,
                       record.method, record.path, record.mission_id, record.status, record.duration_ms))
            self._writes += 1
            if self._writes % 1000 == 0:  # keep the log bounded: prune the oldest rows now and then
                self._run("DELETE FROM audit WHERE seq <= (SELECT MAX(seq) FROM audit) - ?", (self.audit_max_rows,))

    def audit(self, *, limit: int = 100, offset: int = 0, mission_id: str | None = None,
              principal: str | None = None) -> list[AuditRecord]:
        """Newest first."""
        clauses, params = [], []
        if mission_id is not None:
            clauses.append("mission_id = ?")
            params.append(mission_id)
        if principal is not None:
            clauses.append("principal = ?")
            params.append(principal)
        where = f"WHERE {' AND '.join(clauses)}" if clauses else ""
        with self._lock:
            rows = self._run(f"SELECT {_AUDIT_COLUMNS} FROM audit {where} ORDER BY seq DESC LIMIT ? OFFSET ?",
                             (*params, limit, offset)).fetchall()
        return [AuditRecord(*r) for r in rows]

    def close(self) -> None:
        with self._lock:
            self._db.close()


def open_security_store(data_dir: Path, *, audit_max_rows: int = 200_000) -> SQLiteSecurityStore:
    """The key and audit tables in ``data_dir``'s store file."""
    Path(data_dir).mkdir(parents=True, exist_ok=True)
    return SQLiteSecurityStore(Path(data_dir) / "agenticswarm.sqlite3", audit_max_rows=audit_max_rows)
