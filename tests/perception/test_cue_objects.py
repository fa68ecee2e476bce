"""Objects from the pretrained cue's class groups (app.perception.cue_objects)."""

from __future__ import annotations

import numpy as np

from app.domain.grid import OCCUPIED
from app.domain.semantic import SemanticMap
from app.perception import cue_objects as co
from app.perception.instances import Instance, to_semantic_map
from app.perception.occupancy import semantic_to_grid

GROUPS = ["ground", "road", "water", "low_vegetation", "tree", "building", "vehicle", "other_obstacle"]
MPP, CELL_M = 0.25, 2.0  # 8 px per cell


def _probs(rows: int, cols: int) -> np.ndarray:
    p = np.zeros((rows, cols, len(GROUPS)), np.float32)
    p[..., 0] = 1.0
    return p


def _set(p: np.ndarray, r0: int, r1: int, c0: int, c1: int, group: str, value: float = 0.95) -> None:
    p[r0:r1, c0:c1] = (1.0 - value) / (len(GROUPS) - 1)
    p[r0:r1, c0:c1, GROUPS.index(group)] = value


def _smooth_image(shape) -> np.ndarray:
    return np.full((*shape, 3), 120, np.uint8)


def test_a_confident_building_region_becomes_one_building_of_its_size():
    p = _probs(20, 20)
    _set(p, 5, 11, 5, 12, "building")  # 6 x 7 cells = 12 m x 14 m
    shape = (160, 160)
    insts = co.group_objects(p, GROUPS, CELL_M, np.zeros(shape, bool), MPP, image_rgb=_smooth_image(shape))
    assert [i.label for i in insts] == ["building"]
    area_m2 = insts[0].area * MPP**2
    assert 0.7 * 168 <= area_m2 <= 1.3 * 168
    x0, y0, x1, y1 = insts[0].bbox
    assert abs((x0 + x1) / 2 - 8.5 * 8) <= 8 and abs((y0 + y1) / 2 - 8 * 8) <= 8  # where the cells are
    assert insts[0].attributes[co.CUE] is True


def test_no_object_below_the_bar_too_small_too_large_or_held():
    shape = (160, 160)
    weak = _probs(20, 20)
    _set(weak, 5, 11, 5, 12, "building", value=0.4)
    assert co.group_objects(weak, GROUPS, CELL_M, np.zeros(shape, bool), MPP) == []
    small = _probs(20, 20)
    _set(small, 5, 7, 5, 7, "building")  # 16 m^2, under MIN_M2
    assert co.group_objects(small, GROUPS, CELL_M, np.zeros(shape, bool), MPP) == []
    lot = _probs(20, 20)
    _set(lot, 2, 18, 2, 18, "vehicle")  # 1024 m^2 of "vehicle": a car park, not one vehicle
    assert co.group_objects(lot, GROUPS, CELL_M, np.zeros(shape, bool), MPP) == []
    p = _probs(20, 20)
    _set(p, 5, 11, 5, 12, "building")
    held = np.zeros(shape, bool)
    held[40:88, 40:96] = True  # the route holds it as an object already
    assert co.group_objects(p, GROUPS, CELL_M, held, MPP) == []


def test_groups_that_name_no_one_object_make_none():
    shape = (160, 160)
    for group in ("ground", "road", "water", "low_vegetation", "other_obstacle"):
        p = _probs(20, 20)
        _set(p, 5, 11, 5, 12, group)
        assert co.group_objects(p, GROUPS, CELL_M, np.zeros(shape, bool), MPP) == []


def test_a_rough_building_region_is_not_a_roof():
    rng = np.random.default_rng(0)
    p = _probs(20, 20)
    _set(p, 5, 11, 5, 12, "building")
    shape = (160, 160)
    rubble = rng.integers(0, 255, (*shape, 3), dtype=np.uint8)
    assert co.group_objects(p, GROUPS, CELL_M, np.zeros(shape, bool), MPP, image_rgb=rubble) == []
    assert len(co.group_objects(p, GROUPS, CELL_M, np.zeros(shape, bool), MPP, image_rgb=_smooth_image(shape))) == 1


