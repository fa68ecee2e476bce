"""The planning process pool (app.services.workers): real worker processes, a deadline that kills the work,
cancellation, the queue bound, error families across the process boundary, shutdown."""

from __future__ import annotations

import asyncio
import os
import time
from pathlib import Path

import pytest

from app.config import Settings
from app.domain.fleet import Fleet
from app.domain.mission import MissionSpec
from app.domain.semantic import SemanticMap
from app.errors import InputError
from app.routers.examples import YARD_FLEET, YARD_MAP, YARD_TASKS
from app.services.admission import Busy, DeadlineExceeded
from app.services.mission_inputs import NewMission, plan_job
from app.services.workers import ProcessPool

pytestmark = pytest.mark.anyio


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


# jobs: module-level, so a worker process receives them by reference
def sleeping_job(context, deadline, seconds: float) -> int:
    """Ignores its deadline on purpose: only killing the process stops it."""
    time.sleep(seconds)
    return os.getpid()


def pid_job(context, deadline) -> int:
    return os.getpid()


def failing_job(context, deadline) -> None:
    raise InputError("fleet.uavs.0.battery: must be within [0, 1]", where="fleet.uavs.0.battery")


def defect_job(context, deadline) -> None:
    raise RuntimeError("secret internals")


def settings(tmp_path: Path) -> Settings:
    return Settings(data_dir=tmp_path, solver_deterministic=True, solver_time_limit_s=0.3, log_level="WARNING")


def pool(tmp_path: Path, **size) -> ProcessPool:
    values = dict(workers=1, queue=1, deadline_s=30.0)
    values.update(size)
    return ProcessPool("planning", **values, setting="AGENTICSWARM_PLANNING_DEADLINE_S", settings=settings(tmp_path))


def yard() -> NewMission:
    return NewMission(fleet=Fleet.model_validate(YARD_FLEET), name="yard", meters_per_pixel=0.2,
                      semantic_map=SemanticMap.model_validate(YARD_MAP),
                      spec=MissionSpec.model_validate({"tasks": YARD_TASKS}))


async def test_a_mission_is_planned_in_another_process(tmp_path: Path) -> None:
    """The pipeline runs in a worker process (not this one) and its validated plan comes back whole."""
    workers = pool(tmp_path)
    try:
        record, image_name, png = await workers.run_job(plan_job, "m-test", yard())
        (worker_pid,) = workers.pids
        assert worker_pid != os.getpid()
        assert await workers.run_job(pid_job) == worker_pid  # the same worker serves the next job
    finally:
        workers.shutdown()
    assert record.id == "m-test" and record.planned["validation"]["violations"] == []
    assert {s["uav"] for s in record.planned["plan"]["routes"]} <= {u["id"] for u in YARD_FLEET["uavs"]}
    assert png.startswith(b"\x89PNG") and image_name == ""  # no image was sent


async def test_the_deadline_kills_the_worker_and_a_new_one_takes_its_place(tmp_path: Path) -> None:
    """A job past its deadline is a 503 on time, its process is gone, and the pool still serves."""
    workers = pool(tmp_path)
    try:
        first = await workers.run_job(pid_job)
        started = time.monotonic()
        with pytest.raises(DeadlineExceeded) as caught:
            await workers.run_job(sleeping_job, 60.0, deadline_s=1.0)
        assert time.monotonic() - started < 2.0
        assert caught.value.status_code == 503 and "AGENTICSWARM_PLANNING_DEADLINE_S" in caught.value.message
        second = await workers.run_job(pid_job)
        assert second != first
        await asyncio.sleep(0.2)
        assert not _alive(first)
    finally:
        workers.shutdown()


async def test_a_cancelled_request_kills_its_worker(tmp_path: Path) -> None:
    """A client that hangs up (the request task is cancelled) stops the work itself, not only its answer."""
    workers = pool(tmp_path)
    try:
        busy_pid = await workers.run_job(pid_job)
        task = asyncio.ensure_future(workers.run_job(sleeping_job, 60.0))
        await asyncio.sleep(0.5)
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        assert await workers.run_job(pid_job) != busy_pid
        assert not _alive(busy_pid)
        assert workers.in_flight == 0
    finally:
        workers.shutdown()


async def test_a_full_queue_is_refused_at_once(tmp_path: Path) -> None:
    """One worker, no queue: a second request is a 429 with Retry-After while the first runs."""
    workers = pool(tmp_path, queue=0)
    try:
        await workers.run_job(pid_job)
        running = asyncio.ensure_future(workers.run_job(sleeping_job, 1.0))
        await asyncio.sleep(0.2)
        with pytest.raises(Busy) as caught:
            await workers.run_job(pid_job)
        assert caught.value.status_code == 429 and int(caught.value.headers["Retry-After"]) >= 1
        await running
    finally:
        workers.shutdown()


async def test_errors_keep_their_family_and_defects_their_secrets(tmp_path: Path) -> None:
    """An app error comes back as the same class with its message and ``where``; any other exception is a
    generic failure whose text never leaves the worker."""
    workers = pool(tmp_path)
    try:
        with pytest.raises(InputError) as caught:
            await workers.run_job(failing_job)
        assert caught.value.where == "fleet.uavs.0.battery" and caught.value.status_code == 422
        with pytest.raises(Exception) as defect:
            await workers.run_job(defect_job)
        assert "secret internals" not in str(defect.value) and defect.value.status_code == 500
        assert await workers.run_job(pid_job)  # the worker survived both
    finally:
        workers.shutdown()


async def test_shutdown_stops_every_worker_within_its_bound(tmp_path: Path) -> None:
    workers = pool(tmp_path, workers=2)
    await workers.run_job(pid_job)
    task = asyncio.ensure_future(workers.run_job(sleeping_job, 60.0))
    await asyncio.sleep(0.3)
    pids = workers.pids
    assert len(pids) == 2
    started = time.monotonic()
    workers.shutdown(grace_s=1.0)
    assert time.monotonic() - started < 3.0
    assert not any(_alive(pid) for pid in pids)
    task.cancel()
    with pytest.raises((asyncio.CancelledError, Exception)):
        await task


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


async def test_the_service_plans_and_renders_in_worker_processes(tmp_path: Path) -> None:
    """The default mode through the HTTP API: POST /missions is planned and overlay.png drawn in worker
    processes (separate pools), and shutting the app down leaves none of them running."""
    from tests.routers.conftest import service_settings, start, yard_body

    app, lifespan, client = await start(service_settings(tmp_path / "data", planning_workers="process"))
    service = app.state.missions
    try:
        created = await client.post("/missions", json=yard_body())
        assert created.status_code == 201, created.text
        overlay = await client.get(f"/missions/{created.json()['id']}/overlay.png")
        assert overlay.status_code == 200 and overlay.content.startswith(b"\x89PNG")
        ends = time.monotonic() + 10.0
        while len(service.planning.pids + service.rendering.pids) < 4 and time.monotonic() < ends:
            await asyncio.sleep(0.1)  # the second worker of each pool may still be starting
        pids = service.planning.pids + service.rendering.pids
        assert isinstance(service.planning, ProcessPool) and isinstance(service.rendering, ProcessPool)
        assert len(pids) == 4 and os.getpid() not in pids  # 2 planners + 2 renderers (the defaults)
    finally:
        await client.aclose()
        await lifespan.__aexit__(None, None, None)
    await asyncio.sleep(0.2)
    assert not any(_alive(pid) for pid in pids)
