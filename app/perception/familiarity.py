"""How familiar an image looks to the perception it is routed to: a continuous out-of-distribution score.

Issue 13 ("safety when unsure"): on imagery the default was not tuned on, the route's model leaves obstacles
free. The gate routes by crop statistics and cannot tell the project's style-shifted renders or another
renderer's scenes from photographs well enough (session 7: on the independent renderer, 18 of 49 held-out
scenes went to the photo route and 57.5 % of their obstacle cells stayed free). This module measures, in
the pretrained cue's own feature space (:class:`app.perception.pretrained.PretrainedFeatures`), how far an
image's statistics are from the images the cue's head was trained on, per *family* of those images:

- ``photo``: the real split's train tiles (Dubai tiles 1-3 and tile 4's parts 1-6, the YELL 528000 crop's
  left 60 %), what the photo route is for;
- ``render``: the project's own look (random-style built-in layouts and random outdoor layouts);
- ``synthetic``: the project's renders with style shift (including the broad look), what the synthetic
  route is for.

An image's *descriptor* is the mean and the standard deviation over its 2 m cells of the 152 pretrained
features (:func:`descriptor`), standardised by the reference pool's spread. Its distance to a family is the
distance to that family's nearest reference image, in units of the family's own spread: the 90th
percentile of its images' leave-one-out nearest-neighbour distances (:meth:`Familiarity.distances`; 1.0:
as near as a typical member of the family is to the others). The references are built by
``python -m tools.perception.familiarity_build CACHE`` from the head's training cache (no other data).

:func:`photo_unfamiliarity` turns that into a number in [0, 1] for an image on the photo route: 0 when it
is at least as near the photographs as to the synthetic families (ratio up to :data:`PHOTO_RATIO_FAMILIAR`),
1 when it is much nearer the synthetic ones (ratio :data:`PHOTO_RATIO_UNFAMILIAR` or more), linear in the
log ratio in between. :mod:`app.perception.pretrained` widens the cue's uncertain band with it,
continuously, from the photo route's bars towards the bars for other looks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

FAMILIARITY_DATA = Path(__file__).with_name("data") / "cue_familiarity.npz"
#: the families of the head's training images (:func:`family_of` names them from the cache's file names)
FAMILIES = ("photo", "render", "synthetic")
#: leave-one-out quantile that sets each family's distance unit
UNIT_QUANTILE = 0.9
#: photo route: an image whose distance to the photographs is at most this many times its distance to the
#: nearest synthetic family is familiar (0), from :data:`PHOTO_RATIO_UNFAMILIAR` times on it is unfamiliar
#: (1). Set on development images only: the real split's dev tiles reach at most 1.48 (SOAP_061), the
#: style-shift and broad dev renders the gate sends to the photo route at least 2.3 (5 images).
PHOTO_RATIO_FAMILIAR = 1.6
PHOTO_RATIO_UNFAMILIAR = 2.2


def descriptor(cell_features: np.ndarray) -> np.ndarray:
    """(2F,) mean and standard deviation over the cells of (R, C, F) or (N, F) features."""
    f = np.asarray(cell_features, np.float32).reshape(-1, cell_features.shape[-1])
    return np.concatenate([f.mean(axis=0), f.std(axis=0)]).astype(np.float32)


def family_of(name: str) -> str | None:
    """The family of a head-training cache file (``tools/perception/pretrained_training.py build``), by its
    stem: ``real_*`` photographs, ``layout*`` / ``style*`` the project's look, ``shift*`` the style-shifted
    renders; None for anything else."""
    if name.startswith("real"):
        return "photo"
    if name.startswith(("layout", "style")):
        return "render"
    if name.startswith("shift"):
        return "synthetic"
    return None


def nn_unit(refs: np.ndarray, quantile: float = UNIT_QUANTILE) -> float:
    """The family's distance unit: ``quantile`` of its members' leave-one-out nearest-neighbour distances."""
    d = np.linalg.norm(refs[:, None, :] - refs[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.quantile(d.min(axis=1), quantile))


def build(descriptors: dict[str, list[np.ndarray]]) -> dict[str, np.ndarray]:
    """The arrays of :data:`FAMILIARITY_DATA` from each family's training-image descriptors."""
    pool = np.concatenate([np.stack(v) for v in descriptors.values()])
    mean, scale = pool.mean(axis=0), pool.std(axis=0) + 1e-3
    out = {"mean": mean.astype(np.float32), "scale": scale.astype(np.float32),
           "families": np.array(sorted(descriptors))}
    for fam, rows in sorted(descriptors.items()):
        z = ((np.stack(rows) - mean) / scale).astype(np.float32)
        out[f"refs_{fam}"] = z
        out[f"unit_{fam}"] = np.array(nn_unit(z), np.float32)
    return out


class Familiarity:
    """Distances of an image's pretrained-feature statistics to each family of the head's training images."""

    def __init__(self, path: Path = FAMILIARITY_DATA) -> None:
        with np.load(path) as data:
            self.mean = data["mean"].astype(np.float32)
            self.scale = data["scale"].astype(np.float32)
            self.families = [str(f) for f in data["families"]]
            self.refs = {f: data[f"refs_{f}"].astype(np.float32) for f in self.families}
            self.unit = {f: float(data[f"unit_{f}"]) for f in self.families}

    def distances(self, cell_features: np.ndarray) -> dict[str, float]:
        """Per family: distance to its nearest training image over the family's unit (1: a typical member)."""
        z = (descriptor(cell_features) - self.mean) / self.scale
        return {f: float(np.linalg.norm(r - z, axis=1).min() / self.unit[f]) for f, r in self.refs.items()}


def photo_unfamiliarity(distances: dict[str, float]) -> float:
    """In [0, 1]: how much nearer the synthetic families than the photographs an image on the photo route is
    (0: a photograph as far as the references can tell; 1: it looks like synthetic imagery)."""
    synth = min(distances.get("render", math.inf), distances.get("synthetic", math.inf))
    photo = distances.get("photo", math.inf)
    if not math.isfinite(synth) or not math.isfinite(photo):
        return 0.0
    ratio = photo / max(synth, 1e-6)
    lo, hi = math.log(PHOTO_RATIO_FAMILIAR), math.log(PHOTO_RATIO_UNFAMILIAR)
    return float(min(max((math.log(max(ratio, 1e-6)) - lo) / (hi - lo), 0.0), 1.0))
