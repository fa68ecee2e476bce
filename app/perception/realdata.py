"""Real aerial imagery for training and evaluation (issue 13): the Dubai land-cover tiles and the NEON
tree-crown tiles, read by the fixed split in ``data/real_split.json``, and the scores on them.

Dubai masks are colour-coded (building, land, road, vegetation, water, unlabeled); NEON crowns are
Pascal VOC boxes or deepforest ``*_truth.csv`` boxes, or hand-drawn polygons in an ESRI shapefile over a
GeoTIFF (read here with no GIS library: the .shp/.dbf records and the GeoTIFF's georeferencing tags, so that
the polygons land on the image's pixels at the image's own ground resolution). Scores follow the issue's targets: on NEON the share of crown centres that Phi
leaves occupied and that fall inside a predicted tree / vegetation object, and the occupied share of
the tile against the crowns' cover; on Dubai the share of building pixels occupied, of road and bare
land left flyable (free or uncertain), and a per-class IoU of the semantic map read as land cover.
"""

from __future__ import annotations

import csv
import json
import mmap
import os
import struct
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
    """One real image with its reference: a Dubai label map or NEON crown boxes (pixels, xyxy); crowns drawn
    as polygons (a shapefile's) also keep their rings (``crown_polygons``: per crown, a list of (n, 2) arrays
    of pixel x, y with pixel k covering [k, k + 1)), and ``crowns`` holds their bounding boxes."""

    name: str
    image: np.ndarray
    meters_per_pixel: float
    labels: np.ndarray | None = None
    crowns: np.ndarray | None = None
    crown_polygons: list[list[np.ndarray]] | None = None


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
    if "shapes" in entry:
        yield _shapes_entry(entry, path)
        return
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


def _shapes_entry(entry: dict, path: Path) -> RealTile:
    """A GeoTIFF with crown polygons in a shapefile beside it (``entry["shapes"]``): the polygons labelled a
    tree mapped to pixels by the GeoTIFF's georeferencing, at the GeoTIFF's own metres per pixel (not the
    split's NEON 0.1 m). A crown is kept when its centre (:func:`polygon_centre`) lies in the column range."""
    image = read_geotiff_rgb(path)
    geo = geotiff_georef(path)
    shp = path.with_name(entry["shapes"])
    crs = shapefile_crs(shp)
    rings = [r for r, rec in read_shapefile(shp) if _is_tree(rec)]
    if crs is not None and geo.crs is not None and not crs.equals(geo.crs):
        from pyproj import Transformer

        to_image = Transformer.from_crs(crs, geo.crs, always_xy=True)
        rings = [[np.column_stack(to_image.transform(r[:, 0], r[:, 1])) for r in rr] for rr in rings]
    pixel = [[geo.to_pixel(r) for r in rr] for rr in rings]
    rows, cols = image.shape[:2]
    c0, c1 = (int(round(f * cols)) for f in entry.get("columns", (0.0, 1.0)))
    kept = []
    for rr in pixel:
        cx, cy = polygon_centre(rr)
        if c0 <= cx < c1 and 0 <= cy < rows:
            kept.append([r - [c0, 0] for r in rr])
    if rings and not kept:
        raise ValueError(f"none of the {len(rings)} crown polygons of {shp.name} falls on {path.name}: "
                         "check the GeoTIFF's georeferencing and the shapefile's .prj")
    boxes = np.array([[min(r[:, 0].min() for r in rr), min(r[:, 1].min() for r in rr),
                       max(r[:, 0].max() for r in rr), max(r[:, 1].max() for r in rr)] for rr in kept],
                     np.float64).reshape(-1, 4)
    boxes[:, [0, 2]] = np.clip(boxes[:, [0, 2]], 0, c1 - c0)
    boxes[:, [1, 3]] = np.clip(boxes[:, [1, 3]], 0, rows)
    name = f"{path.stem}[{entry.get('columns', (0.0, 1.0))[0]:.1f}:{entry.get('columns', (0.0, 1.0))[1]:.1f}]"
    return RealTile(name, np.ascontiguousarray(image[:, c0:c1]), geo.meters_per_pixel, crowns=boxes,
                    crown_polygons=kept)


def _is_tree(record: dict) -> bool:
    """A shapefile record that labels a tree crown: its ``label`` field (any case) says tree; a file without
    a ``label`` field labels trees only."""
    label = next((v for k, v in record.items() if k.lower() == "label"), None)
    return label is None or str(label).strip().lower() == "tree"


