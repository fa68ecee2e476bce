"""OpenAPI examples (shown at /docs): a tiny yard that plans in well under a second."""

from __future__ import annotations

from typing import Any

YARD_FLEET: dict[str, Any] = {
    "reserve": 0.2,
    "uavs": [
        {"id": "Cam_1", "capabilities": ["camera"], "position": [2.0, 38.0], "battery": 1.0, "speed_mps": 4.0,
         "energy_per_m": 0.003},
        {"id": "Cam_2", "capabilities": ["camera"], "position": [4.0, 38.0], "battery": 0.9, "speed_mps": 4.0,
         "energy_per_m": 0.003},
    ],
}
YARD_MAP: dict[str, Any] = {
    "image_size": [300, 200],
    "meters_per_pixel": 0.2,
    "objects": [
        {"id": "building_1", "label": "building", "bbox": [100, 25, 140, 125],
         "polygon": [[100, 25], [140, 25], [140, 125], [100, 125]]},
        {"id": "person_1", "label": "person", "bbox": [50, 150, 55, 155],
         "polygon": [[50, 150], [55, 150], [55, 155], [50, 155]]},
        {"id": "person_2", "label": "person", "bbox": [160, 40, 165, 45],
         "polygon": [[160, 40], [165, 40], [165, 45], [160, 45]]},
    ],
}
YARD_TASKS: list[dict[str, Any]] = [
    {"id": "find_people", "kind": "photograph", "target_class": "person", "capabilities": ["camera"]},
]

MISSION_CREATE_EXAMPLES: dict[str, Any] = {
    "semantic_map_and_tasks": {
        "summary": "Ready semantic map + structured tasks (no perception, no interpreter)",
        "value": {"name": "yard", "meters_per_pixel": 0.2, "fleet": YARD_FLEET, "semantic_map": YARD_MAP,
                  "tasks": YARD_TASKS, "georef": {"lat": 47.3977, "lon": 8.5456, "alt_m": 488.0, "heading_deg": 0}},
    },
    "semantic_map_and_instruction": {
        "summary": "Ready semantic map + a plain-language instruction",
        "value": {"name": "yard", "meters_per_pixel": 0.2, "fleet": YARD_FLEET, "semantic_map": YARD_MAP,
                  "instruction": "Photograph every person with camera drones and return home."},
    },
}

MULTIPART_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["fleet"],
    "properties": {
        "image": {"type": "string", "format": "binary", "description": "Top-down RGB observation (PNG or JPEG)."},
        "instruction": {"type": "string", "description": "The mission in plain language."},
        "fleet": {"type": "string", "description": "Fleet JSON: {\"reserve\": 0.2, \"uavs\": [...]}"},
        "scene": {"type": "string", "description": "Optional SceneCreate JSON: meters_per_pixel, georef, tasks, "
                                                   "avoid, semantic_map, ..."},
    },
}

EVENT_EXAMPLES: dict[str, Any] = {
    "uav_failure": {"summary": "A UAV drops out", "value": {"type": "uav_failure", "uav": "Cam_1",
                                                            "client_id": "op-7-failure-1"}},
    "battery_update": {"summary": "A battery reading", "value": {"type": "battery_update", "uav": "Cam_2",
                                                                 "battery": 0.35}},
    "task_insert": {"summary": "New work (structured)", "value": {"type": "task_insert", "tasks": [
        {"id": "check_building", "kind": "inspect", "object_ids": ["building_1"], "capabilities": ["camera"]}]}},
    "task_cancel": {"summary": "Drop a task or mission item", "value": {"type": "task_cancel", "task": "find_people"}},
    "return_home": {"summary": "Recall a UAV", "value": {"type": "return_home", "uav": "Cam_2"}},
}
