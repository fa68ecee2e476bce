"""Height from cast shadows (issue 13): shadows are found by luminance dropping while the colour is kept, the
sun by which side of a shadow meets another surface, the caster on that side; the default only moves the
learned cue's unsure band with it, never a confident cell and never the route's own map."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from app.domain.grid import OCCUPIED
from app.perception import pretrained, shadows
from app.perception.occupancy import semantic_to_grid

MPP = 0.1
BOXES = ((100, 100, 150, 140), (250, 200, 290, 260), (80, 280, 120, 330), (300, 60, 340, 90))


def scene(azimuth_deg: float, *, rows: int = 400, cols: int = 400, factor: float = 0.45, seed: int = 0,
          roof=(205, 185, 170)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image, caster mask, shadow mask): grass with four flat-roofed boxes, each casting a 3-4 m shadow away
    from the sun (``azimuth_deg``: where the light comes from, 0 = +x, 90 = +y, as tools/scenes' styles)."""
    rng = np.random.default_rng(seed)
    img = np.full((rows, cols, 3), (90, 140, 60), np.float32) + rng.normal(0, 5, (rows, cols, 3))
    sun = np.array([math.cos(math.radians(azimuth_deg)), math.sin(math.radians(azimuth_deg))])
    shade = np.zeros((rows, cols), bool)
    yy, xx = np.mgrid[0:rows, 0:cols]
    casters = np.zeros((rows, cols), bool)
    for x0, y0, x1, y1 in BOXES:
        casters[y0 : y1 + 1, x0 : x1 + 1] = True
        for k in range(1, 36):  # the footprint swept away from the sun
            dx, dy = -sun * k
            shade |= (xx >= x0 + dx) & (xx <= x1 + dx) & (yy >= y0 + dy) & (yy <= y1 + dy)
    shade &= ~casters
    img[shade] *= factor
    img[casters] = roof
    return np.clip(img, 0, 255).astype(np.uint8), casters, shade


def angle_error(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("azimuth", [20.0, 135.0, 200.0, 300.0])
def test_the_sun_is_on_the_side_where_shadows_meet_their_casters(azimuth):
    image, casters, shade = scene(azimuth)
    found = shadows.cast_shadows(image, MPP)
    assert found.sun is not None and found.confidence >= shadows.MIN_CONFIDENCE
    assert angle_error(found.sun_azimuth_deg, azimuth) <= 30.0
    shape = image.shape[:2]
    shadow = found.at(shape, "shadow")
    hit = int((shadow & shade).sum())  # the work grid is 0.25 m: its edges blur the 0.1 m masks
    assert hit >= 0.6 * shade.sum() and hit >= 0.85 * shadow.sum()
    # the caster band lies on the boxes (the elevated objects; within half a metre: the shadow mask stops a
    # smoothing width short of its caster), the ground shadows on the drawn shadows
    caster, ground = found.at(shape, "caster"), found.at(shape, "ground")
    near = cv2.dilate(casters.astype(np.uint8), np.ones((11, 11), np.uint8)) > 0
    assert caster.any() and (caster & near).sum() >= 0.85 * caster.sum()
    assert (caster & casters).sum() >= 0.5 * caster.sum()
    assert ground.any() and (ground & shade).sum() >= 0.85 * ground.sum()


def test_a_dark_patch_that_changes_colour_is_no_shadow():
    image, _casters, shade = scene(135.0)
    # the same dark footprints, painted dark red instead of darkened grass: luminance drops, colour changes
    painted = image.copy()
    painted[shade] = (120, 30, 30)
    found = shadows.cast_shadows(painted, MPP)
    assert found.at(image.shape[:2], "shadow")[shade].mean() < 0.05
    assert found.sun is None


def test_nothing_is_read_without_shadows_or_at_satellite_scale():
    flat = np.full((200, 200, 3), (120, 130, 110), np.uint8)
    found = shadows.cast_shadows(flat, MPP)
    assert found.sun is None and not found.shadow.any() and not found.caster.any()
    image, _c, _s = scene(135.0)
    coarse = shadows.cast_shadows(image, shadows.MAX_MPP * 2)
    assert coarse.sun is None and not coarse.shadow.any()
    p = np.full(image.shape[:2], 0.6, np.float32)
    same, moved = shadows.adjust_obstacle_probability(p, coarse, 0.8, 0.5)
    assert same is p and moved == {"raised": 0, "lowered": 0}


def test_the_cue_is_deterministic():
    image, _c, _s = scene(200.0, seed=3)
    a, b = shadows.cast_shadows(image, MPP), shadows.cast_shadows(image.copy(), MPP)
    assert a.sun == b.sun and np.array_equal(a.caster, b.caster) and np.array_equal(a.ground, b.ground)


def test_only_the_unsure_band_moves():
    image, _casters, _shade = scene(135.0)
    found = shadows.cast_shadows(image, MPP)
    shape = image.shape[:2]
    caster, ground = found.at(shape, "caster"), found.at(shape, "ground")
    rng = np.random.default_rng(1)
    p = rng.uniform(0.0, 1.0, shape).astype(np.float32)
    occupied_at, uncertain_at = 0.8, 0.6
    out, moved = shadows.adjust_obstacle_probability(p, found, occupied_at, uncertain_at)
    unsure = (p >= uncertain_at) & (p < occupied_at)
    changed = out != p
    assert not changed[~unsure].any()  # a confident pixel (either way) never moves
    assert np.all(out[unsure & caster] >= occupied_at)
    assert np.all(out[unsure & ground & ~caster] < uncertain_at)
    assert moved == {"raised": int((unsure & caster).sum()), "lowered": int((unsure & ground & ~caster).sum())}
    assert moved["raised"] > 0 and moved["lowered"] > 0
    # without lowering (the routes where the detector is not trusted to free cells) nothing goes down
    raised_only, counts = shadows.adjust_obstacle_probability(p, found, occupied_at, uncertain_at, lower=False)
    assert np.all(raised_only >= p) and counts == {"raised": moved["raised"], "lowered": 0}
    # the render route's occupied-only bars have no unsure band: nothing moves
    same, none = shadows.adjust_obstacle_probability(p, found, 0.95, None)
    assert same is p and none == {"raised": 0, "lowered": 0}


@pytest.fixture(scope="module")
def head():
    if not pretrained.HEAD_WEIGHTS.is_file():
        pytest.skip("the pretrained head is not committed")
    return pretrained.PretrainedHead()


def test_the_fusion_hook_never_frees_the_routes_map(head, monkeypatch):
    """Through PretrainedHead.fuse_route: the route's own occupied cells stay occupied, the cue's confident
    cells (P at or above the occupied bar) stay occupied, and the moves are reported on the cue's objects."""
    from app.domain.semantic import SemanticMap

    image, _casters, _shade = scene(135.0, rows=320, cols=360)
    shape = image.shape[:2]
    route_map = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=MPP, objects=[])
    monkeypatch.setattr(pretrained, "SHADOW_CUE", False)
    without = head.fuse_route(route_map, image, MPP, "synthetic")
    monkeypatch.setattr(pretrained, "SHADOW_CUE", True)
    with_cue = head.fuse_route(route_map, image, MPP, "synthetic")
    occ_at, _unc_at = pretrained.route_bars("synthetic")
    p = head.obstacle_map(image, MPP)
    before = semantic_to_grid(without, shape=shape, meters_per_pixel=MPP).cells >= OCCUPIED
    after = semantic_to_grid(with_cue, shape=shape, meters_per_pixel=MPP).cells >= OCCUPIED
    confident = before & (p >= occ_at)
    assert after[confident].all()
    marks = [{k: v for k, v in o.attributes.items() if k.startswith("shadow_")}
             for o in with_cue.objects if o.attributes.get(pretrained.CUE)]
    assert all(m == marks[0] for m in marks)
    if marks and marks[0]:
        assert set(marks[0]) <= {"shadow_raised_px", "shadow_lowered_px", "shadow_cleared_px"}
        # counts, as floats: an attribute is str | float | bool, and an int there warns when the map is saved
        assert all(isinstance(v, float) and v == int(v) >= 0 for v in marks[0].values())
    # the fused map is a valid map: it saves and loads back (session 10: the counts were a dict attribute)
    assert SemanticMap.model_validate(with_cue.model_dump(mode="json")) == with_cue


