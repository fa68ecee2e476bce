"""Phi: the deterministic semantic -> occupancy conversion (paper eq. 4).

Each object's mask (polygon, RLE or, failing both, its box) is painted with its
planning semantics; overlaps keep the most severe code. Classes the mission says to
avoid become no-fly. Objects added by targeted grounding (``attributes["targeted"]``)
serve the mission only: they do not change the trusted navigation grid (paper §III-B). The result is at image resolution (one cell per pixel); inflation
and coarsening happen in the planner.
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import numpy as np

from app.domain.grid import CODE_OF, OccupancyGrid
from app.domain.masks import encode_rle, object_mask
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


#: radius [m] around a UAV's home (stated by the scenario) read as its pad: the UAV stands there, so the pad
#: under it is open ground. The project's own pads are 2.5 m squares and more; a 2 m radius is a 4 m pad.
HOME_PAD_RADIUS_M = 2.0
#: an occupied piece is cleared from a home pad only when all of it lies within this distance [m] of the
#: home: something pad-sized (the pad's own paint read as debris or an obstacle), never a building, a vehicle
#: or a wall reaching onto the pad
HOME_PAD_REACH_M = 4.0
HOME_PAD = "home_pad"


def with_home_pads(
    semantic_map: SemanticMap, homes: Iterable[tuple[float, float]], *, shape: tuple[int, int], meters_per_pixel: float
) -> SemanticMap:
    """The map with each UAV home's pad (a disc of :data:`HOME_PAD_RADIUS_M` at the home, metres in the map
    frame) known free: an **occupied** object's connected piece that touches the disc is cut out of the disc
    only if the whole piece lies within :data:`HOME_PAD_REACH_M` of the home (the object is marked
    ``attributes["home_pad"]``; one cut to nothing is dropped). Larger pieces (anything reaching onto the pad
    from outside), no-fly and uncertain objects and targeted finds are left as they are: this never frees an
    obstacle bigger than a pad. No object is added: the pad is the scenario's statement, not a detection."""
    rows, cols = shape
    objects = list(semantic_map.objects)
    r_px = HOME_PAD_RADIUS_M / meters_per_pixel
    reach_px = HOME_PAD_REACH_M / meters_per_pixel
    for hx, hy in homes:
        cx, cy = hx / meters_per_pixel - 0.5, hy / meters_per_pixel - 0.5
        if not (0 <= cx < cols and 0 <= cy < rows):
            continue
        # a window one pixel wider than the reach: a piece touching its edge reaches beyond (conservative)
        r0, r1 = max(int(cy - reach_px) - 1, 0), min(int(cy + reach_px) + 2, rows)
        c0, c1 = max(int(cx - reach_px) - 1, 0), min(int(cx + reach_px) + 2, cols)
        yy, xx = np.mgrid[r0:r1, c0:c1]
        dist = np.hypot(xx - cx, yy - cy)
        disc = dist <= r_px
        if not disc.any():
            disc[int(np.clip(round(cy), r0, r1 - 1)) - r0, int(np.clip(round(cx), c0, c1 - 1)) - c0] = True
        edge = np.zeros(disc.shape, bool)
        edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = True
        for i, obj in enumerate(objects):
            if obj is None or obj.attributes.get("targeted") is True or planning_semantics(obj) is not Planning.occupied:
                continue
            x0, y0, x1, y1 = obj.bbox
            if x1 < cx - r_px - 1 or x0 > cx + r_px + 1 or y1 < cy - r_px - 1 or y0 > cy + r_px + 1:
                continue
            mask = object_mask(obj, shape)
            window = mask[r0:r1, c0:c1]
            if not (window & disc).any():
                continue
            _n, comp = cv2.connectedComponents(window.astype(np.uint8), connectivity=8)
            cut = np.zeros(disc.shape, bool)
            for label in np.unique(comp[window & disc]):
                piece = comp == label
                if not (piece & edge).any() and dist[piece].max() <= reach_px:
                    cut |= piece & disc
            if cut.any():
                kept = mask.copy()
                kept[r0:r1, c0:c1] &= ~cut
                objects[i] = None if not kept.any() else obj.model_copy(
                    update={"mask_rle": encode_rle(kept), "polygon": None, "attributes": {**obj.attributes, HOME_PAD: True}})
    objects = [o for o in objects if o is not None]
    return semantic_map.model_copy(update={"objects": objects})
