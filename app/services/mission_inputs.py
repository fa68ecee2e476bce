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
from app.services.backends import Backends
from app.services.images import decode_image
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


def plan_new_mission(mission_id: str, new: NewMission, *, settings: Settings, backends: Backends
                     ) -> tuple[MissionRecord, str, bytes]:
    """Decode, perceive and interpret as needed, plan and validate: the record to store, the image file name
    and the occupancy PNG. Raises an app error (nothing is stored) when the inputs cannot be planned."""
    semantic_map = new.semantic_map
    if new.image is None and semantic_map is None:
        raise InputError("no scene: send an 'image' (multipart file or image_base64) or a ready 'semantic_map'",
                         where="image")
    image, image_name = decode_image(new.image, max_pixels=settings.max_image_pixels)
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
                                              scene_profile=new.scene_profile, spec=spec)
    if spec is None:
        spec = backends.interpret(new.instruction or "", semantic_map=semantic_map,
                                       avoid=new.avoid, return_home=new.return_home)
    planned = plan_semantic(name=new.name, semantic_map=semantic_map, spec=spec, fleet=new.fleet, shape=shape,
                            meters_per_pixel=mpp, settings=settings)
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
