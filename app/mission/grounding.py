"""Grounding: mission spec items -> executable leaf tasks on the semantic map (paper §III-C).

A class reference expands to one leaf per matching object; an area task on a region
(crop field, vegetation) decomposes into stable square patches whose ids depend only on
the object and the patch grid, so they survive replanning. Couplings pair leaves one to
one (a single first leaf is replicated per second leaf: one water collection per fire).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from app.domain.fleet import Fleet
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap, SemanticObject
from app.domain.tasks import Task, TaskKind, TaskTarget
from app.errors import GroundingError
from app.mission.capabilities import infer_capabilities, service_defaults
from app.perception.ontology import Planning, normalise_label, planning_of
from app.perception.occupancy import object_mask

AREA_KINDS = frozenset({TaskKind.scan, TaskKind.patrol})
DEFAULT_PATCH_M = 10.0
MIN_PATCH_COVER = 0.2


@dataclass
class GroundingResult:
    tasks: list[Task]
    #: spec id -> leaf ids
    leaves: dict[str, list[str]] = field(default_factory=dict)
    #: entities the map lacks: (spec id, what was asked)
    missing: list[tuple[str, str]] = field(default_factory=list)


@dataclass(frozen=True)
class _Target:
    key: str  # object id or patch id, unique within the spec
    position: tuple[float, float]
    object_id: str | None
    patch_id: str | None
    label: str | None
    extent_m: float = 0.0


def object_position(obj: SemanticObject, meters_per_pixel: float) -> tuple[float, float]:
    """Reference point [m] of an object: its centroid, or the centre of its box."""
    if obj.centroid is not None:
        return (float(obj.centroid[0]), float(obj.centroid[1]))
    x0, y0, x1, y1 = obj.bbox
    return ((x0 + x1) / 2 * meters_per_pixel, (y0 + y1) / 2 * meters_per_pixel)


def region_patches(
    obj: SemanticObject, *, shape: tuple[int, int], meters_per_pixel: float, patch_size_m: float
) -> list[_Target]:
    """Square patches of ``patch_size_m`` covering a region's mask, each at its covered part's centroid."""
    mask = object_mask(obj, shape)
    side = max(int(round(patch_size_m / meters_per_pixel)), 1)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return []
    patches = []
    tile_r, tile_c = rows // side, cols // side
    for tr, tc in sorted(set(zip(tile_r.tolist(), tile_c.tolist()))):
        inside = (tile_r == tr) & (tile_c == tc)
        if inside.sum() < MIN_PATCH_COVER * side * side:
            continue
        cx = (cols[inside].mean() + 0.5) * meters_per_pixel
        cy = (rows[inside].mean() + 0.5) * meters_per_pixel
        patch_id = f"{obj.id}/r{tr}c{tc}"
        patches.append(_Target(patch_id, (float(cx), float(cy)), obj.id, patch_id, normalise_label(obj.label)))
    return patches


def _matching_objects(spec: TaskSpec, semantic_map: SemanticMap) -> list[SemanticObject]:
    if spec.object_ids is not None:
        found = []
        for oid in spec.object_ids:
            obj = semantic_map.get(oid)
            if obj is None:
                raise GroundingError(f"object {oid!r} is not in the semantic map", where=f"tasks[{spec.id}].object_ids")
            found.append(obj)
        return found
    if spec.target_class is None:
        return []
    wanted = normalise_label(spec.target_class)
    return [o for o in semantic_map.objects if normalise_label(o.label) == wanted]


def _targets(
    spec: TaskSpec, semantic_map: SemanticMap, shape: tuple[int, int], mpp: float, fleet: Fleet
) -> list[_Target]:
    if spec.position is not None and spec.target_class is None and spec.object_ids is None:
        return [_Target("point", (float(spec.position[0]), float(spec.position[1])), None, None, None)]
    targets: list[_Target] = []
    for obj in _matching_objects(spec, semantic_map):
        label = normalise_label(obj.label)
        if spec.kind in AREA_KINDS and planning_of(label) == Planning.free:
            targets.extend(
                region_patches(obj, shape=shape, meters_per_pixel=mpp, patch_size_m=spec.patch_size_m or DEFAULT_PATCH_M)
            )
        else:
            x0, y0, x1, y1 = obj.bbox
            extent = 0.5 * math.hypot(x1 - x0, y1 - y0) * mpp
            targets.append(_Target(obj.id, object_position(obj, mpp), obj.id, None, label, extent))
    if spec.count is not None and len(targets) > spec.count:
        operational = [u.position for u in fleet.uavs if u.operational] or [u.position for u in fleet.uavs]
        cx = sum(p[0] for p in operational) / len(operational)
        cy = sum(p[1] for p in operational) / len(operational)
        targets.sort(key=lambda t: (math.hypot(t.position[0] - cx, t.position[1] - cy), t.key))
        targets = targets[: spec.count]
    return targets


def ground_mission(
    spec: MissionSpec,
    semantic_map: SemanticMap,
    *,
    fleet: Fleet,
    shape: tuple[int, int],
    meters_per_pixel: float,
    existing_ids: Sequence[str] = (),
) -> GroundingResult:
    """Expand every spec item into leaf tasks; relations are mapped leaf to leaf."""
    spec_ids = {s.id for s in spec.tasks}
    for item in spec.tasks:
        for ref in [*item.after, *([item.pair_with] if item.pair_with else [])]:
            if ref not in spec_ids and ref not in existing_ids:
                raise GroundingError(f"refers to unknown mission task {ref!r}", where=f"tasks[{item.id}]")

    targets = {s.id: _targets(s, semantic_map, shape, meters_per_pixel, fleet) for s in spec.tasks}
    result = GroundingResult(tasks=[])
    for item in spec.tasks:
        if not targets[item.id]:
            what = item.target_class or ",".join(item.object_ids or []) or "a position"
            result.missing.append((item.id, what))

    # A first-of-pair item with one target is replicated once per second-item target.
    firsts = {s.pair_with: s.id for s in spec.tasks if s.pair_with}
    for first_id, second_id in firsts.items():
        if first_id not in targets:
            continue
        first, second = targets[first_id], targets[second_id]
        if len(first) == 1 and len(second) > 1:
            targets[first_id] = [first[0]] * len(second)
        elif len(first) != len(second):
            raise GroundingError(
                f"cannot couple {len(first)} targets of {first_id!r} one to one with {len(second)} of {second_id!r}",
                where=f"tasks[{second_id}].pair_with",
            )

    def leaf_id(item_id: str, index: int, target: _Target) -> str:
        replicated = item_id in firsts and len({t.key for t in targets[item_id]}) < len(targets[item_id])
        return f"{item_id}.{index}" if replicated or target.key == "point" else f"{item_id}.{target.key}"

    for item in spec.tasks:
        result.leaves[item.id] = [leaf_id(item.id, k, t) for k, t in enumerate(targets[item.id])]

    for item in spec.tasks:
        time_s, energy = service_defaults(item.kind)
        paired_first = item.pair_with
        for k, target in enumerate(targets[item.id]):
            leaf = result.leaves[item.id][k]
            after: list[str] = []
            for ref in item.after:
                after.extend(result.leaves.get(ref, [ref]))
            caps = item.capabilities
            if caps is None:
                caps = infer_capabilities(item.kind, target.label or item.target_class)
            pair = result.leaves[paired_first][k] if paired_first else None
            result.tasks.append(
                Task(
                    id=leaf,
                    parent=item.id,
                    kind=item.kind,
                    target=TaskTarget(object_id=target.object_id, patch_id=target.patch_id, position=target.position,
                                      extent_m=round(target.extent_m, 3)),
                    capabilities=caps,
                    priority=item.priority,
                    required=item.required,
                    service_time_s=item.service_time_s if item.service_time_s is not None else time_s,
                    service_energy=item.service_energy if item.service_energy is not None else energy,
                    after=[a for a in after if a != pair],
                    pair=pair,
                    standoff_m=item.standoff_m,
                    payload_kg=item.payload_kg,
                    uavs=item.uavs,
                )
            )
    return result
