"""The classical segmenter's safety post-processing: filled holes, the leftover obstacle, shape priors,
and the MLP's folded standardisation. Tiny synthetic arrays, no rendering."""

from __future__ import annotations

import numpy as np

from app.domain.ontology import Planning, planning_of
from app.perception.classical import (
    LEFTOVER_LABEL,
    ClassicalSegmenter,
    fill_holes,
    relabel_small_vegetation,
)
from app.perception.instances import Instance
from app.perception.mlp import PixelMLP, train_mlp

MPP = 0.1


def square(label: str, x0: int, y0: int, x1: int, y1: int, shape=(60, 60)) -> Instance:
    mask = np.zeros(shape, bool)
    mask[y0:y1, x0:x1] = True
    return Instance.from_full_mask(label, mask, 0.9)


def test_fill_holes_closes_enclosed_gaps_only():
    """A roof with a chimney-sized hole becomes solid; a notch open to the border stays open."""
    mask = np.zeros((20, 20), bool)
    mask[2:18, 2:18] = True
    mask[8:11, 8:11] = False  # enclosed hole
    mask[2:6, 9:11] = False  # notch reaching the crop's edge
    out = fill_holes(mask)
    assert out[8:11, 8:11].all() and not out[2:6, 9:11].any() and out.dtype == mask.dtype


def test_leftover_covers_confident_obstacle_pixels_no_instance_kept():
    """Obstacle mass in two places; one is a kept building, the other becomes the leftover obstacle
    (occupied for Phi), and specks below the minimum area are dropped."""
    seg = ClassicalSegmenter()
    prob = np.zeros((60, 60), np.float32)
    prob[5:20, 5:20] = 0.9  # covered by the kept building
    prob[30:50, 30:45] = 0.8  # dropped by the per-class decision
    prob[2, 55] = 0.99  # a single-pixel speck
    kept = [square("building", 5, 5, 20, 20)]
    out = seg.leftover(prob, kept, MPP, 1.0, prob.shape)
    assert len(out) == 1 and out[0].label == LEFTOVER_LABEL and out[0].attributes["leftover"] is True
    assert out[0].bbox == (30, 30, 45, 50) and planning_of(out[0].label) is Planning.occupied
    assert seg.leftover(np.zeros((60, 60), np.float32), kept, MPP, 1.0, (60, 60)) == []


def test_small_vegetation_is_a_tree_and_large_stays_vegetation():
    small = relabel_small_vegetation(square("vegetation", 0, 0, 50, 50), MPP)  # 25 m^2
    large = relabel_small_vegetation(square("vegetation", 0, 0, 100, 100, shape=(100, 100)), 1.0)  # 1e4 m^2
    assert small.label == "tree" and small.attributes["relabelled_from"] == "vegetation"
    assert large.label == "vegetation"


def test_folded_standardisation_matches_the_reference_logits():
    rng = np.random.default_rng(0)
    x = rng.normal(3.0, 2.0, (400, 5)).astype(np.float32)
    y = (x[:, 0] > 3).astype(np.int64)
    model: PixelMLP = train_mlp(x, y, ["a", "b"], hidden=(8,), epochs=2)
    z = model.logits(x)
    ref = np.exp(z - z.max(axis=1, keepdims=True))
    ref /= ref.sum(axis=1, keepdims=True)
    assert np.allclose(model.probabilities(x, batch=128), ref, atol=1e-5)
