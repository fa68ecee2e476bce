"""Crown polygons in a shapefile over a GeoTIFF (the NEON test entry's form since session 7): the reader maps
the polygons to the image's pixels through the GeoTIFF's georeferencing, at the image's own ground
resolution, and the benchmark scores such a tile. Every file here is drawn by the test in a temporary folder
under a name of its own: the split's real test tile is never read."""

from __future__ import annotations

import copy
import struct
from pathlib import Path

import cv2
import numpy as np
import pytest
from pyproj import CRS, Transformer

from app.perception import realdata
from app.perception.realdata import (
    crown_centres,
    dbf_records,
    geotiff_georef,
    neon_tiles,
    polygon_centre,
    read_shapefile,
    split,
    tile_crown_mask,
)

UTM53S = 32753
#: the top-left corner of the drawn tile in UTM 53S (metres), and its ground resolution
X0, Y0, MPP = 500_000.0, 7_000_000.0, 0.3


def write_geotiff(path: Path, rgb: np.ndarray, geo: dict[int, tuple], keys: list[tuple[int, int]]) -> None:
    """An uncompressed little-endian RGB TIFF in one strip with the GeoTIFF tags ``geo`` (tag -> doubles) and
    the GeoKeys ``keys`` ((key, short value) pairs)."""
    rows, cols = rgb.shape[:2]
    pixels = np.ascontiguousarray(rgb, np.uint8).tobytes()
    directory = [(1, 0, 0, len(keys)), *[(k, 0, 1, v) for k, v in keys]]
    entries = {256: (3, [cols]), 257: (3, [rows]), 258: (3, [8, 8, 8]), 259: (3, [1]), 262: (3, [2]),
               273: (4, [0]), 277: (3, [3]), 278: (4, [rows]), 279: (4, [len(pixels)]), 284: (3, [1]),
               34735: (3, [v for row in directory for v in row]), **{t: (12, list(v)) for t, v in geo.items()}}
    fmt = {3: "H", 4: "I", 12: "d"}
    ifd_at = 8
    extra_at = ifd_at + 2 + 12 * len(entries) + 4
    extra, ifd = b"", b""
    pixel_at = None
    blobs = {}
    for tag, (typ, values) in sorted(entries.items()):
        raw = struct.pack("<" + fmt[typ] * len(values), *values)
        if len(raw) > 4:
            blobs[tag] = extra_at + len(extra)
            extra += raw + b"\0" * (len(raw) % 2)
    pixel_at = extra_at + len(extra)
    for tag, (typ, values) in sorted(entries.items()):
        if tag == 273:
            values = [pixel_at]
        raw = struct.pack("<" + fmt[typ] * len(values), *values)
        field = struct.pack("<I", blobs[tag]) if tag in blobs else raw.ljust(4, b"\0")
        ifd += struct.pack("<HHI", tag, typ, len(values)) + field
    header = b"II" + struct.pack("<HI", 42, ifd_at)
    path.write_bytes(header + struct.pack("<H", len(entries)) + ifd + struct.pack("<I", 0) + extra + pixels)


