"""What a new mission needs besides planning: the perception and interpreter backends, image
decoding with limits, the mission graph and the overlay picture."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from app.config import Settings
from app.domain.mission import MissionSpec
from app.domain.semantic import SemanticMap
from app.errors import AgenticSwarmError, InputError, PerceptionError
from app.services.pipeline import PlannedMission
from app.storage.repository import MissionRecord

log = logging.getLogger("agenticswarm.missions")


@dataclass
class Backends:
    """The swappable stages a new mission may need, built once in the app's lifespan.
    A stage that cannot be built is None and ``*_error`` says why (shown in the 422)."""

    perception: Any = None
    perception_error: str = ""
    interpreter: Any = None
    interpreter_error: str = ""

    def perceive(self, image: np.ndarray | None, *, meters_per_pixel: float, instruction: str | None,
                 scene_profile: str | None, spec: MissionSpec | None) -> SemanticMap:
        if image is None:
            raise InputError("no scene: send an 'image' (multipart file or image_base64) or a ready 'semantic_map'",
                             where="image")
        if self.perception is None:
            raise InputError(f"perception is not available in this service ({self.perception_error}); "
                             "send a ready 'semantic_map' with the image", where="image")
        from app.perception.scene import perceive_scene

        targets = [t.target_class for t in (spec.tasks if spec else []) if t.target_class]
        try:
            return perceive_scene(self.perception, image, meters_per_pixel=meters_per_pixel,
                                  scene_profile=scene_profile, instruction=instruction, targets=targets)
        except AgenticSwarmError:
            raise
        except Exception as exc:  # a backend defect must not look like a bad request, nor be an opaque 500
            log.exception("perception backend failed")
            raise PerceptionError(f"the perception backend ({getattr(self.perception, 'name', '?')}) failed on this "
                                  f"image ({type(exc).__name__}; logged): send a ready 'semantic_map' instead",
                                  where="image") from None

    def interpret(self, instruction: str, *, semantic_map: SemanticMap, avoid: list[str],
                  return_home: bool) -> MissionSpec:
        if self.interpreter is None:
            raise InputError(f"the mission interpreter is not available ({self.interpreter_error}); "
                             "send the mission as structured 'tasks'", where="instruction")
        spec = self.interpreter.interpret(instruction, scene_classes=sorted({o.label for o in semantic_map.objects}))
        extra = [a for a in avoid if a not in spec.avoid]
        return spec.model_copy(update={"avoid": [*spec.avoid, *extra], "return_home": spec.return_home and return_home})


def build_backends(settings: Settings) -> Backends:
    """Perception and interpreter from settings; a missing stage is reported, not fatal."""
    backends = Backends()
    try:
        from app.perception.factory import build_perception

        backends.perception = build_perception(settings)
    except Exception as exc:  # noqa: BLE001 - the service still plans from ready semantic maps
        backends.perception_error = f"{type(exc).__name__}: {exc}"
        log.warning("perception unavailable", extra={"reason": backends.perception_error})
    try:
        from app.mission import build_interpreter  # type: ignore[attr-defined]

        backends.interpreter = build_interpreter(settings)
    except Exception as exc:  # noqa: BLE001
        try:
            from app.mission.rules import RulesInterpreter

            backends.interpreter = RulesInterpreter(default_standoff_m=settings.default_standoff_m)
        except Exception:  # noqa: BLE001
            backends.interpreter_error = f"{type(exc).__name__}: {exc}"
            log.warning("interpreter unavailable", extra={"reason": backends.interpreter_error})
    return backends


def decode_image(data: bytes | None, *, max_pixels: int) -> tuple[np.ndarray | None, str]:
    """RGB array and the file name to store it under; raises InputError for anything not a PNG/JPEG."""
    if data is None:
        return None, ""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        name = "image.png"
    elif data[:3] == b"\xff\xd8\xff":
        name = "image.jpg"
    else:
        raise InputError(f"the image is not a PNG or JPEG file ({len(data)} bytes starting {data[:8]!r})",
                         where="image")
    if name == "image.png" and len(data) >= 24:  # IHDR: refuse a decompression bomb before decoding it
        width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        if width * height > max_pixels:
            raise InputError(f"the image has {width}x{height} pixels, more than {max_pixels} "
                             "(AGENTICSWARM_MAX_IMAGE_PIXELS)", where="image")
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None or min(image.shape[:2]) < 8:
        raise InputError("the image could not be decoded (truncated or corrupt?), or is smaller than 8x8 pixels",
                         where="image")
    if image.shape[0] * image.shape[1] > max_pixels:
        raise InputError(f"the image has more than {max_pixels} pixels (AGENTICSWARM_MAX_IMAGE_PIXELS)", where="image")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB), name


def mission_graph(planned: PlannedMission) -> dict[str, Any]:
    """The mission graph G (paper §III-D) as JSON, with reachability from the planner's feasibility."""
    from app.mission.graph import build_mission_graph

    return build_mission_graph(planned.tasks, planned.fleet, semantic_map=planned.semantic_map,
                               feasibility=planned.outcome.feasibility.pair_reason).to_json()


ROUTE_COLOURS = [(230, 25, 75), (60, 180, 75), (0, 130, 200), (245, 130, 48), (145, 30, 180), (70, 240, 240),
                 (240, 50, 230), (210, 245, 60)]


def overlay_png(record: MissionRecord, background: bytes | None) -> bytes:
    """The scene (or a grey canvas) with object boxes, targets and each UAV's current route."""
    rows, cols = record.inputs["shape"]
    mpp = record.inputs["meters_per_pixel"]
    canvas = None
    if background is not None:
        canvas = cv2.imdecode(np.frombuffer(background, np.uint8), cv2.IMREAD_COLOR)
    if canvas is None:
        canvas = np.full((rows, cols, 3), 235, np.uint8)
    scale = max(1, int(round(max(rows, cols) / 800)))
    for obj in record.planned["semantic_map"]["objects"]:
        x0, y0, x1, y1 = (int(round(v)) for v in obj["bbox"])
        cv2.rectangle(canvas, (x0, y0), (x1, y1), (90, 90, 90), scale)
    to_px = lambda p: (int(round(p[0] / mpp)), int(round(p[1] / mpp)))  # noqa: E731
    for i, route in enumerate(record.planned["plan"]["routes"]):
        r, g, b = ROUTE_COLOURS[i % len(ROUTE_COLOURS)]
        points = np.array([to_px(w) for w in route["waypoints"]], np.int32)
        if len(points) > 1:
            cv2.polylines(canvas, [points], False, (b, g, r), 2 * scale, cv2.LINE_AA)
        if len(points):
            cv2.circle(canvas, tuple(int(v) for v in points[0]), 4 * scale, (b, g, r), -1)
    for task in record.planned["tasks"]:
        cv2.drawMarker(canvas, to_px(task["target"]["position"]), (0, 0, 255), cv2.MARKER_CROSS, 8 * scale, scale)
    ok, png = cv2.imencode(".png", canvas)
    return png.tobytes()
