"""Train the head on the pretrained cell features (:mod:`app.perception.pretrained`), reproducibly.

    python -m tools.perception.pretrained_training build CACHE     # cell features + labels of the training data
    python -m tools.perception.pretrained_training train CACHE     # writes app/perception/data/pretrained_head.npz
    python -m tools.perception.pretrained_training train CACHE --head other   # ... pretrained_head_other.npz

Training data (development and held-out data never enter):
- the project's renders with style shift: ``style_shift.TRAIN_SHIFT_SEEDS`` (5000-5089), every odd seed seen
  through ``other_renderer`` (the broad look, as ``training.BROAD_SHIFT``), and ``REGION_SHIFT_SEEDS``
  (6000-6039) the same way;
- the project's own look: ``training.TRAIN_SEEDS`` (built-in layouts, random styles) and the first 40 of
  ``training.TRAIN_LAYOUT_SEEDS`` (random layouts);
- the real split's *train* part (``realdata.dubai_tiles("train")``, ``realdata.neon_tiles("train")``);
- session 10: the third renderer's training seeds :data:`DEVRENDER_SEEDS` (``tools/devrender``, development data;
  the split is :mod:`tools.perception.devrender_training`'s, its dev seeds never enter), cache files
  ``devrender<seed>.npz``; their truth is layered, so it is painted in list order. Only the other-look head
  (``--head other``, ``pretrained_head_other.npz``) learns from them; the first head (``--head photo``, the
  default) leaves them out, so it is the same bytes as before they entered the cache.

Labels are the class groups of :data:`app.perception.pretrained.GROUPS`, one per stride-8 cell: the group
covering most of the cell, if it covers at least :data:`PURE` of it (mixed cells are left out). Dubai's
"vegetation" is lawn and tree alike: its cells are left out (neither free nor obstacle is honest). NEON
crowns (ellipses in their boxes) are ``tree``; the rest of a NEON tile is ``ground`` (crowns the annotator
missed are a known label noise).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from app.domain.ontology import is_obstacle, normalise_label
from app.perception.mlp import train_mlp
from app.perception.pretrained import (
    GROUPS,
    HEAD_OTHER_WEIGHTS,
    HEAD_WEIGHTS,
    OBSTACLE_GROUPS,
    PretrainedFeatures,
    cell_fractions,
)

#: a cell is a training example when one group covers at least this share of it ...
PURE = 0.6
#: ... or an obstacle example (its largest obstacle group) when obstacles cover at least this share
OBSTACLE_SHARE = 0.35
IGNORE = 255
#: the third renderer's seeds the head learns from (session 10; a subset of devrender_training.TRAIN_SEEDS)
DEVRENDER_SEEDS = range(100)
GROUP_OF = {
    "road": "road", "parking_lot": "road", "bridge": "road", "water": "water", "vegetation": "low_vegetation",
    "crop_field": "low_vegetation", "grass": "ground", "soil": "ground", "floor": "ground",
    "landing_pad": "ground", "helipad": "ground", "loading_dock": "ground", "pier": "road",
    "tree": "tree", "building": "building", "roof": "building", "shed": "building",
    "damaged_structure": "building", "vehicle": "vehicle", "boat": "vehicle",
}
DUBAI_GROUP = {"building": "building", "land": "ground", "road": "road", "water": "water"}


def group_of(label: str) -> str:
    label = normalise_label(label)
    if label in GROUP_OF:
        return GROUP_OF[label]
    return "other_obstacle" if is_obstacle(label) or label in ("person", "box", "animal", "uav") else "ground"


def truth_groups(truth: dict, shape: tuple[int, int]) -> np.ndarray:
    """Group index per pixel from a render's truth polygons (large objects first, so objects on them win)."""
    from tools.perception.training import paint_truth

    return paint_truth(truth, shape, lambda label: GROUPS.index(group_of(label)), np.uint8)


