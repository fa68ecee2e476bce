"""The region stage: shape features of known masks, the committed classifier's classes, and safety:
an obstacle candidate the classifier rejects without confidence stays occupied (leftover obstacle)."""

from __future__ import annotations

import numpy as np
import pytest

from app.perception.classical import ClassicalSegmenter
from app.perception.instances import Instance
from app.perception.regions import (
    CLUTTER,
    FRAGMENT,
    LEFTOVER_CLASSES,
    REGION_WEIGHTS,
    RegionClassifier,
    geometry,
    region_features,
)
from tools.perception.training import HELDOUT_LAYOUT_SEEDS, HELDOUT_SEEDS, REGION_TRAIN_LAYOUT_SEEDS, REGION_TRAIN_SEEDS

needs_weights = pytest.mark.skipif(not REGION_WEIGHTS.is_file(), reason="region classifier not trained")


def test_geometry_of_a_filled_rectangle():
    """A 40x10 px rectangle at 0.1 m/px: 4 m^2, sides 4 m and 1 m, rectangular, solid, one part."""
    mask = np.ones((10, 40), bool)
    g = geometry(mask, 0.1)
    assert np.exp(g[0]) == pytest.approx(4.0, rel=0.01)
    assert g[3] == pytest.approx(0.25, abs=0.05)  # elongation short/long
    assert g[4] > 0.8 and g[5] > 0.8 and g[8] == 0


def test_region_seeds_are_disjoint_from_held_out():
    trained = set(REGION_TRAIN_SEEDS) | set(REGION_TRAIN_LAYOUT_SEEDS)
    assert not trained & set(HELDOUT_SEEDS) and not trained & set(HELDOUT_LAYOUT_SEEDS)


@needs_weights
def test_classifier_matches_the_pixel_model():
    seg = ClassicalSegmenter()
    regions = RegionClassifier()
    assert regions.classes[-2:] == [FRAGMENT, CLUTTER]
    assert regions.classes[:-2] == seg.model.classes[1:]
    k = len(seg.model.classes)
    feats = np.random.default_rng(0).random((30, 30, 34), dtype=np.float32)
    probs = np.full((30, 30, k - 1), 1.0 / k, np.float32)
    inst = Instance("box", np.ones((5, 5), bool), 10, 10, 0.8)
    x = region_features(inst, feats, probs, seg.model.classes[1:], meters_per_pixel=0.05, scale=1.0)
    assert x.shape == (regions.model.weights[0].shape[0],)


@needs_weights
def test_unconfident_rejection_of_an_obstacle_keeps_it_occupied(monkeypatch):
    seg = ClassicalSegmenter()
    names = seg.regions.classes
    row = np.zeros(len(names))
    row[names.index(FRAGMENT)] = 0.9
    monkeypatch.setattr(seg.regions, "probabilities", lambda x: np.tile(row, (len(x), 1)))
    k = len(seg.model.classes)
    feats = np.zeros((40, 40, 34), np.float32)
    probs = np.full((40, 40, k), 1.0 / k, np.float32)
    wall = Instance("wall", np.ones((3, 20), bool), 5, 5, 0.9)
    kept, folded = seg.classify_regions([wall], feats, probs, None, meters_per_pixel=0.05, scale=1.0)
    assert kept == [] and folded == [wall]
    left = seg.leftover(np.zeros((40, 40), np.float32), kept, 0.05, 1.0, (40, 40), folded)
    assert len(left) == 1 and left[0].area >= 40


@needs_weights
def test_leftover_classifier_drops_only_blobs_it_rejects(monkeypatch):
    """Two leftover blobs; the classifier calls the first free (dropped), the second an obstacle."""
    seg = ClassicalSegmenter()
    assert seg.leftover_model is not None and seg.leftover_model.classes == LEFTOVER_CLASSES

    def by_column(pieces, count, *args):
        cols = np.array([np.nonzero(pieces == k + 1)[1].mean() for k in range(count)])
        return np.where(cols < 30, 0.0, 0.9)

    monkeypatch.setattr(seg, "piece_obstacle_probability", by_column)
    k = len(seg.model.classes)
    prob = np.zeros((60, 60), np.float32)
    prob[5:20, 5:20] = 0.9
    prob[35:55, 35:55] = 0.9
    feats, probs = np.zeros((60, 60, 34), np.float32), np.full((60, 60, k), 1.0 / k, np.float32)
    out = seg.leftover(prob, [], 0.05, 1.0, (60, 60), feats=feats, probs=probs, work_mpp=0.05)
    assert len(out) == 1 and out[0].bbox[0] >= 30
