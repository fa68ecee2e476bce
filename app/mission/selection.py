"""Which semantic-map objects a mission item means: class, name, qualifiers and spatial relations.

Pure functions over the semantic map. A filter that cannot be evaluated on this map (an
anchor the map lacks, an attribute no object carries) keeps every candidate and says so
in a note: selection narrows only on evidence, never silently.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from app.domain.mission import TaskSpec
from app.domain.ontology import normalise_label
from app.domain.semantic import SemanticMap, SemanticObject

#: qualifiers that change nothing here: the planner defers unreachable targets with a reason
NO_OP_QUALIFIERS = frozenset({"reachable", "nearest"})
DAMAGEABLE = frozenset({"building", "roof", "structure", "wall"})
SPATIAL_RELATIONS = ("near", "on", "in", "at")


@dataclass
class Selection:
    objects: list[SemanticObject]
    #: distance [m] of each object to the spatial anchor, when a near-relation ranked them
    anchor_distance: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _words(text: str) -> set[str]:
    return {w for w in re.split(r"[_\-\s\d]+", text.lower()) if w}


def name_matches(obj: SemanticObject, name: str) -> bool:
    """Whether an object carries a name: every word of it in the object's id, label or attribute values."""
    wanted = _words(name)
    if not wanted:
        return False
    carried = _words(obj.id) | _words(obj.label)
    for value in obj.attributes.values():
        if isinstance(value, str):
            carried |= _words(value)
    return wanted <= carried


def by_class_and_name(semantic_map: SemanticMap, target_class: str, name: str | None) -> list[SemanticObject]:
    """Objects of a class, narrowed to those carrying ``name`` when any do; by name alone when the class is absent."""
    wanted = normalise_label(target_class)
    matches = [o for o in semantic_map.objects if normalise_label(o.label) == wanted]
    for label in filter(None, (name, target_class if not matches else None)):
        named = [o for o in (matches or semantic_map.objects) if name_matches(o, label)]
        if named:
            return named
    return matches


def _bbox_m(obj: SemanticObject, mpp: float) -> tuple[float, float, float, float]:
    x0, y0, x1, y1 = obj.bbox
    return x0 * mpp, y0 * mpp, x1 * mpp, y1 * mpp


def distance_to(obj_point: tuple[float, float], anchor: SemanticObject, mpp: float) -> float:
    """Distance [m] from a point to an anchor's box (0 inside)."""
    x0, y0, x1, y1 = _bbox_m(anchor, mpp)
    dx = max(x0 - obj_point[0], 0.0, obj_point[0] - x1)
    dy = max(y0 - obj_point[1], 0.0, obj_point[1] - y1)
    return math.hypot(dx, dy)


def inside(obj_point: tuple[float, float], anchor: SemanticObject, mpp: float) -> bool:
    """Whether a point [m] lies on/in an anchor: its polygon when it has one, else its box."""
    if anchor.polygon is not None:
        contour = np.asarray(anchor.polygon, dtype=np.float32).reshape(-1, 1, 2)
        px = (obj_point[0] / mpp, obj_point[1] / mpp)
        return cv2.pointPolygonTest(contour, px, False) >= 0
    return distance_to(obj_point, anchor, mpp) <= mpp


def _attribute_says(obj: SemanticObject, word: str) -> bool | None:
    """True/False when the object's attributes or label speak about ``word``; None when they are silent."""
    if word in _words(obj.label) or word in _words(obj.id):
        return True
    if word in obj.attributes:
        value = obj.attributes[word]
        return bool(value) if not isinstance(value, str) else value.lower() not in {"false", "no", "0", ""}
    if any(isinstance(v, str) and word in _words(v) for v in obj.attributes.values()):
        return True
    return None


def select(
    spec: TaskSpec,
    semantic_map: SemanticMap,
    *,
    meters_per_pixel: float,
    near_m: float,
    position_of,
) -> Selection:
    """The objects ``spec`` refers to, after its name and qualifiers."""
    if spec.object_ids is not None:
        return Selection([o for oid in spec.object_ids if (o := semantic_map.get(oid)) is not None])
    if spec.target_class is None:
        return Selection([])
    target_class = spec.target_class
    qualifiers = list(spec.qualifiers)
    notes: list[str] = []
    if "damaged" in qualifiers and normalise_label(target_class) in DAMAGEABLE:
        target_class = "damaged_structure"
        qualifiers.remove("damaged")
    objects = by_class_and_name(semantic_map, target_class, spec.name)
    distances: dict[str, float] = {}
    for qualifier in qualifiers:
        if qualifier in NO_OP_QUALIFIERS:
            continue
        relation, _, anchor_name = qualifier.partition(":")
        if anchor_name and relation in SPATIAL_RELATIONS:
            anchors = [a for a in by_class_and_name(semantic_map, anchor_name, anchor_name)
                       if a.id not in {o.id for o in objects}]
            if not anchors:
                notes.append(f"{spec.id}: no {anchor_name!r} on the map, so '{qualifier}' did not filter")
                continue
            points = {o.id: position_of(o) for o in objects}
            if relation in ("on", "in"):
                kept = [o for o in objects if any(inside(points[o.id], a, meters_per_pixel) for a in anchors)]
            else:
                dist = {o.id: min(distance_to(points[o.id], a, meters_per_pixel) for a in anchors) for o in objects}
                kept = [o for o in objects if dist[o.id] <= near_m]
                if not kept and objects:
                    nearest = min(objects, key=lambda o: (dist[o.id], o.id))
                    kept = [nearest]
                    notes.append(f"{spec.id}: nothing within {near_m:g} m of {anchor_name!r}; kept the nearest")
                distances = {o.id: dist[o.id] for o in kept}
            objects = kept
            continue
        said = {o.id: _attribute_says(o, qualifier) for o in objects}
        if all(v is None for v in said.values()):
            notes.append(f"{spec.id}: the map does not say which objects are {qualifier!r}; kept all")
            continue
        objects = [o for o in objects if said[o.id]]
    return Selection(objects, distances, notes)


def nearest_first(points: Sequence[tuple[str, tuple[float, float]]], origin: tuple[float, float]) -> list[str]:
    """Keys ordered by distance from ``origin``, ties by key."""
    return [k for k, p in sorted(points, key=lambda kp: (math.hypot(kp[1][0] - origin[0], kp[1][1] - origin[1]),
                                                         kp[0]))]
