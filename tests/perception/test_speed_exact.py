"""Session 8's speed work keeps the maps bit for bit: each faster stage against the computation it replaced."""

from __future__ import annotations

import numpy as np

from app.perception.photo import superpixels
from app.perception.regions import SHORT_SEGMENT, segment_sums


def test_segment_sums_are_reduceats_sums_bit_for_bit():
    """Short segments (every length up to the reduceat fallback, the pieces' case) and long ones, values over
    twelve orders of magnitude, rows gathered in any order: the same float64 sums and sums of squares."""
    rng = np.random.default_rng(8)
    for trial in range(12):
        top = SHORT_SEGMENT + 40 if trial % 3 else 9000
        lengths = rng.integers(1, top, int(rng.integers(1, 300)))
        lengths[: min(len(lengths), 20)] = np.arange(1, min(len(lengths), 20) + 1)  # 1..20: both branches
        starts = np.r_[0, np.cumsum(lengths)[:-1]]
        n = int(lengths.sum())
        source = (rng.standard_normal((n + 30, 6)) * 10 ** rng.uniform(-6, 6, (n + 30, 6))).astype(np.float32)
        rows = rng.permutation(n + 30)[:n]
        sums, squares = segment_sums(source, rows, starts, square=True)
        values = source[rows].astype(np.float64)
        assert np.array_equal(sums, np.add.reduceat(values, starts, axis=0))
        assert np.array_equal(squares, np.add.reduceat(values**2, starts, axis=0))
        assert np.array_equal(segment_sums(source, rows, starts), sums)


def test_superpixel_seeds_stay_inside_the_image():
    """A float step whose arange overshoots the image by a rounding error (1194 rows at this step put a seed
    on row 1194) used to raise IndexError on the photo route (found forcing the warehouse through it)."""
    step = 4.785571142284569
    assert np.arange(step / 2, 1194, step).astype(int).max() == 1194  # the overshoot itself
    image = np.full((1194, 40, 3), 120, np.uint8)
    image[:, 20:] = 200
    labels, n = superpixels(image, meters_per_pixel=1.0, size_m=step)
    assert labels.shape == (1194, 40)
    assert labels.min() >= 0 and labels.max() < n
    seeds_down = np.arange(step / 2, 1194, step).astype(int).size - 1  # the seed row off the image is dropped
    assert n == seeds_down * np.arange(step / 2, 40, step).astype(int).size