# --- GeoTIFF georeferencing (TIFF tags 33550 ModelPixelScale, 33922 ModelTiepoint, 34264
# ModelTransformation, 34735 GeoKeyDirectory), read from the file's first image directory
TIFF_TYPES = {1: "B", 2: "c", 3: "H", 4: "I", 5: "II", 6: "b", 7: "B", 8: "h", 9: "i", 10: "ii", 11: "f", 12: "d",
              16: "Q", 17: "q", 18: "Q"}


def tiff_tags(path: Path) -> dict[int, tuple]:
    """Every tag of a TIFF's (classic or BigTIFF) first image directory: tag -> tuple of values (ASCII as one
    str, rationals as (numerator, denominator) pairs flattened)."""
    with path.open("rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
        # mapped, not read: only the header and the directory's pages are touched, whatever the image's size
        order = {b"II": "<", b"MM": ">"}.get(data[:2])
        if order is None:
            raise ValueError(f"{path.name} is not a TIFF")
        magic = struct.unpack(order + "H", data[2:4])[0]
        big = magic == 43
        if magic not in (42, 43):
            raise ValueError(f"{path.name} is not a TIFF (magic {magic})")
        offset = struct.unpack(order + ("Q", "I")[not big], data[(8, 4)[not big]:(16, 8)[not big]])[0]
        count_fmt, entry_size, inline = ("Q", 20, 8) if big else ("H", 12, 4)
        n = struct.unpack(order + count_fmt, data[offset:offset + struct.calcsize(count_fmt)])[0]
        tags = {}
        pos = offset + struct.calcsize(count_fmt)
        for _ in range(n):
            tag, typ = struct.unpack(order + "HH", data[pos:pos + 4])
            count = struct.unpack(order + ("Q", "I")[not big], data[pos + 4:pos + 4 + (8, 4)[not big]])[0]
            fmt = TIFF_TYPES.get(typ)
            if fmt is not None:
                size = struct.calcsize(order + fmt) * count
                start = pos + 4 + (8, 4)[not big]
                if size > inline:
                    start = struct.unpack(order + ("Q", "I")[not big], data[start:start + (8, 4)[not big]])[0]
                raw = data[start:start + size]
                values = struct.unpack(order + fmt * count, raw)
                tags[tag] = (raw.rstrip(b"\0").decode("latin-1"),) if typ == 2 else values
            pos += entry_size
        return tags


@dataclass
class GeoRef:
    """The map from a GeoTIFF's model (map) coordinates to its pixels, its ground metres per pixel and its
    coordinate reference system (a pyproj CRS, or None when the file names none by EPSG code)."""

    to_model: np.ndarray  # 2 x 3: (x, y) model = to_model @ (col, row, 1), pixel corners convention
    meters_per_pixel: float
    crs: object | None

    def to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) model x, y -> (n, 2) pixel column, row (pixel k covers [k, k + 1))."""
        a, t = self.to_model[:, :2], self.to_model[:, 2]
        return (np.asarray(xy, np.float64) - t) @ np.linalg.inv(a).T


def geotiff_georef(path: Path) -> GeoRef:
    """The georeferencing of a GeoTIFF: ModelTransformation, else ModelPixelScale with the first
    ModelTiepoint; PixelIsPoint rasters (GeoKey 1025 = 2) are shifted half a pixel; the ground resolution in
    metres from the projected CRS's linear unit or, for a geographic CRS, along the geodesic at the image
    centre."""
    tags = tiff_tags(path)
    if 34264 in tags:
        m = np.array(tags[34264], np.float64).reshape(4, 4)
        to_model = np.array([[m[0, 0], m[0, 1], m[0, 3]], [m[1, 0], m[1, 1], m[1, 3]]])
    elif 33550 in tags and 33922 in tags:
        sx, sy = tags[33550][:2]
        i, j, _k, x, y, _z = tags[33922][:6]
        to_model = np.array([[sx, 0.0, x - i * sx], [0.0, -sy, y + j * sy]])
    else:
        raise ValueError(f"{path.name} has no GeoTIFF georeferencing (ModelPixelScale/ModelTiepoint tags)")
    keys = geo_keys(tags)
    if keys.get(1025) == 2:  # PixelIsPoint: the model point is a pixel's centre
        to_model[:, 2] -= to_model[:, :2] @ [0.5, 0.5]
    crs = _geotiff_crs(keys)
    width, height = tags[256][0], tags[257][0]
    centre = to_model @ [width / 2, height / 2, 1.0]
    step_x, step_y = to_model[:, 0], to_model[:, 1]
    if crs is not None and crs.is_geographic:
        from pyproj import Geod

        geod = Geod(ellps="WGS84")
        dx = geod.inv(*centre, *(centre + step_x))[2]
        dy = geod.inv(*centre, *(centre + step_y))[2]
    else:
        unit = crs.axis_info[0].unit_conversion_factor if crs is not None and crs.axis_info else 1.0
        dx, dy = np.hypot(*step_x) * unit, np.hypot(*step_y) * unit
    return GeoRef(to_model, float(np.sqrt(dx * dy)), crs)


def geo_keys(tags: dict[int, tuple]) -> dict[int, object]:
    """The GeoKeyDirectory's keys whose values are inline shorts or point into the double / ASCII tags."""
    raw = tags.get(34735)
    if not raw:
        return {}
    out = {}
    for k in range(raw[3]):
        key, where, count, value = raw[4 + 4 * k: 8 + 4 * k]
        if where == 0:
            out[key] = value
        elif where == 34736 and where in tags:
            out[key] = tags[where][value:value + count]
        elif where == 34737 and where in tags:
            out[key] = tags[where][0][value:value + count].rstrip("|")
    return out


