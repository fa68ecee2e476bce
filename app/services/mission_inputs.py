"""From request inputs to a planned mission, and from a stored mission back to what a run needs
(the execution context and the mission graph)."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

import cv2

from app.config import Settings
from app.domain.events import Event
from app.domain.fleet import Fleet
from app.domain.mission import MissionSpec
from app.domain.plan import Plan
from app.domain.scenario import GeoReference
from app.domain.semantic import SemanticMap
from app.domain.tasks import Task
from app.errors import InputError
from app.execution.supervisor import MissionContext
from app.mission.interpreter import MissionInterpreter
from app.perception.occupancy import semantic_to_grid
from app.services.admission import Deadline
from app.services.backends import Backends
from app.services.images import check_image_header, decode_image
from app.services.pipeline import PlannedMission, build_grids, occupancy_png, plan_semantic, planner_config
from app.storage.repository import MissionRecord, MissionStatus

log = logging.getLogger("agenticswarm.missions")


@dataclass
class NewMission:
    """What ``POST /missions`` carries once parsed (the router converts its schema into this)."""

    fleet: Fleet
    name: str = "mission"
    meters_per_pixel: float | None = None
    georef: GeoReference | None = None
    instruction: str | None = None
    spec: MissionSpec | None = None  # structured tasks; skips the interpreter
    avoid: list[str] = field(default_factory=list)
    return_home: bool = True
    semantic_map: SemanticMap | None = None  # ready map; skips perception
    image: bytes | None = None
    image_size: tuple[int, int] | None = None  # (width, height) when no image is sent
    scene_profile: str | None = None
    events: list[Event] = field(default_factory=list)  # scheduled (mission time t) during execution


def _over(what: str, count: int, limit: int, setting: str, where: str) -> InputError:
    return InputError(f"{what}: {count}, more than {limit} ({setting})", where=where)


def check_declared_size(size: tuple[int, int] | None, *, max_pixels: int, where: str) -> None:
    """A [width, height] a request declares: both positive, their product within the pixel limit."""
    if size is None:
        return
    width, height = int(size[0]), int(size[1])
    if width < 1 or height < 1:
        raise InputError(f"{where} must be [width, height] with both at least 1 pixel, got {[width, height]}",
                         where=where)
    if width * height > max_pixels:
        raise _over(f"{where} {width}x{height} pixels", width * height, max_pixels, "AGENTICSWARM_MAX_IMAGE_PIXELS",
                    where)


def check_semantic_map(semantic_map: SemanticMap | None, *, settings: Settings, where: str = "semantic_map") -> None:
    if semantic_map is None:
        return
    check_declared_size(semantic_map.image_size, max_pixels=settings.max_image_pixels, where=f"{where}.image_size")
    if len(semantic_map.objects) > settings.max_map_objects:
        raise _over("objects in the semantic map", len(semantic_map.objects), settings.max_map_objects,
                    "AGENTICSWARM_MAX_MAP_OBJECTS", f"{where}.objects")
    for i, obj in enumerate(semantic_map.objects):
        if obj.polygon is not None and len(obj.polygon) > settings.max_polygon_points:
            raise _over(f"vertices in the polygon of {obj.id!r}", len(obj.polygon), settings.max_polygon_points,
                        "AGENTICSWARM_MAX_POLYGON_POINTS", f"{where}.objects.{i}.polygon")
        if obj.mask_rle is not None:
            height, width = obj.mask_rle.size
            check_declared_size((width, height), max_pixels=settings.max_image_pixels,
                                where=f"{where}.objects.{i}.mask_rle.size")


def check_instruction(text: str | None, *, settings: Settings, where: str = "instruction") -> None:
    if text is not None and len(text) > settings.max_instruction_chars:
        raise _over("characters in the instruction", len(text), settings.max_instruction_chars,
                    "AGENTICSWARM_MAX_INSTRUCTION_CHARS", where)


def check_event(event: Event, *, settings: Settings, where: str = "event") -> None:
    """The bounds an event can exceed: a task_insert's instruction and its structured tasks."""
    check_instruction(getattr(event, "instruction", None), settings=settings, where=f"{where}.instruction")
    tasks = getattr(event, "tasks", None) or []
    if len(tasks) > settings.max_leaf_tasks:
        raise _over("tasks in the insert", len(tasks), settings.max_leaf_tasks, "AGENTICSWARM_MAX_LEAF_TASKS",
                    f"{where}.tasks")


