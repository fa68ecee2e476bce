"""The swappable stages a mission may need besides planning: perception and the interpreter.

Built once (the app's lifespan, or once per configuration for the CLI); a stage that cannot
be built is None and its ``*_error`` says why, so a request that needs it gets an actionable
422 while everything else keeps working.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from app.config import Settings
from app.domain.mission import MissionSpec
from app.domain.semantic import SemanticMap
from app.errors import AgenticSwarmError, GroundingError, InputError, PerceptionError
from app.mission.interpreter import MissionInterpreter
from app.perception.protocol import PerceptionBackend

log = logging.getLogger("agenticswarm.missions")


@dataclass
class Backends:
    """The swappable stages a new mission may need, built once in the app's lifespan.
    A stage that cannot be built is None and ``*_error`` says why (shown in the 422)."""

    perception: PerceptionBackend | None = None
    perception_error: str = ""
    interpreter: MissionInterpreter | None = None
    interpreter_error: str = ""

    def perceive(self, image: np.ndarray | None, *, meters_per_pixel: float, instruction: str | None,
                 scene_profile: str | None, spec: MissionSpec | None,
                 homes: list[tuple[float, float]] | None = None) -> SemanticMap:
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
                                  scene_profile=scene_profile, instruction=instruction, targets=targets,
                                  homes=homes or ())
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
        try:
            spec = self.interpreter.interpret(instruction,
                                              scene_classes=sorted({o.label for o in semantic_map.objects}))
        except AgenticSwarmError as exc:
            if exc.where != "interpreter":  # about the instruction itself: the caller can act on it
                raise
            # An upstream (LLM endpoint) failure: its body may carry the provider's internals or the key's
            # account details. Logged here in full, answered with a generic message.
            log.error("interpreter backend failed", extra={"reason": exc.message})
            raise GroundingError("the mission interpreter's language model could not be used (details logged on "
                                 "the server); retry later or send the mission as structured 'tasks'",
                                 where="interpreter") from None
        except Exception as exc:  # a backend defect must not leak its message either
            log.exception("interpreter backend failed")
            raise GroundingError(f"the mission interpreter failed ({type(exc).__name__}; logged on the server); "
                                 "send the mission as structured 'tasks'", where="interpreter") from None
        extra = [a for a in avoid if a not in spec.avoid]
        return spec.model_copy(update={"avoid": [*spec.avoid, *extra], "return_home": spec.return_home and return_home})

    def find(self, image: np.ndarray, label: str, *, meters_per_pixel: float) -> list:
        """Targeted grounding of one label on the image (nothing when perception is unavailable)."""
        if self.perception is None:
            return []
        return self.perception.find(image, label, meters_per_pixel=meters_per_pixel)


def interpreter_for(settings: Settings) -> MissionInterpreter:
    """The interpreter the settings select: rules, llm or hybrid (rules first, the LLM for what they cannot place)."""
    from app.mission import build_interpreter

    return build_interpreter(settings)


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
        backends.interpreter = interpreter_for(settings)
    except Exception as exc:  # noqa: BLE001
        try:
            from app.mission.rules import RulesInterpreter

            backends.interpreter = RulesInterpreter(default_standoff_m=settings.default_standoff_m)
        except Exception:  # noqa: BLE001
            backends.interpreter_error = f"{type(exc).__name__}: {exc}"
            log.warning("interpreter unavailable", extra={"reason": backends.interpreter_error})
    return backends


_CACHE: dict[tuple, Backends] = {}


def backends_for(settings: Settings) -> Backends:
    """:func:`build_backends`, once per perception / interpreter configuration (the CLI's path)."""
    key = tuple(sorted((k, str(v)) for k, v in settings.model_dump().items()
                       if k.startswith(("perception_", "interpreter_", "llm_", "capability_"))))
    if key not in _CACHE:
        _CACHE[key] = build_backends(settings)
    return _CACHE[key]
