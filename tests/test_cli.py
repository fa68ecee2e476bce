"""`agenticswarm plan DIR --out OUT` writes DESIGN.md's outputs; bad input is one line, exit 2."""

import json

import cv2
import numpy as np
import pytest

from app.cli import main
from tests.factories import MPP, SHAPE, yard_fleet, yard_map, yard_spec


def _write_yard(directory):
    directory.mkdir()
    scenario = {
        "name": "yard", "meters_per_pixel": MPP, "instruction": "Visit every person and return home.",
        "fleet": yard_fleet().model_dump(mode="json"),
        "tasks": [t.model_dump(mode="json", exclude_none=True) for t in yard_spec().tasks],
    }
    (directory / "scenario.json").write_text(json.dumps(scenario))
    (directory / "semantic.json").write_text(yard_map().model_dump_json())
    cv2.imwrite(str(directory / "image.png"), np.zeros((SHAPE[0], SHAPE[1], 3), np.uint8))
    return directory


def test_plan_writes_plan_semantic_and_occupancy(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("AGENTICSWARM_SOLVER_DETERMINISTIC", "true")
    monkeypatch.setenv("AGENTICSWARM_SOLVER_TIME_LIMIT_S", "1")
    from app.config import get_settings

    get_settings.cache_clear()
    scene = _write_yard(tmp_path / "yard")
    out = tmp_path / "out"
    assert main(["plan", str(scene), "--out", str(out)]) == 0
    plan = json.loads((out / "plan.json").read_text())
    assert {"semantic_map", "tasks", "plan", "occupancy", "timings"} <= plan.keys()
    assert plan["plan"]["routes"] and plan["validation"]["violations"] == []
    for route in plan["plan"]["routes"]:
        assert {"uav", "tasks", "schedule", "waypoints", "distance_m", "energy", "duration_s", "ends_at_home"} <= route.keys()
    reasons = {d["task"]: d["reason"] for d in plan["plan"]["deferred"]}
    assert reasons["visit_people.person_4"] == "unreachable"
    occupancy = cv2.imread(str(out / "occupancy.png"), cv2.IMREAD_UNCHANGED)
    assert occupancy.shape == SHAPE and set(np.unique(occupancy)) <= {0, 128, 255}
    assert plan["occupancy"]["resolution_m"] == MPP
    assert "planned" in capsys.readouterr().out
    get_settings.cache_clear()


def test_plan_flies_five_sandbags_as_five_and_says_so(tmp_path, capsys, monkeypatch):
    """Issue 12: `agenticswarm plan` on 'Deliver five sandbags to the pond.' plans five units and prints the count;
    `agenticswarm run` flies them and reports five delivered."""
    monkeypatch.setenv("AGENTICSWARM_SOLVER_DETERMINISTIC", "true")
    monkeypatch.setenv("AGENTICSWARM_SOLVER_TIME_LIMIT_S", "1")
    from app.config import get_settings

    get_settings.cache_clear()
    scene = tmp_path / "pond"
    scene.mkdir()
    fleet = yard_fleet().model_dump(mode="json")
    fleet["uavs"][2]["energy_per_m"] = 0.001  # Heavy_1, the one payload UAV: five trips on one battery
    scenario = {"name": "pond", "meters_per_pixel": MPP, "instruction": "Deliver five sandbags to the pond.",
                "fleet": fleet}
    (scene / "scenario.json").write_text(json.dumps(scenario))
    (scene / "semantic.json").write_text(yard_map().model_dump_json())
    assert main(["plan", str(scene), "--out", str(tmp_path / "out")]) == 0
    plan = json.loads((tmp_path / "out" / "plan.json").read_text())
    drops = [t["id"] for t in plan["tasks"] if t["kind"] == "deliver"]
    planned = {t for r in plan["plan"]["routes"] for t in r["tasks"]}
    assert len(drops) == 5 and set(drops) <= planned and plan["validation"]["violations"] == []
    assert "delivery deliver_water: 5 of 5 sandbags to pond" in capsys.readouterr().out
    assert main(["run", str(scene), "--speedup", "0"]) == 0  # and flown: the run report counts what was delivered
    assert "delivered deliver_water: 5 of 5 sandbags to pond" in capsys.readouterr().out
    get_settings.cache_clear()


def test_plan_rejects_a_bad_fleet_with_one_line(tmp_path, capsys):
    scene = _write_yard(tmp_path / "bad")
    data = json.loads((scene / "scenario.json").read_text())
    data["fleet"]["uavs"][1]["battery"] = 1.7
    (scene / "scenario.json").write_text(json.dumps(data))
    assert main(["plan", str(scene)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "fleet.uavs.1.battery" in err and "battery must be a fraction" in err


def test_plan_reports_a_missing_directory(tmp_path, capsys):
    assert main(["plan", str(tmp_path / "nowhere")]) == 2
    assert "no scenario.json" in capsys.readouterr().err


def test_bench_runs_a_benchmark_script_with_its_arguments(capsys):
    assert main(["bench", "planning", "--sizes", "2x10", "--repeats", "1"]) == 0
    assert "== planning" in capsys.readouterr().out


def test_demo_starts_the_service_and_flies_a_built_in_scene_end_to_end(capsys):
    """The README's demo: the real service on a loopback port, POST, emulator, live events, report."""
    assert main(["demo", "indoor_arena", "--speedup", "100"]) == 0
    out = capsys.readouterr().out
    assert "service up at http://127.0.0.1:" in out
    assert "injected uav_failure PhotoDrone_1: replanned in" in out
    assert "tasks completed            6/6" in out and "constraint violations      0" in out
    assert "operational UAVs home      2/2" in out


@pytest.mark.slow
def test_demo_flies_on_simulated_mavlink_vehicles(capsys):
    """`demo --backend mavsdk`: the service reaches simulated PX4 / ArduPilot vehicles through MAVSDK; the
    scene's failure happens to a vehicle (its heartbeat stops) and the service notices it by itself."""
    assert main(["demo", "indoor_arena", "--backend", "mavsdk", "--speedup", "20"]) == 0
    out = capsys.readouterr().out
    assert "simulated MAVLink vehicles via MAVSDK" in out and "heartbeat stopped" in out
    assert "reports uav_failure" in out and "replanned after uav_failure" in out
    assert "operational UAVs home      2/2" in out


def test_demo_names_the_built_in_scenes_when_asked_for_another(capsys):
    assert main(["demo", "atlantis"]) == 2
    assert "available: agriculture" in capsys.readouterr().err
