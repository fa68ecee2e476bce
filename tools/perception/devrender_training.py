"""Training data from the third renderer (``tools/devrender``, development data; issue 13, session 10).

tools/devrender was written by a writer who read no perception code: ten places at 0.05-2 m/px with truth over
every pixel. It is development data, so perception may train on it; the split below was frozen before any
training or tuning on it (session 10) and is never changed:

- :data:`TRAIN_SEEDS` (0-599): ``python -m tools.devrender --count K --seed 0`` scenes, the place picked per
  seed, the ground resolution drawn per scene; the only devrender seeds any learned part may see;
- :data:`DEV_SEEDS` (10000-10059): the development check (all places, mpp drawn, 1000 px): never trained on,
  used to measure and to choose.

The independent renderer (tools/altrender) stays evaluation only, and never enters here.

Truth is layered (``tools/devrender/README.md``): rasterising its polygons *in list order* gives every pixel's
meaning, so :func:`paint_layered` paints in that order (not by area, as the project's renders are painted).
"""

from __future__ import annotations

import zlib

import cv2
import numpy as np

#: devrender seeds that training may use (frozen in session 10 before any training)
TRAIN_SEEDS = range(600)
#: devrender seeds of the development check: never trained on
DEV_SEEDS = range(10000, 10060)
#: image side of the training renders [px] (smaller than the 1000 px dev scenes: CPU)
TRAIN_SIZE = 640


def place_of(seed: int) -> str:
    """The place ``python -m tools.devrender --count K --seed N`` draws for ``seed`` (random pick per seed)."""
    from tools.devrender.places import PLACES

    names = list(PLACES)
    return names[zlib.crc32(f"pick{seed}".encode()) % len(names)]


def devrender_scene(seed: int, size: int = TRAIN_SIZE) -> tuple[np.ndarray, dict, dict]:
    """(RGB image, scenario, truth) of devrender ``seed`` with its drawn place and ground resolution; the truth
    gains ``meters_per_pixel`` (as the project's renders' truth has it)."""
    from tools.devrender.scene import generate

    if seed in DEV_SEEDS:
        raise ValueError(f"devrender seed {seed} is a development seed: never trained on")
    image, scenario, truth = generate(place_of(seed), seed, None, size)
    truth = {**truth, "meters_per_pixel": float(scenario["meters_per_pixel"])}
    return image, scenario, truth


def paint_layered(truth: dict, shape: tuple[int, int], index_of, dtype=np.int32) -> np.ndarray:
    """``index_of(label)`` per pixel from a devrender truth, its polygons painted in list order (later on top)."""
    out = np.zeros(shape, dtype)
    for obj in truth["objects"]:
        pts = np.round(np.asarray(obj["polygon"], np.float64) * 8).astype(np.int32)
        if len(pts) < 3:
            continue
        mask = np.zeros(shape, np.uint8)
        cv2.fillPoly(mask, [pts], 1, lineType=cv2.LINE_8, shift=3)
        out[mask.astype(bool)] = index_of(obj["label"])
    return out


def head_check(scene_root, heads: dict, bars=(0.3, 0.5, 0.8)) -> dict:
    """Per head (name -> weights path): over the pure cells (``pretrained_training.labels_of``) of the devrender
    scenes under ``scene_root`` (``*/image.png`` + ``truth.json`` + ``scenario.json``): group accuracy, and per
    bar the share of obstacle cells at P(obstacle) >= bar and of free cells below it."""
    import json
    from pathlib import Path

    from app.perception.mlp import PixelMLP
    from app.perception.pretrained import OBSTACLE_GROUPS, PretrainedFeatures
    from app.perception.realdata import read_rgb
    from tools.perception.pretrained_training import IGNORE, cell_fractions_of, devrender_groups, labels_of

    ext = PretrainedFeatures()
    models = {name: PixelMLP.load(Path(path)) for name, path in heads.items()}
    feats_all, labels_all = [], []
    for scene in sorted(p.parent for p in Path(scene_root).glob("*/truth.json")):
        truth = json.loads((scene / "truth.json").read_text())
        mpp = float(json.loads((scene / "scenario.json").read_text())["meters_per_pixel"])
        image = read_rgb(scene / "image.png")
        feats, _cell = ext.cells(image, mpp)
        lab = labels_of(cell_fractions_of(devrender_groups(truth, image.shape[:2]), feats.shape[:2])).ravel()
        keep = lab != IGNORE
        feats_all.append(feats.reshape(-1, feats.shape[-1])[keep])
        labels_all.append(lab[keep])
    x, y = np.concatenate(feats_all), np.concatenate(labels_all)
    out = {}
    for name, model in models.items():
        p = model.probabilities(x)
        obstacle = np.array([g in OBSTACLE_GROUPS for g in model.classes])
        p_obs, is_obs = p[:, obstacle].sum(axis=1), obstacle[y]
        out[name] = {"cells": int(len(y)), "accuracy": float((p.argmax(axis=1) == y).mean()),
                     **{f"obstacle_at_{b}": float((p_obs[is_obs] >= b).mean()) for b in bars},
                     **{f"free_below_{b}": float((p_obs[~is_obs] < b).mean()) for b in bars}}
    return out


if __name__ == "__main__":  # python -m tools.perception.devrender_training SCENES NAME=HEAD.npz ...
    import sys

    result = head_check(sys.argv[1], dict(a.split("=", 1) for a in sys.argv[2:]))
    for head_name, row in result.items():
        print(head_name, " ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
