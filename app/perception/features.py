"""Per-pixel features of a top-down image for the classical segmenter, at a scale set in metres.

Colour (chromaticity, CIELAB, saturation, hue), vegetation indices (ExG = 2g - r - b and
ExR = 1.4r - g on chromatic coordinates), brightness relative to the scene's median (exposure
and shadow invariance), texture (local standard deviation and gradient energy over windows of
fixed size in metres) and context (local mean colour). Windows in metres keep the features
comparable across ground resolutions; scene-relative terms keep them comparable across palettes.
"""

from __future__ import annotations

import hashlib

import cv2
import numpy as np

from app.perception.kernels import disc_m


def image_digest(image_rgb: np.ndarray) -> tuple:
    """A key for "the same image again": its shape and a 128-bit hash of its pixels (about 1 ms a megapixel).
    Stages that keep their last image's result (the gate, the photo path's probabilities) compare it."""
    return image_rgb.shape, hashlib.blake2b(np.ascontiguousarray(image_rgb).data, digest_size=16).digest()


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


def channel_sum(stack: np.ndarray, channels) -> np.ndarray:
    """``stack[..., channels].sum(axis=-1)`` bit for bit, without gathering the channels (session 10: 0.1 s of a
    megapixel's 14 obstacle classes). ``channels``: a boolean mask or indices. numpy lays the channels a fancy
    index on the last axis picks out plane by plane, so its sum adds them one after the other, in the order
    picked; so does this, over views of the planes."""
    picked = np.asarray(channels)
    picked = np.flatnonzero(picked) if picked.dtype == bool else picked.ravel()
    if len(picked) == 0:
        return np.zeros(stack.shape[:-1], stack.dtype)
    if len(picked) == 1:
        return stack[..., picked[0]].copy()
    total = stack[..., picked[0]] + stack[..., picked[1]]
    for k in picked[2:]:
        total += stack[..., k]
    return total


def _box(img: np.ndarray, size_px: float) -> np.ndarray:
    k = max(int(round(size_px)), 1) | 1
    return cv2.blur(img, (k, k), borderType=cv2.BORDER_REFLECT)


def _interleave(planes: list[np.ndarray]) -> np.ndarray:
    """(rows, cols, len(planes)) float32 from 2-D planes: one cv2.merge, not a strided write per plane
    (34 planes: 0.04 s against 0.24 s at a megapixel). The values are the planes' cast to float32, as an
    assignment into a float32 array casts them."""
    return cv2.merge([np.ascontiguousarray(p, dtype=np.float32) for p in planes])