def cell_fractions_of(groups: np.ndarray, cell_shape: tuple[int, int]) -> np.ndarray:
    """(R, C, len(GROUPS) + 1) share of each group in each cell, the last channel the ignored pixels."""
    frac = cell_fractions(groups, len(GROUPS), cell_shape)
    ignored = cv2.resize((groups == IGNORE).astype(np.float32), cell_shape[::-1], interpolation=cv2.INTER_AREA)
    return np.concatenate([frac, ignored[..., None]], axis=2)


def labels_of(frac: np.ndarray) -> np.ndarray:
    """Label per cell from :func:`cell_fractions_of`: a cell whose obstacle groups cover at least
    :data:`OBSTACLE_SHARE` is its largest obstacle group (safety: a partly occupied cell is an obstacle);
    otherwise the majority group if it covers :data:`PURE`; else :data:`IGNORE`, as where ignored pixels
    make up more than half the cell."""
    groups = frac[..., : len(GROUPS)].astype(np.float32)
    obstacle = np.array([g in OBSTACLE_GROUPS for g in GROUPS])
    lab = groups.argmax(axis=2).astype(np.uint8)
    lab[groups.max(axis=2) < PURE] = IGNORE
    obs_share = groups[..., obstacle].sum(axis=2)
    obs_best = np.flatnonzero(obstacle)[groups[..., obstacle].argmax(axis=2)]
    hit = obs_share >= OBSTACLE_SHARE
    lab[hit] = obs_best[hit]
    lab[frac[..., len(GROUPS)] > 0.5] = IGNORE
    return lab


def cell_labels(groups: np.ndarray, cell_shape: tuple[int, int]) -> np.ndarray:
    """(R, C) label per cell of a full-size group map (:func:`labels_of`)."""
    return labels_of(cell_fractions_of(groups, cell_shape))


def devrender_groups(truth: dict, shape: tuple[int, int]) -> np.ndarray:
    """Group index per pixel from a devrender truth (layered: painted in list order, later on top)."""
    from tools.perception.devrender_training import paint_layered

    return paint_layered(truth, shape, lambda label: GROUPS.index(group_of(label)), np.uint8)


def devrender_sources(seeds=None):
    """(name, callable -> (image, truth)) of the third renderer's training scenes."""
    from tools.perception.devrender_training import devrender_scene

    for seed in DEVRENDER_SEEDS if seeds is None else seeds:
        yield f"devrender{seed}", (lambda s=seed: devrender_scene(s)[::2])


def render_sources():
    """(name, callable -> (image, truth)) of the training renders."""
    from tools.perception.style_shift import REGION_SHIFT_SEEDS, TRAIN_SHIFT_SEEDS, broad_variant, shifted_variant
    from tools.perception.training import TRAIN_LAYOUT_SEEDS, TRAIN_SEEDS, random_variant, render_variant, scene_layouts

    for seed in [*TRAIN_SHIFT_SEEDS, *REGION_SHIFT_SEEDS]:
        yield f"shift{seed}", (lambda s=seed: broad_variant(s) if s % 2 else shifted_variant(s))
    layouts = [d for d in scene_layouts() if not d.layout.indoor]
    for k, seed in enumerate(TRAIN_SEEDS):
        defn = layouts[k % len(layouts)]
        yield f"style{seed}", (lambda d=defn, s=seed: render_variant(d, s))
    for seed in list(TRAIN_LAYOUT_SEEDS)[:40]:
        if seed % 2 == 0:  # outdoor layouts only (even seeds)
            yield f"layout{seed}", (lambda s=seed: random_variant(s))


def real_sources():
    from app.perception import realdata

    for tile in realdata.dubai_tiles("train"):
        names = realdata.DUBAI_CLASSES
        groups = np.full(tile.labels.shape, IGNORE, np.uint8)
        for k, name in enumerate(names):
            if name in DUBAI_GROUP:
                groups[tile.labels == k] = GROUPS.index(DUBAI_GROUP[name])
        yield tile.name, tile.image, tile.meters_per_pixel, groups
    for tile in realdata.neon_tiles("train"):
        groups = np.where(realdata.crown_mask(tile.crowns, tile.image.shape[:2]), GROUPS.index("tree"),
                          GROUPS.index("ground")).astype(np.uint8)
        yield tile.name, tile.image, tile.meters_per_pixel, groups