def write_shapefile(path: Path, polygons: list[np.ndarray], records: list[dict], crs: CRS | None,
                    deleted: tuple[int, ...] = ()) -> None:
    """A polygon shapefile (.shp, .dbf and, with ``crs``, .prj) as an ESRI tool writes it: one ring per
    polygon, its records' fields as text."""
    body = b""
    for k, ring in enumerate(polygons):
        ring = np.vstack([ring, ring[:1]])  # a shapefile ring is closed
        content = struct.pack("<i4d2ii", 5, *ring.min(axis=0), *ring.max(axis=0), 1, len(ring), 0)
        content += ring.astype("<f8").tobytes()
        body += struct.pack(">ii", k + 1, len(content) // 2) + content
    allp = np.vstack(polygons)
    header = struct.pack(">i5ii", 9994, 0, 0, 0, 0, 0, (100 + len(body)) // 2)
    header += struct.pack("<ii4d4d", 1000, 5, *allp.min(axis=0), *allp.max(axis=0), 0, 0, 0, 0)
    path.write_bytes(header + body)
    names = list(records[0])
    width = 16
    dbf_header_len = 32 + 32 * len(names) + 1
    head = struct.pack("<B3BIHH20x", 3, 126, 12, 18, len(records), dbf_header_len, 1 + width * len(names))
    for name in names:
        head += name.encode().ljust(11, b"\0") + b"C" + b"\0" * 4 + bytes([width, 0]) + b"\0" * 14
    rows = b"".join((b"*" if k in deleted else b" ") + b"".join(str(r[n]).encode().ljust(width) for n in names)
                    for k, r in enumerate(records))
    path.with_suffix(".dbf").write_bytes(head + b"\r" + rows + b"\x1a")
    if crs is not None:
        path.with_suffix(".prj").write_text(crs.to_wkt("WKT1_ESRI"))


def disc(centre_px: tuple[float, float], radius_px: float, n: int = 24) -> np.ndarray:
    """A crown outline in UTM metres around a pixel centre of the drawn tile."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    col, row = centre_px[0] + radius_px * np.cos(t), centre_px[1] + radius_px * np.sin(t)
    return np.column_stack([X0 + col * MPP, Y0 - row * MPP])


def drawn_tile(folder: Path, name: str = "drawn_crowns", *, transform: bool = False, pixel_is_point: bool = False,
               shapes_crs: int = UTM53S) -> dict:
    """Sand with four dark crowns at 0.3 m/px; a shapefile draws crown 1 (label Tree), crown 2 labelled
    otherwise, and crown 3 as a deleted record. The other crowns are trees nobody drew."""
    rng = np.random.default_rng(2)
    image = np.clip(rng.normal(180, 10, (200, 240, 3)), 0, 255).astype(np.uint8)
    crowns = ((60.0, 60.0), (170.0, 70.0), (90.0, 150.0), (190.0, 160.0))
    for c in crowns:
        cv2.circle(image, (int(c[0]), int(c[1])), 20, (45, 75, 40), -1)
    tie = (0.5, 0.5) if pixel_is_point else (0.0, 0.0)
    corner = (X0 + tie[0] * MPP, Y0 - tie[1] * MPP)
    geo = ({34264: (MPP, 0, 0, corner[0], 0, -MPP, 0, corner[1], 0, 0, 0, 0, 0, 0, 0, 1)} if transform else
           {33550: (MPP, MPP, 0.0), 33922: (0.0, 0.0, 0.0, *corner, 0.0)})
    keys = [(1024, 1), (1025, 2 if pixel_is_point else 1), (3072, UTM53S), (3076, 9001)]
    write_geotiff(folder / f"{name}.tif", image, geo, keys)
    rings = [disc(c, 20.0) + [MPP / 2, -MPP / 2] for c in crowns[:3]]  # outlines about the pixel centres
    if shapes_crs != UTM53S:
        to = Transformer.from_crs(UTM53S, shapes_crs, always_xy=True)
        rings = [np.column_stack(to.transform(r[:, 0], r[:, 1])) for r in rings]
    records = [{"Class": "EM", "label": "Tree"}, {"Class": "XX", "label": "Shadow"}, {"Class": "EM", "label": "Tree"}]
    write_shapefile(folder / f"{name}.shp", rings, records, CRS.from_epsg(shapes_crs), deleted=(2,))
    return {"image": f"{name}.tif", "columns": [0.0, 1.0], "wheel": "deepforest-1.4.1", "shapes": f"{name}.shp"}


@pytest.fixture
def patched_test(tmp_path, monkeypatch):
    """The split with its NEON test entry replaced by a drawn tile in ``tmp_path`` (the real test tile's file
    names are not used), and the 1.4.1 wheel folder pointed there."""
    def install(entry: dict) -> dict:
        patched = copy.deepcopy(split())
        patched["neon"]["test"] = [entry]
        monkeypatch.setattr(realdata, "split", lambda: patched)
        monkeypatch.setenv("AGENTICSWARM_NEON_DATA_1_4_1", str(tmp_path))
        return patched
    return install


def test_dbf_and_shp_records_are_read_in_order(tmp_path):
    """The .dbf records match the .shp shapes one for one (a deleted record keeps its place, empty), and the
    polygon comes back in map coordinates, closed ring included."""
    entry = drawn_tile(tmp_path)
    shapes = read_shapefile(tmp_path / entry["shapes"])
    assert [rec.get("label") for _rings, rec in shapes] == ["Tree", "Shadow"]  # the deleted record is skipped
    assert dbf_records(tmp_path / "drawn_crowns.dbf") == [{"Class": "EM", "label": "Tree"},
                                                          {"Class": "XX", "label": "Shadow"}, None]
    rings, _rec = shapes[0]
    assert len(rings) == 1 and rings[0].shape == (25, 2)
    assert np.allclose(rings[0][0], disc((60.0, 60.0), 20.0)[0] + [MPP / 2, -MPP / 2])


@pytest.mark.parametrize("form", ["scale_tiepoint", "transformation", "pixel_is_point"])
def test_georeferencing_puts_the_drawn_crown_on_its_pixels(tmp_path, patched_test, form):
    """The GeoTIFF's scale + tiepoint, its transformation matrix or a PixelIsPoint tiepoint all map the drawn
    crown onto the dark disc at (60, 60) px, at the tile's own 0.3 m/px; only the label=Tree record counts."""
    entry = drawn_tile(tmp_path, transform=form == "transformation", pixel_is_point=form == "pixel_is_point")
    geo = geotiff_georef(tmp_path / entry["image"])
    assert geo.meters_per_pixel == pytest.approx(MPP) and geo.crs.to_epsg() == UTM53S
    assert np.allclose(geo.to_pixel([[X0, Y0]]), [[0.0, 0.0]])
    patched_test(entry)
    (tile,) = neon_tiles("test")
    assert tile.meters_per_pixel == pytest.approx(MPP) and tile.name == "drawn_crowns[0.0:1.0]"
    assert len(tile.crown_polygons) == 1 and tile.crowns.shape == (1, 4)
    cx, cy = crown_centres(tile)
    assert (cx[0], cy[0]) == (60, 60)
    mask = tile_crown_mask(tile)
    dark = tile.image.mean(axis=2) < 100
    assert abs(int(mask.sum()) - int(dark[:110, :120].sum())) < 0.05 * dark[:110, :120].sum()
    assert (mask & dark).sum() > 0.95 * mask.sum()


def test_shapes_in_another_crs_are_reprojected(tmp_path, patched_test):
    """Crown polygons stated in longitude / latitude (the .prj's CRS) land where the same crowns in the
    GeoTIFF's UTM zone do."""
    utm = drawn_tile(tmp_path, "utm")
    lonlat = drawn_tile(tmp_path, "lonlat", shapes_crs=4326)
    patched_test(utm)
    (a,) = neon_tiles("test")
    patched_test(lonlat)
    (b,) = neon_tiles("test")
    assert np.allclose(a.crown_polygons[0][0], b.crown_polygons[0][0], atol=0.01)


def test_column_range_and_misplaced_shapes(tmp_path, patched_test):
    """A column range keeps the crowns whose centre is in it, shifted to the cropped image; polygons that fall
    off the image say so instead of scoring nothing."""
    entry = drawn_tile(tmp_path)
    patched_test({**entry, "columns": [0.2, 1.0]})
    (tile,) = neon_tiles("test")
    assert tile.image.shape[1] == 192 and tile.crowns.shape[0] == 1
    assert crown_centres(tile)[0][0] == 60 - 48
    shp = tmp_path / entry["shapes"]
    write_shapefile(shp, [disc((60.0, 60.0), 20.0) + [10_000.0, 0.0]], [{"label": "Tree"}], CRS.from_epsg(UTM53S))
    patched_test(entry)
    with pytest.raises(ValueError, match="falls on"):
        list(neon_tiles("test"))


def test_polygon_centre_is_the_area_centroid():
    """An L-shaped crown's centre is its area centroid (a 4 x 1 bar and a 1 x 3 bar: (9.5 / 7, 9.5 / 7)), not
    the mean of its vertices (5 / 3); wound either way; a hole wound the other way subtracts."""
    ring = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]], np.float64)
    assert polygon_centre([ring]) == pytest.approx((9.5 / 7, 9.5 / 7))
    assert polygon_centre([ring[::-1]]) == pytest.approx((9.5 / 7, 9.5 / 7))
    square = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], np.float64)
    hole = np.array([[2, 0], [4, 0], [4, 4], [2, 4]], np.float64)[::-1]  # the right half, wound the other way
    assert polygon_centre([square, hole]) == pytest.approx((1.0, 2.0))


def test_bench_scores_a_shapefile_test_tile(tmp_path, patched_test, monkeypatch, capsys):
    """The lead's ``--part test`` command on a drawn stand-in: the shapefile's one labelled crown is scored at
    the GeoTIFF's 0.3 m/px, the cover is reported beside the drawn crown's and not judged, and the
    calibration lines are printed with the caveat that undrawn trees count as open ground."""
    import benchmarks.bench_perception_real as bench

    patched = patched_test(drawn_tile(tmp_path))
    monkeypatch.setattr(bench, "split", lambda: patched)
    assert bench.main(["--part", "test", "--skip-altrender", "--skip-dubai"]) == 0
    out = capsys.readouterr().out
    assert "NEON test (drawn_crowns[0.0:1.0]; 1 crowns, 0.30 m/px): crown centres occupied" in out
    assert "drawn_crowns[0.0:1.0] (1 crowns, 0.300 m/px)" in out
    assert "reported, not judged" in out
    assert "calibration of the photo model (test:" in out and "a tree nobody drew" in out