def test_touching_crowns_are_split():
    mask = np.zeros((60, 100), bool)
    yy, xx = np.mgrid[:60, :100]
    mask |= np.hypot(xx - 30, yy - 30) <= 18
    mask |= np.hypot(xx - 64, yy - 30) <= 18  # two 9 m crowns at 0.25 m/px, overlapping a little
    pieces = co.split_crowns(mask, MPP)
    assert len(pieces) == 2
    assert all(p.sum() > 0.3 * mask.sum() for p in pieces)
    assert not (pieces[0] & pieces[1]).any()


def _route_map(shape, label: str, box) -> SemanticMap:
    full = np.zeros(shape, bool)
    r0, r1, c0, c1 = box
    full[r0:r1, c0:c1] = True
    return to_semantic_map([Instance.from_full_mask(label, full, 0.9)], shape=shape, meters_per_pixel=MPP)


def test_an_unsupported_route_object_is_demoted_in_place_and_phi_is_unchanged():
    shape = (160, 160)
    smap = _route_map(shape, "vehicle", (40, 56, 40, 60))
    p = _probs(20, 20)  # the cue sees ground there: no vehicle
    out = co.demote_unsupported(smap, p, GROUPS, CELL_M, MPP)
    (obj,) = out.objects
    assert obj.id == smap.objects[0].id and obj.label == co.DEMOTED_LABEL
    assert obj.attributes["demoted_from"] == "vehicle"
    before = semantic_to_grid(smap, shape=shape, meters_per_pixel=MPP).cells
    after = semantic_to_grid(out, shape=shape, meters_per_pixel=MPP).cells
    assert (before == after).all()
    _set(p, 5, 7, 5, 7, "vehicle")  # now the cue supports it
    assert co.demote_unsupported(smap, p, GROUPS, CELL_M, MPP).objects[0].label == "vehicle"


def test_added_objects_only_add_obstacles_and_skip_our_own_renders():
    shape = (160, 160)
    smap = _route_map(shape, "vehicle", (120, 136, 120, 140))
    p = _probs(20, 20)
    _set(p, 5, 11, 5, 12, "building")
    _set(p, 15, 17, 15, 18, "vehicle")
    out = co.add_group_objects(smap, p, GROUPS, CELL_M, meters_per_pixel=MPP, key="synthetic",
                               image_rgb=_smooth_image(shape))
    before = semantic_to_grid(smap, shape=shape, meters_per_pixel=MPP).cells
    after = semantic_to_grid(out, shape=shape, meters_per_pixel=MPP).cells
    assert (after >= before).all() and (after[64, 68] >= OCCUPIED)
    assert {o.id for o in smap.objects} <= {o.id for o in out.objects}
    assert [o.label for o in out.objects if o.source == co.SOURCE] == ["building"]
    assert all(o.id.startswith("cue_") for o in out.objects if o.attributes.get(co.CUE) is True)
    # the project's own renders (trusted render route) keep the route's map as it is
    assert co.add_group_objects(smap, p, GROUPS, CELL_M, meters_per_pixel=MPP, key="render") is smap


def test_the_class_named_figure_leaves_class_less_regions_out():
    from app.domain.semantic import SemanticObject
    from app.perception.evaluation import named_detection_rates, score_scene

    def obj(i, label, box):
        return SemanticObject(id=f"o{i}", label=label, bbox=box)

    truth = SemanticMap(image_size=(100, 100), meters_per_pixel=0.5,
                        objects=[obj(0, "vehicle", (10, 10, 20, 20)), obj(1, "tree", (50, 50, 70, 70))])
    pred = SemanticMap(image_size=(100, 100), meters_per_pixel=0.5,
                       objects=[obj(0, "vehicle", (10, 10, 20, 21)), obj(1, co.DEMOTED_LABEL, (80, 80, 90, 90))])
    named = named_detection_rates(pred, truth)
    table = score_scene(pred, truth, shape=(100, 100), meters_per_pixel=0.5)
    assert table.precision == 0.5 and named["precision"] == 1.0  # Table I counts the class-less region
    assert named["recall"] == table.recall == 0.5
    assert abs(named["f1"] - 2 / 3) < 1e-9
