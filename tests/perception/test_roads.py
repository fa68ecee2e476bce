"""The road and pad cue from image geometry (issue 13, session 9): long constant-width strips and the painted
pad at a stated home free the default's class-less obstacles, never a car on the road, a named object or a
cell the learned cue is sure of."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from app.domain.grid import OCCUPIED
from app.domain.masks import encode_rle
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception import roads
from app.perception.occupancy import semantic_to_grid


def _ground(shape, seed=0) -> np.ndarray:
    """Mottled sand-coloured ground with pixel noise (texture the edges must ignore)."""
    rng = np.random.default_rng(seed)
    low = cv2.resize(rng.normal(0, 1, (shape[0] // 16 + 1, shape[1] // 16 + 1)).astype(np.float32),
                     (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)
    base = np.array([190, 165, 120], np.float32)
    img = base + 12 * low[..., None] + rng.normal(0, 4, (*shape, 1)).astype(np.float32)
    return img


def _scene(mpp: float, *, car: bool = True, roof: bool = True):
    """(image, road mask, car mask, roof mask): 120 x 90 m of ground with a diagonal 8 m asphalt road with a
    dashed centre line, a car on it, and a square grey roof of the road's colour, all drawn in metres (at
    0.1 m/px at most, then reduced as a camera would)."""
    fine = min(mpp, 0.1)
    image, road, car_mask, roof_mask = _draw(fine, car=car, roof=roof)
    if fine == mpp:
        return image, road, car_mask, roof_mask
    size = (int(round(120 / mpp)), int(round(90 / mpp)))
    small = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    masks = [cv2.resize(m.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0 for m in (road, car_mask, roof_mask)]
    return small, *masks


def _draw(mpp: float, *, car: bool, roof: bool):
    rows, cols = int(round(90 / mpp)), int(round(120 / mpp))
    img = _ground((rows, cols))
    road = np.zeros((rows, cols), np.uint8)
    p0, p1 = (0.0, 20.0), (120.0, 70.0)  # metres (x, y)
    px = lambda p: (int(round(p[0] / mpp)), int(round(p[1] / mpp)))
    cv2.line(road, px(p0), px(p1), 1, thickness=max(int(round(8.0 / mpp)), 1))
    road = road > 0
    img[road] = (70, 72, 75)
    direction = np.array(p1) - np.array(p0)
    direction /= np.linalg.norm(direction)
    for t in np.arange(4.0, 130.0, 6.0):  # 3 m dashes, 0.15 m wide
        a, b = np.array(p0) + direction * t, np.array(p0) + direction * (t + 3.0)
        cv2.line(img, px(a), px(b), (235, 235, 235), thickness=max(int(round(0.15 / mpp)), 1))
    car_mask = np.zeros((rows, cols), np.uint8)
    if car:
        centre = np.array(p0) + direction * 60.0 + np.array([-direction[1], direction[0]]) * 2.0
        angle = float(np.degrees(np.arctan2(direction[1], direction[0])))
        box = cv2.boxPoints(((centre[0] / mpp, centre[1] / mpp), (4.5 / mpp, 1.9 / mpp), angle))
        cv2.fillPoly(car_mask, [np.round(box).astype(np.int32)], 1)
        img[car_mask > 0] = (200, 40, 40)
    roof_mask = np.zeros((rows, cols), bool)
    if roof:
        r0, c0 = int(round(55 / mpp)), int(round(10 / mpp))
        side = int(round(20 / mpp))
        roof_mask[r0 : r0 + side, c0 : c0 + side] = True
        img[roof_mask] = (72, 74, 77)
        dark = np.zeros_like(roof_mask)  # its cast shadow
        dark[r0 + side : r0 + side + int(round(3 / mpp)), c0 + int(round(3 / mpp)) : c0 + side + int(round(3 / mpp))] = True
        img[dark & ~roof_mask] *= 0.5
    return np.clip(img, 0, 255).astype(np.uint8), road, car_mask > 0, roof_mask


def _obj(oid: str, label: str, mask: np.ndarray, **attrs) -> SemanticObject:
    ys, xs = np.nonzero(mask)
    return SemanticObject(id=oid, label=label, bbox=(float(xs.min()), float(ys.min()), float(xs.max() + 1),
                                                     float(ys.max() + 1)), mask_rle=encode_rle(mask), attributes=attrs)


def _occupied(smap: SemanticMap, shape) -> np.ndarray:
    return semantic_to_grid(smap, shape=shape, meters_per_pixel=smap.meters_per_pixel).cells >= OCCUPIED


@pytest.mark.parametrize("mpp", [0.1, 0.25, 0.6])
def test_a_drawn_road_is_found_in_metres_at_every_resolution_and_a_roof_of_its_colour_is_not(mpp):
    image, road, car, roof = _scene(mpp)
    found = roads.road_mask(image, mpp)
    assert found[road].mean() >= 0.6  # the road's border margin and the car's surroundings are left out
    assert not (found & car).any()
    assert found[roof].mean() <= 0.02
    far = cv2.dilate(road.astype(np.uint8), np.ones((int(4 / mpp) | 1,) * 2, np.uint8)) == 0
    assert found[far].mean() <= 0.002


def test_plain_ground_has_no_road():
    image = np.clip(_ground((400, 500), seed=3), 0, 255).astype(np.uint8)
    assert not roads.road_mask(image, 0.25).any()


def test_a_leftover_over_the_road_is_cut_there_but_the_car_and_named_objects_stay_occupied():
    mpp = 0.25
    image, road, car, roof = _scene(mpp)
    shape = image.shape[:2]
    spill = cv2.dilate(road.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
    leftover = _obj("obstacle_1", "obstacle", spill | roof, leftover=True)
    truck = np.zeros(shape, bool)
    truck[int(30 / mpp) : int(33 / mpp), int(40 / mpp) : int(48 / mpp)] = True
    truck &= road
    named = _obj("vehicle_1", "vehicle", truck)
    smap = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp, objects=[leftover, named])
    out = roads.free_roads_and_pads(smap, image, mpp, p_obstacle=np.zeros(shape, np.float32))
    occ = _occupied(out, shape)
    assert occ[road].mean() <= 0.45  # was 1.0
    assert occ[car].all()  # the car on the road stays an obstacle
    assert occ[roof].all()
    assert occ[truck].all()  # a named object is never cut
    cut = [o for o in out.objects if o.id == "obstacle_1"]
    assert cut and cut[0].attributes.get(roads.ROAD_CUE) is True
    # nothing the map did not mark occupied became occupied, nothing outside the road was freed
    before = _occupied(smap, shape)
    assert not (occ & ~before).any()
    assert not (before & ~occ & ~road).any()


def test_a_road_never_frees_what_the_cue_is_sure_of():
    mpp = 0.25
    image, road, _car, _roof = _scene(mpp, car=False, roof=False)
    shape = image.shape[:2]
    smap = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp,
                       objects=[_obj("cue_obstacle_1", "obstacle", road, pretrained_cue=True)])
    p = np.zeros(shape, np.float32)
    p[:, : shape[1] // 2] = roads.SURE_OBSTACLE  # the left half: as likely an obstacle as not
    occ = _occupied(roads.free_roads_and_pads(smap, image, mpp, p_obstacle=p), shape)
    assert occ[road & (p >= roads.SURE_OBSTACLE)].all()
    assert occ[road & (p < roads.SURE_OBSTACLE)].mean() <= 0.45


def test_only_class_less_obstacles_of_the_default_are_cuttable():
    m = np.ones((4, 4), bool)
    assert roads.cuttable(_obj("a", "obstacle", m, leftover=True))
    assert roads.cuttable(_obj("b", "tree", m, pretrained_cue=True))
    assert not roads.cuttable(_obj("c", "obstacle", m, demoted_from="vehicle"))
    assert not roads.cuttable(_obj("d", "building", m, pretrained_cue=True))
    assert not roads.cuttable(_obj("e", "obstacle", m))


def _pad_scene(mpp: float, *, pad: bool = True):
    rows = cols = int(round(24 / mpp))
    img = _ground((rows, cols), seed=5)
    home = (12.0, 12.0)
    pad_mask = np.zeros((rows, cols), bool)
    if pad:
        half = int(round(1.5 / mpp))  # a 3 m pad
        c = int(round(12.0 / mpp))
        pad_mask[c - half : c + half, c - half : c + half] = True
        img[pad_mask] = (40, 110, 60)
        w = max(int(round(0.3 / mpp)), 1)  # the H
        h = int(round(0.9 / mpp))
        img[c - h : c + h, c - h : c - h + w] = (240, 240, 240)
        img[c - h : c + h, c + h - w : c + h] = (240, 240, 240)
        img[c - w // 2 - 1 : c + w // 2 + 1, c - h : c + h] = (240, 240, 240)
    return np.clip(img, 0, 255).astype(np.uint8), home, pad_mask


@pytest.mark.parametrize("mpp", [0.05, 0.1, 0.3])
def test_the_painted_pad_at_a_home_is_found_and_nothing_where_there_is_none(mpp):
    image, home, pad = _pad_scene(mpp)
    found = roads.pad_region(image, mpp, home)
    assert found is not None
    assert found[pad].mean() >= 0.95
    assert found.sum() * mpp**2 <= 2.0 * pad.sum() * mpp**2
    plain, home, _ = _pad_scene(mpp, pad=False)
    assert roads.pad_region(plain, mpp, home) is None


def test_a_found_pad_is_cut_out_of_a_large_obstacle_and_reported_as_a_landing_pad():
    mpp = 0.1
    image, home, pad = _pad_scene(mpp)
    shape = image.shape[:2]
    blob = np.zeros(shape, bool)
    blob[40:200, 30:230] = True  # 16 x 20 m: larger than the home-pad rule clears
    smap = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp,
                       objects=[_obj("obstacle_1", "obstacle", blob, leftover=True),
                                _obj("fire_1", "fire", blob)])
    out = roads.free_roads_and_pads(smap, image, mpp, [home], p_obstacle=np.zeros(shape, np.float32))
    cells = semantic_to_grid(out, shape=shape, meters_per_pixel=mpp).cells
    assert (cells[pad] >= OCCUPIED).all()  # no-fly fire is never cut: the pad stays blocked
    out = roads.free_roads_and_pads(smap.model_copy(update={"objects": smap.objects[:1]}), image, mpp, [home],
                                    p_obstacle=np.zeros(shape, np.float32))
    occ = _occupied(out, shape)
    assert not occ[pad].any()
    assert occ[blob & ~cv2.dilate(pad.astype(np.uint8), np.ones((21, 21), np.uint8)).astype(bool)].all()
    pads = [o for o in out.objects if o.label == "landing_pad"]
    assert len(pads) == 1 and pads[0].attributes[roads.PAD_CUE] is True
    # the cue's sure cells are never freed by a pad
    p = np.full(shape, roads.PAD_SURE_OBSTACLE, np.float32)
    held = roads.free_roads_and_pads(smap.model_copy(update={"objects": smap.objects[:1]}), image, mpp, [home],
                                     p_obstacle=p)
    assert _occupied(held, shape)[pad].all()


def test_a_backend_without_the_cue_keeps_its_map():
    image, road, _car, _roof = _scene(0.25, car=False, roof=False)
    smap = SemanticMap(image_size=(image.shape[1], image.shape[0]), meters_per_pixel=0.25,
                       objects=[_obj("obstacle_1", "obstacle", road, leftover=True)])

    class NoCue:
        cue = None

    assert roads.with_roads_and_pads(NoCue(), smap, image, 0.25, []) is smap


def test_colour_distance_is_numpys_norm_bit_for_bit():
    """The growth's colour distance (channels as rows, session 9b's speed-up) is ``np.linalg.norm`` over the
    colour axis exactly: every float32 equal bit for bit, on L*a*b*-like values and on tiny and huge ones."""
    rng = np.random.default_rng(3)
    for scale in (1e-3, 1.0, 60.0, 1e4):
        lab = (rng.standard_normal((300, 400, 3)) * scale).astype(np.float32)
        centre = np.median(lab.reshape(-1, 3)[:500], axis=0)
        want = np.linalg.norm(lab - centre, axis=2)
        got = roads._colour_distance(np.ascontiguousarray(lab.reshape(-1, 3).T), centre).reshape(want.shape)
        assert got.dtype == want.dtype == np.float32
        assert np.array_equal(got.view(np.uint32), want.view(np.uint32))


def test_median_gradient_is_numpys_median():
    """The edge bars' median gradient read off a histogram (uint8 channels) is ``np.median`` exactly, odd and
    even pixel counts, flat and busy channels; other dtypes go through ``np.median`` itself."""
    rng = np.random.default_rng(5)
    for k in range(60):
        h, w = (int(v) for v in rng.integers(1, 50, 2))
        ch = rng.integers(0, 256, (h, w)).astype(np.uint8) if k % 2 else (rng.integers(0, 3, (h, w)) * 90).astype(np.uint8)
        grad = np.abs(cv2.Sobel(ch, cv2.CV_32F, 1, 0, ksize=3)) + np.abs(cv2.Sobel(ch, cv2.CV_32F, 0, 1, ksize=3))
        assert roads._median_gradient(grad, exact_integers=True) == float(np.median(grad))
    odd = rng.random((7, 9)).astype(np.float32)
    assert roads._median_gradient(odd, exact_integers=False) == float(np.median(odd))


def test_dilate_disc_is_cv2_dilate():
    """The disc dilation over the mask's grown bounding box equals ``cv2.dilate`` over the whole image, pixel for
    pixel: sparse blobs, blobs at the border, an empty mask, a radius larger than the image."""
    rng = np.random.default_rng(9)
    for radius in (1, 4, 17, 90):
        for density in (0.0, 0.0005, 0.02):
            mask = rng.random((120, 150)) < density
            mask[rng.integers(0, 120), 149] = density > 0  # one on the border
            kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
            want = cv2.dilate(mask.astype(np.uint8), kernel)
            got = roads._dilate_disc(mask, radius)
            assert got.dtype == np.uint8 and np.array_equal(got, want), (radius, density)
            stamped = roads._stamp(mask.astype(np.uint8), kernel, radius)  # both paths, whichever is cheaper
            assert np.array_equal(stamped, want), (radius, density)


def test_the_heads_road_group_frees_a_leftover_where_it_is_sure_but_never_a_car_a_named_object_or_elsewhere(monkeypatch):
    monkeypatch.setattr(roads, "HEAD_ROAD_AT", 0.8)
    mpp = 0.25
    shape = (200, 240)
    image = _ground(shape, seed=3).clip(0, 255).astype(np.uint8)  # no strip geometry: only the head says road
    band = np.zeros(shape, bool)
    band[80:120, :] = True  # 10 m wide
    spill = np.zeros(shape, bool)
    spill[60:140, :] = True
    car = np.zeros(shape, bool)
    car[95:102, 100:118] = True  # 1.75 x 4.5 m on the road, inside the leftover
    truck = np.zeros(shape, bool)
    truck[85:95, 160:200] = True
    smap = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp,
                       objects=[_obj("obstacle_1", "obstacle", spill & ~car, leftover=True),
                                _obj("obstacle_2", "obstacle", car, leftover=True),
                                _obj("vehicle_1", "vehicle", truck)])
    p_road = np.where(band, 0.9, 0.1).astype(np.float32)
    p_obs = np.where(band, 0.05, 0.6).astype(np.float32)
    out = roads.free_roads_and_pads(smap, image, mpp, p_obstacle=p_obs, p_road=p_road)
    occ = _occupied(out, shape)
    assert occ[band & ~car & ~truck].mean() <= 0.05  # the road is won back
    assert occ[car].all() and occ[truck].all()  # a car-sized piece and a named object stay
    assert occ[spill & ~band].all()  # nothing beyond the head's road
    assert not (occ & ~_occupied(smap, shape)).any()
    # the learned cue's sure cells are never freed, whatever the road group says
    sure = roads.free_roads_and_pads(smap, image, mpp, p_obstacle=np.full(shape, roads.SURE_OBSTACLE, np.float32),
                                     p_road=p_road)
    assert _occupied(sure, shape)[band].all()
    # off (None): geometry only, and this ground has none
    monkeypatch.setattr(roads, "HEAD_ROAD_AT", None)
    assert _occupied(roads.free_roads_and_pads(smap, image, mpp, p_obstacle=p_obs, p_road=p_road), shape)[band].all()


def test_a_helipad_sized_pad_at_a_home_is_found_at_a_larger_scale_and_cut_out_of_a_leftover():
    mpp = 1.0
    shape = (120, 120)
    image = _ground(shape, seed=7)
    pad = np.zeros(shape, bool)
    pad[53:67, 53:67] = True  # a 14 m pad (14 px)
    image[pad] = (205, 205, 200)
    image[58:62, 57:63] = (235, 200, 40)
    image = image.clip(0, 255).astype(np.uint8)
    home = (60.0, 60.0)
    assert roads.pad_region(image, mpp, home) is not None  # the larger scales are tried by default
    found = roads.pad_region(image, mpp, home)
    assert found[pad].mean() >= 0.9 and found.sum() <= 2.0 * pad.sum()
    plain = _ground(shape, seed=7).clip(0, 255).astype(np.uint8)
    assert roads.pad_region(plain, mpp, home) is None
    blob = np.zeros(shape, bool)
    blob[30:90, 30:90] = True  # 60 x 60 m: far larger than the home-pad rule clears
    smap = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=mpp,
                       objects=[_obj("obstacle_1", "obstacle", blob, leftover=True)])
    out = roads.free_roads_and_pads(smap, image, mpp, [home], p_obstacle=np.zeros(shape, np.float32))
    occ = _occupied(out, shape)
    assert not occ[pad].any()
    assert occ[blob & ~cv2.dilate(found.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)].all()


def test_the_heads_road_group_is_read_on_other_looks_only():
    m = np.ones((4, 4), bool)
    own = SemanticMap(image_size=(4, 4), meters_per_pixel=1.0,
                      objects=[_obj("a", "obstacle", m, pretrained_cue=True, cue_route="render")])
    other = SemanticMap(image_size=(4, 4), meters_per_pixel=1.0,
                        objects=[_obj("a", "obstacle", m, pretrained_cue=True, cue_route="render_other")])
    assert not roads.head_road_applies("render", own)
    assert not roads.head_road_applies("render", SemanticMap(image_size=(4, 4), meters_per_pixel=1.0, objects=[]))
    assert roads.head_road_applies("render", other)
    assert roads.head_road_applies("synthetic", own) and roads.head_road_applies("photo", own)
