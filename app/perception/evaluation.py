"""Perception evaluation as in paper §IV-B, and the ``agenticswarm eval-perception`` command (Table I).

Predictions and references are normalised to the ontology, then matched one to one by
Hungarian assignment (class agreement and box IoU >= 0.5) for precision, recall and F1;
label accuracy is measured over class-agnostic localised matches (IoU >= 0.5); critical
recall over :data:`MISSION_CRITICAL` references. The navigation side compares Phi of the
prediction with Phi of the reference at image resolution, before inflation: the occupancy
envelope is every occupied or no-fly cell, and the false-free rate is the share of the
reference envelope the prediction leaves passable (free or uncertain). Scenes are
macro-averaged; a metric a scene cannot define (no critical reference) is left out of its mean.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from app.domain.grid import OCCUPIED
from app.domain.ontology import CLASS_PLANNING, MISSION_CRITICAL, normalise_label
from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.occupancy import semantic_to_grid

IOU_THRESHOLD = 0.5
_INFEASIBLE = 1e6


@dataclass
class SceneScores:
    """Counts and rates of one scene; rates are fractions in [0, 1] (NaN when undefined)."""

    name: str
    n_pred: int
    n_truth: int
    tp: int
    fp: int
    fn: int
    localised: int
    label_correct: int
    critical_truth: int
    critical_tp: int
    occupancy_iou: float
    false_free: float
    per_class: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else (1.0 if self.fn == 0 else 0.0)

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else math.nan

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r > 0 else 0.0

    @property
    def label_accuracy(self) -> float:
        return self.label_correct / self.localised if self.localised else math.nan

    @property
    def critical_recall(self) -> float:
        return self.critical_tp / self.critical_truth if self.critical_truth else math.nan

    def rates(self) -> dict[str, float]:
        return {m: getattr(self, m) for m in METRICS}

    def to_json(self) -> dict:
        return {**asdict(self), **{k: _finite(v) for k, v in self.rates().items()}}


#: Table I rows, in order
METRICS = ("precision", "recall", "f1", "label_accuracy", "critical_recall", "occupancy_iou", "false_free")
TITLES = {
    "precision": "Precision (%)", "recall": "Recall (%)", "f1": "F1 (%)", "label_accuracy": "Label accuracy (%)",
    "critical_recall": "Critical recall (%)", "occupancy_iou": "Occupancy IoU (%)", "false_free": "False-free (%)",
}


def _finite(value: float) -> float | None:
    return None if math.isnan(value) else round(value, 4)


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU matrix (n, m) of boxes ``a`` (n, 4) and ``b`` (m, 4), [x0, y0, x1, y1]."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    ix = np.clip(np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0]), 0, None)
    iy = np.clip(np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1]), 0, None)
    inter = ix * iy
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    union = area_a[:, None] + area_b[None, :] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


def match(
    pred_boxes: np.ndarray,
    pred_labels: Sequence[str],
    truth_boxes: np.ndarray,
    truth_labels: Sequence[str],
    *,
    class_aware: bool = True,
    iou_threshold: float = IOU_THRESHOLD,
) -> list[tuple[int, int]]:
    """One-to-one (prediction, reference) pairs with IoU >= ``iou_threshold`` (and equal class when
    ``class_aware``) maximising total IoU (Hungarian assignment on 1 - IoU)."""
    if len(pred_labels) == 0 or len(truth_labels) == 0:
        return []
    iou = box_iou(pred_boxes, truth_boxes)
    ok = iou >= iou_threshold
    if class_aware:
        ok &= np.asarray(pred_labels, dtype=object)[:, None] == np.asarray(truth_labels, dtype=object)[None, :]
    cost = np.where(ok, 1.0 - iou, _INFEASIBLE)
    rows, cols = linear_sum_assignment(cost)
    return [(int(r), int(c)) for r, c in zip(rows, cols) if ok[r, c]]


def truth_map(truth: dict, *, image_size: tuple[int, int], meters_per_pixel: float) -> SemanticMap:
    """The reference of a ``truth.json`` as a semantic map (its ``planning`` kept as the override)."""
    objects = []
    for k, item in enumerate(truth.get("objects", [])):
        planning = item.get("planning")
        objects.append(
            SemanticObject(
                id=str(item.get("id", f"truth_{k}")),
                label=normalise_label(str(item["label"])),
                bbox=tuple(float(v) for v in item["bbox"]),
                polygon=[tuple(p) for p in item["polygon"]] if item.get("polygon") else None,
                planning=planning if planning in {"free", "uncertain", "occupied", "no_fly"} else None,
                source="truth",
            )
        )
    return SemanticMap(image_size=image_size, meters_per_pixel=meters_per_pixel, objects=objects)


def envelope(semantic_map: SemanticMap, *, shape: tuple[int, int], meters_per_pixel: float) -> np.ndarray:
    """Boolean occupancy envelope (occupied or no-fly cells) of Phi(semantic_map), before inflation."""
    grid = semantic_to_grid(semantic_map, shape=shape, meters_per_pixel=meters_per_pixel)
    return grid.cells >= OCCUPIED


def score_scene(
    prediction: SemanticMap, truth: SemanticMap, *, shape: tuple[int, int], meters_per_pixel: float, name: str = ""
) -> SceneScores:
    """Detection, labelling and navigation scores of one scene (``shape`` = image rows, cols)."""
    p_labels = [normalise_label(o.label) for o in prediction.objects]
    t_labels = [normalise_label(o.label) for o in truth.objects]
    p_boxes = np.array([o.bbox for o in prediction.objects], dtype=np.float64).reshape(-1, 4)
    t_boxes = np.array([o.bbox for o in truth.objects], dtype=np.float64).reshape(-1, 4)

    pairs = match(p_boxes, p_labels, t_boxes, t_labels)
    localised = match(p_boxes, p_labels, t_boxes, t_labels, class_aware=False)
    matched_truth = {j for _, j in pairs}
    matched_pred = {i for i, _ in pairs}
    critical = [j for j, label in enumerate(t_labels) if label in MISSION_CRITICAL]

    per_class: dict[str, dict[str, int]] = {}
    for j, label in enumerate(t_labels):
        entry = per_class.setdefault(label, {"tp": 0, "fn": 0, "fp": 0})
        entry["tp" if j in matched_truth else "fn"] += 1
    for i, label in enumerate(p_labels):
        if i not in matched_pred:
            per_class.setdefault(label, {"tp": 0, "fn": 0, "fp": 0})["fp"] += 1

    pred_env = envelope(prediction, shape=shape, meters_per_pixel=meters_per_pixel)
    true_env = envelope(truth, shape=shape, meters_per_pixel=meters_per_pixel)
    inter = int(np.logical_and(pred_env, true_env).sum())
    union = int(np.logical_or(pred_env, true_env).sum())
    truth_cells = int(true_env.sum())
    return SceneScores(
        name=name,
        n_pred=len(p_labels),
        n_truth=len(t_labels),
        tp=len(pairs),
        fp=len(p_labels) - len(pairs),
        fn=len(t_labels) - len(pairs),
        localised=len(localised),
        label_correct=sum(1 for i, j in localised if p_labels[i] == t_labels[j]),
        critical_truth=len(critical),
        critical_tp=sum(1 for j in critical if j in matched_truth),
        occupancy_iou=inter / union if union else 1.0,
        false_free=(truth_cells - inter) / truth_cells if truth_cells else 0.0,
        per_class=per_class,
    )


def named_detection_rates(prediction: SemanticMap, truth: SemanticMap) -> dict[str, float]:
    """Precision, recall and F1 of one scene over the predictions that name an ontology class (matched as
    :func:`score_scene` does). A class-less region (the pretrained cue's ``obstacle``, an object demoted for
    want of evidence) holds cells for the planner but names no object for grounding; :func:`score_scene`
    counts it as a false detection, this figure leaves it out. A secondary figure, beside Table I's."""
    named = [o for o in prediction.objects if normalise_label(o.label) in CLASS_PLANNING]
    p_labels = [normalise_label(o.label) for o in named]
    t_labels = [normalise_label(o.label) for o in truth.objects]
    p_boxes = np.array([o.bbox for o in named], dtype=np.float64).reshape(-1, 4)
    t_boxes = np.array([o.bbox for o in truth.objects], dtype=np.float64).reshape(-1, 4)
    tp = len(match(p_boxes, p_labels, t_boxes, t_labels))
    precision = tp / len(named) if named else (1.0 if not t_labels else 0.0)
    recall = tp / len(t_labels) if t_labels else math.nan
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {"precision": precision, "recall": recall, "f1": f1}


