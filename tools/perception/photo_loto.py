"""Leave-one-tile-out model selection for the photo route (issue 13): choices are made on figures of tiles
the model did not see, not on one dev part.

    python -m tools.perception.photo_loto train DIR [--gsd-jitter] [--pale-crowns] [--jobs 2]   # a model set per fold
    python -m tools.perception.photo_loto score DIR                              # out-of-fold figures, bar sweep

The pool is the split's train + dev parts (:func:`app.perception.realdata.pool_tiles`): Dubai tiles 1-4 and
the NEON images YELL 528000 and SOAP_061, each whole. :data:`FOLDS` holds out every pooled group in exactly
one fold. A fold trains every stage on the rest
(``photo_training --pool --hold-out ... --no-calibration --out DIR/foldK``).

``score`` samples each fold's held-out pixels (per class, as in training) through the fold's stages, fits for
fold k an isotonic map on the *other* folds' out-of-fold pixels (so no figure is on data its map saw), and
scores the held-out tiles under a sweep of decision bars: Dubai building pixels occupied, road + land
flyable, per-class IoU; NEON crown centres occupied, inside a tree object, tile cover against crowns; the
calibration (ECE, reliability) out of fold. The split's test and spent parts are never read.
"""

from __future__ import annotations

import os

# one BLAS thread for the folds (inherited by their training processes): the MLP's small matrix products run
# 30x slower with two threads on a loaded two-core machine (65 ms against 2 ms of CPU a batch, measured). The
# weights' bytes depend on the thread count; the folds are never committed
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import itertools
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

#: held-out groups per fold (two folds: the machine's two shared cores leave no room for one per tile): each
#: fold holds out a desert tile, and the first the residential tile 4 and the pale-crowned SOAP_061, the
#: second a second desert tile and the dark-crowned YELL 528000; so every pooled group is out of fold once
FOLDS = (("tile1", "tile4", "SOAP_061"), ("tile2", "tile3", "2019_YELL_2_528000_4978000_image_crop2"))
#: (occupied bar, uncertain bar, block closing [m]) swept by ``score``
SWEEP = tuple(itertools.product((0.30, 0.34, 0.38, 0.42, 0.46), (0.15,), (15.0, 25.0)))
PER_CLASS = 1500


def fold_dirs(root: Path) -> list[Path]:
    """The trained folds under ``root`` (their log ends on the segment stage written)."""
    return sorted(p.parent for p in root.glob("fold*/fold.json")
                  if "photo_segment_mlp.npz" in (p.parent / "train.log").read_text(errors="replace"))


def train(root: Path, extra: list[str], jobs: int, only: list[int] | None = None) -> None:
    """Train every fold's stages (or the folds ``only``; ``jobs`` at a time, each its own process) into
    ``root/foldK``."""
    running: list[subprocess.Popen] = []
    for k, hold in enumerate(FOLDS):
        if only and k not in only:
            continue
        out = root / f"fold{k}"
        out.mkdir(parents=True, exist_ok=True)
        (out / "fold.json").write_text(json.dumps({"hold_out": list(hold), "extra": extra}))
        cmd = [sys.executable, "-m", "tools.perception.photo_training", "--skip-gate", "--pool", "--no-calibration",
               "--out", str(out), "--hold-out", *hold, *extra]
        while len(running) >= jobs:
            running.pop(0).wait()
        log = (out / "train.log").open("w")
        running.append(subprocess.Popen(["nice", "-n", "10", *cmd], stdout=log, stderr=subprocess.STDOUT))
    for proc in running:
        proc.wait()


def _segmenter(fold: Path, calibrated: bool):
    from app.perception.photo import PHOTO_WEIGHTS, PhotoSegmenter

    seg = PhotoSegmenter(fold / PHOTO_WEIGHTS.name)
    if not calibrated:
        seg.calibration = None
    return seg


def fold_pixels(fold: Path) -> dict[str, np.ndarray]:
    """The fold's held-out pixels, sampled per class through its stages (no map): cached in ``oof.npz``."""
    cache = fold / "oof.npz"
    if cache.is_file():
        with np.load(cache) as data:
            return dict(data)
    from tools.perception.photo_training import Pool, _take_per_class, real_examples, resize_labels

    hold = json.loads((fold / "fold.json").read_text())["hold_out"]
    seg = _segmenter(fold, calibrated=False)
    rng = np.random.default_rng(11)
    ps, ys = [], []
    every = [g for f in FOLDS for g in f]
    for image, mpp, labels in real_examples(Pool([g for g in every if g not in hold]), rng, augment=False):
        seg._last = None
        probs, _, _ = seg.probabilities(image, mpp)
        lab = resize_labels(labels, probs.shape[:2]).ravel()
        _take_per_class(probs.reshape(-1, probs.shape[-1]), lab, rng, PER_CLASS, ps, ys)
    out = {"probs": np.concatenate(ps), "y": np.concatenate(ys).astype(np.int64)}
    np.savez(cache, **out)
    return out


def out_of_fold_pixels(folds: list[Path]):
    """(obstacle probability, truth obstacle, class probabilities, class) of every fold's held-out pixels."""
    from tools.perception.photo_training import PHOTO_CLASSES

    data = [fold_pixels(f) for f in folds]
    probs = np.concatenate([d["probs"] for d in data])
    y = np.concatenate([d["y"] for d in data])
    occ = [PHOTO_CLASSES.index(c) for c in ("building", "tree", "obstacle")]
    return probs[:, occ].sum(axis=1), np.isin(y, occ), probs, y


