"""The bounded frozen-model cut (session 9, issue 13's speed): a big leftover crop is not cut but bounded, and the
bound only ever adds obstacle pixels to what GrabCut itself gives."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from app.perception import boundaries
from app.perception.boundaries import band_labels, frozen_cut_bounds, learn_models, refine_boundaries
from app.perception.instances import Instance


def _scattered(seed: int, size: int = 360) -> tuple[np.ndarray, np.ndarray]:
    """An outdoor-like image (textured ground, blobs of other colours, some of them faint) and a noisy mask of
    the blobs: haloed, short of some, with specks, as a leftover is."""
    rng = np.random.default_rng(seed)
    image = np.empty((size, size, 3), np.float32)
    image[:] = rng.uniform(90, 170, 3)
    image += cv2.GaussianBlur(rng.normal(0, 25, (size, size, 3)).astype(np.float32), (0, 0), 2)
    truth = np.zeros((size, size), np.uint8)
    for _ in range(40):
        (x, y), r = (int(v) for v in rng.integers(10, size - 10, 2)), int(rng.integers(3, 14))
        colour = image[y, x] + rng.normal(0, 50 if rng.random() < 0.6 else 12, 3)
        cv2.circle(image, (x, y), r, tuple(float(c) for c in colour), -1)
        cv2.circle(truth, (x, y), r, 1, -1)
    image = np.clip(image + rng.normal(0, 6, image.shape), 0, 255).astype(np.uint8)
    mask = cv2.dilate(truth, np.ones((3, 3), np.uint8)) if seed % 2 else cv2.erode(truth, np.ones((3, 3), np.uint8))
    mask |= (rng.random(mask.shape) < 0.002).astype(np.uint8)
    return image, mask


@pytest.mark.parametrize("seed", range(6))
def test_grabcuts_foreground_lies_between_the_bounds(seed):
    image, mask = _scattered(seed)
    inst = Instance.from_full_mask("obstacle", mask > 0, 0.5)
    models = learn_models(image, inst, 1, 8)
    assert models is not None
    for band in (1, 2):
        labels = band_labels(mask, band)
        surely, maybe = frozen_cut_bounds(image, labels.copy(), models)
        boundaries._grab_cut(image, labels, None, models[0].copy(), models[1].copy(), 1, cv2.GC_EVAL_FREEZE_MODEL)
        fg = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
        assert not (surely & ~fg).any(), "a pixel proven foreground that the cut put on the background"
        assert not (fg & ~maybe).any(), "a pixel the cut put on the foreground that the bound ruled out"
        probable = (band_labels(mask, band) == cv2.GC_PR_FGD) | (band_labels(mask, band) == cv2.GC_PR_BGD)
        decided = (surely | ~maybe) & probable
        assert decided.sum() > 0.2 * probable.sum()  # the bound decides a real share of the band, not nothing


def _sprawling(seed: int, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Patches of another colour over half the image, all within a few pixels of each other (one crop, as the
    leftover of a busy scene), and a mask of them a pixel off here and there."""
    rng = np.random.default_rng(seed)
    field = cv2.GaussianBlur(rng.normal(0, 1, (size, size)).astype(np.float32), (0, 0), 6)
    truth = field > 0
    truth[:, :40] = False
    truth[100:110, 10:20] = True  # a part of its own: the leftover is scattered, cut with frozen colour models
    image = np.where(truth[..., None], rng.uniform(60, 120, 3), rng.uniform(120, 200, 3)).astype(np.float32)
    image = np.clip(image + rng.normal(0, 14, image.shape), 0, 255).astype(np.uint8)
    mask = cv2.dilate(truth.astype(np.uint8), np.ones((3, 3), np.uint8))  # a pixel of halo
    mask[rng.random(mask.shape) < 0.01] = 0  # and pinholes
    return image, mask


def test_a_bounded_leftover_keeps_every_pixel_the_cut_keeps(monkeypatch):
    """refine_boundaries with ``bound`` on a sprawling leftover whose crop is over BOUND_PX: the bounded result
    contains the cut's (without ``bound``), is not just the whole reach of the band, and its extras say where."""
    image, mask = _sprawling(7, 420)
    inst = Instance.from_full_mask("obstacle", mask > 0, 0.5)
    assert inst.mask.size > boundaries.BOUND_PX
    mpp = 0.25  # band 1 px: the crop cannot be cut at a reduced scale
    calls = []
    bound = boundaries.frozen_cut_bounds
    monkeypatch.setattr(boundaries, "frozen_cut_bounds", lambda *a: calls.append(a[1].size) or bound(*a))
    extras = np.zeros(image.shape[:2], bool)
    (bounded,) = refine_boundaries([inst], image, mpp, bound=True, extras=extras)
    assert calls and max(calls) > boundaries.BOUND_PX  # the big crop was bounded
    (exact,) = refine_boundaries([inst], image, mpp)  # without bound: cut
    assert max(calls) == calls[0] and len(calls) == 1
    shape = image.shape[:2]
    a, b = bounded.full_mask(shape), exact.full_mask(shape)
    assert not (b & ~a).any()
    reach = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))) > 0
    assert a.sum() < reach.sum() and (a != b).any()
    # the extras cover every pixel the bounded result holds beyond the cut's, and only pixels it holds
    assert not ((a & ~b) & ~extras).any() and not (extras & ~a).any()


def test_the_cue_reads_a_bounded_map_with_its_extras_and_roof_buildings_passable():
    """passable_side: every cell the cut's own map could leave passable is passable for the cue (the extras, and
    the roof cue's buildings, which depend on what the leftover holds); every other object still holds its cells."""
    from app.domain.grid import OCCUPIED
    from app.perception.classical import passable_side
    from app.perception.instances import to_semantic_map

    shape = (40, 50)
    leftover, roof, car = (np.zeros(shape, bool) for _ in range(3))
    leftover[5:20, 5:30] = True
    roof[25:35, 30:45] = True
    car[25:30, 5:10] = True
    insts = [Instance.from_full_mask("obstacle", leftover, 0.4), Instance.from_full_mask("building", roof, 0.5),
             Instance.from_full_mask("vehicle", car, 0.9)]
    insts[1].attributes["roof_cue"] = True
    smap = to_semantic_map(insts, shape=shape, meters_per_pixel=0.25)
    extras = np.zeros(shape, bool)
    extras[5:8, 5:30] = True  # the bound's undecided rim of the leftover
    cells = passable_side(smap, extras, 0.25)
    assert (cells[extras] < OCCUPIED).all() and (cells[roof] < OCCUPIED).all()
    assert (cells[leftover & ~extras] >= OCCUPIED).all() and (cells[car] >= OCCUPIED).all()