def check_document(document: Any, *, settings: Settings, where: str = "body") -> None:
    """The count limits, on the parsed JSON of a request *before* model validation (validating 10,000 UAVs
    alone takes half a second): a fleet, a scene or a whole MissionCreate body."""
    if not isinstance(document, dict):
        return
    prefix = "" if where == "body" else f"{where}."
    limits = (("uavs", "UAVs in the fleet", settings.max_fleet_uavs, "AGENTICSWARM_MAX_FLEET_UAVS"),
              ("tasks", "tasks in the mission", settings.max_leaf_tasks, "AGENTICSWARM_MAX_LEAF_TASKS"),
              ("events", "scheduled events", settings.max_leaf_tasks, "AGENTICSWARM_MAX_LEAF_TASKS"))
    for key, what, limit, setting in limits:
        for holder, path in ((document, key), (document.get("fleet"), f"fleet.{key}")):
            items = holder.get(key) if isinstance(holder, dict) else None
            if isinstance(items, list) and len(items) > limit:
                raise _over(what, len(items), limit, setting, prefix + path)
    objects = document.get("semantic_map", {}).get("objects") if isinstance(document.get("semantic_map"), dict) else None
    if isinstance(objects, list) and len(objects) > settings.max_map_objects:
        raise _over("objects in the semantic map", len(objects), settings.max_map_objects,
                    "AGENTICSWARM_MAX_MAP_OBJECTS", f"{prefix}semantic_map.objects")
    for i, obj in enumerate(objects if isinstance(objects, list) else []):
        polygon = obj.get("polygon") if isinstance(obj, dict) else None
        if isinstance(polygon, list) and len(polygon) > settings.max_polygon_points:
            raise _over("vertices in a polygon", len(polygon), settings.max_polygon_points,
                        "AGENTICSWARM_MAX_POLYGON_POINTS", f"{prefix}semantic_map.objects.{i}.polygon")
    if isinstance(document.get("instruction"), str):
        check_instruction(document["instruction"], settings=settings, where=prefix + "instruction")


def check_bounds(new: NewMission, *, settings: Settings) -> None:
    """Every size limit a new mission can exceed, checked before it takes a planning slot (cheap: counts and
    headers only). Raises InputError naming the input and the setting."""
    if len(new.fleet.uavs) > settings.max_fleet_uavs:
        raise _over("UAVs in the fleet", len(new.fleet.uavs), settings.max_fleet_uavs, "AGENTICSWARM_MAX_FLEET_UAVS",
                    "fleet.uavs")
    check_instruction(new.instruction, settings=settings)
    if new.spec is not None and len(new.spec.tasks) > settings.max_leaf_tasks:
        raise _over("tasks in the mission", len(new.spec.tasks), settings.max_leaf_tasks,
                    "AGENTICSWARM_MAX_LEAF_TASKS", "tasks")
    check_declared_size(new.image_size, max_pixels=settings.max_image_pixels, where="image_size")
    check_semantic_map(new.semantic_map, settings=settings)
    if new.image is not None:
        check_image_header(new.image, max_pixels=settings.max_image_pixels)
    if len(new.events) > settings.max_leaf_tasks:
        raise _over("scheduled events", len(new.events), settings.max_leaf_tasks, "AGENTICSWARM_MAX_LEAF_TASKS",
                    "events")
    for i, event in enumerate(new.events):
        check_event(event, settings=settings, where=f"events.{i}")


def check_leaf_tasks(spec: MissionSpec, semantic_map: SemanticMap, *, fleet: Fleet, shape: tuple[int, int],
                     meters_per_pixel: float, settings: Settings) -> None:
    """Ground the mission once to count its leaf tasks before paths and allocation are computed for them
    (grounding is cheap next to A* over every UAV-task pair; one instruction can expand into thousands)."""
    from app.mission.grounding import ground_mission

    grounded = ground_mission(spec, semantic_map, fleet=fleet, shape=shape, meters_per_pixel=meters_per_pixel,
                              near_m=settings.grounding_near_m, max_leaves=settings.max_leaf_tasks)
    if len(grounded.tasks) > settings.max_leaf_tasks:
        raise _over("leaf tasks after grounding the mission on the map", len(grounded.tasks),
                    settings.max_leaf_tasks, "AGENTICSWARM_MAX_LEAF_TASKS", "tasks")


