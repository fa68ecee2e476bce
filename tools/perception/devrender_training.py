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
