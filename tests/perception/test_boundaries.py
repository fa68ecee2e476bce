"""Boundary refinement: halos come off obstacle masks, obstacle pixels never do, piles fill to their hull."""

from __future__ import annotations

import cv2
import numpy as np

from app.perception.boundaries import BAND_M, band_labels, cut, pile_hull, refine_boundaries, tiles
from app.perception.instances import Instance

MPP = 0.02  # indoor resolution: the band is 7 px


def _floor(rows: int = 200, cols: int = 200, seed: int = 0) -> np.ndarray:
    """A beige floor with a little noise."""
    rng = np.random.default_rng(seed)
    image = np.empty((rows, cols, 3), np.float32)
    image[:] = (190, 180, 160)
    image += rng.normal(0, 4, image.shape)
    return np.clip(image, 0, 255).astype(np.uint8)


def _haloed(x0: int, y0: int, x1: int, y1: int, halo: int, label: str = "table") -> Instance:
    return Instance(label, np.ones((y1 - y0 + 2 * halo, x1 - x0 + 2 * halo), bool), x0 - halo, y0 - halo, 0.8)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def test_halo_comes_off_and_every_object_pixel_stays():
    image = _floor()
    image[60:120, 70:150] = (120, 70, 40)  # a brown table
    truth = np.zeros(image.shape[:2], bool)
    truth[60:120, 70:150] = True
    haloed = _haloed(70, 60, 150, 120, halo=6)  # 0.12 m of floor all round, as the pixel classifier leaves it
    (snapped,) = refine_boundaries([haloed], image, MPP)
    mask = snapped.full_mask(image.shape[:2])
    assert _iou(mask, truth) > 0.95 > _iou(haloed.full_mask(image.shape[:2]), truth)
    assert mask[truth].all()
    assert snapped.attributes["snapped"] is True


def test_a_boundary_moves_at_most_the_band():
    """A halo wider than the band loses the band and no more; a mask short of its object grows back."""
    image = _floor()
    image[60:140, 60:140] = (60, 60, 70)
    band = int(round(BAND_M / MPP))
    (shrunk,) = refine_boundaries([_haloed(60, 60, 140, 140, halo=band + 4)], image, MPP)
    x0, y0, x1, y1 = shrunk.bbox
    assert 60 - band - 4 < x0 <= 60 - 4 and 140 + 4 <= x1 < 140 + band + 4 and x0 == y0 and x1 == y1
    (grown,) = refine_boundaries([_haloed(63, 63, 137, 137, halo=0)], image, MPP)
    assert grown.bbox == (60, 60, 140, 140)


def test_only_surface_coloured_pixels_leave_a_mask():
    """A mask that covers a red box and, beside it, a grey slab: whatever the colour models say, the
    slab is not floor-coloured, so it stays occupied."""
    image = _floor()
    image[60:120, 60:100] = (200, 30, 30)
    image[60:120, 100:104] = (90, 90, 95)  # a thin slab along the box
    mask = Instance("vehicle", np.ones((60, 44), bool), 60, 60, 0.8)
    (snapped,) = refine_boundaries([mask], image, MPP)
    full = snapped.full_mask(image.shape[:2])
    assert full[60:120, 60:104].all()


def test_free_classes_are_left_alone():
    image = _floor()
    road = _haloed(20, 20, 180, 60, halo=5, label="road")
    (out,) = refine_boundaries([road], image, MPP)
    assert out is road


def test_debris_pile_fills_to_the_hull_of_its_fragments():
    mask = np.zeros((40, 60), bool)
    mask[5:15, 5:15] = True
    mask[25:35, 45:55] = True
    pile = pile_hull(Instance("debris", mask, 10, 10, 0.7))
    assert pile.mask[mask].all() and pile.mask[20, 30]  # the floor between the fragments is inside
    assert pile.attributes["hull"] is True


def test_scattered_leftover_is_cut_piecewise_and_keeps_its_obstacles():
    """A leftover made of a diagonal chain of small dark blobs, each with a halo: cut in tiles and
    clusters, every blob pixel stays and most of the halo goes."""
    image = _floor(300, 300)
    truth = np.zeros(image.shape[:2], bool)
    haloed = np.zeros_like(truth)
    for k in range(7):
        y = x = 20 + 38 * k
        image[y : y + 18, x : x + 18] = (70, 65, 60)
        truth[y : y + 18, x : x + 18] = True
        haloed[y - 5 : y + 23, x - 5 : x + 23] = True
    leftover = Instance.from_full_mask("obstacle", haloed, 0.4)
    assert len(tiles(leftover, 64)) > 1  # the chain's box is mostly empty
    (snapped,) = refine_boundaries([leftover], image, MPP)
    mask = snapped.full_mask(image.shape[:2])
    assert mask[truth].all()
    assert _iou(mask, truth) > 0.9 > _iou(haloed, truth)


def test_smoke_grows_by_its_margin_and_stays_on_the_image():
    from app.perception.boundaries import MARGINS_M

    image = _floor()
    plume = Instance("smoke", np.ones((40, 40), bool), 0, 80, 0.6)  # against the left border
    (grown,) = refine_boundaries([plume], image, MPP)
    margin = int(round(MARGINS_M["smoke"] / MPP))
    assert grown.bbox == (0, 80 - margin, 40 + margin, 120 + margin)
    assert grown.full_mask(image.shape[:2])[80:120, 0:40].all()
    assert grown.attributes["margin_m"] == MARGINS_M["smoke"]


def test_a_large_mask_is_cut_at_a_reduced_scale_with_the_same_result():
    """A 480x480 px table (its crop over MAX_CUT_PX): the halo still comes off, every table pixel stays."""
    from app.perception.boundaries import MAX_CUT_PX

    image = _floor(600, 600)
    image[60:540, 60:540] = (120, 70, 40)
    truth = np.zeros(image.shape[:2], bool)
    truth[60:540, 60:540] = True
    haloed = _haloed(60, 60, 540, 540, halo=6)
    assert haloed.mask.size > MAX_CUT_PX
    (snapped,) = refine_boundaries([haloed], image, MPP)
    mask = snapped.full_mask(image.shape[:2])
    assert mask[truth].all() and _iou(mask, truth) > 0.98


def test_a_cut_is_a_function_of_its_inputs_not_of_opencvs_random_state():
    """GrabCut's colour models start from k-means on OpenCV's per-thread random state: the raw call gives other
    masks after other draws (checked here, so that the test has teeth); ``cut`` seeds it first and does not."""
    rng = np.random.default_rng(3)
    image = rng.integers(0, 255, (80, 80, 3)).astype(np.uint8)
    image[20:60, 20:60] = (image[20:60, 20:60] // 2 + 100).astype(np.uint8)
    mask = np.zeros((80, 80), np.uint8)
    mask[22:58, 18:62] = 1
    raw, seeded = [], []
    for draw in (1, 2, 3):
        cv2.setRNGSeed(draw)
        labels = band_labels(mask, 4)
        cv2.grabCut(image, labels, None, np.zeros((1, 65)), np.zeros((1, 65)), 1, cv2.GC_INIT_WITH_MASK)
        raw.append(labels.copy())
        cv2.setRNGSeed(draw)
        seeded.append(cut(image, mask, 4))
    assert any((r != raw[0]).any() for r in raw[1:])
    assert all((s == seeded[0]).all() for s in seeded[1:])
