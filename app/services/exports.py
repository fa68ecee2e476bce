"""Exports people load into the tools they already use: one QGroundControl ``.plan`` per UAV route
and the whole plan as GeoJSON (routes, targets, deferred tasks, no-fly zones), both through the
scene's geo-reference (:mod:`app.fleet.georef`). Inputs are always a stored plan (a mission record or
the ``plan.json`` of ``agenticswarm plan --out``), never a re-plan. The ``.plan`` items come from
:mod:`app.fleet.mission_items` (the items the MAVSDK adapter uploads), with holds and acceptance
radii from the flight model, in the PX4 or ArduPilot flavour of the fleet entry or the request.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

from app.domain.energy import default_energy_model, starts_airborne
from app.domain.execution import RouteUpload, TaskItem
from app.domain.fleet import UAV
from app.domain.ontology import Planning, planning_of
from app.domain.scenario import GeoReference
from app.errors import InputError, NotFoundError
from app.fleet.georef import map_to_geodetic
from app.fleet.mission_items import FRAME_GLOBAL_RELATIVE_ALT_INT, route_items

# QGroundControl .plan: file format 1, mission format 2; firmwareType / vehicleType are MAV_AUTOPILOT / MAV_TYPE
PLAN_FILE_VERSION, MISSION_VERSION, GEOFENCE_VERSION, RALLY_VERSION = 1, 2, 2, 2
FIRMWARE_TYPE = {"px4": 12, "ardupilot": 3}  # MAV_AUTOPILOT_PX4, MAV_AUTOPILOT_ARDUPILOTMEGA
VEHICLE_TYPE = {"quadrotor": 2, "coaxial": 3, "hexarotor": 13, "octorotor": 14}
QGC_FRAME = {FRAME_GLOBAL_RELATIVE_ALT_INT: 3, 5: 0}  # .plan files use the float frames (MAV_FRAME_GLOBAL[_RELATIVE_ALT])
ALTITUDE_MODE_RELATIVE = 1
STILL_M = 0.01  # a route shorter than this with no task does not fly [m]


def georef_of(planned: dict[str, Any], inputs: dict[str, Any]) -> GeoReference:
    if not inputs.get("georef"):
        raise InputError("the mission has no geo-reference; exports need georef {lat, lon, alt_m, heading_deg} "
                         "(the image origin's pose) in scenario.json or the POST /missions body", where="georef")
    return GeoReference.model_validate(inputs["georef"])


def flies(route: dict[str, Any]) -> bool:
    """An idle UAV at home (no task, no distance) stays on the ground: it gets no .plan and no route line."""
    return bool(route["tasks"]) or route.get("distance_m", 0.0) > STILL_M


def _uav(planned: dict[str, Any], inputs: dict[str, Any], uav_id: str) -> UAV:
    for fleet in (planned.get("fleet"), inputs.get("fleet")):
        for entry in (fleet or {}).get("uavs", []):
            if entry["id"] == uav_id:
                return UAV.model_validate(entry)
    raise NotFoundError(f"UAV {uav_id!r} is not in the mission's fleet", where="uav")


def _qgc_item(raw: Any, jump_id: int) -> dict[str, Any]:
    """A MISSION_ITEM_INT as a QGroundControl SimpleItem (params[4:7] = lat, lon, alt; NaN as null)."""
    def num(value: float) -> float | None:
        return None if math.isnan(value) else round(value, 3)

    positional = raw.frame in QGC_FRAME
    lat, lon = (raw.x / 1e7, raw.y / 1e7) if positional else (0.0, 0.0)
    alt = round(raw.z, 2) if positional else 0.0
    item: dict[str, Any] = {"type": "SimpleItem", "command": raw.command, "frame": QGC_FRAME.get(raw.frame, raw.frame),
                            "params": [num(raw.param1), num(raw.param2), num(raw.param3), num(raw.param4), lat, lon, alt],
                            "autoContinue": bool(raw.autocontinue), "doJumpId": jump_id}
    if positional:
        item.update(AltitudeMode=ALTITUDE_MODE_RELATIVE, Altitude=alt, AMSLAltAboveTerrain=None)
    return item


def qgc_plan(planned: dict[str, Any], inputs: dict[str, Any], uav_id: str, *, firmware: str | None = None) -> dict[str, Any]:
    """QGroundControl plan (file format 1, mission format 2) of ``uav_id``'s stored route: take-off, the
    cruise speed, every route waypoint (task waypoints hold for service and planned waits), land at home;
    ``firmware`` (px4 | ardupilot) overrides the fleet entry's."""
    ref = georef_of(planned, inputs)
    route = next((r for r in planned["plan"]["routes"] if r["uav"] == uav_id), None)
    if route is None:
        uavs = [r["uav"] for r in planned["plan"]["routes"]]
        raise NotFoundError(f"UAV {uav_id!r} has no route in this plan (routes: {uavs})", where="uav")
    if not flies(route):
        raise NotFoundError(f"UAV {uav_id!r} has no work in this plan and stays on the ground at home: "
                            "there is no .plan to fly", where="uav")
    if firmware is not None and firmware not in FIRMWARE_TYPE:
        raise InputError(f"unknown firmware {firmware!r}: use px4 or ardupilot", where="firmware")
    uav = _uav(planned, inputs, uav_id)
    flavour = firmware or uav.firmware
    items = tuple(TaskItem(task=e["task"], waypoint=route["task_waypoints"][e["task"]], service_s=e["end_s"] - e["start_s"],
                           energy=0.0, not_before_s=e["start_s"]) for e in route["schedule"])
    upload = RouteUpload(uav_id, tuple(tuple(w) for w in route["waypoints"]), items)
    start_s = route.get("start_s", 0.0)
    layout = route_items(upload, georef=ref, home=uav.home_point, speed_mps=uav.speed_mps, altitude_m=uav.altitude_m,
                         flavour=flavour, airborne=starts_airborne(uav, start_s), start_s=start_s,
                         profile=default_energy_model().profile(uav))
    flown = layout.items[layout.first_seq:]  # ArduPilot's item 0 (home) is plannedHomePosition in a .plan
    home_lat, home_lon, home_alt = map_to_geodetic(uav.home_point, ref)
    return {
        "fileType": "Plan", "version": PLAN_FILE_VERSION, "groundStation": "AgenticSwarm",
        "mission": {"version": MISSION_VERSION, "firmwareType": FIRMWARE_TYPE[flavour],
                    "vehicleType": VEHICLE_TYPE[uav.vehicle_type], "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
                    "cruiseSpeed": uav.speed_mps, "hoverSpeed": uav.speed_mps,
                    "plannedHomePosition": [round(home_lat, 8), round(home_lon, 8), round(home_alt, 2)],
                    "items": [_qgc_item(raw, k + 1) for k, raw in enumerate(flown)]},
        "geoFence": {"version": GEOFENCE_VERSION, "circles": [], "polygons": [
            {"inclusion": False, "version": 1, "polygon": ring[:-1]}
            for ring, _ in _no_fly_rings(planned, inputs, ref, latlon=True)]},
        "rallyPoints": {"version": RALLY_VERSION, "points": []},
    }


