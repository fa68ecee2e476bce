"""Exports people load into the tools they already use: one QGroundControl ``.plan`` per UAV route
and the whole plan as GeoJSON (routes, targets, deferred tasks, no-fly zones), both through the
scene's geo-reference (:mod:`app.fleet.georef`). Inputs are the stored planned-mission JSON."""

from __future__ import annotations

from typing import Any

from app.domain.ontology import Planning, planning_of
from app.domain.scenario import GeoReference
from app.errors import InputError, NotFoundError
from app.fleet.georef import map_to_geodetic

# MAVLink commands and frames QGroundControl plan items use
NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF = 16, 21, 22
FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION = 3, 2
MAV_AUTOPILOT_PX4, MAV_TYPE_QUADROTOR = 12, 2


def georef_of(planned: dict[str, Any], inputs: dict[str, Any]) -> GeoReference:
    if not inputs.get("georef"):
        raise InputError("the mission has no geo-reference; exports need georef {lat, lon, alt_m, heading_deg} "
                         "(the image origin's pose) in scenario.json or the POST /missions body", where="georef")
    return GeoReference.model_validate(inputs["georef"])


def _item(seq: int, command: int, lat: float, lon: float, rel_alt: float, hold_s: float = 0.0) -> dict[str, Any]:
    return {"AMSLAltAboveTerrain": None, "Altitude": round(rel_alt, 2), "AltitudeMode": 1, "autoContinue": True,
            "command": command, "doJumpId": seq, "frame": FRAME_GLOBAL_RELATIVE_ALT,
            "params": [round(hold_s, 2), 0, 0, None, round(lat, 8), round(lon, 8), round(rel_alt, 2)],
            "type": "SimpleItem"}


def qgc_plan(planned: dict[str, Any], inputs: dict[str, Any], uav_id: str) -> dict[str, Any]:
    """QGroundControl plan (file format version 1, mission version 2) of ``uav_id``'s route: take-off, the
    route's waypoints (task waypoints hold for the service time), land at the last waypoint (home)."""
    ref = georef_of(planned, inputs)
    route = next((r for r in planned["plan"]["routes"] if r["uav"] == uav_id), None)
    if route is None:
        uavs = [r["uav"] for r in planned["plan"]["routes"]]
        raise NotFoundError(f"UAV {uav_id!r} has no route in this plan (routes: {uavs})", where="uav")
    hold = {route["task_waypoints"][e["task"]]: e["end_s"] - e["start_s"] for e in route["schedule"]
            if e["task"] in route.get("task_waypoints", {})}
    waypoints = route["waypoints"]
    fleet = {u["id"]: u for u in inputs["fleet"]["uavs"]}
    cruise = fleet.get(uav_id, {}).get("speed_mps", 3.0)
    home_lat, home_lon, home_alt = map_to_geodetic(waypoints[0][:2], ref)
    items = []
    first_alt = waypoints[1][2] if len(waypoints) > 1 else waypoints[0][2]
    items.append(_item(1, NAV_TAKEOFF, home_lat, home_lon, first_alt))
    for index, wp in enumerate(waypoints[1:-1], start=1):
        lat, lon, _ = map_to_geodetic(wp[:2], ref)
        items.append(_item(len(items) + 1, NAV_WAYPOINT, lat, lon, wp[2], hold.get(index, 0.0)))
    if len(waypoints) > 1:
        lat, lon, _ = map_to_geodetic(waypoints[-1][:2], ref)
        command = NAV_LAND if route["ends_at_home"] else NAV_WAYPOINT
        items.append(_item(len(items) + 1, command, lat, lon, 0.0 if route["ends_at_home"] else waypoints[-1][2]))
    return {
        "fileType": "Plan", "version": 1, "groundStation": "AgenticSwarm",
        "mission": {"version": 2, "firmwareType": MAV_AUTOPILOT_PX4, "vehicleType": MAV_TYPE_QUADROTOR,
                    "globalPlanAltitudeMode": 1, "cruiseSpeed": cruise, "hoverSpeed": cruise,
                    "plannedHomePosition": [round(home_lat, 8), round(home_lon, 8), round(home_alt, 2)],
                    "items": items},
        "geoFence": {"version": 2, "circles": [], "polygons": [
            {"inclusion": False, "version": 1, "polygon": ring[:-1]} for ring, _ in _no_fly_rings(planned, inputs, ref,
                                                                                                   latlon=True)]},
        "rallyPoints": {"version": 2, "points": []},
    }