def _pixel_planes(image_rgb: np.ndarray, meters_per_pixel: float) -> tuple[list[np.ndarray], dict]:
    """The planes of :func:`pixel_features` in :data:`FEATURE_NAMES` order, and the intermediates
    :func:`photo_features` reads again (rgb, L, its Sobel gradients, ExG)."""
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
    LL = L * L
    mean_f = _box(L, px[0])
    std_fine = np.sqrt(np.maximum(_box(LL, px[0]) - mean_f**2, 0))
    mean_o = _box(L, px[1])
    std_obj = np.sqrt(np.maximum(_box(LL, px[1]) - mean_o**2, 0))
    gx = cv2.Sobel(L, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(L, cv2.CV_32F, 0, 1, ksize=3)
    grad = np.sqrt(gx * gx + gy * gy)
    edges = (grad > 0.08).astype(np.float32)
    # shadows darken a surface but keep its chromaticity (slightly bluer): ratios against the context
    L_ctx = _box(L, px[2])
    r_ctx, g_ctx = _box(r, px[2]), _box(g, px[2])
    blue_red = b - r
    exg = 2 * g - r - b
    planes = [
        r, g, b, L, A, B, sat, val, np.cos(hue) * sat, np.sin(hue) * sat, exg, 1.4 * r - g,
        L / med_L, dA, dB, dist_bg,
        std_fine * 5, std_obj * 5, _box(grad, px[0]), _box(grad, px[1]),
        L_ctx / med_L, _box(dA, px[2]), _box(dB, px[2]), (L - L_ctx) / med_L,
        _box(sat, px[1]), _box(edges, px[1]),
        L / (L_ctx + 0.02), np.sqrt((r - r_ctx) ** 2 + (g - g_ctx) ** 2) * 5, (blue_red - _box(blue_red, px[2])) * 5,
        np.sqrt(np.maximum(_box(LL, px[2]) - L_ctx**2, 0)) * 5, _box(grad, px[2]), _box(exg, px[2]),
        _box(L, px[3]) / med_L, _box(dist_bg, px[1]),
    ]
    return planes, {"rgb": rgb, "L": L, "LL": LL, "gx": gx, "gy": gy, "exg": exg}


def pixel_features(image_rgb: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """(rows, cols, F) float32 features, F = len(FEATURE_NAMES)."""
    return _interleave(_pixel_planes(image_rgb, meters_per_pixel)[0])


#: window sizes [m] of the photograph cues: local contrast, shadow neighbourhood, structure
PHOTO_SCALES_M = (1.5, 5.0, 12.0)

PHOTO_FEATURE_NAMES = (*FEATURE_NAMES,
    "L_norm_obj", "L_norm_wide", "dark", "dark_obj", "dark_wide", "near_shadow", "coherence_obj",
    "coherence_wide", "exg_wide", "std_wide", "green_dark_edge",
    "r_grey_world", "g_grey_world", "b_grey_world", "L_robust_z", "exg_robust_z",
)


def photo_features(image_rgb: np.ndarray, meters_per_pixel: float) -> np.ndarray:
    """(rows, cols, F) float32 features, F = len(PHOTO_FEATURE_NAMES): :func:`photo_planes` interleaved."""
    return _interleave(photo_planes(image_rgb, meters_per_pixel))


def photo_planes(image_rgb: np.ndarray, meters_per_pixel: float) -> list[np.ndarray]:
    """The planes of :func:`photo_features` in :data:`PHOTO_FEATURE_NAMES` order (a caller that wants a few
    of them interleaved too takes them from here, not by indexing the interleaved array: session 10):
    :func:`pixel_features`' planes plus
    cues that survive a change of camera and style, all over windows in metres: brightness under local
    contrast normalisation, cast-shadow evidence (a dark, slightly blue patch; its density around a
    pixel and whether one lies next to it: an elevated object casts one), the coherence of gradient
    orientation (rectilinear roofs and linear roads are coherent, canopy and lawn are not) and wide
    context of greenness and texture (canopy against lawn)."""
    planes, shared = _pixel_planes(image_rgb, meters_per_pixel)
    # the same rgb, L (CIELAB of the same image) and gradients as pixel_features', computed there once
    rgb, L, LL, gx, gy = shared["rgb"], shared["L"], shared["LL"], shared["gx"], shared["gy"]
    px = [s / meters_per_pixel for s in PHOTO_SCALES_M]
    extra = []
    means, squares = [], []
    for size in px[:2]:
        mean = _box(L, size)
        square = _box(LL, size)
        std = np.sqrt(np.maximum(square - mean**2, 0))
        extra.append((L - mean) / (std + 0.03))
        means.append(mean)
        squares.append(square)
    # shadow: darker than the wide surroundings (a soft score, not a threshold), chroma kept
    wide = _box(L, px[2]) + 1e-3
    dark = np.clip((0.75 * wide - L) / wide, 0, 1)
    kernel = disc_m(2.0, meters_per_pixel)
    extra += [dark, _box(dark, px[0]), _box(dark, px[1]), cv2.dilate(dark, kernel)]
    for size in px[:2]:
        jxx, jyy, jxy = _box(gx * gx, size), _box(gy * gy, size), _box(gx * gy, size)
        extra.append(np.sqrt((jxx - jyy) ** 2 + 4 * jxy**2) / (jxx + jyy + 1e-4))
    exg = np.ascontiguousarray(planes[FEATURE_NAMES.index("exg")], dtype=np.float32)
    extra += [_box(exg, px[2]), np.sqrt(np.maximum(squares[1] - means[1]**2, 0)) * 5,
              _box(np.clip(exg, 0, None) * (dark > 0.2), px[0]) * 5]
    # colour constancy: grey-world chromaticity and image-robust z-scores (camera / season / tile changes)
    step = max(1, int(np.sqrt(L.size / 40_000)))
    grey = rgb / (rgb[::step, ::step].reshape(-1, 3).mean(axis=0) + 1e-3)
    grey = grey / (grey.sum(axis=2, keepdims=True) + 1e-3)
    extra += [grey[..., 0], grey[..., 1], grey[..., 2]]
    for f in (L, exg):
        lo, mid, hi = np.percentile(f[::step, ::step], (25, 50, 75))
        extra.append((f - mid) / (hi - lo + 0.02))
    del shared, grey
    return planes + extra
