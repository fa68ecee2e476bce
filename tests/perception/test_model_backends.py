"""SAM3 and Grounding DINO + SAM 2.1 through their real code path, on tiny random-weight models.

The models are built from configs and saved to a temporary directory (no download), then
loaded by the backends exactly as real weights would be. Random weights give meaningless
masks, so the tests check shapes, thresholds, offline loading and the conversion into the
semantic map. Skipped where torch or transformers is not installed (the [models] extra).
"""

from __future__ import annotations

import numpy as np
import pytest

from app.config import Settings
from app.domain.masks import object_mask
from app.domain.semantic import SemanticMap
from app.errors import PerceptionError
from app.perception.factory import build_perception
from app.perception.occupancy import semantic_to_grid
from app.perception.prompts import to_instances
from app.perception.protocol import PerceptionBackend

IMAGE = (np.random.default_rng(0).random((90, 120, 3)) * 255).astype(np.uint8)


def test_conversion_thresholds_scores_and_resizes_masks():
    """Query 0 passes; query 1 scores too low; query 2 has an empty mask and keeps its box."""
    scores = np.array([0.9, 0.2, 0.6])
    boxes = np.array([[0.0, 0.0, 0.5, 0.5], [0.5, 0.5, 1.0, 1.0], [0.5, 0.5, 1.0, 1.0]])
    logits = np.full((3, 8, 8), -5.0, np.float32)
    logits[0, :4, :4] = 5.0
    out = to_instances(scores, boxes, logits, label="cars", image_shape=(40, 80), score_threshold=0.5,
                       mask_threshold=0.5, source="t")
    assert [i.label for i in out] == ["vehicle", "vehicle"]
    assert out[0].bbox == (0, 0, 40, 20) and out[0].score == pytest.approx(0.9)
    assert out[1].bbox == (40, 20, 80, 40) and out[1].mask.all()


def test_model_backend_without_model_dir_is_an_actionable_error():
    with pytest.raises(PerceptionError, match="MODEL_DIR"):
        build_perception(Settings(perception_backend="sam3"))


@pytest.fixture(scope="module")
def tiny_dirs(tmp_path_factory):
    pytest.importorskip("torch")
    transformers = pytest.importorskip("transformers")
    if not hasattr(transformers, "Sam3Model"):
        pytest.skip("transformers without Sam3Model")
    from tiny_models import save_tiny_gdino_sam2, save_tiny_sam3

    root = tmp_path_factory.mktemp("models")
    save_tiny_sam3(root / "sam3")
    save_tiny_gdino_sam2(root / "gdino_sam2")
    return root


def check_map(smap: SemanticMap, source: str) -> None:
    assert smap.image_size == (120, 90)
    for obj in smap.objects:
        assert obj.source == source and 0 <= obj.score <= 1
        x0, y0, x1, y1 = obj.bbox
        assert 0 <= x0 < x1 <= 120 and 0 <= y0 < y1 <= 90
        assert object_mask(obj, (90, 120)).any()
    semantic_to_grid(smap, shape=(90, 120), meters_per_pixel=0.5)


@pytest.mark.parametrize("name", ["sam3", "gdino_sam2"])
def test_tiny_model_backend_runs_end_to_end(tiny_dirs, name, monkeypatch):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    settings = Settings(perception_backend=name, perception_model_dir=tiny_dirs / name, perception_device="cpu",
                        perception_score_threshold=0.0, perception_find_threshold=0.0)
    backend = build_perception(settings)
    assert isinstance(backend, PerceptionBackend)
    if name == "gdino_sam2":
        backend.detector_side = 98
    # everything passes at threshold 0: one instance per query and phrase before the audit
    raw = backend.segment(IMAGE, ["tree", "vehicle"], threshold=0.0)
    assert raw and {i.label for i in raw} <= {"tree", "vehicle"}
    assert all(i.full_mask((90, 120)).shape == (90, 120) for i in raw)
    smap = backend.perceive(IMAGE, meters_per_pixel=0.5, classes=["tree", "vehicle"])
    check_map(smap, name)
    found = backend.find(IMAGE, "person", meters_per_pixel=0.5)
    assert all(o.label == "person" for o in found)
    # above every possible score nothing survives
    assert backend.segment(IMAGE, ["tree"], threshold=1.0) == []