def _no_fly_rings(planned: dict[str, Any], inputs: dict[str, Any], ref: GeoReference, *, latlon: bool):
    """Closed rings of every no-fly object (ontology no_fly, a planning override, or a class the mission avoids)."""
    mpp = inputs["meters_per_pixel"]
    avoid = set(planned["mission"].get("avoid", []))
    for obj in planned["semantic_map"]["objects"]:
        no_fly = obj.get("planning") == "no_fly" or (obj.get("planning") is None and (
            planning_of(obj["label"]) == Planning.no_fly or obj["label"] in avoid))
        if not no_fly:
            continue
        x0, y0, x1, y1 = obj["bbox"]
        pixels = obj.get("polygon") or [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
        ring = []
        for col, row in [*pixels, pixels[0]]:
            lat, lon, _ = map_to_geodetic((col * mpp, row * mpp), ref)
            ring.append([round(lat, 8), round(lon, 8)] if latlon else [round(lon, 8), round(lat, 8)])
        yield ring, obj


def geojson(planned: dict[str, Any], inputs: dict[str, Any]) -> dict[str, Any]:
    """FeatureCollection (RFC 7946, [lon, lat, alt]): routes, task targets, deferred tasks, no-fly zones."""
    ref = georef_of(planned, inputs)
    plan = planned["plan"]

    def point(p: list[float]) -> list[float]:
        lat, lon, alt = map_to_geodetic(tuple(p), ref)
        return [round(lon, 8), round(lat, 8), round(alt, 2)]

    features: list[dict[str, Any]] = []
    for route in plan["routes"]:
        features.append({"type": "Feature", "geometry": {"type": "LineString",
                                                          "coordinates": [point(w) for w in route["waypoints"]]},
                         "properties": {"kind": "route", "uav": route["uav"], "tasks": route["tasks"],
                                        "distance_m": route["distance_m"], "duration_s": route["duration_s"],
                                        "energy": route["energy"], "ends_at_home": route["ends_at_home"]}})
    assigned = {t: r["uav"] for r in plan["routes"] for t in r["tasks"]}
    deferred = {d["task"]: d for d in plan["deferred"]}
    for task in planned["tasks"]:
        target = task["target"]
        props: dict[str, Any] = {"kind": "deferred" if task["id"] in deferred else "target", "task": task["id"],
                                 "task_kind": task["kind"], "object_id": target.get("object_id"),
                                 "patch_id": target.get("patch_id"), "uav": assigned.get(task["id"])}
        if task["id"] in deferred:
            props.update(reason=deferred[task["id"]]["reason"], detail=deferred[task["id"]].get("detail", ""))
        features.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": point(target["position"])[:2]},
                         "properties": props})
    for ring, obj in _no_fly_rings(planned, inputs, ref, latlon=False):
        features.append({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]},
                         "properties": {"kind": "no_fly", "object_id": obj["id"], "label": obj["label"]}})
    return {"type": "FeatureCollection", "name": planned.get("name", "mission"), "features": features}


def export_scenario(directory: str, *, fmt: str, out: str, settings: Any = None) -> list[str]:
    """``agenticswarm export``: plan a scenario directory and write ``OUT/<uav>.plan`` files (qgc) or
    ``OUT/<name>.geojson``; returns the paths written."""
    import json
    from pathlib import Path

    from app.services.pipeline import plan_scenario
    from app.services.scenarios import load_scenario

    if fmt not in ("qgc", "geojson"):
        raise InputError(f"unknown export format {fmt!r}: use qgc or geojson", where="--format")
    scenario = load_scenario(directory).scenario
    mission = plan_scenario(directory, settings=settings)
    planned = mission.to_json()
    inputs = {"georef": scenario.georef.model_dump() if scenario.georef else None,
              "meters_per_pixel": scenario.meters_per_pixel, "fleet": scenario.fleet.model_dump(mode="json")}
    target = Path(out)
    target.mkdir(parents=True, exist_ok=True)
    written = []
    if fmt == "geojson":
        path = target / f"{scenario.name}.geojson"
        path.write_text(json.dumps(geojson(planned, inputs), indent=1))
        written.append(str(path))
    else:
        for route in planned["plan"]["routes"]:
            path = target / f"{route['uav']}.plan"
            path.write_text(json.dumps(qgc_plan(planned, inputs, route["uav"]), indent=1))
            written.append(str(path))
    return written


def main_export(args: Any) -> int:
    """CLI handler of ``agenticswarm export``."""
    for path in export_scenario(args.scenario, fmt=args.format, out=args.out):
        print(path)
    return 0
