"""The semantic audit (paper §III-B): merge fragments of one object, drop spurious instances.

The paper's failure case is fragmentation (165 debris instances for 21 objects) and
spurious detections. The audit is backend-independent and runs on :class:`Instance` lists:

1. labels are normalised; instances below the class's minimum area [m^2] or score go;
2. fragments of one class whose masks come within the class's merge gap [m] are joined
   (union-find over dilated-mask contact), so a debris field or a fire front is one object
   per connected cluster rather than dozens of pieces;
3. duplicates (two detections covering the same pixels, possibly with different labels)
   keep the more confident one, except that region ("stuff") classes may contain objects.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from app.domain.ontology import CLASS_PLANNING, Planning, normalise_label
from app.perception.instances import Instance, overlap, union, zero_padded
from app.perception.kernels import disc

#: classes that are regions rather than countable objects: they may contain other objects
REGION_CLASSES = frozenset(c for c, p in CLASS_PLANNING.items() if p is Planning.free) | {"smoke"}

#: class -> merge gap [m]: fragments closer than this are one object
MERGE_GAP_M: dict[str, float] = {
    "debris": 1.0, "damaged_structure": 1.0, "fire": 1.5, "smoke": 2.0, "water": 1.0, "crop_field": 0.5,
    "vegetation": 0.5, "road": 0.5, "building": 0.0, "roof": 0.0,
}

#: class -> minimum plausible area [m^2]
MIN_AREA_M2: dict[str, float] = {
    "person": 0.08, "box": 0.05, "vehicle": 1.0, "tree": 0.5, "building": 6.0, "roof": 6.0, "rack": 0.5,
    "fire": 0.3, "smoke": 1.0, "debris": 0.1, "water": 2.0, "road": 4.0, "crop_field": 10.0,
    "vegetation": 2.0, "solar_panel": 0.5, "damaged_structure": 4.0,
}
DEFAULT_MIN_AREA_M2 = 0.1


@dataclass(frozen=True)
class AuditConfig:
    """Thresholds of the audit; ``min_score`` in [0, 1], ``duplicate_overlap`` a share of the smaller mask."""

    min_score: float = 0.3
    duplicate_overlap: float = 0.6
    min_area_scale: float = 1.0


def _dilated(inst: Instance, radius_px: int) -> Instance:
    if radius_px <= 0:
        return inst
    padded = zero_padded(inst.mask, radius_px)
    kernel = disc(radius_px)
    grown = cv2.dilate(padded, kernel).astype(bool)
    return Instance(inst.label, grown, inst.x0 - radius_px, inst.y0 - radius_px, inst.score)


def _boxes_near(a: Instance, b: Instance, gap: int) -> bool:
    ax0, ay0, ax1, ay1 = a.bbox
    bx0, by0, bx1, by1 = b.bbox
    return ax0 - gap < bx1 and bx0 - gap < ax1 and ay0 - gap < by1 and by0 - gap < ay1


def merge_fragments(instances: Sequence[Instance], *, meters_per_pixel: float) -> list[Instance]:
    """Join same-class instances whose masks come within the class's merge gap (union-find)."""
    by_class: dict[str, list[Instance]] = {}
    for inst in instances:
        by_class.setdefault(inst.label, []).append(inst)
    out: list[Instance] = []
    for label, group in by_class.items():
        gap_m = MERGE_GAP_M.get(label)
        if gap_m is None or len(group) == 1:
            out.extend(group)
            continue
        radius = max(int(round(gap_m / meters_per_pixel / 2)), 1)
        grown = [_dilated(g, radius) for g in group]
        parent = list(range(len(group)))

        def find(i: int, parent: list[int] = parent) -> int:  # this group's union-find
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for i in range(len(group)):
            for j in range(i + 1, len(group)):
                if find(i) != find(j) and _boxes_near(group[i], group[j], 2 * radius) and overlap(grown[i], grown[j]):
                    parent[find(j)] = find(i)
        clusters: dict[int, Instance] = {}
        areas: dict[int, float] = {}
        for i, inst in enumerate(group):
            root = find(i)
            if root in clusters:
                # the merged score is the area-weighted mean of its parts
                total = areas[root] + inst.area
                score = (clusters[root].score * areas[root] + inst.score * inst.area) / total
                clusters[root] = union(clusters[root], inst, score=score)
                areas[root] = total
            else:
                clusters[root], areas[root] = inst, float(inst.area)
        out.extend(clusters.values())
    return out


def drop_duplicates(instances: Sequence[Instance], *, duplicate_overlap: float) -> list[Instance]:
    """Of two object instances covering mostly the same pixels keep the more confident; regions may nest.
    The kept instances whose boxes meet the candidate's (of its kind, object or region) are found with one
    array comparison, and only those are overlapped, in the order they were kept."""
    order = sorted(range(len(instances)), key=lambda i: -instances[i].score)
    boxes = np.array([inst.bbox for inst in instances], np.int64).reshape(-1, 4)
    region = np.array([inst.label in REGION_CLASSES for inst in instances], bool)
    areas = [inst.area for inst in instances]
    kept = np.empty(len(instances), np.int64)
    n_kept = 0
    for i in order:
        cand = instances[i]
        held = kept[:n_kept]
        b = boxes[held]
        x0, y0, x1, y1 = boxes[i]
        near = held[(region[held] == region[i]) & (x0 < b[:, 2]) & (b[:, 0] < x1) & (y0 < b[:, 3]) & (b[:, 1] < y1)]
        duplicate = False
        for j in near:
            shared = overlap(cand, instances[j])
            if shared and shared >= duplicate_overlap * min(areas[i], areas[j]):
                duplicate = True
                break
        if not duplicate:
            kept[n_kept] = i
            n_kept += 1
    return [instances[i] for i in kept[:n_kept]]


def audit(
    instances: Iterable[Instance],
    *,
    meters_per_pixel: float,
    classes: Sequence[str] | None = None,
    config: AuditConfig = AuditConfig(),
) -> list[Instance]:
    """Normalise, filter, merge fragments and drop duplicates; ``classes`` (the inventory) limits labels."""
    wanted = None if classes is None else {normalise_label(c) for c in classes}
    pixel_m2 = meters_per_pixel**2
    cleaned = []
    for inst in instances:
        inst.label = normalise_label(inst.label)
        if wanted is not None and inst.label not in wanted:
            continue
        if inst.score < config.min_score or inst.area == 0:
            continue
        cleaned.append(inst)
    merged = merge_fragments(cleaned, meters_per_pixel=meters_per_pixel)
    plausible = [
        inst for inst in merged
        if inst.area * pixel_m2 >= config.min_area_scale * MIN_AREA_M2.get(inst.label, DEFAULT_MIN_AREA_M2)
    ]
    return drop_duplicates(plausible, duplicate_overlap=config.duplicate_overlap)
