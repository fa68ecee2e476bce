"""Real aerial imagery for training and evaluation (issue 13): the Dubai land-cover tiles and the NEON
tree-crown tiles, read by the fixed split in ``data/real_split.json``, and the scores on them.

Dubai masks are colour-coded (building, land, road, vegetation, water, unlabeled); NEON crowns are
Pascal VOC boxes. Scores follow the issue's targets: on NEON the share of crown centres that Phi
leaves occupied and that fall inside a predicted tree / vegetation object, and the occupied share of
the tile against the crowns' cover; on Dubai the share of building pixels occupied, of road and bare
land left flyable (free or uncertain), and a per-class IoU of the semantic map read as land cover.
"""

from __future__ import annotations

import csv
import json
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from app.domain.grid import OCCUPIED
from app.domain.masks import object_mask
from app.domain.ontology import normalise_label
from app.domain.semantic import SemanticMap
from app.perception.occupancy import semantic_to_grid

SPLIT = Path(__file__).with_name("data") / "real_split.json"
#: the Dubai land-cover classes, in the order of their index in a label map (0 = ignore)
DUBAI_CLASSES = ("ignore", "building", "land", "road", "vegetation", "water")
DUBAI_COLOURS = {
    (60, 16, 152): "building", (132, 41, 246): "land", (110, 193, 228): "road",
    (254, 221, 58): "vegetation", (226, 169, 41): "water", (155, 155, 155): "ignore",
}
#: ontology class -> Dubai land-cover class of a predicted object (unlisted occupied labels count as
#: building: at satellite scale an unnamed occupied mass is mostly built structure; the rest as land)
LANDCOVER_OF = {
    **{c: "road" for c in ("road", "parking_lot", "bridge", "landing_pad", "helipad")},
    **{c: "vegetation" for c in ("vegetation", "tree", "grass", "crop_field")},
    "water": "water", "soil": "land", "floor": "land",
}
#: paint order of predicted land cover: later wins where objects overlap
PAINT_ORDER = ("land", "vegetation", "road", "water", "building")


def real_root() -> Path:
    """``AGENTICSWARM_REAL_DATA``, else ``shared/data/real`` beside the checkout (or beside its parent,
    for a git worktree one level deeper)."""
    env = os.environ.get("AGENTICSWARM_REAL_DATA")
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parents[2]
    candidates = [repo.parent / "shared" / "data" / "real", repo.parent.parent / "shared" / "data" / "real"]
    return next((c for c in candidates if c.is_dir()), candidates[0])


def neon_root(wheel: str | None = None) -> Path:
    """The unpacked ``deepforest/data`` folder of deepforest 2.1.0 (``AGENTICSWARM_NEON_DATA``, default
    /tmp/df/deepforest/data), or of another wheel version such as ``deepforest-1.4.1``
    (``AGENTICSWARM_NEON_DATA_1_4_1``, default /tmp/df-1.4.1/deepforest/data)."""
    if wheel is None:
        return Path(os.environ.get("AGENTICSWARM_NEON_DATA", "/tmp/df/deepforest/data"))
    version = wheel.rsplit("-", 1)[-1]
    return Path(os.environ.get("AGENTICSWARM_NEON_DATA_" + version.replace(".", "_"),
                               f"/tmp/df-{version}/deepforest/data"))


def split() -> dict:
    return json.loads(SPLIT.read_text())


@dataclass
class RealTile:
    """One real image with its reference: a Dubai label map or NEON crown boxes (pixels, xyxy)."""

    name: str
    image: np.ndarray
    meters_per_pixel: float
    labels: np.ndarray | None = None
    crowns: np.ndarray | None = None


