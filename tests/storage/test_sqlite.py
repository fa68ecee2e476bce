"""The SQLite repository: round trips, the lifecycle state machine, idempotent events, durability."""

from __future__ import annotations

import time

import pytest

from app.errors import ConflictError, NotFoundError
from app.storage.files import MissionFiles
from app.storage.repository import EventRecord, MissionRecord, MissionRepository, MissionStatus
from app.storage.sqlite import open_repository


def record(mission_id: str = "m-1", created: float | None = None) -> MissionRecord:
    now = created if created is not None else time.time()
    return MissionRecord(id=mission_id, name="yard", status=MissionStatus.planned, created_at=now, updated_at=now,
                         inputs={"fleet": {"uavs": []}}, planned={"plan": {"routes": []}})


def test_round_trip_and_protocol(tmp_path):
    store = open_repository(tmp_path)
    assert isinstance(store, MissionRepository)
    store.add(record("m-1", 1.0))
    store.add(record("m-2", 2.0))
    assert store.get("m-1").inputs == {"fleet": {"uavs": []}}
    assert [s.id for s in store.list()] == ["m-2", "m-1"]
    assert [s.id for s in store.list(limit=1, offset=1)] == ["m-1"]
    with pytest.raises(ConflictError):
        store.add(record("m-1"))
    with pytest.raises(NotFoundError):
        store.get("m-404")


@pytest.mark.parametrize(
    ("path", "legal"),
    [
        (["executing", "completed"], True),
        (["executing", "aborted"], True),
        (["executing", "interrupted", "aborted"], True),
        (["aborted"], True),
        (["completed"], False),  # planned -> completed skips execution
        (["executing", "completed", "executing"], False),  # a finished mission never flies again
        (["executing", "executing"], False),
    ],
)
def test_state_machine(tmp_path, path, legal):
    """Property: a legal path applies fully; an illegal step raises 409 and leaves the status unchanged."""
    store = open_repository(tmp_path)
    store.add(record())
    try:
        for step in path:
            before = store.get("m-1").status
            store.set_status("m-1", MissionStatus(step))
    except ConflictError:
        assert not legal
        assert store.get("m-1").status == before
    else:
        assert legal and store.get("m-1").status == MissionStatus(path[-1])


def test_events_are_applied_at_most_once_per_client_id(tmp_path):
    store = open_repository(tmp_path)
    store.add(record())
    first = store.add_event(EventRecord("m-1", 0, {"type": "uav_failure"}, {"installed": True}, client_id="a"))
    again = store.add_event(EventRecord("m-1", 0, {"type": "uav_failure"}, {"installed": False}, client_id="a"))
    other = store.add_event(EventRecord("m-1", 0, {"type": "return_home"}, {}))
    assert (first.seq, again.seq, other.seq) == (1, 1, 2)
    assert again.outcome == {"installed": True}
    assert [e.seq for e in store.events("m-1")] == [1, 2]
    assert store.find_event("m-1", "a").seq == 1 and store.find_event("m-1", "b") is None


def test_everything_survives_reopening(tmp_path):
    store = open_repository(tmp_path)
    store.add(record())
    store.set_status("m-1", MissionStatus.executing)
    store.save_execution("m-1", {"snapshot": {"t": 3.5}}, {"tasks_completed": 1})
    store.add_event(EventRecord("m-1", 0, {"type": "uav_failure"}, {}, client_id="a"))
    store.close()
    reopened = open_repository(tmp_path)
    got = reopened.get("m-1")
    assert got.status == MissionStatus.executing and got.execution == {"snapshot": {"t": 3.5}}
    assert got.report == {"tasks_completed": 1} and reopened.find_event("m-1", "a") is not None


def test_files_stay_inside_the_mission_folder(tmp_path):
    files = MissionFiles(tmp_path)
    files.write("m-1", "image.png", b"x")
    assert files.read("m-1", "image.png") == b"x"
    for bad in ("../x", "a/b", ".."):
        with pytest.raises(NotFoundError):
            files.path("m-1", bad)
