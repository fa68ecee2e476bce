"""Per-pixel features of a top-down image for the classical segmenter, at a scale set in metres.

Colour (chromaticity, CIELAB, saturation, hue), vegetation indices (ExG = 2g - r - b and
ExR = 1.4r - g on chromatic coordinates), brightness relative to the scene's median (exposure
and shadow invariance), texture (local standard deviation and gradient energy over windows of
fixed size in metres) and context (local mean colour). Windows in metres keep the features
comparable across ground resolutions; scene-relative terms keep them comparable across palettes.
"""

from __future__ import annotations

import cv2
import numpy as np

#: window sizes [m]: fine texture, object scale, context, wide context
SCALES_M = (0.15, 0.6, 2.0, 6.0)

FEATURE_NAMES = (
    "r", "g", "b", "L", "A", "B", "sat", "val", "hue_cos", "hue_sin", "exg", "exr",
    "L_rel", "dA", "dB", "dist_bg",
    "std_fine", "std_obj", "grad_fine", "grad_obj",
    "L_ctx", "A_ctx", "B_ctx", "L_minus_ctx", "sat_obj", "edge_density",
    "L_ratio_ctx", "chroma_minus_ctx", "blue_red_minus_ctx", "std_ctx", "grad_ctx", "exg_ctx", "L_wide",
    "dist_bg_obj",
)


def _box(img: np.ndarray, size_px: float) -> np.ndarray:
    k = max(int(round(size_px)), 1) | 1
    return cv2.blur(img, (k, k), borderType=cv2.BORDER_REFLECT)


def pixel_features(image_rgb: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """(rows, cols, F) float32 features, F = len(FEATURE_NAMES)."""
    rgb = image_rgb.astype(np.float32) / 255.0
    total = rgb.sum(axis=2, keepdims=True) + 1e-3
    chroma = rgb / total
    r, g, b = chroma[..., 0], chroma[..., 1], chroma[..., 2]
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
    L, A, B = lab[..., 0] / 100.0, lab[..., 1] / 100.0, lab[..., 2] / 100.0
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    hue = np.deg2rad(hsv[..., 0])
    sat, val = hsv[..., 1], hsv[..., 2]

    # the scene's dominant surface (floor, ground): colour terms relative to it generalise across palettes
    step = max(1, int(np.sqrt(L.size / 40_000)))
    med_L = float(np.median(L[::step, ::step])) + 1e-3
    med_A = float(np.median(A[::step, ::step]))
    med_B = float(np.median(B[::step, ::step]))
    dA, dB = A - med_A, B - med_B
    dist_bg = np.sqrt(((L - med_L) / 2) ** 2 + dA**2 + dB**2)

    px = [s / meters_per_pixel for s in SCALES_M]
    mean_f = _box(L, px[0])
    std_fine = np.sqrt(np.maximum(_box(L * L, px[0]) - mean_f**2, 0))
    mean_o = _box(L, px[1])
    std_obj = np.sqrt(np.maximum(_box(L * L, px[1]) - mean_o**2, 0))
    gx = cv2.Sobel(L, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(L, cv2.CV_32F, 0, 1, ksize=3)
    grad = np.sqrt(gx * gx + gy * gy)
    edges = (grad > 0.08).astype(np.float32)
    # shadows darken a surface but keep its chromaticity (slightly bluer): ratios against the context
    L_ctx = _box(L, px[2])
    r_ctx, g_ctx = _box(r, px[2]), _box(g, px[2])
    blue_red = b - r
    exg = 2 * g - r - b
    feats = [
        r, g, b, L, A, B, sat, val, np.cos(hue) * sat, np.sin(hue) * sat, exg, 1.4 * r - g,
        L / med_L, dA, dB, dist_bg,
        std_fine * 5, std_obj * 5, _box(grad, px[0]), _box(grad, px[1]),
        L_ctx / med_L, _box(dA, px[2]), _box(dB, px[2]), (L - _box(L, px[2])) / med_L,
        _box(sat, px[1]), _box(edges, px[1]),
        L / (L_ctx + 0.02), np.sqrt((r - r_ctx) ** 2 + (g - g_ctx) ** 2) * 5, (blue_red - _box(blue_red, px[2])) * 5,
        np.sqrt(np.maximum(_box(L * L, px[2]) - L_ctx**2, 0)) * 5, _box(grad, px[2]), _box(exg, px[2]),
        _box(L, px[3]) / med_L, _box(dist_bg, px[1]),
    ]
    out = np.empty((*L.shape, len(feats)), np.float32)
    for k, f in enumerate(feats):
        out[..., k] = f
    return out