def score(root: Path) -> None:
    from app.config import Settings
    from app.perception.factory import build_perception
    from app.perception.photo import CALIBRATION, OCCUPIED_CLASSES, calibrate_obstacle
    from app.perception.realdata import DUBAI_CLASSES, pool_tiles, score_dubai, score_neon
    from app.perception.scene import perceive_scene
    from tools.perception.photo_training import expected_calibration_error, isotonic, obstacle_reliability

    folds = fold_dirs(root)
    backend = build_perception(Settings(perception_domain="photo"))
    rows: dict[tuple, list] = {s: [] for s in SWEEP}
    cal_p, cal_y = [], []
    if len(folds) == 1:
        print("one fold trained: its map is fitted on its own out-of-fold pixels (the bars chosen below are then "
              "chosen on the same held-out tiles as the map)")
    for k, fold in enumerate(folds):
        others = [f for f in folds if f != fold] or [fold]
        p, truth, _probs, _y = out_of_fold_pixels(others)
        kx, ky = isotonic(p, truth.astype(np.float64))
        np.savez(fold / CALIBRATION.name, x=kx, y=ky)
        seg = _segmenter(fold, calibrated=True)
        mine = fold_pixels(fold)
        cal_p.append(calibrate_obstacle(mine["probs"].copy()[:, None, :], kx, ky, seg._index(OCCUPIED_CLASSES))[:, 0])
        cal_y.append(mine["y"])
        backend.photo = seg
        hold = json.loads((fold / "fold.json").read_text())["hold_out"]
        every = [g for f in FOLDS for g in f]
        for group, tile in pool_tiles([g for g in every if g not in hold]):
            for setting in SWEEP:
                seg.occupied_at, seg.uncertain_at, seg.block_close_m = setting
                dubai = tile.labels is not None
                pred = perceive_scene(backend, tile.image, meters_per_pixel=tile.meters_per_pixel,
                                      scene_profile="outdoor satellite image" if dubai else "outdoor aerial forest")
                r = score_dubai(pred, tile) if dubai else score_neon(pred, tile)
                rows[setting].append({"fold": k, "group": group, "name": tile.name, "dubai": dubai, **r})
        print(f"fold {k} ({', '.join(hold)}) scored", flush=True)
    probs, y = np.concatenate(cal_p), np.concatenate(cal_y)
    print(f"out-of-fold calibration ({len(y)} pixels, balanced per class; fold k's map fitted on the other folds): "
          f"ECE {100 * expected_calibration_error(probs, y):.1f} %")
    for row in obstacle_reliability(probs, y):
        print("  {}: {:>6} px  predicted {:.2f}  observed {:.2f}".format(*row))
    for setting, rs in rows.items():
        print(f"bars occupied {setting[0]:.2f}, uncertain {setting[1]:.2f}, block closing {setting[2]:.0f} m:")
        print("  " + summary(rs, DUBAI_CLASSES))
        for g in dict.fromkeys(r["group"] for r in rs):
            print(f"    {g[:24]}: " + summary([r for r in rs if r["group"] == g], DUBAI_CLASSES))
    (root / "loto.json").write_text(json.dumps({str(k): v for k, v in rows.items()}, default=float))


def summary(rs: list[dict], classes) -> str:
    """Pixel-pooled Dubai figures and crown-pooled NEON figures of score rows."""
    out = []
    d = [r for r in rs if r["dubai"]]
    if d:
        nb, no = sum(r["n_building"] for r in d), sum(r["n_open"] for r in d)
        b = sum(r["building_occupied"] * r["n_building"] for r in d if r["n_building"]) / max(nb, 1)
        o = sum(r["open_flyable"] * r["n_open"] for r in d if r["n_open"]) / max(no, 1)
        iou = []
        for name in classes[1:]:
            union = sum(r[f"union_{name}"] for r in d)
            iou.append(f"{100 * sum(r[f'inter_{name}'] for r in d) / union:.1f}" if union else "-")
        out.append(f"Dubai building occupied {100 * b:.1f} %, road+land flyable {100 * o:.1f} %, IoU "
                   + "/".join(iou))
    n = [r for r in rs if not r["dubai"]]
    if n:
        c = sum(r["n_crowns"] for r in n)
        occ = sum(r["centres_occupied"] * r["n_crowns"] for r in n) / max(c, 1)
        tree = sum(r["centres_in_tree"] * r["n_crowns"] for r in n) / max(c, 1)
        cover = float(np.mean([r["occupied_share"] - r["crown_share"] for r in n]))
        out.append(f"NEON centres occupied {100 * occ:.1f} %, in tree {100 * tree:.1f} %, cover over crowns "
                   f"{100 * cover:+.1f} pts")
    return "; ".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("train", "score"))
    parser.add_argument("root", type=Path)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--gsd-jitter", action="store_true")
    parser.add_argument("--pale-crowns", type=float, nargs="?", const=0.5, default=None, metavar="SHARE")
    parser.add_argument("--fold", type=int, action="append", help="train only this fold (repeatable)")
    args = parser.parse_args(argv)
    if args.command == "train":
        extra = ["--gsd-jitter"] * args.gsd_jitter + (["--pale-crowns", str(args.pale_crowns)] if args.pale_crowns else [])
        train(args.root, extra, args.jobs, args.fold)
    else:
        score(args.root)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
