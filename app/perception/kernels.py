"""Disc structuring elements sized in metres (session 10: the one place a disc kernel is spelt out).

A disc of radius ``r`` px is OpenCV's elliptic element ``2 r + 1`` px wide; a radius in metres becomes
``max(round(radius_m / meters_per_pixel), minimum)`` px (Python's ``round``, halves to even), so that a feature
sized in metres keeps its size at any ground resolution.
"""

from __future__ import annotations

import cv2
import numpy as np


def radius_px(radius_m: float, meters_per_pixel: float, minimum: int = 1) -> int:
    """``radius_m`` in whole pixels at ``meters_per_pixel``, rounded, at least ``minimum``."""
    return max(int(round(radius_m / meters_per_pixel)), minimum)


def disc(radius: int) -> np.ndarray:
    """The elliptic structuring element of radius ``radius`` px (``2 radius + 1`` square; 0: one pixel)."""
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)


def disc_m(radius_m: float, meters_per_pixel: float, minimum: int = 1) -> np.ndarray:
    """The disc of radius ``radius_m`` metres at ``meters_per_pixel`` (:func:`radius_px`, at least ``minimum`` px)."""
    return disc(radius_px(radius_m, meters_per_pixel, minimum))
