"""Home pads known from the scenario (session 6, issue 13): a UAV's home is where it stands, so its pad is
open ground; perception clears pad-sized occupied pieces there and nothing larger."""

from __future__ import annotations

import numpy as np

from app.domain.grid import FREE, OCCUPIED
from app.domain.masks import encode_rle
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.occupancy import HOME_PAD_RADIUS_M, semantic_to_grid, with_home_pads
from app.perception.scene import perceive_scene

MPP = 0.1
SHAPE = (200, 200)


def _obj(oid: str, label: str, mask: np.ndarray, **kw) -> SemanticObject:
    ys, xs = np.nonzero(mask)
    return SemanticObject(id=oid, label=label, bbox=(float(xs.min()), float(ys.min()), float(xs.max() + 1),
                                                     float(ys.max() + 1)), mask_rle=encode_rle(mask), **kw)


def _box(r0, r1, c0, c1) -> np.ndarray:
    m = np.zeros(SHAPE, bool)
    m[r0:r1, c0:c1] = True
    return m


def _grid(smap: SemanticMap) -> np.ndarray:
    return semantic_to_grid(smap, shape=SHAPE, meters_per_pixel=MPP).cells


HOME = (10.05, 10.05)  # metres: pixel (100, 100)


def test_pad_paint_read_as_debris_is_cleared_and_the_pad_added():
    paint = _box(95, 106, 92, 108)  # a 1.6 m mark on the pad
    smap = SemanticMap(image_size=SHAPE, meters_per_pixel=MPP, objects=[_obj("d", "debris", paint)])
    assert (_grid(smap)[100, 100]) == OCCUPIED
    out = with_home_pads(smap, [HOME], shape=SHAPE, meters_per_pixel=MPP)
    cells = _grid(out)
    assert cells[100, 100] == FREE and not (cells[paint] == OCCUPIED).any()
    assert not [o for o in out.objects if o.label == "landing_pad"]  # the pad is no detection
    assert not [o for o in out.objects if o.id == "d"]  # cut to nothing: dropped


def test_a_building_reaching_onto_the_pad_is_never_freed():
    wall = _box(0, 200, 0, 101)  # a building whose edge runs through the home
    smap = SemanticMap(image_size=SHAPE, meters_per_pixel=MPP, objects=[_obj("b", "building", wall)])
    cells = _grid(with_home_pads(smap, [HOME], shape=SHAPE, meters_per_pixel=MPP))
    assert (cells[wall] == OCCUPIED).all()


def test_no_fly_and_far_objects_stay():
    fire = _obj("f", "fire", _box(97, 103, 97, 103))
    far = _box(10, 20, 10, 20)  # 8 m away
    smap = SemanticMap(image_size=SHAPE, meters_per_pixel=MPP, objects=[fire, _obj("v", "vehicle", far)])
    before = _grid(smap)
    after = _grid(with_home_pads(smap, [HOME], shape=SHAPE, meters_per_pixel=MPP))
    assert np.array_equal(before, after)


def test_only_the_pad_is_cut_from_a_pad_sized_piece():
    piece = _box(50, 150, 100, 101)  # a thin 10 m line through the home: reaches beyond 4 m, kept whole
    small = _box(100, 121, 100, 121)  # a 2.1 m square from the home outwards: only its part inside the disc
    smap = SemanticMap(image_size=SHAPE, meters_per_pixel=MPP,
                       objects=[_obj("l", "obstacle", piece), _obj("s", "debris", small)])
    cells = _grid(with_home_pads(smap, [HOME], shape=SHAPE, meters_per_pixel=MPP))
    assert (cells[piece] == OCCUPIED).all()
    assert [o.attributes.get("home_pad") for o in _cut(smap)] == [None, True]
    r = HOME_PAD_RADIUS_M / MPP
    yy, xx = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    inside = np.hypot(yy - 100, xx - 100) <= r
    assert (cells[small & inside & ~piece] == FREE).all() and (cells[small & ~inside] == OCCUPIED).all()


def _cut(smap):
    return with_home_pads(smap, [HOME], shape=SHAPE, meters_per_pixel=MPP).objects


def test_perceive_scene_passes_the_homes():
    class Backend:
        name = "stub-test"

        def perceive(self, image, *, meters_per_pixel, classes):
            return SemanticMap(image_size=SHAPE, meters_per_pixel=MPP, objects=[_obj("d", "debris", _box(98, 103, 98, 103))])

        def find(self, image, label, *, meters_per_pixel):
            return []

    image = np.zeros((*SHAPE, 3), np.uint8)
    plain = perceive_scene(Backend(), image, meters_per_pixel=MPP)
    told = perceive_scene(Backend(), image, meters_per_pixel=MPP, homes=[HOME])
    assert _grid(plain)[100, 100] == OCCUPIED and _grid(told)[100, 100] == FREE


def test_plan_dir_perceives_with_the_fleet_homes(tmp_path, monkeypatch):
    """`agenticswarm plan DIR` (pipeline.scene_semantic_map) hands the scenario's UAV homes to perception."""
    import json
    import shutil
    from pathlib import Path

    from app.services import pipeline
    from app.services.backends import Backends
    from app.services.scenarios import load_scenario

    src = Path(__file__).resolve().parents[2] / "scenarios" / "small_city"
    for name in ("image.png", "scenario.json"):
        shutil.copy(src / name, tmp_path / name)
    scenario = json.loads((tmp_path / "scenario.json").read_text())
    mpp = scenario["meters_per_pixel"]
    hx, hy = scenario["fleet"]["uavs"][0].get("home") or scenario["fleet"]["uavs"][0]["position"]
    col, row = int(hx / mpp), int(hy / mpp)

    class Backend:
        name = "stub-test"

        def perceive(self, image, *, meters_per_pixel, classes):
            shape = image.shape[:2]
            mark = np.zeros(shape, bool)
            mark[row - 2 : row + 3, col - 2 : col + 3] = True  # 1.25 m of "debris" on the first home's pad
            return SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=meters_per_pixel,
                               objects=[_obj("d", "debris", mark)])

        def find(self, image, label, *, meters_per_pixel):
            return []

    monkeypatch.setattr(pipeline, "backends_for", lambda _settings: Backends(perception=Backend()))
    smap = pipeline.scene_semantic_map(load_scenario(tmp_path))
    assert not [o for o in smap.objects if o.id == "d"]
