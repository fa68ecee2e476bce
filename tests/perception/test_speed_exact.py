"""Session 8's speed work keeps the maps bit for bit: each faster stage against the computation it replaced."""

from __future__ import annotations

import numpy as np

from app.perception.photo import superpixels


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