def macro_average(scores: Sequence[SceneScores]) -> dict[str, float]:
    """Mean of each rate over the scenes that define it (NaN when none does)."""
    out = {}
    for metric in METRICS:
        values = [v for v in (getattr(s, metric) for s in scores) if not math.isnan(v)]
        out[metric] = float(np.mean(values)) if values else math.nan
    return out


def format_table(scores: Sequence[SceneScores], *, title: str = "macro") -> str:
    """Table I: one column per scene and the macro average, rates in percent."""
    names = [s.name for s in scores] + [title]
    columns = [s.rates() for s in scores] + [macro_average(scores)]
    width = max(10, *(len(n) + 1 for n in names))
    head = f"{'Metric':<21}" + "".join(f"{n:>{width}}" for n in names)
    lines = [head, "-" * len(head)]
    for metric in METRICS:
        cells = "".join(
            f"{'-':>{width}}" if math.isnan(c[metric]) else f"{100 * c[metric]:>{width}.1f}" for c in columns
        )
        lines.append(f"{TITLES[metric]:<21}{cells}")
    counts = "".join(f"{f'{s.tp}/{s.n_pred}/{s.n_truth}':>{width}}" for s in scores)
    lines.append(f"{'TP/pred/truth':<21}{counts}")
    return "\n".join(lines)


def scores_json(scores: Sequence[SceneScores]) -> str:
    return json.dumps(
        {"scenes": [s.to_json() for s in scores], "macro": {k: _finite(v) for k, v in macro_average(scores).items()}},
        indent=2,
    )
