"""The shared disc kernel (app.perception.kernels): the element each caller spelt out before session 10."""

import cv2
import numpy as np
import pytest

from app.perception.kernels import disc, disc_m, radius_px


@pytest.mark.parametrize("radius", [0, 1, 2, 5, 17])
def test_disc_is_opencvs_ellipse(radius):
    kernel = disc(radius)
    assert kernel.shape == (2 * radius + 1,) * 2
    assert np.array_equal(kernel, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1)))
    assert kernel[radius].all() and kernel[:, radius].all()  # a full row and column through the centre
    if radius >= 2:
        assert not kernel[0, 0]  # a disc, not a square


def test_radius_in_metres_rounds_and_floors():
    assert radius_px(2.0, 0.27) == 7  # 7.41
    assert radius_px(2.0, 0.8) == 2  # 2.5: halves to even, as round() did at every caller
    assert radius_px(0.1, 1.0) == 1  # at least one pixel by default
    assert radius_px(0.1, 1.0, minimum=0) == 0
    assert np.array_equal(disc_m(3.0, 0.5), disc(6))
    assert disc_m(0.1, 2.0).shape == (3, 3)
