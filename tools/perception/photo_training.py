"""Offline training of the photograph model (issue 13): a pixel classifier over coarse land-cover classes
learned from real imagery (the split's train parts) and from outdoor renders under training styles,
calibrated by temperature on the split's dev parts, and the render / photograph gate.

``python -m tools.perception.photo_training`` writes ``app/perception/data/photo_mlp.npz``, ``photo_context_mlp.npz``,
``photo_segment_mlp.npz``, ``photo_calibration.npz`` and ``photo_gate.npz``;
``python -m tools.perception.photo_training --skip-gate --segment-only`` only the segment stage and the
isotonic calibration, over the committed first two stages.

``--pool`` trains on the split's train and dev parts pooled (Dubai tiles 1-4, the NEON images YELL 528000 and
SOAP_061 whole), less ``--hold-out`` groups; with no dev part left, each stage's temperature is fitted on
held-back training pixels and the isotonic map on the out-of-fold pixels of leave-one-tile-out folds
(``--folds``, trained by :mod:`tools.perception.photo_loto`). ``--gsd-jitter`` adds Dubai examples resized
with their stated m/px kept (:data:`MISSTATED_SCALES`). ``--out DIR`` writes the files elsewhere.

BLAS threads: on a loaded two-core machine ``OPENBLAS_NUM_THREADS=1`` makes the MLP training about 30 times
faster (65 ms against 2 ms of CPU a batch, measured), but the float rounding, and so the weights' bytes, depend
on the thread count: the committed weights were trained with the default (two threads on this machine), so
reproduce them without it. :mod:`tools.perception.photo_loto` sets one thread for its folds.

Label mapping, stated plainly:
- Dubai: building -> building, road -> road, water -> water, land -> open; **vegetation -> vegetation**
  although it holds lawn and trees alike (the masks do not separate them). The photo model therefore
  learns "vegetation" as *green cover that may hold trees*; the segmenter plans it uncertain (flown at a
  cost) unless the tree probability, learned from NEON crowns and rendered trees only, settles it.
- NEON: the ellipse inscribed in each crown box (or a crown's drawn polygon) -> tree; the rest of the tile
  (sand, grass, shadows, the corners of crown boxes) -> open. Pixels in a crown box but outside its crown are
  not sampled.
- Renders (outdoor layouts, :data:`tools.perception.training.TRAIN_SEEDS` styles and
  ``TRAIN_LAYOUT_SEEDS`` random layouts only): ontology classes folded as :data:`RENDER_FOLD`.
Never reads the split's test or spent parts nor the independent renderer. Not imported by the service.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from app.domain.ontology import normalise_label
from app.perception.features import photo_features
from app.perception.gate import GATE_WEIGHTS, RENDER_THRESHOLD, Gate, gate_features
from app.perception.mlp import PixelMLP, train_mlp
from app.perception.photo import (
    CALIBRATION,
    CONTEXT_WEIGHTS,
    PHOTO_WEIGHTS,
    SEGMENT_WEIGHTS,
    PhotoSegmenter,
    context_features,
    segment_features,
)
from app.perception.realdata import DUBAI_CLASSES, dubai_tiles, neon_tiles, pool_tiles, tile_crown_mask

PHOTO_CLASSES = ("open", "building", "road", "water", "vegetation", "tree", "obstacle")
DUBAI_FOLD = {"building": "building", "land": "open", "road": "road", "vegetation": "vegetation", "water": "water"}
RENDER_FOLD = {
    **{c: "building" for c in ("building", "roof", "shed", "damaged_structure", "container", "tank",
                               "solar_panel", "wall", "fence", "pillar", "rack", "table")},
    **{c: "obstacle" for c in ("vehicle", "debris", "person", "box", "animal", "uav", "fire", "smoke")},
    **{c: "road" for c in ("road", "parking_lot", "bridge", "landing_pad", "helipad", "loading_dock")},
    **{c: "vegetation" for c in ("vegetation", "grass", "crop_field")},
    "tree": "tree", "water": "water", "soil": "open", "floor": "open",
}
#: NEON crop examples sample this many times the per-class pixels of one Dubai image (see neon_crops)
NEON_BOOST = 4
#: the working image side [px] at which the photo model sees an image (as the segmenter does)
WORK_SIDE = 768
#: Dubai examples are also drawn resized by these factors with the stated 1.0 m/px kept (``--gsd-jitter``):
#: the tiles' real GSD is not published and differs per tile (0.8-2 m/px), so a user's stated scale is a
#: guess; the model learns not to read object size against it too literally
MISSTATED_SCALES = (0.65, 1.5)


class Pool(tuple):
    """The split's train and dev parts pooled, less the held-out groups (leave-one-tile-out)."""

    def __new__(cls, hold_out=()):
        return super().__new__(cls, ("pool", tuple(hold_out)))

    @property
    def hold_out(self) -> tuple[str, ...]:
        return self[1]


