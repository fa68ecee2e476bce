"""``agenticswarm export``: QGroundControl plans per UAV and GeoJSON from a scenario directory."""

from __future__ import annotations

import json
from pathlib import Path

from app.cli import main

SCENES = Path(__file__).resolve().parents[2] / "scenarios"


def test_export_qgc_and_geojson(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("AGENTICSWARM_SOLVER_TIME_LIMIT_S", "0.3")
    assert main(["export", str(SCENES / "warehouse"), "--format", "qgc", "--out", str(tmp_path)]) == 0
    plans, printed = sorted(tmp_path.glob("*.plan")), capsys.readouterr().out
    assert plans and all(str(p) in printed for p in plans)
    plan = json.loads(plans[0].read_text())
    assert plan["fileType"] == "Plan" and plan["mission"]["items"][0]["command"] == 22
    lat, lon, _ = plan["mission"]["plannedHomePosition"]
    assert abs(lat - 47.3977) < 0.01 and abs(lon - 8.5456) < 0.01

    assert main(["export", str(SCENES / "warehouse"), "--format", "geojson", "--out", str(tmp_path)]) == 0
    collection = json.loads((tmp_path / "warehouse.geojson").read_text())
    kinds = {f["properties"]["kind"] for f in collection["features"]}
    assert {"route", "target", "deferred"} <= kinds


def test_export_without_georef_is_a_one_line_error(tmp_path, capsys):
    assert main(["export", str(SCENES / "indoor_arena"), "--format", "geojson", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "georef" in err