def build(cache: Path) -> None:
    cache.mkdir(parents=True, exist_ok=True)
    extractor = PretrainedFeatures()
    # the project's renders (truth painted large objects first), then devrender's (layered truth, in list order)
    for sources, painter in ((render_sources(), truth_groups), (devrender_sources(), devrender_groups)):
        for name, make in sources:
            path = cache / f"{name}.npz"
            if path.is_file():
                continue
            image, truth = make()
            feats, _cell = extractor.cells(image, float(truth["meters_per_pixel"]))
            frac = cell_fractions_of(painter(truth, image.shape[:2]), feats.shape[:2])
            np.savez_compressed(path, x=feats.astype(np.float16), frac=frac.astype(np.float16), real=False)
            print(name, feats.shape, flush=True)
    for name, image, mpp, groups in real_sources():
        path = cache / f"real_{name.replace('/', '_')}.npz"
        if path.is_file():
            continue
        feats, _cell = extractor.cells(image, mpp)
        frac = cell_fractions_of(groups, feats.shape[:2])
        np.savez_compressed(path, x=feats.astype(np.float16), frac=frac.astype(np.float16), real=True)
        print(name, feats.shape, flush=True)


#: cells drawn per class and file (at most), and the real data's share of the examples
PER_CLASS_PER_FILE = 400
REAL_WEIGHT = 3.0


def dataset(cache: Path, seed: int = 0, devrender: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cells, groups, weights) of the cache's files; the third renderer's only with ``devrender``."""
    rng = np.random.default_rng(seed)
    xs, ys, ws = [], [], []
    for path in sorted(cache.glob("*.npz")):
        if path.stem.startswith("devrender") and not devrender:
            continue
        with np.load(path) as d:
            x, y, real = d["x"].reshape(-1, d["x"].shape[-1]), labels_of(d["frac"]).ravel(), bool(d["real"])
        per = PER_CLASS_PER_FILE * (8 if real else 1)
        for k in range(len(GROUPS)):
            idx = np.flatnonzero(y == k)
            if idx.size:
                take = rng.choice(idx, size=min(per, idx.size), replace=False)
                xs.append(x[take].astype(np.float32))
                ys.append(np.full(take.size, k, np.int64))
                ws.append(np.full(take.size, REAL_WEIGHT if real else 1.0, np.float32))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ws)


def train(cache: Path, out: Path = HEAD_WEIGHTS, epochs: int = 30, devrender: bool = False) -> None:
    from app.perception.mlp import single_thread_blas

    x, y, w = dataset(cache, devrender=devrender)
    counts = np.bincount(y, minlength=len(GROUPS)).astype(np.float64)
    cw = np.where(counts > 0, counts.sum() / (len(GROUPS) * np.maximum(counts, 1)), 0.0) ** 0.5
    print("examples per group", dict(zip(GROUPS, counts.astype(int).tolist())), flush=True)
    with single_thread_blas():  # the weights' bytes depend on the BLAS thread count: one thread everywhere
        model = train_mlp(x, y, list(GROUPS), hidden=(64, 32), epochs=epochs, lr=2e-3, weight_decay=1e-4,
                          class_weight=cw, sample_weight=w, seed=0)
    model.save(out)
    print(f"wrote {out} ({out.stat().st_size} bytes) from {len(y)} cells", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=("build", "train"))
    ap.add_argument("cache", type=Path)
    ap.add_argument("--head", choices=("photo", "other"), default="photo",
                    help="photo: the first head (no devrender scenes); other: the other-look head (with them)")
    ap.add_argument("--out", type=Path, default=None,
                    help="default: pretrained_head.npz, or pretrained_head_other.npz with --head other")
    ap.add_argument("--epochs", type=int, default=30)
    args = ap.parse_args(argv)
    if args.command == "build":
        build(args.cache)
    else:
        other = args.head == "other"
        out = args.out or (HEAD_OTHER_WEIGHTS if other else HEAD_WEIGHTS)
        train(args.cache, out, args.epochs, devrender=other)
    return 0


if __name__ == "__main__":
    sys.exit(main())