def _distinct(coords: list[list[float]]) -> list[list[float]]:
    """Consecutive repeats dropped (a LineString of two identical points is not a valid geometry)."""
    out: list[list[float]] = []
    for c in coords:
        if not out or c[:2] != out[-1][:2]:
            out.append(c)
    return out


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
        for col, row in pixels:
            lat, lon, _ = map_to_geodetic((col * mpp, row * mpp), ref)
            ring.append([round(lat, 8), round(lon, 8)] if latlon else [round(lon, 8), round(lat, 8)])
        ring = _distinct(ring)
        if len(ring) > 1 and ring[0] == ring[-1]:
            ring.pop()
        if len(ring) < 3:
            continue  # a degenerate outline is no area to avoid
        yield [*ring, ring[0]], obj


def geojson(planned: dict[str, Any], inputs: dict[str, Any]) -> dict[str, Any]:
    """FeatureCollection (RFC 7946, [lon, lat, alt]): routes, task targets, deferred tasks, no-fly zones.
    Idle UAVs have no route feature; every LineString has at least two distinct positions."""
    ref = georef_of(planned, inputs)
    plan = planned["plan"]

    def point(p: list[float]) -> list[float]:
        lat, lon, alt = map_to_geodetic(tuple(p), ref)
        return [round(lon, 8), round(lat, 8), round(alt, 2)]

    features: list[dict[str, Any]] = []
    for route in plan["routes"]:
        line = _distinct([point(w) for w in route["waypoints"]])
        if not flies(route) or len(line) < 2:
            continue
        features.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": line},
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