def _geotiff_crs(keys: dict[int, object]):
    """The CRS named by EPSG code in the GeoKeys (ProjectedCSType 3072, else GeographicType 2048), or None."""
    from pyproj import CRS

    for key in (3072, 2048):
        code = keys.get(key)
        if isinstance(code, int) and 1024 <= code < 32767:
            return CRS.from_epsg(code)
    return None


def read_geotiff_rgb(path: Path) -> np.ndarray:
    """The GeoTIFF's first three bands as 8-bit RGB (a single band as grey); deeper samples are scaled so that
    their 99.5th percentile is 255."""
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # libtiff warns of every GeoTIFF tag
    try:
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    finally:
        cv2.utils.logging.setLogLevel(level)
    if image is None and path.is_file():
        image = _pillow_read(path)
    if image is None:
        raise FileNotFoundError(path)
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    else:
        image = cv2.cvtColor(np.ascontiguousarray(image[..., :3]), cv2.COLOR_BGR2RGB)
    if image.dtype != np.uint8:
        top = float(np.percentile(image, 99.5)) or 1.0
        image = np.clip(image.astype(np.float64) * (255.0 / top), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(image)


def _pillow_read(path: Path) -> np.ndarray | None:
    """A TIFF OpenCV's libtiff cannot decode, through Pillow where it is installed (it is not a dependency),
    as BGR like cv2; else a clear error."""
    try:
        from PIL import Image
    except ImportError:
        raise ValueError(f"OpenCV cannot decode {path.name} (and Pillow is not installed to try)") from None
    with Image.open(path) as im:
        array = np.asarray(im.convert("RGB") if im.mode not in ("RGB", "I;16", "I", "F") else im)
    return cv2.cvtColor(array, cv2.COLOR_RGB2BGR) if array.ndim == 3 else array


# --- ESRI shapefile: polygons (.shp) and their attribute records (.dbf); the .prj names the CRS
def read_shapefile(path: Path) -> list[tuple[list[np.ndarray], dict]]:
    """(rings, record) of every polygon of a shapefile (shape types Polygon, PolygonZ, PolygonM; null shapes
    and shapes whose .dbf record is marked deleted skipped): rings as (n, 2) arrays of map x, y; the record
    from the .dbf beside it (empty without one)."""
    data = path.read_bytes()
    if len(data) < 100 or struct.unpack(">i", data[:4])[0] != 9994:
        raise ValueError(f"{path.name} is not an ESRI shapefile")
    dbf = path.with_suffix(".dbf")
    records = dbf_records(dbf) if dbf.is_file() else []
    out, pos, n = [], 100, 0
    while pos + 8 <= len(data):
        length = struct.unpack(">i", data[pos + 4:pos + 8])[0] * 2
        content = data[pos + 8:pos + 8 + length]
        pos += 8 + length
        record = records[n] if n < len(records) else {}
        n += 1
        shape_type = struct.unpack("<i", content[:4])[0]
        if shape_type == 0 or record is None:
            continue
        if shape_type not in (5, 15, 25):
            raise ValueError(f"{path.name}: shape type {shape_type} is not a polygon")
        n_parts, n_points = struct.unpack("<ii", content[36:44])
        parts = list(struct.unpack(f"<{n_parts}i", content[44:44 + 4 * n_parts])) + [n_points]
        start = 44 + 4 * n_parts
        xy = np.frombuffer(content[start:start + 16 * n_points], "<f8").reshape(-1, 2)
        out.append(([xy[a:b].copy() for a, b in zip(parts[:-1], parts[1:]) if b - a >= 3], record))
    return out


def dbf_records(path: Path) -> list[dict | None]:
    """The records of a dBASE III table (a shapefile's .dbf): field name -> text (stripped), numbers as
    float; a deleted record is None, kept in place so that record k still matches shape k."""
    data = path.read_bytes()
    n, header, size = struct.unpack("<IHH", data[4:12])
    fields, pos = [], 32
    while pos < header - 1 and data[pos] != 0x0D:
        name = data[pos:pos + 11].split(b"\0", 1)[0].decode("latin-1")
        fields.append((name, chr(data[pos + 11]), data[pos + 16]))
        pos += 32
    out = []
    for k in range(n):
        row = data[header + k * size:header + (k + 1) * size]
        if row[:1] == b"*":
            out.append(None)
            continue
        rec, at = {}, 1
        for name, kind, width in fields:
            text = row[at:at + width].decode("latin-1").strip()
            at += width
            if kind in "NF" and text:
                try:
                    rec[name] = float(text)
                    continue
                except ValueError:
                    pass
            rec[name] = text
        out.append(rec)
    return out


def shapefile_crs(path: Path):
    """The CRS of a shapefile's .prj (ESRI WKT), or None without one."""
    prj = path.with_suffix(".prj")
    if not prj.is_file():
        return None
    from pyproj import CRS

    return CRS.from_wkt(prj.read_text(errors="replace"))


def polygon_centre(rings: list[np.ndarray]) -> tuple[float, float]:
    """A crown polygon's centre: the area centroid of its rings (holes, wound the other way, subtract)."""
    area, cx, cy = 0.0, 0.0, 0.0
    for r in rings:
        x, y = r[:, 0], r[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        cross = x * yn - xn * y
        area += cross.sum() / 2
        cx += ((x + xn) * cross).sum() / 6
        cy += ((y + yn) * cross).sum() / 6
    if abs(area) < 1e-12:
        pts = np.concatenate(rings)
        return float(pts[:, 0].mean()), float(pts[:, 1].mean())
    return cx / area, cy / area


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


def tile_crown_mask(tile: RealTile, shape: tuple[int, int] | None = None) -> np.ndarray:
    """The crowns of a NEON tile as pixels: the drawn polygons filled, else the ellipses in the boxes."""
    shape = shape or tile.image.shape[:2]
    if tile.crown_polygons is None:
        return crown_mask(tile.crowns, shape)
    out = np.zeros(shape, np.uint8)
    for rings in tile.crown_polygons:
        # pixel centres sit at k + 0.5; cv2 draws at integer centres, with 4 bits of sub-pixel precision
        pts = [np.round((r - 0.5) * 16).astype(np.int32) for r in rings]
        cv2.fillPoly(out, pts, 1, lineType=cv2.LINE_8, shift=4)
    return out.astype(bool)


def crown_centres(tile: RealTile, shape: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(columns, rows) of the crowns' centre pixels: a box's middle, or a polygon's centroid."""
    shape = shape or tile.image.shape[:2]
    if tile.crown_polygons is None:
        cx = ((tile.crowns[:, 0] + tile.crowns[:, 2]) / 2).astype(int)
        cy = ((tile.crowns[:, 1] + tile.crowns[:, 3]) / 2).astype(int)
    else:
        centres = np.array([polygon_centre(r) for r in tile.crown_polygons], np.float64).reshape(-1, 2)
        cx, cy = np.floor(centres[:, 0]).astype(int), np.floor(centres[:, 1]).astype(int)
    return np.clip(cx, 0, shape[1] - 1), np.clip(cy, 0, shape[0] - 1)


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
    cx, cy = crown_centres(tile, shape)
    crowns = tile_crown_mask(tile, shape)
    return {
        "n_crowns": len(cx),
        "centres_occupied": float(occupied[cy, cx].mean()) if len(cx) else float("nan"),
        "centres_in_tree": float(green[cy, cx].mean()) if len(cx) else float("nan"),
        "occupied_share": float(occupied.mean()),
        "crown_share": float(crowns.mean()),
        "crown_pixels_occupied": float(occupied[crowns].mean()) if crowns.any() else float("nan"),
    }
