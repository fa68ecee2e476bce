"""Render a :class:`Layout` into an aerial RGB image and its ground truth, deterministically from a seed.

``render(layout, style, seed)`` paints the base ground, ground patches, then items in layer order
(flat regions, solid objects by height, fire, smoke on top), and finally the sensor: exposure,
tint, vignette, optical blur, noise. The truth carries one entry per item (DESIGN.md truth.json).
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from app.domain.ontology import normalise_label, planning_of
from tools.scenes import paint_hazards as hz
from tools.scenes import paint_objects as ob
from tools.scenes import paint_regions as rg
from tools.scenes.canvas import Canvas, to_px
from tools.scenes.layout import Item, Layout, centroid
from tools.scenes.style import Style, default_style
from tools.scenes.textures import material

Painter = Callable[[Canvas, Item, list[np.ndarray]], None]

#: class -> (painter, layer). Lower layers are painted first.
PAINTERS: dict[str, tuple[Painter, int]] = {
    "crop_field": (rg.paint_crop_field, 0), "vegetation": (rg.paint_vegetation, 0), "water": (rg.paint_water, 0),
    "parking_lot": (rg.paint_parking_lot, 1), "road": (rg.paint_road, 1), "loading_dock": (rg.paint_loading_dock, 1),
    "floor_marking": (rg.paint_floor_marks, 1), "landing_pad": (rg.paint_landing_pad, 2), "bridge": (rg.paint_bridge, 2),
    "debris": (hz.paint_debris, 3), "person": (ob.paint_person, 3), "box": (ob.paint_box, 3),
    "uav": (ob.paint_uav, 3), "vehicle": (ob.paint_vehicle, 4), "solar_panel": (ob.paint_solar_panel, 4),
    "table": (ob.paint_table, 4), "wall": (ob.paint_wall, 5), "fence": (ob.paint_wall, 5),
    "pillar": (ob.paint_pillar, 5), "rack": (ob.paint_rack, 5), "container": (ob.paint_container, 5),
    "shed": (ob.paint_container, 5), "tank": (ob.paint_pillar, 5), "building": (ob.paint_building, 6),
    "roof": (ob.paint_building, 6), "damaged_structure": (hz.paint_damaged_structure, 6),
    "tree": (ob.paint_tree, 7), "fire": (hz.paint_fire, 8), "smoke": (hz.paint_smoke, 9),
}


def item_polygons(item: Item, mpp: float) -> list[np.ndarray]:
    return [to_px(p, mpp) for p in (item.parts or [item.polygon])]


def truth_entry(item: Item, mpp: float) -> dict:
    """One truth.json object: id, label, bbox and polygon [px], planning semantics, centroid [m]."""
    poly = to_px(item.polygon, mpp)
    label = normalise_label(item.label)
    planning = item.planning or planning_of(label).value
    cx, cy = centroid([tuple(p) for p in poly])
    entry = {
        "id": item.id,
        "label": label,
        "bbox": [round(float(v), 2) for v in (poly[:, 0].min(), poly[:, 1].min(), poly[:, 0].max(), poly[:, 1].max())],
        "polygon": [[round(float(x), 2), round(float(y), 2)] for x, y in poly],
        "planning": planning,
        "centroid": [round(cx * mpp, 3), round(cy * mpp, 3)],
    }
    if item.attributes:
        entry["attributes"] = dict(item.attributes)
    return entry


def _sensor(image: np.ndarray, style: Style, rng: np.random.Generator) -> np.ndarray:
    rows, cols = image.shape[:2]
    img = image * style.ambient * np.asarray(style.tint, np.float32)[None, None, :]
    if style.vignette > 0:
        yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
        r2 = ((xx - cols / 2) / (cols / 2)) ** 2 + ((yy - rows / 2) / (rows / 2)) ** 2
        img = img * (1 - style.vignette * np.clip(r2 / 2, 0, 1))[..., None]
    if style.blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), style.blur_sigma)
    img = np.clip(img, 0, 1) ** (1 / 1.05) * 255.0
    if style.noise_sigma > 0:
        img = img + rng.normal(0, style.noise_sigma, size=img.shape).astype(np.float32)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def render(layout: Layout, style: Style | None = None, seed: int = 0) -> tuple[np.ndarray, dict]:
    """Draw ``layout``; returns (RGB uint8 image (rows, cols, 3), truth dict). Same inputs, same bytes."""
    style = style or default_style(layout.indoor)
    mpp = style.meters_per_pixel or layout.meters_per_pixel
    width, height = layout.image_size(mpp)
    rng = np.random.default_rng(seed)
    canvas = Canvas(np.zeros((height, width, 3), np.float32), mpp, style, rng)
    canvas.image[...] = material(layout.ground, (height, width), rng, style, mpp)
    for name, poly in layout.patches:
        rg.paint_ground_patch(canvas, name, [to_px(poly, mpp)])
    order = sorted(range(len(layout.items)),
                   key=lambda i: (PAINTERS.get(normalise_label(layout.items[i].label), (None, 5))[1], i))
    for index in order:
        item = layout.items[index]
        label = normalise_label(item.label) if item.label != "floor_marking" else item.label
        painter = PAINTERS.get(label, (ob.paint_container, 5))[0]
        painter(canvas, item, item_polygons(item, mpp))
    image = _sensor(canvas.image, style, rng)
    truth = {
        "image_size": [width, height],
        "meters_per_pixel": mpp,
        "objects": [truth_entry(item, mpp) for item in layout.items if item.in_truth],
    }
    return image, truth


def semantic_from_truth(truth: dict) -> dict:
    """semantic.json: the truth's objects as a ready semantic map (score 1, source 'truth')."""
    objects = []
    for obj in truth["objects"]:
        entry = {"id": obj["id"], "label": obj["label"], "bbox": obj["bbox"], "polygon": obj["polygon"],
                 "centroid": obj["centroid"], "score": 1.0, "source": "truth"}
        if obj["planning"] != planning_of(obj["label"]).value:
            entry["planning"] = obj["planning"]
        objects.append(entry)
    return {"image_size": truth["image_size"], "meters_per_pixel": truth["meters_per_pixel"], "objects": objects}
