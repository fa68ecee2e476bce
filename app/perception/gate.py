"""The render / photograph gate: which pixel model reads an image.

The default pixel classifier was fitted to the project's own renders and reads photographs inside out;
the photo model (:mod:`app.perception.photo`) learned from real imagery. A tiny committed logistic
model on global image statistics (flat areas, colour count, noise and gradient spectrum, saturation)
says how much an image looks like one of the project's renders. Images it is not sure about go to the
photo model: its outputs are calibrated and its unsure cells are uncertain, never free.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from app.perception.mlp import PixelMLP

GATE_WEIGHTS = Path(__file__).with_name("data") / "photo_gate.npz"
#: the image is read as one of the project's renders when the gate's render probability is at least this
RENDER_THRESHOLD = 0.5


def gate_features(image_rgb: np.ndarray) -> np.ndarray:
    """(12,) statistics of an image that tell a synthetic render from a photograph, independent of size."""
    rows, cols = image_rgb.shape[:2]
    side = min(rows, cols, 256)
    r0, c0 = (rows - side) // 2, (cols - side) // 2
    crop = image_rgb[r0 : r0 + side, c0 : c0 + side].astype(np.float32)
    grey = crop.mean(axis=2)
    local = cv2.blur(grey * grey, (3, 3)) - cv2.blur(grey, (3, 3)) ** 2
    std = np.sqrt(np.maximum(local, 0))
    q = (crop // 8).astype(np.int32)
    codes = q[..., 0] * 1024 + q[..., 1] * 32 + q[..., 2]
    unique = np.unique(codes).size / codes.size
    lap = cv2.Laplacian(grey, cv2.CV_32F)
    lap_abs = np.abs(lap)
    small = cv2.resize(grey, (max(side // 4, 2),) * 2, interpolation=cv2.INTER_AREA)
    fine_energy = float(np.mean(lap_abs))
    coarse_energy = float(np.mean(np.abs(cv2.Laplacian(small, cv2.CV_32F)))) + 1e-3
    hsv = cv2.cvtColor(crop / 255.0, cv2.COLOR_RGB2HSV)
    kurt = float(np.mean(lap**4) / (np.mean(lap**2) ** 2 + 1e-6))
    hist = np.bincount(codes.ravel(), minlength=32768).astype(np.float64) / codes.size
    entropy = float(-(hist[hist > 0] * np.log(hist[hist > 0])).sum())
    return np.array([
        np.mean(std < 0.5), np.mean(std < 2.0), np.mean(std < 5.0), unique, np.log1p(fine_energy),
        np.log(fine_energy + 1e-3) - np.log(coarse_energy), np.median(hsv[..., 1]), np.std(hsv[..., 1]),
        np.log1p(kurt), entropy / 10, np.mean(np.abs(np.diff(grey, axis=1)) == 0), np.std(grey) / 64,
    ], np.float32)


class Gate:
    """P(render) of an image from the committed gate model; every image is a photo without the model."""

    def __init__(self, weights: Path = GATE_WEIGHTS, threshold: float = RENDER_THRESHOLD) -> None:
        self.model = PixelMLP.load(weights) if weights.is_file() else None
        self.threshold = threshold

    def render_probability(self, image_rgb: np.ndarray) -> float:
        if self.model is None:
            return 0.0
        p = self.model.probabilities(gate_features(image_rgb)[None, :])[0]
        return float(p[self.model.classes.index("render")])

    def is_render(self, image_rgb: np.ndarray) -> bool:
        return self.render_probability(image_rgb) >= self.threshold