def _tiles(part, dubai: bool):
    """The Dubai (``dubai``) or NEON images of a split part name or a :class:`Pool`."""
    if isinstance(part, Pool):
        return (t for _g, t in pool_tiles(part.hold_out) if (t.labels is not None) == dubai)
    return dubai_tiles(part) if dubai else neon_tiles(part)


def working(image: np.ndarray, mpp: float, side: int = WORK_SIDE) -> tuple[np.ndarray, float, float]:
    """(image at most ``side`` px on its long side, its m/px, full/working scale)."""
    rows, cols = image.shape[:2]
    factor = max(rows, cols) / side
    if factor <= 1:
        return image, mpp, 1.0
    size = (max(int(round(cols / factor)), 1), max(int(round(rows / factor)), 1))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA), mpp * cols / size[0], cols / size[0]


def resize_labels(labels: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    return cv2.resize(labels, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)


def jitter(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Camera / season change: per-channel gain and a gamma (colour constancy is learned, not assumed)."""
    gain = rng.uniform(0.85, 1.15, 3) * rng.uniform(0.8, 1.2)
    out = (image.astype(np.float32) / 255.0 * gain) ** rng.uniform(0.8, 1.25)
    return np.clip(out * 255, 0, 255).astype(np.uint8)


def neon_crops(part, rng: np.random.Generator, n_crops: int = 4, pale: np.random.Generator | None = None,
               pale_share: float = 0.5):
    """Extra NEON examples: random crops (half to all of the tile) at 0.1-0.4 m/px, jittered. The forest
    tiles are few against the Dubai images and the renders; without these the photo model reads a
    meadow and a crown alike at drone scale. The dev parts are never cropped (scored as they are). With
    ``pale`` (``--pale-crowns SHARE``), ``pale_share`` of the crops have their crowns made pale
    (:func:`pale_crowns`), drawn from that generator so that ``rng``'s draws are the same as without."""
    for image, mpp, labels in real_examples(part, rng, dubai=False):
        for _ in range(n_crops):
            r, c = image.shape[:2]
            h, w = int(r * rng.uniform(0.5, 1.0)), int(c * rng.uniform(0.5, 1.0))
            y0, x0 = rng.integers(0, r - h + 1), rng.integers(0, c - w + 1)
            crop = jitter(np.ascontiguousarray(image[y0 : y0 + h, x0 : x0 + w]), rng)
            lab = np.ascontiguousarray(labels[y0 : y0 + h, x0 : x0 + w])
            if pale is not None and pale.random() < pale_share:
                crop = pale_crowns(crop, lab, pale)
            yield crop, mpp, lab


def pale_crowns(image: np.ndarray, labels: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The crop with its labelled crowns grey and bright, their texture and shadows kept: a dead or
    pale-leaved crown is a tree as much as a dark conifer is, and the dark-crowned YELL crop has none. The
    ground is untouched."""
    tree = labels == PHOTO_CLASSES.index("tree")
    if not tree.any():
        return image
    f = image.astype(np.float32)
    lum = f.mean(axis=2, keepdims=True)
    pale = lum * rng.uniform(0.5, 0.9) + rng.uniform(90.0, 150.0) + rng.normal(0.0, 5.0, 3).astype(np.float32)
    f[tree] = pale[tree]
    return np.clip(f, 0, 255).astype(np.uint8)


def real_examples(part, rng: np.random.Generator, *, scales=(1.0,), augment: bool = True, dubai: bool = True,
                  misstated=()):
    """(image, m/px, label map over PHOTO_CLASSES with -1 = not sampled) of the split's real ``part`` (a part
    name or a :class:`Pool`); Dubai images also resized by each of ``misstated`` with their m/px kept."""
    for tile in _tiles(part, True) if dubai else ():
        fold = np.array([-1] + [PHOTO_CLASSES.index(DUBAI_FOLD[c]) for c in DUBAI_CLASSES[1:]])
        labels = fold[tile.labels].astype(np.int16)
        for s in scales:
            yield scaled(tile.image, tile.meters_per_pixel, labels, s, rng, augment)
        for s in misstated:
            image, _mpp, lab = scaled(tile.image, tile.meters_per_pixel, labels, s, rng, augment)
            yield image, tile.meters_per_pixel, lab
    for tile in _tiles(part, False):
        shape = tile.image.shape[:2]
        labels = np.zeros(shape, np.int16)
        boxes = np.zeros(shape, bool)
        for x0, y0, x1, y1 in tile.crowns.astype(int):
            boxes[y0:y1, x0:x1] = True
        labels[boxes] = -1
        labels[tile_crown_mask(tile, shape)] = PHOTO_CLASSES.index("tree")
        for s in (*scales, 0.5, 0.25):
            yield scaled(tile.image, tile.meters_per_pixel, labels, s, rng, augment)


def scaled(image, mpp, labels, s, rng, augment):
    if s != 1.0:
        size = (max(int(image.shape[1] * s), 8), max(int(image.shape[0] * s), 8))
        image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
        labels = cv2.resize(labels, size, interpolation=cv2.INTER_NEAREST)
        mpp = mpp / s
    return (jitter(image, rng) if augment else image), mpp, labels


def render_examples(n_styles: int = 6, n_layouts: int = 16):
    """Outdoor renders under training styles and training random layouts, labels folded."""
    from tools.perception.training import (
        TRAIN_LAYOUT_SEEDS,
        TRAIN_SEEDS,
        label_map,
        random_variant,
        render_variant,
        scene_layouts,
    )

    renders = [render_variant(d, s) for d in scene_layouts() if not d.layout.indoor for s in TRAIN_SEEDS[:n_styles]]
    renders += [random_variant(s) for s in TRAIN_LAYOUT_SEEDS[: 2 * n_layouts : 2]]  # even seeds: outdoor
    for image, truth in renders:
        classes = ["background"] + sorted({normalise_label(o["label"]) for o in truth["objects"]})
        labels = label_map(truth, image.shape[:2], classes)
        fold = np.array([PHOTO_CLASSES.index(RENDER_FOLD.get(c, "open")) if k else 0 for k, c in enumerate(classes)])
        yield image, truth["meters_per_pixel"], fold[labels].astype(np.int16)


def _take_per_class(feats: np.ndarray, lab: np.ndarray, rng: np.random.Generator, per_class: int,
                    xs: list[np.ndarray], ys: list[np.ndarray]) -> None:
    """Append up to ``per_class`` rows of ``feats`` (and their labels) drawn from each labelled class
    (labels < 0 are unlabelled and skipped)."""
    for k in np.unique(lab):
        if k < 0:
            continue
        idx = np.flatnonzero(lab == k)
        take = rng.choice(idx, size=min(per_class, idx.size), replace=False)
        xs.append(feats[take])
        ys.append(lab[take])


def sample_pixels(examples, rng: np.random.Generator, per_class: int):
    xs, ys = [], []
    for image, mpp, labels in examples:
        work, wmpp, _ = working(image, mpp)
        lab = resize_labels(labels, work.shape[:2]).ravel()
        feats = photo_features(work, wmpp)
        _take_per_class(feats.reshape(-1, feats.shape[-1]), lab, rng, per_class, xs, ys)
    return np.concatenate(xs), np.concatenate(ys).astype(np.int64)


def sample_context(examples, seg: PhotoSegmenter, rng: np.random.Generator, per_class: int):
    """Second-stage inputs (first-stage probabilities in context) of pixels sampled per class."""
    xs, ys = [], []
    for image, mpp, labels in examples:
        probs, wmpp, _ = seg.probabilities(image, mpp)
        lab = resize_labels(labels, probs.shape[:2]).ravel()
        feats = context_features(probs, wmpp)
        _take_per_class(feats.reshape(-1, feats.shape[-1]), lab, rng, per_class, xs, ys)
    return np.concatenate(xs), np.concatenate(ys).astype(np.int64)


def train_context(args, rng: np.random.Generator) -> None:
    """Fit, calibrate (dev temperature) and save the second stage over the first stage's probabilities."""
    seg = PhotoSegmenter(out_path(args, PHOTO_WEIGHTS))
    seg.context, seg.segment = None, None  # the first stage alone
    train, _dev = parts(args)
    x, y = sample_context(real_examples(train, rng, scales=(1.0, 0.5), misstated=args.misstated), seg, rng,
                          args.per_class)
    xn, yn = sample_context(neon_crops(train, rng, **pale_args(args, 2)), seg, rng, args.per_class * NEON_BOOST)
    x, y = np.concatenate([x, xn]), np.concatenate([y, yn])
    xr, yr = sample_context(render_examples(n_styles=3, n_layouts=8), seg, rng, args.per_class // 3)
    x, y = np.concatenate([x, xr]), np.concatenate([y, yr])
    counts = np.bincount(y, minlength=len(PHOTO_CLASSES)).astype(np.float64)
    weight = (counts.sum() / np.maximum(counts, 1)) ** 0.5
    model = train_mlp(x, y, list(PHOTO_CLASSES), hidden=(48,), epochs=args.epochs, batch=1024, lr=3e-3,
                      weight_decay=1e-5, class_weight=weight / weight.mean())
    print(f"context stage: {len(y)} pixels, training accuracy {np.mean(model.logits(x).argmax(axis=1) == y):.3f}")
    xd, yd = (sample_context(real_examples(_dev, rng, augment=False), seg, rng, args.per_class) if _dev is not None
              else held_back(x, y, rng))
    report(model, xd, yd)
    model.save(out_path(args, CONTEXT_WEIGHTS))
    print(f"wrote {out_path(args, CONTEXT_WEIGHTS)}")


def sample_segment(examples, seg: PhotoSegmenter, rng: np.random.Generator, per_class: int):
    """Third-stage inputs (second-stage probabilities with their superpixel's and block's features) of
    pixels sampled per class, on the working image as the segmenter sees it."""
    xs, ys = [], []
    for image, mpp, labels in examples:
        work, wmpp, _ = working(image, mpp)
        probs, kept = seg.stages(work, wmpp)
        feats = segment_features(work, probs, kept, wmpp)
        lab = resize_labels(labels, work.shape[:2]).ravel()
        _take_per_class(feats.reshape(-1, feats.shape[-1]), lab, rng, per_class, xs, ys)
    return np.concatenate(xs), np.concatenate(ys).astype(np.int64)


def train_segment(args, rng: np.random.Generator) -> None:
    """Fit, calibrate (dev temperature) and save the segment stage over the first two stages: the
    residential blocks of the Dubai masks (houses + gardens + driveways labelled building as a whole) are
    a property of a superpixel and its block, not of a pixel."""
    seg = PhotoSegmenter(out_path(args, PHOTO_WEIGHTS))
    seg.segment = None
    train, _dev = parts(args)
    x, y = sample_segment(real_examples(train, rng, scales=(1.0, 0.5), misstated=args.misstated), seg, rng,
                          args.per_class)
    xn, yn = sample_segment(neon_crops(train, rng, **pale_args(args, 3)), seg, rng, args.per_class * NEON_BOOST)
    xr, yr = sample_segment(render_examples(n_styles=3, n_layouts=8), seg, rng, args.per_class // 3)
    x, y = np.concatenate([x, xn, xr]), np.concatenate([y, yn, yr])
    counts = np.bincount(y, minlength=len(PHOTO_CLASSES)).astype(np.float64)
    weight = (counts.sum() / np.maximum(counts, 1)) ** 0.5
    model = train_mlp(x, y, list(PHOTO_CLASSES), hidden=(args.segment_hidden,), epochs=args.segment_epochs, batch=1024,
                      lr=3e-3, weight_decay=1e-5, class_weight=weight / weight.mean())
    print(f"segment stage: {len(y)} pixels, training accuracy {np.mean(model.logits(x).argmax(axis=1) == y):.3f}")
    xd, yd = (sample_segment(real_examples(_dev, rng, augment=False), seg, rng, args.per_class) if _dev is not None
              else held_back(x, y, rng))
    model = report(model, xd, yd)
    model.save(out_path(args, SEGMENT_WEIGHTS))
    print(f"wrote {out_path(args, SEGMENT_WEIGHTS)}")


def isotonic(x: np.ndarray, y: np.ndarray, n_bins: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Knots (x, q) of the non-decreasing weighted least-squares fit of ``y`` on ``x`` (pool adjacent
    violators over ``n_bins`` quantile bins of ``x``: knot = the bin's mean x), spanning [0, 1]."""
    edges = np.unique(np.quantile(x, np.linspace(0, 1, n_bins + 1)))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    w = np.bincount(idx, minlength=len(edges) - 1).astype(np.float64)
    keep = w > 0
    cx = (np.bincount(idx, weights=x, minlength=len(w)) / np.maximum(w, 1))[keep]
    cy = (np.bincount(idx, weights=y.astype(np.float64), minlength=len(w)) / np.maximum(w, 1))[keep]
    w = w[keep]
    values, weights, xs = [], [], []
    for xv, v, wv in zip(cx, cy, w):
        values.append(v), weights.append(wv), xs.append([xv])
        while len(values) > 1 and values[-2] > values[-1]:
            tw = weights[-2] + weights[-1]
            values[-2] = (values[-2] * weights[-2] + values[-1] * weights[-1]) / tw
            weights[-2] = tw
            xs[-2] += xs[-1]
            values.pop(), weights.pop(), xs.pop()
    kx = np.array([xv for block in xs for xv in block])
    ky = np.array([v for v, block in zip(values, xs) for _ in block])
    kx = np.concatenate([[0.0], kx, [1.0]])
    ky = np.concatenate([[ky[0]], ky, [ky[-1]]])
    kx, first = np.unique(kx, return_index=True)
    return kx.astype(np.float32), np.maximum.accumulate(ky[first]).astype(np.float32)


def obstacle_pixels(part, seg: PhotoSegmenter, rng: np.random.Generator, per_class: int):
    """(summed obstacle probability, truth obstacle, class probabilities, class) of pixels of the split's
    ``part`` sampled per class as in training, through the whole segmenter (its calibration off)."""
    ps, ys = [], []
    for image, mpp, labels in real_examples(part, rng, augment=False):
        seg._last = None
        probs, _, _ = seg.probabilities(image, mpp)
        lab = resize_labels(labels, probs.shape[:2]).ravel()
        _take_per_class(probs.reshape(-1, probs.shape[-1]), lab, rng, per_class, ps, ys)
    p, y = np.concatenate(ps), np.concatenate(ys).astype(np.int64)
    occ = [PHOTO_CLASSES.index(c) for c in ("building", "tree", "obstacle")]
    return p[:, occ].sum(axis=1), np.isin(y, occ), p, y


def train_calibration(args, rng: np.random.Generator) -> None:
    """Isotonic map of the summed obstacle probability, fitted on the dev parts' pixels after all three
    stages (each already temperature-scaled): the stages were over-confident above 0.7."""
    if args.pool:
        # out of fold: each leave-one-tile-out model on the tiles it did not see (tools.perception.photo_loto)
        from tools.perception.photo_loto import out_of_fold_pixels

        p, truth, probs, y = out_of_fold_pixels(args.folds)
        where = f"out-of-fold pixels of {len(args.folds)} leave-one-tile-out folds"
    else:
        seg = PhotoSegmenter(out_path(args, PHOTO_WEIGHTS))
        seg.calibration = None
        p, truth, probs, y = obstacle_pixels("dev", seg, rng, args.per_class)
        where = "dev pixels"
    kx, ky = isotonic(p, truth.astype(np.float64))
    np.savez(out_path(args, CALIBRATION), x=kx, y=ky)
    print(f"calibration: {len(p)} {where}, {len(kx)} knots; ECE before {expected_calibration_error(probs, y):.3f}")
    for row in obstacle_reliability(probs, y):
        print("  before {}: {} px, predicted {:.2f}, observed {:.2f}".format(*row))
    print(f"wrote {out_path(args, CALIBRATION)}")


def parts(args):
    """(training examples' part, dev part or None): the split's train and dev parts, or with ``--pool`` the
    pooled train + dev parts less ``--hold-out`` and no dev part (its temperatures are then fitted on
    held-back training pixels, :func:`held_back`, and its calibration out of fold)."""
    if args.pool:
        return Pool(args.hold_out), None
    return "train", "dev"


def held_back(x: np.ndarray, y: np.ndarray, rng: np.random.Generator, n: int = 40_000):
    """A random sample of training rows, to fit a stage's temperature when no dev part is kept apart."""
    take = rng.choice(len(y), size=min(n, len(y)), replace=False)
    return x[take], y[take]


def pale_args(args, stage: int) -> dict:
    """:func:`neon_crops`' pale-crown arguments for a stage (``--pale-crowns SHARE``: a generator of its own
    per stage and the share), or none."""
    share = getattr(args, "pale_crowns", None)
    return {} if not share else {"pale": np.random.default_rng(1000 + stage), "pale_share": share}


def out_path(args, default: Path) -> Path:
    """Where a model file is written (and read by the next stage): ``--out`` or app/perception/data."""
    return default if args.out is None else args.out / default.name


def report(model: PixelMLP, xd: np.ndarray, yd: np.ndarray) -> PixelMLP:
    """Fold the dev temperature into ``model`` and print dev accuracy, ECE and obstacle reliability."""
    logits = model.logits(xd)
    temperature = fit_temperature(logits, yd)
    before = model.probabilities(xd)
    model = fold_temperature(model, temperature)
    after = model.probabilities(xd)
    print(f"dev pixels {len(yd)}: accuracy {np.mean(after.argmax(axis=1) == yd):.3f}; temperature {temperature:.2f}; "
          f"ECE {expected_calibration_error(before, yd):.3f} -> {expected_calibration_error(after, yd):.3f}")
    pred = after.argmax(axis=1)
    for k, name in enumerate(PHOTO_CLASSES):
        if (yd == k).any():
            print(f"  dev {name}: recall {np.mean(pred[yd == k] == k):.2f} ({int((yd == k).sum())} px)")
    for row in obstacle_reliability(after, yd):
        print("  obstacle probability {}: {} px, predicted {:.2f}, observed {:.2f}".format(*row))
    return model


def fold_temperature(model: PixelMLP, temperature: float) -> PixelMLP:
    """The model with its logits divided by ``temperature`` (folded into the last layer)."""
    model.weights[-1] = (model.weights[-1] / temperature).astype(np.float32)
    model.biases[-1] = (model.biases[-1] / temperature).astype(np.float32)
    return model


def fit_temperature(logits: np.ndarray, y: np.ndarray) -> float:
    """The temperature minimising the negative log-likelihood on held-back pixels (grid search)."""
    best, best_t = np.inf, 1.0
    for t in np.exp(np.linspace(np.log(0.3), np.log(5.0), 60)):
        z = logits / t
        z = z - z.max(axis=1, keepdims=True)
        nll = -np.mean(z[np.arange(len(y)), y] - np.log(np.exp(z).sum(axis=1)))
        if nll < best:
            best, best_t = nll, float(t)
    return best_t


def expected_calibration_error(probs: np.ndarray, y: np.ndarray, bins: int = 10) -> float:
    """ECE of the top-class probability (equal-width bins)."""
    conf = probs.max(axis=1)
    correct = probs.argmax(axis=1) == y
    edges = np.linspace(0, 1, bins + 1)
    ece = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (conf > lo) & (conf <= hi)
        if sel.any():
            ece += sel.mean() * abs(correct[sel].mean() - conf[sel].mean())
    return float(ece)


def obstacle_reliability(probs: np.ndarray, y: np.ndarray, bins=(0, 0.1, 0.2, 0.35, 0.5, 0.7, 0.9, 1.0)) -> list:
    """(bin, pixels, mean predicted obstacle probability, observed obstacle share) of the occupied decision."""
    occ = [PHOTO_CLASSES.index(c) for c in ("building", "tree", "obstacle")]
    p = probs[:, occ].sum(axis=1)
    truth = np.isin(y, occ)
    rows = []
    for lo, hi in zip(bins[:-1], bins[1:]):
        sel = (p >= lo) & (p < hi if hi < 1 else p <= hi)
        if sel.any():
            rows.append((f"{lo:.2f}-{hi:.2f}", int(sel.sum()), float(p[sel].mean()), float(truth[sel].mean())))
    return rows


def degrade_photo(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A photograph as a user's tool may hand it over: smoothed (Gaussian, bilateral, median), reduced and
    enlarged again, JPEG-compressed or left as it is. It is still a photograph (the gate must say so)."""
    kind = rng.integers(0, 6)
    if kind == 0:
        return image
    if kind == 1:
        return cv2.GaussianBlur(image, (0, 0), float(rng.uniform(0.7, 2.5)))
    if kind == 2:
        return cv2.bilateralFilter(image, 7, float(rng.uniform(20, 60)), float(rng.uniform(3, 7)))
    if kind == 3:
        return cv2.medianBlur(image, int(rng.choice([3, 5])))
    if kind == 4:
        f = float(rng.uniform(0.2, 0.5))
        small = cv2.resize(image, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
        return cv2.resize(small, (image.shape[1], image.shape[0]), interpolation=cv2.INTER_LINEAR)
    _ok, buf = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(25, 70))])
    return cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1]


def degrade_render(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A render as it may reach the service: as drawn, JPEG-compressed (light) or reduced."""
    kind = rng.integers(0, 3)
    if kind == 0:
        return image
    if kind == 1:
        _ok, buf = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(80, 95))])
        return cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1]
    f = float(rng.uniform(0.6, 0.9))
    return cv2.resize(image, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)


def gate_renders(seeds, layout_seeds) -> list[np.ndarray]:
    from tools.perception.training import random_variant, render_variant, scene_layouts

    out = [render_variant(d, s)[0] for d in scene_layouts() for s in seeds]
    return out + [random_variant(s)[0] for s in layout_seeds]


def gate_photos(part: str, rng: np.random.Generator, n_crops: int):
    """Random crops (any size) of the split's real ``part``, at full and half scale, each degraded."""
    for image, _mpp, _ in real_examples(part, rng, scales=(1.0, 0.5), augment=part == "train"):
        for _ in range(n_crops):
            r, c = image.shape[:2]
            h, w = int(r * rng.uniform(0.3, 1.0)), int(c * rng.uniform(0.3, 1.0))
            y0, x0 = rng.integers(0, r - h + 1), rng.integers(0, c - w + 1)
            yield degrade_photo(np.ascontiguousarray(image[y0 : y0 + h, x0 : x0 + w]), rng)


def train_gate(rng: np.random.Generator) -> PixelMLP:
    """Logistic gate (render = 0, photograph = 1) on per-crop statistics; every crop is a sample. Renders:
    the committed looks and training styles of the scene layouts, training random layouts; photographs:
    the split's train parts, cropped and degraded (:func:`degrade_photo`). Checked on the held-out
    render styles / layouts and the split's dev photographs (degraded too)."""
    from tools.perception.training import HELDOUT_LAYOUT_SEEDS, HELDOUT_SEEDS, TRAIN_LAYOUT_SEEDS, TRAIN_SEEDS

    xs, ys = [], []
    for image in gate_renders([None, *TRAIN_SEEDS[:10]], TRAIN_LAYOUT_SEEDS[:30]):
        for variant in (image, degrade_render(image, rng)):
            f = gate_features(variant)
            xs.append(f)
            ys.append(np.zeros(len(f), int))
    for image in gate_photos("train", rng, 6):
        f = gate_features(image)
        xs.append(f)
        ys.append(np.ones(len(f), int))
    x, y = np.concatenate(xs), np.concatenate(ys)
    counts = np.bincount(y, minlength=2).astype(np.float64)
    weight = counts.sum() / counts
    model = train_mlp(x, y, ["render", "photo"], hidden=(8,), epochs=300, batch=64, lr=3e-3, weight_decay=1e-3,
                      class_weight=weight / weight.mean())
    acc = np.mean(model.logits(x).argmax(axis=1) == y)
    print(f"gate: {len(y)} crops ({int(counts[0])} of renders, {int(counts[1])} of photos), training accuracy {acc:.3f}")
    gate = Gate(model=model, synthetic_weights=None)
    renders = gate_renders(list(HELDOUT_SEEDS), list(HELDOUT_LAYOUT_SEEDS[::2]))
    p_r = [gate.render_probability(im) for im in renders]
    p_p = [gate.render_probability(im) for im in gate_photos("dev", rng, 4)]
    print(f"gate dev: held-out renders P(render) min {min(p_r):.3f} ({sum(p >= RENDER_THRESHOLD for p in p_r)}/"
          f"{len(p_r)} to the render path); dev photographs P(render) max {max(p_p):.3f} "
          f"({sum(p >= RENDER_THRESHOLD for p in p_p)}/{len(p_p)} to the render path)")
    return model


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=15)
    parser.add_argument("--per-class", type=int, default=1500)
    parser.add_argument("--gate-only", action="store_true")
    parser.add_argument("--skip-gate", action="store_true")
    parser.add_argument("--context-only", action="store_true", help="retrain the second stage only")
    parser.add_argument("--segment-only", action="store_true", help="retrain the third (segment) stage only")
    parser.add_argument("--calibration-only", action="store_true", help="refit the isotonic calibration only")
    parser.add_argument("--segment-hidden", type=int, default=48)
    parser.add_argument("--segment-epochs", type=int, default=20)
    parser.add_argument("--cache", type=Path, default=None, help="sampled pixel features cache (.npz)")
    parser.add_argument("--hidden", type=int, nargs="+", default=[64, 48])
    parser.add_argument("--render-share", type=float, default=1 / 3, help="render pixels per class vs real")
    parser.add_argument("--pool", action="store_true",
                        help="train on the split's train + dev parts pooled (less --hold-out); calibration out of fold")
    parser.add_argument("--hold-out", nargs="*", default=[], help="pooled groups left out (tile4, SOAP_061, ...)")
    parser.add_argument("--folds", type=Path, nargs="*", default=[],
                        help="leave-one-tile-out fold directories whose out-of-fold pixels fit the calibration")
    parser.add_argument("--no-calibration", action="store_true", help="train the stages only (a fold)")
    parser.add_argument("--gsd-jitter", action="store_true",
                        help=f"Dubai examples also resized by {MISSTATED_SCALES} with the stated m/px kept")
    parser.add_argument("--out", type=Path, default=None, help="directory for the model files (default: the app's)")
    parser.add_argument("--pale-crowns", type=float, nargs="?", const=0.5, default=None, metavar="SHARE",
                        help="this share (0.5 without one) of the NEON training crops with their crowns made pale")
    args = parser.parse_args(argv)
    args.misstated = MISSTATED_SCALES if args.gsd_jitter else ()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        for f in (PHOTO_WEIGHTS, CONTEXT_WEIGHTS, SEGMENT_WEIGHTS):  # a stage-only run reads the committed rest
            if not (args.out / f.name).is_file():
                (args.out / f.name).write_bytes(f.read_bytes())
    if args.pool and not args.no_calibration and not args.folds and not args.gate_only:
        parser.error("--pool fits its calibration out of fold: give --folds DIR... or --no-calibration")
    calibrate = (lambda: None) if args.no_calibration else (lambda: train_calibration(args, rng))
    rng = np.random.default_rng(0)
    if not args.skip_gate:
        gate = train_gate(rng)
        gate.save(GATE_WEIGHTS)
    if args.gate_only:
        return 0
    if args.context_only:
        train_context(args, rng)
        train_segment(args, rng)
        calibrate()
        return 0
    if args.segment_only:
        train_segment(args, rng)
        calibrate()
        return 0
    if args.calibration_only:
        calibrate()
        return 0
    if args.cache is not None and args.cache.is_file():
        with np.load(args.cache) as data:
            x, y, xr, yr, xd, yd = (data[k] for k in ("x", "y", "xr", "yr", "xd", "yd"))
    else:
        train, dev = parts(args)
        x, y = sample_pixels(real_examples(train, rng, scales=(1.0, 0.5), misstated=args.misstated), rng,
                             args.per_class)
        xn, yn = sample_pixels(neon_crops(train, rng, **pale_args(args, 1)), rng, args.per_class * NEON_BOOST)
        x, y = np.concatenate([x, xn]), np.concatenate([y, yn])
        xr, yr = sample_pixels(render_examples(), rng, args.per_class // 3)
        xd, yd = sample_pixels(real_examples(dev, rng, augment=False), rng, args.per_class) if dev else held_back(x, y, rng)
        if args.cache is not None:
            np.savez(args.cache, x=x, y=y, xr=xr, yr=yr, xd=xd, yd=yd)
    keep = rng.random(len(yr)) < min(args.render_share * 3, 1.0)
    xr, yr = xr[keep], yr[keep]
    print(f"{len(y)} real pixels, {len(yr)} render pixels")
    x, y = np.concatenate([x, xr]), np.concatenate([y, yr])
    counts = np.bincount(y, minlength=len(PHOTO_CLASSES)).astype(np.float64)
    weight = (counts.sum() / np.maximum(counts, 1)) ** 0.5
    model = train_mlp(x, y, list(PHOTO_CLASSES), hidden=tuple(args.hidden), epochs=args.epochs, batch=1024, lr=3e-3,
                      weight_decay=1e-5, class_weight=weight / weight.mean())
    print(f"training accuracy {np.mean(model.logits(x).argmax(axis=1) == y):.3f}")
    model = report(model, xd, yd)
    model.save(out_path(args, PHOTO_WEIGHTS))
    print(f"wrote {out_path(args, PHOTO_WEIGHTS)}")
    train_context(args, rng)
    train_segment(args, rng)
    calibrate()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
