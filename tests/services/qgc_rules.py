"""QGroundControl's .plan loader rules as a checker (from QGC's documented plan format and its loaders:
PlanMasterController::loadFromFile, MissionController::_loadJsonMissionFileV2, MissionItem::load).
Returns the reasons QGC would refuse a file; an empty list means it loads."""

from __future__ import annotations

import math
from typing import Any

MAV_AUTOPILOT = {3: "ardupilot", 12: "px4"}
GLOBAL_FRAMES = {0, 3, 10}  # MAV_FRAME_GLOBAL, _GLOBAL_RELATIVE_ALT, _GLOBAL_TERRAIN_ALT
NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF, DO_CHANGE_SPEED = 16, 21, 22, 178


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def plan_problems(plan: Any) -> list[str]:
    out: list[str] = []
    if not isinstance(plan, dict):
        return ["the file is not a JSON object"]
    if plan.get("fileType") != "Plan":
        out.append("fileType must be 'Plan'")
    if plan.get("version") != 1:
        out.append("plan file version must be 1")
    if not isinstance(plan.get("groundStation"), str):
        out.append("groundStation must be a string")
    for key in ("mission", "geoFence", "rallyPoints"):
        if not isinstance(plan.get(key), dict):
            out.append(f"{key} object is required")
    if out:
        return out
    mission = plan["mission"]
    if mission.get("version") != 2:
        out.append("mission version must be 2")
    for key, required in (("firmwareType", True), ("vehicleType", True), ("cruiseSpeed", False),
                          ("hoverSpeed", False), ("globalPlanAltitudeMode", False)):
        if key in mission and not _number(mission[key]):
            out.append(f"mission.{key} must be a number")
        elif required and key not in mission:
            out.append(f"mission.{key} is required")
    if mission.get("firmwareType") not in MAV_AUTOPILOT:
        out.append(f"firmwareType {mission.get('firmwareType')} is neither PX4 (12) nor ArduPilot (3)")
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3 and all(_number(v) for v in home)):
        out.append("plannedHomePosition must be [lat, lon, alt]")
    elif not (-90 <= home[0] <= 90 and -180 <= home[1] <= 180):
        out.append("plannedHomePosition is not a valid coordinate")
    items = mission.get("items")
    if not isinstance(items, list):
        return [*out, "mission.items must be an array"]
    jump_ids = []
    for k, item in enumerate(items):
        where = f"item {k}"
        if not isinstance(item, dict) or item.get("type") != "SimpleItem":
            out.append(f"{where}: type must be SimpleItem")
            continue
        for key in ("frame", "command"):
            if not isinstance(item.get(key), int) or isinstance(item.get(key), bool):
                out.append(f"{where}: {key} must be an integer")
        if not isinstance(item.get("autoContinue"), bool):
            out.append(f"{where}: autoContinue must be a boolean")
        if "doJumpId" in item:
            if not isinstance(item["doJumpId"], int):
                out.append(f"{where}: doJumpId must be an integer")
            jump_ids.append(item["doJumpId"])
        params = item.get("params")
        if not (isinstance(params, list) and len(params) == 7):
            out.append(f"{where}: params must hold 7 values")
            continue
        if not all(p is None or _number(p) for p in params):
            out.append(f"{where}: params must be numbers or null (NaN)")
            continue
        if item.get("frame") in GLOBAL_FRAMES and item.get("command") in (NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF):
            lat, lon = params[4], params[5]
            if lat is None or lon is None or not (-90 <= lat <= 90 and -180 <= lon <= 180) or (lat == 0 and lon == 0):
                out.append(f"{where}: a navigation item needs a real coordinate")
        if item.get("command") == DO_CHANGE_SPEED and not (_number(params[1]) and params[1] > 0):
            out.append(f"{where}: DO_CHANGE_SPEED needs a speed > 0 in param 2")
    if len(set(jump_ids)) != len(jump_ids) or any(j < 1 for j in jump_ids):
        out.append("doJumpId values must be unique and >= 1")
    fence = plan["geoFence"]
    if fence.get("version") != 2 or not isinstance(fence.get("polygons"), list) or not isinstance(fence.get("circles"), list):
        out.append("geoFence must be version 2 with polygons and circles")
    for polygon in fence.get("polygons", []):
        ring = polygon.get("polygon")
        if not isinstance(polygon.get("inclusion"), bool) or not isinstance(ring, list) or len(ring) < 3:
            out.append("a geofence polygon needs inclusion and at least 3 vertices")
        elif any(not (isinstance(v, list) and len(v) == 2 and all(_number(c) and math.isfinite(c) for c in v)) for v in ring):
            out.append("geofence vertices must be [lat, lon]")
    rally = plan["rallyPoints"]
    if rally.get("version") != 2 or not isinstance(rally.get("points"), list):
        out.append("rallyPoints must be version 2 with points")
    return out
