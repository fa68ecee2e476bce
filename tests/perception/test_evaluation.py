"""Paper §IV-B metrics on hand-made truth/prediction pairs whose scores are known by counting."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.domain.semantic import SemanticMap, SemanticObject
from app.perception.evaluation import box_iou, format_table, macro_average, match, score_scene, truth_map

SHAPE = (100, 100)


def box_object(oid: str, label: str, box: tuple[float, float, float, float], **kw) -> SemanticObject:
    return SemanticObject(id=oid, label=label, bbox=box, **kw)


def semantic(*objects: SemanticObject) -> SemanticMap:
    return SemanticMap(image_size=(100, 100), meters_per_pixel=0.1, objects=list(objects))


def test_box_iou_known_values():
    a = np.array([[0, 0, 10, 10]])
    b = np.array([[0, 0, 10, 10], [5, 0, 15, 10], [20, 20, 30, 30]])
    assert np.allclose(box_iou(a, b), [[1.0, 50 / 150, 0.0]])


def test_hungarian_is_one_to_one_and_class_aware():
    """Two predictions on one reference give one match; a wrong class never matches class-aware."""
    pred = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60]])
    truth = np.array([[0, 0, 10, 10], [50, 50, 60, 60]])
    pairs = match(pred, ["tree", "tree", "vehicle"], truth, ["tree", "person"])
    assert pairs == [(0, 0)]
    assert sorted(match(pred, ["tree", "tree", "vehicle"], truth, ["tree", "person"], class_aware=False)) == [
        (0, 0), (2, 1)]


def test_hungarian_prefers_the_assignment_that_matches_more():
    """Greedy best-IoU would give the middle prediction to the first reference and lose one match."""
    truth = np.array([[0, 0, 10, 10], [4, 0, 14, 10]])
    pred = np.array([[2, 0, 12, 10], [0, 0, 10, 10]])
    pairs = match(pred, ["tree", "tree"], truth, ["tree", "tree"])
    assert len(pairs) == 2


def test_scene_scores_count_tp_fp_fn_labels_and_critical():
    truth = semantic(
        box_object("t1", "building", (0, 0, 40, 40)),
        box_object("t2", "car", (60, 60, 70, 70)),        # normalises to vehicle (critical)
        box_object("t3", "person", (80, 10, 84, 14)),     # critical, missed
    )
    pred = semantic(
        box_object("p1", "building", (0, 0, 40, 38)),     # TP
        box_object("p2", "tree", (60, 60, 70, 70)),       # localised, wrong label: FP and FN
        box_object("p3", "tree", (45, 0, 55, 10)),        # spurious: FP
    )
    s = score_scene(pred, truth, shape=SHAPE, meters_per_pixel=0.1, name="toy")
    assert (s.tp, s.fp, s.fn) == (1, 2, 2)
    assert s.precision == pytest.approx(1 / 3) and s.recall == pytest.approx(1 / 3)
    assert s.f1 == pytest.approx(1 / 3)
    assert (s.localised, s.label_correct) == (2, 1) and s.label_accuracy == pytest.approx(0.5)
    assert (s.critical_truth, s.critical_tp) == (2, 0) and s.critical_recall == 0.0
    assert s.per_class["vehicle"] == {"tp": 0, "fn": 1, "fp": 0}


def test_occupancy_envelope_iou_and_false_free():
    """Reference obstacle 40x40 = 1600 cells; prediction covers its left half and 400 cells outside."""
    truth = semantic(box_object("t", "building", (0, 0, 40, 40)), box_object("r", "road", (0, 50, 100, 60)))
    pred = semantic(box_object("p", "building", (0, 0, 20, 40)), box_object("q", "tree", (50, 0, 60, 40)))
    s = score_scene(pred, truth, shape=SHAPE, meters_per_pixel=0.1)
    assert s.occupancy_iou == pytest.approx(800 / (1600 + 400))
    assert s.false_free == pytest.approx(800 / 1600)


def test_uncertain_prediction_over_obstacle_counts_as_false_free():
    truth = semantic(box_object("t", "vehicle", (0, 0, 10, 10)))
    pred = semantic(box_object("p", "person", (0, 0, 10, 10)))
    assert score_scene(pred, truth, shape=SHAPE, meters_per_pixel=0.1).false_free == 1.0


def test_truth_planning_override_is_honoured():
    truth = truth_map({"objects": [{"id": "b", "label": "bridge", "bbox": [0, 0, 10, 10],
                                    "polygon": [[0, 0], [10, 0], [10, 10], [0, 10]], "planning": "occupied"}]},
                      image_size=(100, 100), meters_per_pixel=0.1)
    s = score_scene(semantic(), truth, shape=SHAPE, meters_per_pixel=0.1)
    assert s.false_free == 1.0 and s.recall == 0.0 and s.precision == 0.0


def test_macro_average_skips_undefined_and_table_prints():
    truth = semantic(box_object("t", "building", (0, 0, 40, 40)))
    a = score_scene(semantic(box_object("p", "building", (0, 0, 40, 40))), truth, shape=SHAPE, meters_per_pixel=0.1,
                    name="a")
    b = score_scene(semantic(), truth, shape=SHAPE, meters_per_pixel=0.1, name="b")
    macro = macro_average([a, b])
    assert macro["recall"] == pytest.approx(0.5)
    assert math.isnan(macro["critical_recall"])  # neither scene has a critical reference
    table = format_table([a, b])
    assert "Precision (%)" in table and "False-free (%)" in table and "macro" in table
