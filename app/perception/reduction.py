"""Big images: perceive a reduced copy so memory stays bounded whatever the input size, and scale the
semantic map back to the full image.

Masks stay at the reduced size (Phi resizes a run-length mask to the grid it paints, nearest
neighbour); boxes are scaled; every object records the ground resolution it was perceived at, which
the plan turns into a warning.
"""

from __future__ import annotations

import cv2
import numpy as np

from app.domain.semantic import SemanticMap

#: attribute on every object of a map perceived on a reduced image: the ground resolution used [m/px]
REDUCED_ATTRIBUTE = "perceived_at_m_per_px"


def reduce_image(image_rgb: np.ndarray, meters_per_pixel: float, max_side_px: int):
    """(image, m/px, factor): the image downsampled (area average) so that its long side is at most
    ``max_side_px``; factor 1 when it already is."""
    rows, cols = image_rgb.shape[:2]
    factor = max(rows, cols) / max_side_px
    if factor <= 1:
        return image_rgb, meters_per_pixel, 1.0
    size = (max(int(round(cols / factor)), 1), max(int(round(rows / factor)), 1))
    small = cv2.resize(image_rgb, size, interpolation=cv2.INTER_AREA)
    return small, meters_per_pixel * cols / size[0], cols / size[0]


def restore_map(smap: SemanticMap, *, shape: tuple[int, int], meters_per_pixel: float, factor: float,
                reduced_mpp: float) -> SemanticMap:
    """The map of a reduced image in the full image's pixel frame (``shape`` = full rows, cols)."""
    rows, cols = shape
    sx = cols / smap.image_size[0]
    sy = rows / smap.image_size[1]
    objects = []
    for obj in smap.objects:
        x0, y0, x1, y1 = obj.bbox
        bbox = (min(x0 * sx, cols), min(y0 * sy, rows), min(x1 * sx, cols), min(y1 * sy, rows))
        polygon = [(x * sx, y * sy) for x, y in obj.polygon] if obj.polygon else None
        attributes = {**obj.attributes, REDUCED_ATTRIBUTE: round(reduced_mpp, 4)}
        objects.append(obj.model_copy(update={"bbox": bbox, "polygon": polygon, "attributes": attributes}))
    return SemanticMap(image_size=(cols, rows), meters_per_pixel=meters_per_pixel, objects=objects)


def reduction_warning(smap: SemanticMap) -> str | None:
    """A plan warning when the map was perceived on a reduced copy of the image, else None."""
    used = [o.attributes.get(REDUCED_ATTRIBUTE) for o in smap.objects]
    used = [u for u in used if isinstance(u, float)]
    if not used:
        return None
    return (f"the image ({smap.image_size[0]}x{smap.image_size[1]} px at {smap.meters_per_pixel:g} m/px) was "
            f"perceived downsampled to {max(used):g} m/px to bound memory: objects smaller than a few of those "
            f"pixels may be missed")
