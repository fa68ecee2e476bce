"""A small multilayer perceptron in numpy: the pixel classifier of the classical segmenter.

Trained offline on the project's renders (:mod:`tools.perception.training`), committed as a
few-kB ``.npz``; inference is two matrix products per pixel batch.
"""

from __future__ import annotations

import ctypes
import glob
import os
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _openblas():
    """(get, set) of the thread count of numpy's bundled OpenBLAS, or None (another BLAS, no wheel library)."""
    libs = glob.glob(os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs", "libscipy_openblas*"))
    for path in libs:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for get, set_ in (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                          ("openblas_get_num_threads", "openblas_set_num_threads")):
            if hasattr(lib, get) and hasattr(lib, set_):
                return getattr(lib, get), getattr(lib, set_)
    return None


_BLAS = _openblas()
_BLAS_LOCK = threading.Lock()
_BLAS_STATE = {"depth": 0, "saved": 0}


@contextmanager
def single_thread_blas():
    """Matrix products on one BLAS thread while inside (restored on leaving; nested and concurrent uses
    restore once, when the last one leaves). The pixel MLP's products are thin (34 -> 64 -> 48 -> 26 a
    pixel): two OpenBLAS threads spend about twice the CPU for them, and their sums depend on the thread
    count, so one thread also makes the probabilities the same on every machine."""
    if _BLAS is None:
        yield
        return
    get, set_ = _BLAS
    with _BLAS_LOCK:
        if _BLAS_STATE["depth"] == 0:
            _BLAS_STATE["saved"] = int(get())
            set_(1)
        _BLAS_STATE["depth"] += 1
    try:
        yield
    finally:
        with _BLAS_LOCK:
            _BLAS_STATE["depth"] -= 1
            if _BLAS_STATE["depth"] == 0:
                set_(_BLAS_STATE["saved"])


@dataclass
class PixelMLP:
    """Standardised features -> ReLU hidden layers -> softmax over ``classes``."""

    classes: list[str]
    mean: np.ndarray
    scale: np.ndarray
    weights: list[np.ndarray]
    biases: list[np.ndarray]

    def logits(self, features: np.ndarray) -> np.ndarray:
        """(N, F) -> (N, K) logits."""
        h = (features - self.mean) / self.scale
        for k, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ w + b
            if k < len(self.weights) - 1:
                np.maximum(h, 0, out=h)
        return h

    def probabilities(self, features: np.ndarray, *, batch: int = 131_072) -> np.ndarray:
        """(N, F) -> (N, K) softmax; the standardisation is folded into the first layer (one pass less)."""
        w0 = (self.weights[0] / self.scale[:, None]).astype(np.float32)
        b0 = (self.biases[0] - (self.mean / self.scale) @ self.weights[0]).astype(np.float32)
        layers = [(w0, b0), *zip(self.weights[1:], self.biases[1:])]
        out = np.empty((features.shape[0], len(self.classes)), np.float32)
        with single_thread_blas():
            self._forward(features, layers, out, batch)
        return out

    @staticmethod
    def _forward(features: np.ndarray, layers, out: np.ndarray, batch: int) -> None:
        for s in range(0, features.shape[0], batch):
            h = features[s : s + batch]
            for k, (w, b) in enumerate(layers):
                h = h @ w
                h += b
                if k < len(layers) - 1:
                    np.maximum(h, 0, out=h)
            h -= h.max(axis=1, keepdims=True)
            np.exp(h, out=h)
            np.divide(h, h.sum(axis=1, keepdims=True), out=out[s : s + batch])  # straight into the output

    def save(self, path: Path) -> None:
        arrays = {f"w{k}": w for k, w in enumerate(self.weights)} | {f"b{k}": b for k, b in enumerate(self.biases)}
        np.savez_compressed(path, classes=np.array(self.classes), mean=self.mean, scale=self.scale,
                            layers=np.array(len(self.weights)), **arrays)

    @classmethod
    def load(cls, path: Path) -> PixelMLP:
        with np.load(path) as data:
            n = int(data["layers"])
            return cls([str(c) for c in data["classes"]], data["mean"].astype(np.float32),
                       data["scale"].astype(np.float32),
                       [data[f"w{k}"].astype(np.float32) for k in range(n)],
                       [data[f"b{k}"].astype(np.float32) for k in range(n)])


@dataclass
class ObstacleMaxMLP:
    """Two pixel models over the same classes read as one: the free classes from ``learned`` (a model trained on
    more looks), every obstacle class at the larger of the two models' probabilities, renormalised. So where
    either model sees an obstacle the pixel keeps that obstacle probability: the added training can turn
    uncertain ground into its free class, but a roof the first model held is not given up because the second
    calls it road (issue 13, session 11: the synthetic route's pixel model with the third renderer)."""

    base: PixelMLP
    learned: PixelMLP
    obstacle: np.ndarray  # (K,) bool: the obstacle classes (background excluded)

    def __post_init__(self) -> None:
        self.obstacle = np.asarray(self.obstacle, bool)
        if self.base.classes != self.learned.classes or len(self.obstacle) != len(self.base.classes):
            raise ValueError("ObstacleMaxMLP: both models must have the same classes, in the same order")

    @property
    def classes(self) -> list[str]:
        return self.base.classes

    def probabilities(self, features: np.ndarray, *, batch: int = 131_072) -> np.ndarray:
        out = self.learned.probabilities(features, batch=batch)
        base = self.base.probabilities(features, batch=batch)
        np.maximum(out, base, out=out, where=self.obstacle[None, :])  # in place: no gathered column copies
        out /= out.sum(axis=1, keepdims=True)
        return out


def train_mlp(
    x: np.ndarray, y: np.ndarray, classes: list[str], *, hidden: tuple[int, ...] = (48, 48), epochs: int = 25,
    batch: int = 1024, lr: float = 3e-3, weight_decay: float = 1e-5, class_weight: np.ndarray | None = None,
    seed: int = 0, sample_weight: np.ndarray | None = None,
) -> PixelMLP:
    """Adam on softmax cross-entropy; ``class_weight`` (K,) rebalances rare classes, ``sample_weight``
    (N,) weighs single samples (a cost-sensitive decision)."""
    rng = np.random.default_rng(seed)
    mean = x.mean(axis=0)
    scale = x.std(axis=0) + 1e-6
    xs = ((x - mean) / scale).astype(np.float32)
    sizes = [x.shape[1], *hidden, len(classes)]
    weights = [rng.normal(0, np.sqrt(2 / a), (a, b)).astype(np.float32) for a, b in zip(sizes[:-1], sizes[1:])]
    biases = [np.zeros(b, np.float32) for b in sizes[1:]]
    params = weights + biases
    m = [np.zeros_like(p) for p in params]
    v = [np.zeros_like(p) for p in params]
    cw = np.ones(len(classes), np.float32) if class_weight is None else class_weight.astype(np.float32)
    t = 0
    for epoch in range(epochs):
        order = rng.permutation(len(xs))
        rate = lr * (0.5 * (1 + np.cos(np.pi * epoch / epochs)))
        for s in range(0, len(order), batch):
            idx = order[s : s + batch]
            acts = [xs[idx]]
            for k, (w, b) in enumerate(zip(weights, biases)):
                z = acts[-1] @ w + b
                acts.append(np.maximum(z, 0) if k < len(weights) - 1 else z)
            z = acts[-1] - acts[-1].max(axis=1, keepdims=True)
            p = np.exp(z)
            p /= p.sum(axis=1, keepdims=True)
            sample_w = cw[y[idx]] if sample_weight is None else cw[y[idx]] * sample_weight[idx]
            p[np.arange(len(idx)), y[idx]] -= 1
            grad = p * (sample_w / sample_w.sum())[:, None]
            grads_w, grads_b = [], []
            for k in range(len(weights) - 1, -1, -1):
                grads_w.insert(0, acts[k].T @ grad + weight_decay * weights[k])
                grads_b.insert(0, grad.sum(axis=0))
                if k:
                    grad = (grad @ weights[k].T) * (acts[k] > 0)
            t += 1
            for i, (p_, g_) in enumerate(zip(params, grads_w + grads_b)):
                m[i] = 0.9 * m[i] + 0.1 * g_
                v[i] = 0.999 * v[i] + 0.001 * g_ * g_
                p_ -= rate * (m[i] / (1 - 0.9**t)) / (np.sqrt(v[i] / (1 - 0.999**t)) + 1e-8)
    return PixelMLP(list(classes), mean.astype(np.float32), scale.astype(np.float32), weights, biases)