def read_rgb(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise FileNotFoundError(path)
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def dubai_labels(mask_rgb: np.ndarray) -> np.ndarray:
    """Index map (DUBAI_CLASSES) of a colour mask; unknown colours (stray black pixels) are ignored."""
    out = np.zeros(mask_rgb.shape[:2], np.uint8)
    for colour, name in DUBAI_COLOURS.items():
        out[np.all(np.abs(mask_rgb.astype(np.int16) - colour) <= 3, axis=2)] = DUBAI_CLASSES.index(name)
    return out


def dubai_tiles(part: str, root: Path | None = None, skip=()) -> Iterator[RealTile]:
    """The Dubai images of the split's ``part`` (train, dev, test, spent) that are on this machine, less the
    tiles named in ``skip`` (never read); an entry is a tile name or ``{"tile": name, "parts": [image numbers]}``."""
    cfg = split()["dubai"]
    root = (root or real_root()) / "dubai"
    for entry in cfg.get(part, []):
        tile, parts = (entry, None) if isinstance(entry, str) else (entry["tile"], set(entry["parts"]))
        if tile in skip:
            continue
        if not (root / tile / "images").is_dir():
            continue  # a reserved tile that is not on this machine (see missing_tiles)
        for img_path in sorted((root / tile / "images").glob("*.jpg")):
            if parts is not None and int(img_path.stem.rsplit("_", 1)[-1]) not in parts:
                continue
            mask_path = root / tile / "masks" / (img_path.stem + ".png")
            yield RealTile(f"{tile}/{img_path.stem}", read_rgb(img_path), cfg["meters_per_pixel"],
                           labels=dubai_labels(read_rgb(mask_path)))


def missing_tiles(part: str, root: Path | None = None) -> list[str]:
    """The Dubai tiles of the split's ``part`` that are not on this machine (reserved tiles are never fetched)."""
    root = (root or real_root()) / "dubai"
    tiles = [t if isinstance(t, str) else t["tile"] for t in split()["dubai"].get(part, [])]
    return [t for t in tiles if not (root / t / "images").is_dir()]


def voc_boxes(path: Path) -> np.ndarray:
    root = ET.parse(path).getroot()
    boxes = [[float(o.find("bndbox").find(k).text) for k in ("xmin", "ymin", "xmax", "ymax")]
             for o in root.iter("object")]
    return np.array(boxes, np.float64).reshape(-1, 4)


def truth_boxes(path: Path) -> np.ndarray:
    """Crown boxes (xyxy) of a deepforest ``*_truth.csv`` (columns image_path, xmin, xmax, ymin, ymax, label)."""
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    boxes = [[float(r[k]) for k in ("xmin", "ymin", "xmax", "ymax")] for r in rows]
    return np.array(boxes, np.float64).reshape(-1, 4)


def neon_tiles(part: str, root: Path | None = None) -> Iterator[RealTile]:
    """The NEON images (column ranges) of the split's ``part``; crowns whose centre is in the range."""
    for entry in split()["neon"].get(part, []):
        yield from _neon_entry(entry, root)


def _neon_entry(entry: dict, root: Path | None = None) -> Iterator[RealTile]:
    """The one NEON image (column range) of a split entry, if its wheel is unpacked here."""
    path = (root or neon_root(entry.get("wheel"))) / entry["image"]
    if not path.is_file():
        return  # a tile of another wheel version that is not unpacked here (see neon_root)
    image = read_rgb(path)
    boxes = truth_boxes(path.with_name(entry["boxes"])) if "boxes" in entry else voc_boxes(path.with_suffix(".xml"))
    cols = image.shape[1]
    c0, c1 = (int(round(f * cols)) for f in entry["columns"])
    centre = (boxes[:, 0] + boxes[:, 2]) / 2
    keep = (centre >= c0) & (centre < c1)
    crowns = boxes[keep] - [c0, 0, c0, 0]
    crowns[:, [0, 2]] = np.clip(crowns[:, [0, 2]], 0, c1 - c0)
    name = f"{path.stem}[{entry['columns'][0]:.1f}:{entry['columns'][1]:.1f}]"
    yield RealTile(name, np.ascontiguousarray(image[:, c0:c1]), split()["neon"]["meters_per_pixel"], crowns=crowns)


#: the split's parts that make the model-selection pool (leave-one-tile-out); test and spent stay out
POOL_PARTS = ("train", "dev")


def tile_group(tile: RealTile) -> str:
    """The tile a real image belongs to: the Dubai tile (``tile4``) or the NEON image's stem (``SOAP_061``)."""
    return tile.name.split("/", 1)[0] if "/" in tile.name else tile.name.split("[", 1)[0]


def pool_tiles(exclude=(), root: Path | None = None) -> Iterator[tuple[str, RealTile]]:
    """(group, image) of the split's train and dev parts pooled (:data:`POOL_PARTS`), for leave-one-tile-out
    model selection: every Dubai image of a pooled tile once, and each NEON image whole (its train and dev
    column ranges joined when they meet). Groups named in ``exclude`` (a tile or a NEON stem) are left out.
    The test and spent parts are never read."""
    seen = set()
    for part in POOL_PARTS:
        for tile in dubai_tiles(part, root, skip=exclude):
            group = tile_group(tile)
            if tile.name not in seen:
                seen.add(tile.name)
                yield group, tile
    cfg = split()["neon"]
    ranges: dict[str, list] = {}
    for part in POOL_PARTS:
        for entry in cfg.get(part, []):
            ranges.setdefault(entry["image"], []).append(entry)
    for image, entries in ranges.items():
        spans = sorted(tuple(e["columns"]) for e in entries)
        joined = [list(spans[0])]
        for lo, hi in spans[1:]:
            if lo <= joined[-1][1] + 1e-9:
                joined[-1][1] = max(joined[-1][1], hi)
            else:
                joined.append([lo, hi])
        if Path(image).stem in exclude:
            continue
        entry = {k: v for k, v in entries[0].items() if k != "columns"}
        for span in joined:
            for tile in _neon_entry({**entry, "columns": span}, root):
                yield tile_group(tile), tile


def crown_mask(crowns: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Ellipses inscribed in the crown boxes (a crown is round; its box corners are ground)."""
    out = np.zeros(shape, np.uint8)
    for x0, y0, x1, y1 in crowns:
        centre = (int(round((x0 + x1) / 2)), int(round((y0 + y1) / 2)))
        axes = (max(int(round((x1 - x0) / 2)), 1), max(int(round((y1 - y0) / 2)), 1))
        cv2.ellipse(out, centre, axes, 0, 0, 360, 1, -1)
    return out.astype(bool)


def landcover(pred: SemanticMap, shape: tuple[int, int]) -> np.ndarray:
    """The semantic map read as Dubai land cover (index map, land where no object is)."""
    grid_occupied = semantic_to_grid(pred, shape=shape, meters_per_pixel=pred.meters_per_pixel or 1.0).cells
    out = np.full(shape, DUBAI_CLASSES.index("land"), np.uint8)
    layers = {name: np.zeros(shape, bool) for name in PAINT_ORDER}
    for obj in pred.objects:
        if obj.attributes.get("targeted") is True:
            continue
        label = normalise_label(obj.label)
        name = LANDCOVER_OF.get(label)
        mask = object_mask(obj, shape)
        if name is None:
            mask &= grid_occupied >= OCCUPIED  # an uncertain unnamed region is not a building
            name = "building"
        layers[name] |= mask
    for name in PAINT_ORDER:
        out[layers[name]] = DUBAI_CLASSES.index(name)
    return out


def score_dubai(pred: SemanticMap, tile: RealTile) -> dict[str, float]:
    """Building occupied, road + land flyable, and the per-class IoU (fractions) of one Dubai image."""
    shape = tile.labels.shape
    cells = semantic_to_grid(pred, shape=shape, meters_per_pixel=tile.meters_per_pixel).cells
    occupied = cells >= OCCUPIED
    lab = tile.labels
    out = {"n_building": int((lab == 1).sum()), "n_open": int(np.isin(lab, (2, 3)).sum())}
    out["building_occupied"] = float(occupied[lab == 1].mean()) if out["n_building"] else float("nan")
    out["open_flyable"] = float((~occupied)[np.isin(lab, (2, 3))].mean()) if out["n_open"] else float("nan")
    cover = landcover(pred, shape)
    valid = lab > 0
    for k, name in enumerate(DUBAI_CLASSES[1:], start=1):
        inter = int(((cover == k) & (lab == k) & valid).sum())
        union = int((((cover == k) | (lab == k)) & valid).sum())
        out[f"iou_{name}"] = inter / union if union else float("nan")
        out[f"inter_{name}"], out[f"union_{name}"] = inter, union
    return out


def score_neon(pred: SemanticMap, tile: RealTile) -> dict[str, float]:
    """Crown centres occupied / inside a tree or vegetation object, occupied share vs crown cover."""
    shape = tile.image.shape[:2]
    cells = semantic_to_grid(pred, shape=shape, meters_per_pixel=tile.meters_per_pixel).cells
    occupied = cells >= OCCUPIED
    green = np.zeros(shape, bool)
    for obj in pred.objects:
        if obj.attributes.get("targeted") is not True and normalise_label(obj.label) in ("tree", "vegetation"):
            green |= object_mask(obj, shape)
    cx = np.clip(((tile.crowns[:, 0] + tile.crowns[:, 2]) / 2).astype(int), 0, shape[1] - 1)
    cy = np.clip(((tile.crowns[:, 1] + tile.crowns[:, 3]) / 2).astype(int), 0, shape[0] - 1)
    crowns = crown_mask(tile.crowns, shape)
    return {
        "n_crowns": len(cx),
        "centres_occupied": float(occupied[cy, cx].mean()) if len(cx) else float("nan"),
        "centres_in_tree": float(green[cy, cx].mean()) if len(cx) else float("nan"),
        "occupied_share": float(occupied.mean()),
        "crown_share": float(crowns.mean()),
        "crown_pixels_occupied": float(occupied[crowns].mean()) if crowns.any() else float("nan"),
    }