def _object(label: str, mask: np.ndarray, oid: str):
    from app.domain.masks import encode_rle
    from app.domain.semantic import SemanticObject

    ys, xs = np.nonzero(mask)
    return SemanticObject(id=oid, label=label, score=0.8, mask_rle=encode_rle(mask),
                          bbox=[int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1])


def test_ground_shadows_are_cut_from_a_crown_that_spills_into_them_but_never_a_person():
    from app.domain.semantic import SemanticMap

    image, casters, shade = scene(135.0)
    shape = image.shape[:2]
    found = shadows.cast_shadows(image, MPP)
    spill = casters | shade  # a land-cover model's "tree" over the box and its whole shadow
    person = np.zeros(shape, bool)
    person[215:225, 296:302] = True  # someone standing in the second box's shadow
    assert shade[person].all()
    route_map = SemanticMap(image_size=(shape[1], shape[0]), meters_per_pixel=MPP,
                            objects=[_object("tree", spill, "t1"), _object("person", person, "p1")])
    p = np.zeros(shape, np.float32)  # the learned cue sees no obstacle anywhere
    cleared, cut = shadows.clear_ground_shadows(route_map, found, p, 0.6, shape=shape, meters_per_pixel=MPP)
    grid = semantic_to_grid(cleared, shape=shape, meters_per_pixel=MPP).cells >= OCCUPIED
    assert cut > 0.3 * shade.sum()
    assert grid[casters].all()  # the elevated objects stay occupied
    assert grid[person].all()  # a person in the shade is never cut
    assert not grid[found.at(shape, "ground") & ~person].any()
    tree = next(o for o in cleared.objects if o.label == "tree")
    assert tree.attributes.get("shadow_cleared") is True
    # where the learned cue is at its uncertain bar or above, nothing is cut
    same, none = shadows.clear_ground_shadows(route_map, found, np.full(shape, 0.6, np.float32), 0.6,
                                              shape=shape, meters_per_pixel=MPP)
    assert none == 0 and same is route_map


def test_on_a_real_tile_the_ground_shadows_lie_beside_the_crowns():
    """NEON's development tile (YELL, 0.1 m/px, from the deepforest wheel; skipped where it is not unpacked):
    a sun direction is found, and the shadows it calls open ground fall on annotated crowns far less often than
    the crowns cover the tile."""
    from app.perception.realdata import crown_mask, neon_tiles

    tiles = [t for t in neon_tiles("dev") if t.name.startswith("2019_YELL")]
    if not tiles:
        pytest.skip("the deepforest wheel's NEON tiles are not unpacked here")
    tile = tiles[0]
    found = shadows.cast_shadows(tile.image, tile.meters_per_pixel)
    assert found.sun is not None
    shape = tile.image.shape[:2]
    crowns = crown_mask(tile.crowns, shape)
    ground = found.at(shape, "ground")
    assert ground.mean() > 0.02
    assert crowns[ground].mean() < 0.5 * crowns.mean()