# --- agenticswarm export ---------------------------------------------------------------------


def load_stored_plan(source: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(planned mission, export inputs) from a ``plan.json`` or a directory holding one (the output of
    ``agenticswarm plan DIR --out OUT``). A scenario directory without a stored plan is refused: exports
    never plan again, so what is exported is what the operator reviewed."""
    path = Path(source)
    if path.is_dir():
        if not (path / "plan.json").is_file():
            hint = (f"run `agenticswarm plan {source} --out OUT`, then `agenticswarm export --plan OUT/plan.json`"
                    if (path / "scenario.json").is_file() else "give the plan.json written by `agenticswarm plan DIR --out OUT`")
            raise InputError(f"{source} holds no stored plan (plan.json): {hint}; exports never re-plan", where="--plan")
        path = path / "plan.json"
    try:
        planned = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"no such plan file: {path}", where="--plan") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}", where="--plan") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path} is not a plan.json (invalid JSON: {exc})", where="--plan") from None
    if not isinstance(planned, dict) or not {"plan", "fleet", "tasks", "semantic_map", "mission"} <= planned.keys():
        raise InputError(f"{path} is not a plan.json written by `agenticswarm plan --out`", where="--plan")
    stored = planned.get("inputs") or {}
    inputs = {"georef": stored.get("georef"), "fleet": planned["fleet"],
              "meters_per_pixel": stored.get("meters_per_pixel") or planned["semantic_map"].get("meters_per_pixel")}
    if "inputs" not in planned:
        raise InputError(f"{path} was written before plans stored their geo-reference: plan the scenario again "
                         "with `agenticswarm plan DIR --out OUT`", where="--plan")
    return planned, inputs


def _write(path: Path, text: str) -> None:
    try:
        path.write_text(text)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}", where="--out") from None


def _out_dir(out: str) -> Path:
    target = Path(out)
    if target.exists() and not target.is_dir():
        raise InputError(f"--out {out} exists and is not a directory", where="--out")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create --out directory {out}: {exc.strerror or exc}", where="--out") from None
    return target


def export_plan(source: str, *, fmt: str, out: str, firmware: str | None = None) -> tuple[list[str], list[str]]:
    """``agenticswarm export``: write ``OUT/<uav>.plan`` files (qgc) or ``OUT/<name>.geojson`` from a stored
    plan; returns (paths written, notes for idle UAVs)."""
    if fmt not in ("qgc", "geojson"):
        raise InputError(f"unknown export format {fmt!r}: use qgc or geojson", where="--format")
    planned, inputs = load_stored_plan(source)
    georef_of(planned, inputs)  # one clear error before anything is written
    target = _out_dir(out)
    written, notes = [], []
    if fmt == "geojson":
        path = target / f"{planned.get('name', 'mission')}.geojson"
        _write(path, json.dumps(geojson(planned, inputs), indent=1))
        written.append(str(path))
        return written, notes
    for route in planned["plan"]["routes"]:
        if not flies(route):
            notes.append(f"{route['uav']}: no work, stays on the ground at home (no .plan)")
            continue
        path = target / f"{route['uav']}.plan"
        _write(path, json.dumps(qgc_plan(planned, inputs, route["uav"], firmware=firmware), indent=1))
        written.append(str(path))
    return written, notes


def main_export(args: Any) -> int:
    """CLI handler of ``agenticswarm export``."""
    source = args.plan or args.source
    if not source:
        raise InputError("give the stored plan: agenticswarm export --plan OUT/plan.json --format qgc --out DIR",
                         where="--plan")
    written, notes = export_plan(source, fmt=args.format, out=args.out, firmware=args.firmware)
    for path in written:
        print(path)
    for note in notes:
        print(note, file=sys.stderr)
    return 0
