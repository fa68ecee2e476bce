"""Property (issue 14, one timeline): whatever runtime events hit a run, every service starts when the
validated plan in force scheduled it, and the executed trace keeps every constraint.

Hypothesis draws event sequences (failures, restores, battery drops, recalls, cancellations,
insertions, at any time in the first 80 % of the makespan) on a small field with a precedence chain
across capabilities; each run is flown on the emulator and audited from the raw backend messages.
A replan that models a vehicle ahead of where it really is (seed 529 of the robustness run: a
restored UAV still climbing, planned as at altitude) breaks the first half; a successor starting
before its predecessor really ended breaks the second.
"""

from __future__ import annotations

import asyncio
from functools import cache

import pytest
from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from app.domain.events import EVENT_ADAPTER
from app.domain.fleet import UAV, Fleet
from app.domain.plan import DeferReason
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task, TaskTarget
from benchmarks.bench_robustness import Scene, _grids, bench_settings, fly, plan_tasks

UAVS = ("A", "B", "C")
KINDS = ("uav_failure", "uav_restore", "battery_update", "return_home", "task_cancel", "task_insert")


@cache
def scene_and_plan():
    s = bench_settings()
    mpp, shape = 0.5, (80, 100)  # 50 m x 40 m, open
    semantic_map = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp, objects=[])
    fleet = Fleet(reserve=0.15, uavs=[
        UAV(id="A", capabilities=["camera"], position=(2.0, 2.0), speed_mps=3.0, energy_per_m=0.003, altitude_m=5.0),
        UAV(id="B", capabilities=["camera", "scanner"], position=(6.0, 2.0), speed_mps=4.0, energy_per_m=0.003,
            altitude_m=5.0),
        UAV(id="C", capabilities=["scanner"], position=(10.0, 2.0), speed_mps=3.5, energy_per_m=0.003,
            altitude_m=5.0),
    ])

    def look(k, xy, caps, after=(), service=2.0):
        return Task(id=f"look.{k}", parent="look", kind="inspect", target=TaskTarget(position=xy),
                    capabilities=list(caps), service_time_s=service, after=list(after))

    tasks = [look(1, (20.0, 14.0), ["camera"]), look(2, (30.0, 26.0), ["scanner"], ["look.1"]),
             look(3, (42.0, 32.0), ["camera"], ["look.2"], 3.0), look(4, (12.0, 30.0), ["scanner"]),
             look(5, (36.0, 10.0), ["camera"], ["look.4"])]
    scene = Scene("timeline_property", semantic_map, shape, mpp, fleet, tasks, _grids(semantic_map, shape, mpp, s))
    outcome, violations = plan_tasks(name=scene.name, fleet=fleet, tasks=tasks, grids=scene.grids, settings=s)
    assert not violations
    return s, scene, outcome.plan


@st.composite
def event_sequences(draw):
    _, scene, plan = scene_and_plan()
    horizon = max(plan.makespan_s, 5.0) * 0.8
    out = []
    for k in range(draw(st.integers(1, 5))):
        kind = draw(st.sampled_from(KINDS))
        t = draw(st.floats(0.5, horizon, allow_nan=False).map(lambda x: round(x, 2)))
        uav = draw(st.sampled_from(UAVS))
        if kind == "battery_update":
            out.append({"type": kind, "uav": uav, "battery": draw(st.floats(0.12, 0.8).map(lambda x: round(x, 3))), "t": t})
        elif kind == "task_cancel":
            out.append({"type": kind, "task": draw(st.sampled_from([t_.id for t_ in scene.tasks])), "t": t})
        elif kind == "task_insert":
            x, y = draw(st.floats(5.0, 45.0)), draw(st.floats(5.0, 35.0))
            spec = {"id": f"ins{k}", "kind": "inspect", "position": [round(x, 2), round(y, 2)],
                    "capabilities": [draw(st.sampled_from(["camera", "scanner"]))]}
            if draw(st.booleans()):
                spec["after"] = [draw(st.sampled_from([t_.id for t_ in scene.tasks]))]
            out.append({"type": kind, "t": t, "tasks": [spec]})
        else:
            out.append({"type": kind, "uav": uav, "t": t})
    return [EVENT_ADAPTER.validate_python(e) for e in sorted(out, key=lambda e: e["t"])]


@pytest.mark.slow
@hsettings(max_examples=20, deadline=None, derandomize=True,
           suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(event_sequences())
def test_any_event_sequence_flies_the_validated_timeline(events):
    s, scene, plan = scene_and_plan()
    report, violations, repeats, _ = asyncio.run(fly(scene, plan, events, s))
    assert violations == [], violations  # the audit: constraints by flown times, and every start on schedule
    assert report.violations == []
    assert repeats <= report.repeated_work
    assert report.operational_uavs_home == report.operational_uavs
    assert all(why in {r.value for r in DeferReason} for why in report.unfinished.values()), report.unfinished
