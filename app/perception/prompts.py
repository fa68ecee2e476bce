"""Shared pieces of the model backends: noun phrases per class, device choice, raw outputs -> instances.

The conversion is plain numpy so it is tested without torch; the backends hand it
per-query scores, normalised xyxy boxes and mask logits.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from app.domain.ontology import normalise_label
from app.errors import PerceptionError
from app.perception.instances import Instance

#: ontology class -> the noun phrase a promptable model understands best
PHRASES: dict[str, str] = {
    "solar_panel": "solar panel", "crop_field": "crop field", "damaged_structure": "collapsed building",
    "landing_pad": "landing pad", "parking_lot": "parking lot", "loading_dock": "loading dock",
    "vehicle": "car", "debris": "rubble", "rack": "storage rack", "box": "cardboard box", "uav": "drone",
}


def phrase_of(label: str) -> str:
    label = normalise_label(label)
    return PHRASES.get(label, label.replace("_", " "))


def offline_model_dir(model_dir: str | Path) -> Path:
    """The local model directory, with hub access switched off for this process."""
    path = Path(model_dir)
    if not (path / "config.json").is_file() and not any(path.glob("*/config.json")):
        raise PerceptionError(f"no model found in {path}: expected a saved transformers model (config.json)")
    os.environ["HF_HUB_OFFLINE"] = "1"
    os.environ["TRANSFORMERS_OFFLINE"] = "1"
    return path


def pick_device(device: str) -> str:
    import torch

    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return device


def to_instances(
    scores: np.ndarray,
    boxes_norm: np.ndarray,
    mask_logits: np.ndarray | None,
    *,
    label: str,
    image_shape: tuple[int, int],
    score_threshold: float,
    mask_threshold: float,
    source: str,
) -> list[Instance]:
    """Instances of the queries scoring above ``score_threshold``.

    ``scores`` (Q,) in [0, 1]; ``boxes_norm`` (Q, 4) xyxy in [0, 1]; ``mask_logits`` (Q, h, w) or None.
    Masks are upsampled bilinearly to ``image_shape`` (rows, cols) and cut at ``mask_threshold``
    probability; a query whose mask is empty keeps its box as the mask (the safe choice for Phi).
    """
    rows, cols = image_shape
    keep = np.flatnonzero(np.asarray(scores) > score_threshold)
    cut = float(np.log(mask_threshold / (1 - mask_threshold))) if 0 < mask_threshold < 1 else 0.0
    out = []
    for q in keep:
        x0, y0, x1, y1 = np.clip(boxes_norm[q], 0, 1) * [cols, rows, cols, rows]
        box = (int(np.floor(x0)), int(np.floor(y0)), int(np.ceil(x1)), int(np.ceil(y1)))
        mask = None
        if mask_logits is not None:
            logits = cv2.resize(np.asarray(mask_logits[q], np.float32), (cols, rows), interpolation=cv2.INTER_LINEAR)
            mask = logits > cut
        if mask is None or not mask.any():
            if box[2] <= box[0] or box[3] <= box[1]:
                continue
            mask = np.zeros((rows, cols), dtype=bool)
            mask[box[1] : box[3], box[0] : box[2]] = True
        out.append(Instance.from_full_mask(normalise_label(label), mask, float(scores[q]), source=source))
    return out