def plan_new_mission(mission_id: str, new: NewMission, *, settings: Settings, backends: Backends,
                     deadline: Deadline | None = None) -> tuple[MissionRecord, str, bytes]:
    """Decode, perceive and interpret as needed, plan and validate: the record to store, the image file name
    and the occupancy PNG. Raises an app error (nothing is stored) when the inputs cannot be planned, and
    stops between stages once ``deadline`` has passed."""
    check = deadline.check if deadline is not None else (lambda stage="": None)
    check_bounds(new, settings=settings)
    semantic_map = new.semantic_map
    if new.image is None and semantic_map is None:
        raise InputError("no scene: send an 'image' (multipart file or image_base64) or a ready 'semantic_map'",
                         where="image")
    image, image_name = decode_image(new.image, max_pixels=settings.max_image_pixels)
    check("decoding")
    if image is not None:
        shape = (int(image.shape[0]), int(image.shape[1]))
    elif new.image_size is not None:
        shape = (int(new.image_size[1]), int(new.image_size[0]))
    elif semantic_map is not None and semantic_map.image_size is not None:
        shape = (int(semantic_map.image_size[1]), int(semantic_map.image_size[0]))
    else:
        raise InputError("the scene's size is unknown: send an image, or semantic_map.image_size / image_size "
                         "as [width, height] pixels", where="semantic_map.image_size")
    mpp = new.meters_per_pixel or (semantic_map.meters_per_pixel if semantic_map else None)
    if mpp is None:
        raise InputError("meters_per_pixel is required (the scene's ground resolution [m/px])",
                         where="meters_per_pixel")
    spec = _spec(new)
    if semantic_map is None:
        semantic_map = backends.perceive(image, meters_per_pixel=mpp, instruction=new.instruction,
                                         scene_profile=new.scene_profile, spec=spec,
                                         homes=[tuple(u.home_point) for u in new.fleet.uavs])
        check_semantic_map(semantic_map, settings=settings, where="perception")
        check("perception")
    if spec is None:
        spec = backends.interpret(new.instruction or "", semantic_map=semantic_map,
                                  avoid=new.avoid, return_home=new.return_home)
        check("interpretation")
    check_leaf_tasks(spec, semantic_map, fleet=new.fleet, shape=shape, meters_per_pixel=mpp, settings=settings)
    check("grounding")
    planned = plan_semantic(name=new.name, semantic_map=semantic_map, spec=spec, fleet=new.fleet, shape=shape,
                            meters_per_pixel=mpp, settings=settings)
    check("planning")
    document = planned.to_json()
    document["graph"] = mission_graph(planned)
    _, png = cv2.imencode(".png", occupancy_png(planned.grids.fine))
    now = time.time()
    inputs = {
        "fleet": new.fleet.model_dump(mode="json"),
        "meters_per_pixel": mpp,
        "shape": list(shape),
        "georef": new.georef.model_dump(mode="json") if new.georef else None,
        "instruction": new.instruction,
        "spec": spec.model_dump(mode="json"),
        "semantic_map": semantic_map.model_dump(mode="json"),
        "scene_profile": new.scene_profile,
        "image": image_name if new.image is not None else None,
        "events": [e.model_dump(mode="json", exclude_none=True) for e in new.events],
    }
    record = MissionRecord(id=mission_id, name=new.name, status=MissionStatus.planned, created_at=now,
                           updated_at=now, inputs=inputs, planned=document)
    return record, image_name, png.tobytes()


def plan_job(context: Any, deadline: Deadline, mission_id: str, new: NewMission
             ) -> tuple[MissionRecord, str, bytes]:
    """:func:`plan_new_mission` as a planning-pool job (``context``: the worker's settings and backends);
    module-level, so a worker process receives it by reference."""
    return plan_new_mission(mission_id, new, settings=context.settings, backends=context.backends,
                            deadline=deadline)


def _spec(new: NewMission) -> MissionSpec | None:
    if new.spec is not None:
        return new.spec
    if not (new.instruction or "").strip():
        raise InputError("the mission is missing: send an 'instruction' (plain language) or structured 'tasks'",
                         where="instruction")
    return None  # interpreted once the semantic map is known


def execution_context(
    record: MissionRecord, *, settings: Settings, interpreter: MissionInterpreter | None = None
) -> tuple[MissionContext, Plan]:
    """What a run needs, rebuilt from the stored mission (so it works after a restart too)."""
    inputs = record.inputs
    semantic_map = SemanticMap.model_validate(inputs["semantic_map"])
    spec = MissionSpec.model_validate(inputs["spec"])
    shape = tuple(inputs["shape"])
    raw = semantic_to_grid(semantic_map, shape=shape, meters_per_pixel=inputs["meters_per_pixel"],
                           avoid=spec.avoid)
    context = MissionContext(
        name=record.name, semantic_map=semantic_map, shape=shape, meters_per_pixel=inputs["meters_per_pixel"],
        grids=build_grids(raw, settings), fleet=Fleet.model_validate(inputs["fleet"]),
        tasks=[Task.model_validate(t) for t in record.planned["tasks"]], planner=planner_config(settings),
        interpreter=interpreter)
    return context, Plan.model_validate(record.planned["plan"])


def mission_graph(planned: PlannedMission) -> dict[str, Any]:
    """The mission graph G (paper §III-D) as JSON, with reachability from the planner's feasibility."""
    from app.mission.graph import build_mission_graph

    return build_mission_graph(planned.tasks, planned.fleet, semantic_map=planned.semantic_map,
                               feasibility=planned.outcome.feasibility.pair_reason).to_json()
