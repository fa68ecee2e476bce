"""Phi: the deterministic semantic -> occupancy conversion (paper eq. 4).

Each object's mask (polygon, RLE or, failing both, its box) is painted with its
planning semantics; overlaps keep the most severe code. Classes the mission says to
avoid become no-fly. Objects added by targeted grounding (``attributes["targeted"]``)
serve the mission only: they do not change the trusted navigation grid (paper §III-B). The result is at image resolution (one cell per pixel); inflation
and coarsening happen in the planner.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from app.domain.grid import CODE_OF, OccupancyGrid
from app.domain.masks import object_mask
from app.domain.ontology import Planning, normalise_label, planning_of
from app.domain.semantic import SemanticMap, SemanticObject

#: cells codes per planning semantics
PLANNING_CODE = {p: CODE_OF[p.value] for p in Planning}


def planning_semantics(obj: SemanticObject, avoid: Iterable[str] = ()) -> Planning:
    """Planning semantics of one object: its override, the mission's avoid list, then the ontology."""
    avoided = {normalise_label(a) for a in avoid}
    if normalise_label(obj.label) in avoided:
        return Planning.no_fly
    if obj.planning is not None:
        return Planning(obj.planning)
    return planning_of(obj.label)


def semantic_to_grid(
    semantic_map: SemanticMap, *, shape: tuple[int, int], meters_per_pixel: float, avoid: Iterable[str] = ()
) -> OccupancyGrid:
    """Phi: rasterise a semantic map into an image-resolution occupancy grid of ``shape`` (rows, cols)."""
    avoid = list(avoid)
    cells = np.zeros(shape, dtype=np.uint8)
    for obj in semantic_map.objects:
        if obj.attributes.get("targeted") is True:
            continue
        code = PLANNING_CODE[planning_semantics(obj, avoid)]
        if code == 0:
            continue
        mask = object_mask(obj, shape)
        cells[mask] = np.maximum(cells[mask], code)
    return OccupancyGrid(cells, meters_per_pixel)
