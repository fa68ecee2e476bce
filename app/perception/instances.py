"""Instances as backends produce them (label, mask, score) and their conversion into the semantic map.

Every backend, classical or learned, ends with a list of :class:`Instance`; the audit works on
those, and :func:`to_semantic_map` turns the survivors into ``SemanticObject`` with a box in
pixels, a centroid in map metres and the mask as run lengths, so Phi rasterises exactly what
the backend saw.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from app.domain.ontology import normalise_label
from app.domain.semantic import MaskRLE, SemanticMap, SemanticObject


@dataclass
class Instance:
    """One detected object or region: a boolean mask cropped to its box, placed at (``x0``, ``y0``)."""

    label: str
    mask: np.ndarray  # bool, (rows, cols) of the crop
    x0: int
    y0: int
    score: float
    source: str = "classical"
    attributes: dict[str, str | float | bool] = field(default_factory=dict)

    @classmethod
    def from_full_mask(cls, label: str, mask: np.ndarray, score: float, **kwargs) -> Instance:
        """Crop a full-image boolean mask to its bounding box (the mask must not be empty)."""
        rows = np.flatnonzero(mask.any(axis=1))
        cols = np.flatnonzero(mask.any(axis=0))
        if rows.size == 0:
            raise ValueError("empty mask")
        y0, y1, x0, x1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        return cls(label, np.ascontiguousarray(mask[y0:y1, x0:x1]), int(x0), int(y0), float(score), **kwargs)

    @property
    def bbox(self) -> tuple[int, int, int, int]:
        """[x0, y0, x1, y1] pixels, exclusive upper corner."""
        rows, cols = self.mask.shape
        return self.x0, self.y0, self.x0 + cols, self.y0 + rows

    @property
    def area(self) -> int:
        """Mask area [pixels]."""
        return int(self.mask.sum())

    def full_mask(self, shape: tuple[int, int]) -> np.ndarray:
        """The mask on a full image of ``shape`` (rows, cols)."""
        out = np.zeros(shape, dtype=bool)
        x0, y0, x1, y1 = self.bbox
        out[y0:y1, x0:x1] = self.mask
        return out

    def centroid_px(self) -> tuple[float, float]:
        """(col, row) of the mask's centre of mass, in pixel-corner coordinates."""
        rows, cols = np.nonzero(self.mask)
        return float(cols.mean() + self.x0 + 0.5), float(rows.mean() + self.y0 + 0.5)


def zero_padded(mask: np.ndarray, width: int, dtype=np.uint8) -> np.ndarray:
    """``np.pad(mask, width)`` as ``dtype`` (zeros around it), without np.pad's per-call overhead (about 100 us:
    it is called once per candidate component)."""
    rows, cols = mask.shape
    out = np.zeros((rows + 2 * width, cols + 2 * width), dtype)
    out[width : width + rows, width : width + cols] = mask
    return out


def union(a: Instance, b: Instance, *, score: float | None = None) -> Instance:
    """One instance covering both masks, labelled as ``a``."""
    ax0, ay0, ax1, ay1 = a.bbox
    bx0, by0, bx1, by1 = b.bbox
    x0, y0, x1, y1 = min(ax0, bx0), min(ay0, by0), max(ax1, bx1), max(ay1, by1)
    mask = np.zeros((y1 - y0, x1 - x0), dtype=bool)
    mask[ay0 - y0 : ay1 - y0, ax0 - x0 : ax1 - x0] |= a.mask
    mask[by0 - y0 : by1 - y0, bx0 - x0 : bx1 - x0] |= b.mask
    merged_score = score if score is not None else max(a.score, b.score)
    fragments = float(a.attributes.get("fragments", 1)) + float(b.attributes.get("fragments", 1))
    return Instance(a.label, mask, x0, y0, merged_score, a.source, {**a.attributes, "fragments": fragments})


def overlap(a: Instance, b: Instance) -> int:
    """Number of pixels both masks cover."""
    ax0, ay0, ax1, ay1 = a.bbox
    bx0, by0, bx1, by1 = b.bbox
    x0, y0, x1, y1 = max(ax0, bx0), max(ay0, by0), min(ax1, bx1), min(ay1, by1)
    if x1 <= x0 or y1 <= y0:
        return 0
    sa = a.mask[y0 - ay0 : y1 - ay0, x0 - ax0 : x1 - ax0]
    sb = b.mask[y0 - by0 : y1 - by0, x0 - bx0 : x1 - bx0]
    return int(np.logical_and(sa, sb).sum())


def encode_crop_rle(inst: Instance, shape: tuple[int, int]) -> MaskRLE:
    """Run lengths of the instance's mask over the full image, computed from the crop alone."""
    rows, cols = shape
    crop_rows, crop_cols = inst.mask.shape
    padded = np.zeros((crop_rows, crop_cols + 2), dtype=np.int8)
    padded[:, 1:-1] = inst.mask
    row_idx, col_idx = np.nonzero(np.diff(padded, axis=1))  # alternating run starts / ends, row-major
    flat = (row_idx + inst.y0) * cols + col_idx + inst.x0
    boundaries = np.concatenate(([0], flat, [rows * cols]))
    runs = np.diff(boundaries)
    # a zero-length run (one row's run touching the next row's) joins its neighbours; a trailing one is dropped
    zero = np.flatnonzero(runs[1:] == 0) + 1
    if zero.size == 0:
        return MaskRLE(size=(rows, cols), counts=runs.tolist())
    new_run = np.ones(runs.size, bool)
    new_run[zero] = False
    new_run[zero[zero + 1 < runs.size] + 1] = False
    keep = np.ones(runs.size, bool)
    keep[zero] = False
    group = np.cumsum(new_run[keep]) - 1
    counts = np.zeros(int(group[-1]) + 1, np.int64) if group.size else np.zeros(0, np.int64)
    np.add.at(counts, group, runs[keep])
    return MaskRLE(size=(rows, cols), counts=counts.tolist())


def to_semantic_map(
    instances: Iterable[Instance], *, shape: tuple[int, int], meters_per_pixel: float, id_prefix: str = ""
) -> SemanticMap:
    """Semantic map of the instances: ids ``<label>_<n>``, boxes [px], centroids [m], masks as RLE."""
    counters: dict[str, int] = {}
    objects = []
    for inst in sorted(instances, key=lambda i: (i.label, i.y0, i.x0)):
        label = normalise_label(inst.label)
        counters[label] = counters.get(label, 0) + 1
        cx, cy = inst.centroid_px()
        objects.append(
            SemanticObject(
                id=f"{id_prefix}{label}_{counters[label]}",
                label=label,
                bbox=tuple(float(v) for v in inst.bbox),
                mask_rle=encode_crop_rle(inst, shape),
                centroid=(round(cx * meters_per_pixel, 3), round(cy * meters_per_pixel, 3)),
                score=round(min(max(inst.score, 0.0), 1.0), 4),
                source=inst.source,
                attributes=dict(inst.attributes),
            )
        )
    rows, cols = shape
    return SemanticMap(image_size=(cols, rows), meters_per_pixel=meters_per_pixel, objects=objects)
