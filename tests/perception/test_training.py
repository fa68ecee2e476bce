"""Training never sees the held-out renders: style seeds and random-layout seeds are disjoint."""

from __future__ import annotations

from tools.perception.training import HELDOUT_LAYOUT_SEEDS, HELDOUT_SEEDS, TRAIN_LAYOUT_SEEDS, TRAIN_SEEDS


def test_held_out_seeds_are_never_trained_on():
    trained = set(TRAIN_SEEDS) | set(TRAIN_LAYOUT_SEEDS)
    assert not trained & set(HELDOUT_SEEDS) and not trained & set(HELDOUT_LAYOUT_SEEDS)
