"""The render / photograph gate: which pixel model reads an image.

The default pixel classifier was fitted to the project's own renders and reads photographs inside out;
the photo model (:mod:`app.perception.photo`) learned from real imagery. A tiny committed logistic
model on global image statistics says how much an image looks like one of the project's renders.

The gate errs to the photo side (a photograph read as a render is read inside out; a render read as a
photo is only read coarsely, and the photo path's unsure cells are uncertain, never free):

- its statistics are taken over several crops and the *least* render-like crop counts, so one flat
  patch (water, a roof, a smooth field) does not make a photograph a render;
- besides the statistics of the image as given, they include the image's *flatness signature*: the
  project's renders are flat-shaded fills with a fine added grain, so nearly every 3x3 neighbourhood
  is within a few grey levels and the colours collapse onto a small palette; a smooth or blurred
  photograph has soft gradients instead (many neighbourhoods of moderate spread, many colours);
- it is trained with photographs smoothed, blurred, compressed and reduced, which a user's camera or
  tool may do, so smoothness alone never reads as a render;
- the render path needs P(render) >= :data:`RENDER_THRESHOLD` (0.7), not a coin flip. The bar was set on
  the gate's dev images: the held-out render styles and layouts (lowest 0.77) against the split's dev
  photographs, degraded as in training (highest 0.009).

An image below the render bar may still be synthetic: another renderer, another style (session 5).
From P(render) >= :data:`SYNTHETIC_THRESHOLD` (0.1) up to the render bar it goes to the render path's
*synthetic-imagery* model set (trained with style-shifted renders too, ``training.py --style-shift``),
not to the photo model: on the style-shifted development renders (``tools/perception/style_shift.py``,
seeds 7000-7015, never trained on) that model set reads every one of them better than the photo model
does (figures in the session-5 note). The lower bar was set on dev images only: the split's dev
photographs, degraded as in the gate's training, reach at most 0.037 on their least render-like crop
(56 crops), whole dev photographs at most 0.001, so 0.1 keeps every photograph on the photo path; 13 of
the 16 style-shifted dev renders reach it. (A second logistic gate trained for "synthetic vs photo" was
tried and dropped: whole dev photographs reached P(synthetic) 0.40 against dev renders from 0.02.)

Session 6: a second gate, **synthetic vs photograph** (:class:`SyntheticGate`, ``synthetic_gate.npz``),
sends an image to the synthetic route too when P(synthetic) >= :data:`SYNTHETIC_GATE_THRESHOLD` (0.7),
even if P(render) is below 0.1. Images from another renderer have procedural textures, noise and a
camera model, so they are not flat like the project's renders and P(render) called half of them
photographs. The second gate is trained on the same crop statistics, with synthetic = the committed
renders, style-shifted renders and style-shifted renders seen through "another renderer"
(``tools/perception/style_shift.py``: hue rotation, channel permutation, procedural texture, vignetting,
noise, blur, resolution change, JPEG), photograph = the split's train photographs, cropped and degraded.
It is an average of five small MLPs (one alone varied from seed to seed by up to 0.4 on a dev photograph
crop), and the least synthetic-like crop counts, as for P(render). Bar and design were chosen on dev
only (``training.py --synthetic-gate`` prints the figures): the split's dev photographs, cropped and
degraded, reach at most 0.52 (84 crops) and whole at most 0.011; 15 of the 16 style-shift dev renders
(7000-7015) and 12 of the 16 broad dev renders (7100-7115) reach 0.7.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from app.perception.features import image_digest
from app.perception.mlp import PixelMLP

GATE_WEIGHTS = Path(__file__).with_name("data") / "photo_gate.npz"
SYNTHETIC_GATE_WEIGHTS = Path(__file__).with_name("data") / "synthetic_gate.npz"
#: the image is read as one of the project's renders only when the gate is this sure of it
RENDER_THRESHOLD = 0.7
#: below the render bar but at least this render-like: synthetic imagery that is not the project's renders
SYNTHETIC_THRESHOLD = 0.1
#: below the render bar, P(synthetic) of the synthetic-vs-photograph gate from which an image is synthetic
SYNTHETIC_GATE_THRESHOLD = 0.7
#: the three routes of :meth:`Gate.route`
RENDER, SYNTHETIC, PHOTO = "render", "synthetic", "photo"
#: side of a crop the statistics are taken on [px]
CROP_PX = 256


def _crop_features(crop_rgb: np.ndarray) -> np.ndarray:
    crop = crop_rgb.astype(np.float32)
    side = crop.shape[0]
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
    # flatness signature: the grain removed (median 3x3), how flat is the picture, and how concentrated
    # are its colours on a palette (share of pixels in the 16 most common coarse colours)
    med = cv2.medianBlur(crop_rgb, 3).astype(np.float32)
    mgrey = med.mean(axis=2)
    mstd = np.sqrt(np.maximum(cv2.blur(mgrey * mgrey, (5, 5)) - cv2.blur(mgrey, (5, 5)) ** 2, 0))
    coarse = (med // 32).astype(np.int32)
    ccodes = coarse[..., 0] * 64 + coarse[..., 1] * 8 + coarse[..., 2]
    chist = np.sort(np.bincount(ccodes.ravel(), minlength=512))[::-1] / ccodes.size
    half = cv2.resize(grey, (max(side // 2, 2),) * 2, interpolation=cv2.INTER_AREA)
    hstd = np.sqrt(np.maximum(cv2.blur(half * half, (3, 3)) - cv2.blur(half, (3, 3)) ** 2, 0))
    return np.array([
        np.mean(std < 0.5), np.mean(std < 2.0), np.mean(std < 5.0), unique, np.log1p(fine_energy),
        np.log(fine_energy + 1e-3) - np.log(coarse_energy), np.median(hsv[..., 1]), np.std(hsv[..., 1]),
        np.log1p(kurt), entropy / 10, np.mean(np.abs(np.diff(grey, axis=1)) == 0), np.std(grey) / 64,
        np.mean(mstd < 1.0), np.mean(mstd < 3.0), np.mean((mstd >= 3.0) & (mstd < 12.0)), float(chist[:16].sum()),
        float(chist[:4].sum()), np.mean(hstd < 2.0),
    ], np.float32)


def crops(image_rgb: np.ndarray, side: int = CROP_PX) -> list[np.ndarray]:
    """Up to five square crops of an image (centre and four quadrants' centres), deterministic."""
    rows, cols = image_rgb.shape[:2]
    side = max(min(rows, cols, side), 8)
    centres = [(rows / 2, cols / 2)]
    if rows >= 2 * side and cols >= 2 * side:
        centres += [(rows * fy, cols * fx) for fy in (0.25, 0.75) for fx in (0.25, 0.75)]
    out = []
    for cy, cx in centres:
        r0 = int(np.clip(round(cy - side / 2), 0, rows - side))
        c0 = int(np.clip(round(cx - side / 2), 0, cols - side))
        out.append(np.ascontiguousarray(image_rgb[r0 : r0 + side, c0 : c0 + side, :3]))
    return out


def gate_features(image_rgb: np.ndarray) -> np.ndarray:
    """(n_crops, F) statistics that tell a synthetic render from a photograph, independent of size."""
    return np.stack([_crop_features(c) for c in crops(image_rgb)])


def save_ensemble(models: list[PixelMLP], path: Path) -> None:
    """Several :class:`PixelMLP` of the same classes in one ``.npz`` (keys prefixed ``m<k>_``)."""
    arrays: dict[str, np.ndarray] = {"members": np.array(len(models)), "classes": np.array(models[0].classes)}
    for k, m in enumerate(models):
        arrays |= {f"m{k}_mean": m.mean, f"m{k}_scale": m.scale, f"m{k}_layers": np.array(len(m.weights))}
        arrays |= {f"m{k}_w{j}": w for j, w in enumerate(m.weights)} | {f"m{k}_b{j}": b for j, b in enumerate(m.biases)}
    np.savez_compressed(path, **arrays)


def load_ensemble(path: Path) -> list[PixelMLP]:
    with np.load(path) as data:
        classes = [str(c) for c in data["classes"]]
        out = []
        for k in range(int(data["members"])):
            n = int(data[f"m{k}_layers"])
            out.append(PixelMLP(classes, data[f"m{k}_mean"].astype(np.float32), data[f"m{k}_scale"].astype(np.float32),
                                [data[f"m{k}_w{j}"].astype(np.float32) for j in range(n)],
                                [data[f"m{k}_b{j}"].astype(np.float32) for j in range(n)]))
        return out


class SyntheticGate:
    """P(synthetic) against a photograph: the mean of an ensemble's probabilities on each crop, the least
    synthetic-like crop counting (one photographic crop makes the image a photograph)."""

    def __init__(self, weights: Path = SYNTHETIC_GATE_WEIGHTS) -> None:
        self.models = load_ensemble(weights) if weights.is_file() else []

    def probability_of(self, features: np.ndarray) -> float:
        """From :func:`gate_features` (n_crops, F); 0 without the model."""
        if not self.models:
            return 0.0
        k = self.models[0].classes.index("synthetic")
        return float(np.mean([m.probabilities(features)[:, k] for m in self.models], axis=0).min())


class Gate:
    """P(render) of an image from the committed gate model; every image is a photo without the model.
    Below the render bar, :class:`SyntheticGate` may still call the image synthetic."""

    def __init__(self, weights: Path = GATE_WEIGHTS, threshold: float = RENDER_THRESHOLD,
                 synthetic_threshold: float = SYNTHETIC_THRESHOLD,
                 synthetic_weights: Path | None = SYNTHETIC_GATE_WEIGHTS,
                 synthetic_gate_threshold: float = SYNTHETIC_GATE_THRESHOLD, model: PixelMLP | None = None) -> None:
        """``model``: a gate model in memory (a training run's), used instead of ``weights``."""
        self.model = model if model is not None else PixelMLP.load(weights) if weights.is_file() else None
        self.threshold = threshold
        self.synthetic_threshold = synthetic_threshold
        self.synthetic_gate = SyntheticGate(synthetic_weights) if synthetic_weights is not None else None
        self.synthetic_gate_threshold = synthetic_gate_threshold
        self._last: tuple | None = None

    def render_probability(self, image_rgb: np.ndarray) -> float:
        """The least render-like crop's P(render): one photographic crop makes the image a photo. The last
        image's is kept: a perception and its targeted finds ask about the same image (~70 ms a call)."""
        if self.model is None:
            return 0.0
        key = image_digest(image_rgb)
        cached = self._last
        if cached is not None and cached[0] == key:
            return cached[1]
        self._probabilities(image_rgb, key)
        return self._last[1]

    def _probabilities(self, image_rgb: np.ndarray, key: str) -> None:
        feats = gate_features(image_rgb)
        p = self.model.probabilities(feats)
        p_render = float(p[:, self.model.classes.index("render")].min())
        p_synth = self.synthetic_gate.probability_of(feats) if self.synthetic_gate is not None else 0.0
        self._last = (key, p_render, p_synth)

    def synthetic_probability(self, image_rgb: np.ndarray) -> float:
        """P(synthetic) of :class:`SyntheticGate` (0 without either model); kept with P(render)."""
        if self.model is None:
            return 0.0
        key = image_digest(image_rgb)
        if self._last is None or self._last[0] != key:
            self._probabilities(image_rgb, key)
        return self._last[2]

    def is_render(self, image_rgb: np.ndarray) -> bool:
        return self.render_probability(image_rgb) >= self.threshold

    def route(self, image_rgb: np.ndarray) -> str:
        """:data:`RENDER` (one of the project's renders), :data:`SYNTHETIC` (synthetic, another look) or
        :data:`PHOTO` (a photograph, or no gate model)."""
        if self.model is None:
            return PHOTO
        p = self.render_probability(image_rgb)
        if p >= self.threshold:
            return RENDER
        if p >= self.synthetic_threshold or self.synthetic_probability(image_rgb) >= self.synthetic_gate_threshold:
            return SYNTHETIC
        return PHOTO
