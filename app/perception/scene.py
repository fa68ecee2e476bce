"""One call from an observation to the audited semantic map: inventory, generic pass, targeted grounding.

This is the entry point the service uses (paper §III-B): the open inventory comes from the
scene profile and the mission's nouns; the backend's generic pass gives the map; any class
the mission names that the generic pass did not keep is looked for again with the backend's
targeted ``find``. Objects found that way are marked ``attributes["targeted"] = True``: they
serve grounding, and Phi leaves them out so the trusted navigation grid is unchanged.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from app.domain.ontology import CLASS_PLANNING, normalise_label
from app.domain.semantic import SemanticMap
from app.errors import PerceptionError
from app.perception.cues import MAP, Fusion, run_cues
from app.perception.grid_objects import name_held_objects
from app.perception.inventory import mission_nouns, open_inventory
from app.perception.occupancy import with_home_pads
from app.perception.pretrained import clear_cue_at_homes
from app.perception.protocol import PerceptionBackend

TARGETED = "targeted"


def check_image(image_rgb: np.ndarray) -> np.ndarray:
    """The image as contiguous uint8 RGB (rows, cols, 3); raises :class:`PerceptionError` otherwise."""
    image = np.asarray(image_rgb)
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], 3, axis=2)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or min(image.shape[:2]) < 8:
        raise PerceptionError(f"expected an RGB image of at least 8x8 pixels, got an array of shape {image.shape}")
    if image.dtype != np.uint8:
        image = np.clip(image, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(image[:, :, :3])


def perceive_scene(
    backend: PerceptionBackend,
    image_rgb: np.ndarray,
    *,
    meters_per_pixel: float,
    scene_profile: str | None = None,
    instruction: str | None = None,
    targets: Iterable[str] = (),
    targeted_grounding: bool = True,
    homes: Iterable[tuple[float, float]] = (),
) -> SemanticMap:
    """Audited semantic map of the observation; ``targets`` are classes the structured mission names.
    ``homes`` [m]: where the scenario's UAVs stand; each one's pad is known open ground
    (:func:`app.perception.occupancy.with_home_pads`: pad-sized occupied pieces only, never a larger obstacle)."""
    image = check_image(image_rgb)
    targets = [normalise_label(t) for t in targets if t]
    classes = open_inventory(scene_profile=scene_profile, instruction=instruction, targets=targets)
    semantic_map = backend.perceive(image, meters_per_pixel=meters_per_pixel, classes=classes)
    homes = [(float(h[0]), float(h[1])) for h in homes]
    if homes:
        semantic_map = clear_cue_at_homes(semantic_map, homes, shape=image.shape[:2], meters_per_pixel=meters_per_pixel)
        semantic_map = with_home_pads(semantic_map, homes, shape=image.shape[:2], meters_per_pixel=meters_per_pixel)
    semantic_map = run_cues(MAP, Fusion(semantic_map, image, meters_per_pixel, backend=backend, homes=homes)).semantic_map
    if not targeted_grounding:
        return name_held_objects(backend, semantic_map, image, meters_per_pixel)

    named = [c for c in dict.fromkeys([*mission_nouns(instruction), *targets]) if c in CLASS_PLANNING]
    kept = {normalise_label(o.label) for o in semantic_map.objects}
    objects = list(semantic_map.objects)
    taken = {o.id for o in objects}
    for label in named:
        if label in kept:
            continue
        for obj in backend.find(image, label, meters_per_pixel=meters_per_pixel):
            new_id, k = f"found_{obj.id}", 1
            while new_id in taken:
                k += 1
                new_id = f"found_{obj.id}_{k}"
            taken.add(new_id)
            objects.append(obj.model_copy(update={"id": new_id, "attributes": {**obj.attributes, TARGETED: True}}))
    # the objects the grid holds but the list does not name, on other looks (app.perception.grid_objects)
    return name_held_objects(backend, semantic_map.model_copy(update={"objects": objects}), image, meters_per_pixel)
