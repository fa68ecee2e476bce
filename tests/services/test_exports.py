"""``agenticswarm export``: QGroundControl plans per UAV and GeoJSON from the stored plan.json (never a
re-plan), valid for QGroundControl's loader in both firmware flavours, nothing for idle UAVs, and one
clear line for every filesystem error."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

from app.cli import main
from app.domain.scenario import GeoReference
from app.fleet.georef import geodetic_to_map
from tests.services.qgc_rules import DO_CHANGE_SPEED, NAV_LAND, NAV_TAKEOFF, NAV_WAYPOINT, plan_problems

SCENES = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def stored(tmp_path_factory) -> Path:
    """OUT/plan.json of ``agenticswarm plan scenarios/warehouse --out OUT``."""
    out = tmp_path_factory.mktemp("planned")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("AGENTICSWARM_SOLVER_TIME_LIMIT_S", "0.3")
        assert main(["plan", str(SCENES / "warehouse"), "--out", str(out)]) == 0
    return out / "plan.json"


def edited(stored: Path, tmp_path: Path, change) -> Path:
    planned = json.loads(stored.read_text())
    change(planned)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(planned))
    return path


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err and err.count("\n") == 0 and "Traceback" not in err, err
    return err


def test_qgc_export_is_the_stored_plan(stored, tmp_path, capsys, monkeypatch):
    """Every .plan flies exactly the stored route (waypoints back through the georef to a centimetre); the
    planner is never called."""
    from app.services import pipeline

    monkeypatch.setattr(pipeline, "plan_scenario", lambda *a, **k: pytest.fail("export re-planned"))
    assert main(["export", "--plan", str(stored), "--format", "qgc", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    planned = json.loads(stored.read_text())
    ref = GeoReference.model_validate(planned["inputs"]["georef"])
    routes = {r["uav"]: r for r in planned["plan"]["routes"] if r["tasks"]}
    assert sorted(p.stem for p in tmp_path.glob("*.plan")) == sorted(routes)
    for uav, route in routes.items():
        assert str(tmp_path / f"{uav}.plan") in printed
        items = json.loads((tmp_path / f"{uav}.plan").read_text())["mission"]["items"]
        waypoints = [i for i in items if i["command"] == NAV_WAYPOINT]
        assert len(waypoints) == len(route["waypoints"])
        for item, wp in zip(waypoints, route["waypoints"]):
            back = geodetic_to_map(item["params"][4], item["params"][5], ref)
            assert math.dist(back[:2], wp[:2]) < 0.02 and item["params"][6] == pytest.approx(wp[2])


@pytest.mark.parametrize(("firmware", "firmware_type"), [("px4", 12), ("ardupilot", 3)])
def test_both_flavours_pass_qgroundcontrols_loader_rules(stored, tmp_path, firmware, firmware_type):
    """fileType/version/groundStation, mission {version 2, firmwareType, vehicleType, speeds, home, items of
    SimpleItem with 7 params}: take-off, the cruise speed, the waypoints holding service + waits, land."""
    assert main(["export", str(stored), "--format", "qgc", "--out", str(tmp_path), "--firmware", firmware]) == 0
    planned = json.loads(stored.read_text())
    speed = {u["id"]: u["speed_mps"] for u in planned["fleet"]["uavs"]}
    routes = {r["uav"]: r for r in planned["plan"]["routes"]}
    for path in tmp_path.glob("*.plan"):
        plan = json.loads(path.read_text())
        assert plan_problems(plan) == []
        mission, route = plan["mission"], routes[path.stem]
        assert mission["firmwareType"] == firmware_type and mission["vehicleType"] == 2
        commands = [i["command"] for i in mission["items"]]
        assert commands[:2] == [NAV_TAKEOFF, DO_CHANGE_SPEED] and commands[-1] == NAV_LAND
        assert mission["items"][1]["params"][1] == speed[path.stem] == mission["cruiseSpeed"]
        waypoints = [i for i in mission["items"] if i["command"] == NAV_WAYPOINT]
        holds = {route["task_waypoints"][e["task"]]: e["end_s"] - e["start_s"] + e["start_s"] - e["arrival_s"]
                 for e in route["schedule"]}
        for k, item in enumerate(waypoints):
            assert item["params"][0] == pytest.approx(holds.get(k, 0.0), abs=0.02)


def test_the_fleet_entry_chooses_the_flavour(stored, tmp_path):
    def ardupilot(planned):
        for uav in planned["fleet"]["uavs"]:
            uav["firmware"] = "ardupilot"

    path = edited(stored, tmp_path, ardupilot)
    assert main(["export", "--plan", str(path), "--format", "qgc", "--out", str(tmp_path / "out")]) == 0
    plans = [json.loads(p.read_text()) for p in (tmp_path / "out").glob("*.plan")]
    assert plans and {p["mission"]["firmwareType"] for p in plans} == {3}


def test_an_idle_uav_gets_no_plan_and_no_route_line(stored, tmp_path, capsys):
    """A UAV with no work stays on the ground: no .plan file (a note says so), no degenerate LineString."""
    planned = json.loads(stored.read_text())
    idle = planned["plan"]["routes"][0]["uav"]
    home = next(u for u in planned["fleet"]["uavs"] if u["id"] == idle)["home"]

    def make_idle(p):
        route = p["plan"]["routes"][0]
        route.update(tasks=[], schedule=[], task_waypoints={}, waypoints=[[*home, 10.0], [*home, 10.0]], distance_m=0.0)

    path = edited(stored, tmp_path, make_idle)
    assert main(["export", str(path), "--format", "qgc", "--out", str(tmp_path / "qgc")]) == 0
    assert not (tmp_path / "qgc" / f"{idle}.plan").exists() and f"{idle}: no work" in capsys.readouterr().err
    assert main(["export", str(path), "--format", "geojson", "--out", str(tmp_path / "geo")]) == 0
    collection = json.loads(next((tmp_path / "geo").glob("*.geojson")).read_text())
    lines = [f for f in collection["features"] if f["geometry"]["type"] == "LineString"]
    assert lines and idle not in {f["properties"]["uav"] for f in lines}
    for feature in collection["features"]:
        coords = feature["geometry"]["coordinates"]
        if feature["geometry"]["type"] == "LineString":
            assert all(a[:2] != b[:2] for a, b in zip(coords, coords[1:])) and len(coords) >= 2
        if feature["geometry"]["type"] == "Polygon":
            ring = coords[0]
            assert ring[0] == ring[-1] and len({tuple(c) for c in ring}) >= 3


def test_the_directory_form_reads_its_stored_plan_only(stored, tmp_path, capsys):
    """``export OUT`` reads OUT/plan.json; a scenario directory without a stored plan is refused in one line."""
    assert main(["export", str(stored.parent), "--format", "geojson", "--out", str(tmp_path)]) == 0
    assert list(tmp_path.glob("*.geojson"))
    capsys.readouterr()
    assert main(["export", str(SCENES / "warehouse"), "--format", "qgc", "--out", str(tmp_path / "x")]) == 2
    assert "never re-plan" in one_line_error(capsys) and not (tmp_path / "x").exists()


def test_export_without_georef_is_a_one_line_error(stored, tmp_path, capsys):
    path = edited(stored, tmp_path, lambda p: p["inputs"].update(georef=None))
    assert main(["export", str(path), "--format", "geojson", "--out", str(tmp_path / "out")]) == 2
    assert "georef" in one_line_error(capsys)


def test_every_filesystem_error_is_one_line(stored, tmp_path, capsys):
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    cases = [
        ["export", str(stored), "--format", "qgc", "--out", str(a_file)],  # --out is a file
        ["export", str(stored), "--format", "qgc", "--out", str(a_file / "sub")],  # under a file
        ["export", str(tmp_path / "missing.json"), "--format", "qgc", "--out", str(tmp_path / "o1")],
        ["export", str(bad), "--format", "qgc", "--out", str(tmp_path / "o2")],
        ["export", "--format", "qgc", "--out", str(tmp_path / "o3")],  # no plan at all
    ]
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        cases.append(["export", str(stored), "--format", "geojson", "--out", str(locked)])
        cases.append(["export", str(stored), "--format", "qgc", "--out", str(locked / "new")])
    for argv in cases:
        assert main(argv) == 2, argv
        one_line_error(capsys)


def test_the_loader_rules_catch_what_qgroundcontrol_refuses(stored, tmp_path):
    """The checker is not vacuous: each mutation QGC's loader rejects is reported."""
    assert main(["export", str(stored), "--format", "qgc", "--out", str(tmp_path)]) == 0
    good = json.loads(next(tmp_path.glob("*.plan")).read_text())
    mutations = [
        lambda p: p.update(fileType="plan"),
        lambda p: p["mission"].pop("firmwareType"),
        lambda p: p["mission"].update(plannedHomePosition=[47.0, 8.0]),
        lambda p: p["mission"]["items"][2].update(params=[0, 0, 0, 0, 1, 2]),
        lambda p: p["mission"]["items"][2].update(type="ComplexItem"),
        lambda p: p["mission"]["items"][2].update(autoContinue=1),
        lambda p: p["mission"]["items"][1]["params"].__setitem__(1, None),  # DO_CHANGE_SPEED without a speed
        lambda p: p.pop("rallyPoints"),
    ]
    assert plan_problems(good) == []
    for mutate in mutations:
        plan = json.loads(json.dumps(good))
        mutate(plan)
        assert plan_problems(plan), mutate


def test_the_endpoint_refuses_a_plan_for_an_idle_uav(stored):
    """GET /missions/{id}/export/qgc/{uav} for a UAV with no work: 404 with the reason, not a take-off-and-land file."""
    from app.errors import NotFoundError
    from app.services.exports import load_stored_plan, qgc_plan

    planned, inputs = load_stored_plan(str(stored))
    route = planned["plan"]["routes"][0]
    home = next(u for u in planned["fleet"]["uavs"] if u["id"] == route["uav"])["home"]
    route.update(tasks=[], schedule=[], task_waypoints={}, waypoints=[[*home, 3.0], [*home, 3.0]], distance_m=0.0)
    with pytest.raises(NotFoundError, match="no work"):
        qgc_plan(planned, inputs, route["uav"])
