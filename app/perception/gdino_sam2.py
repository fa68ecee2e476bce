"""The paper's baseline: Grounding DINO boxes for the inventory's phrases, then SAM 2.1 masks per box.

Needs the ``[models]`` extra and a local directory holding ``grounding_dino/`` and ``sam2/``
(each a ``save_pretrained`` model; Grounding DINO's with its BERT tokenizer). Both image
processors import torchvision, so the inputs are built here: ImageNet normalisation, the
shorter side resized to Grounding DINO's working size, SAM 2.1's square input; the prompt is
"class. class. class." in lower case and a query's label is the phrase whose tokens score highest.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from app.domain.semantic import SemanticMap, SemanticObject
from app.errors import PerceptionError
from app.perception.audit import AuditConfig, audit
from app.perception.instances import Instance, to_semantic_map
from app.perception.prompts import offline_model_dir, phrase_of, pick_device, to_instances

IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], np.float32)


def phrase_spans(offsets: list[tuple[int, int]], phrases: Sequence[str], text: str) -> list[int]:
    """For each token (character offsets into ``text``), the index of the phrase it belongs to, or -1."""
    bounds, start = [], 0
    for phrase in phrases:
        begin = text.index(phrase, start)
        bounds.append((begin, begin + len(phrase)))
        start = begin + len(phrase)
    owner = []
    for a, b in offsets:
        hit = [k for k, (p0, p1) in enumerate(bounds) if b > a >= p0 and b <= p1]
        owner.append(hit[0] if hit else -1)
    return owner


def query_labels(token_scores: np.ndarray, owner: Sequence[int], n_phrases: int) -> tuple[np.ndarray, np.ndarray]:
    """Per query (Q, T) sigmoid scores -> (best phrase index (Q,), its score (Q,)); a phrase scores its best token."""
    owner = np.asarray(owner)
    per_phrase = np.full((token_scores.shape[0], n_phrases), 0.0, np.float32)
    for k in range(n_phrases):
        cols = np.flatnonzero(owner[: token_scores.shape[1]] == k)
        if cols.size:
            per_phrase[:, k] = token_scores[:, cols].max(axis=1)
    return per_phrase.argmax(axis=1), per_phrase.max(axis=1)


class GroundingDinoSam2Backend:
    """Open-vocabulary boxes (Grounding DINO) refined into masks (SAM 2.1); loads on first use."""

    name = "gdino_sam2"

    def __init__(
        self,
        *,
        model_dir: str | Path,
        device: str = "auto",
        score_threshold: float = 0.35,
        mask_threshold: float = 0.5,
        find_threshold: float = 0.25,
        detector_side: int = 800,
    ) -> None:
        self.model_dir = Path(model_dir)
        self.device = device
        self.score_threshold = score_threshold
        self.mask_threshold = mask_threshold
        self.find_threshold = find_threshold
        self.detector_side = detector_side
        self._detector = self._tokenizer = self._segmenter = None

    def _load(self) -> None:
        if self._detector is not None:
            return
        try:
            import torch  # noqa: F401
            from transformers import AutoTokenizer, GroundingDinoForObjectDetection, Sam2Model
        except ImportError as exc:
            raise PerceptionError(f"the gdino_sam2 backend needs the [models] extra (torch, transformers): {exc}") from None
        root = offline_model_dir(self.model_dir)
        self.device = pick_device(self.device)
        self._detector = GroundingDinoForObjectDetection.from_pretrained(
            root / "grounding_dino", local_files_only=True).to(self.device).eval()
        self._tokenizer = AutoTokenizer.from_pretrained(root / "grounding_dino", local_files_only=True)
        self._segmenter = Sam2Model.from_pretrained(root / "sam2", local_files_only=True).to(self.device).eval()

    def _normalised(self, image_rgb: np.ndarray, size: tuple[int, int]):
        import torch

        resized = cv2.resize(image_rgb, size, interpolation=cv2.INTER_LINEAR).astype(np.float32) / 255.0
        return torch.from_numpy(((resized - IMAGENET_MEAN) / IMAGENET_STD).transpose(2, 0, 1)[None].copy()).to(self.device)

    def detect(self, image_rgb: np.ndarray, labels: Sequence[str], *, threshold: float):
        """(phrase index (N,), score (N,), normalised xyxy boxes (N, 4)) of the queries above ``threshold``."""
        import torch

        phrases = [phrase_of(label).lower() for label in labels]
        text = ". ".join(phrases) + "."
        rows, cols = image_rgb.shape[:2]
        scale = self.detector_side / min(rows, cols)
        size = (max(int(round(cols * scale)), 32), max(int(round(rows * scale)), 32))
        tokens = self._tokenizer([text], return_tensors="pt", return_offsets_mapping=True, truncation=True,
                                 max_length=int(self._detector.config.max_text_len))
        offsets = [tuple(o) for o in tokens.pop("offset_mapping")[0].tolist()]
        with torch.inference_mode():
            out = self._detector(pixel_values=self._normalised(image_rgb, size),
                                 **{k: v.to(self.device) for k, v in tokens.items()})
        token_scores = out.logits[0].sigmoid().float().cpu().numpy()
        owner = phrase_spans(offsets, phrases, text)
        best, score = query_labels(token_scores, owner, len(phrases))
        cx, cy, w, h = out.pred_boxes[0].float().cpu().numpy().T
        boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
        keep = score > threshold
        return best[keep], score[keep], boxes[keep]

    def segment(self, image_rgb: np.ndarray, labels: Sequence[str], *, threshold: float) -> list[Instance]:
        import torch

        self._load()
        best, score, boxes = self.detect(image_rgb, labels, threshold=threshold)
        if len(score) == 0:
            return []
        rows, cols = image_rgb.shape[:2]
        side = int(self._segmenter.config.vision_config.backbone_config.image_size[0]
                   if isinstance(self._segmenter.config.vision_config.backbone_config.image_size, (list, tuple))
                   else self._segmenter.config.vision_config.backbone_config.image_size)
        input_boxes = torch.from_numpy((np.clip(boxes, 0, 1) * side).astype(np.float32))[None].to(self.device)
        with torch.inference_mode():
            out = self._segmenter(pixel_values=self._normalised(image_rgb, (side, side)), input_boxes=input_boxes,
                                  multimask_output=False)
        mask_logits = out.pred_masks[0, :, 0].float().cpu().numpy()  # (N, h, w)
        instances: list[Instance] = []
        for k, label in enumerate(labels):
            sel = np.flatnonzero(best == k)
            if sel.size:
                instances += to_instances(score[sel], boxes[sel], mask_logits[sel], label=label,
                                          image_shape=(rows, cols), score_threshold=threshold,
                                          mask_threshold=self.mask_threshold, source=self.name)
        return instances

    def perceive(self, image_rgb: np.ndarray, *, meters_per_pixel: float, classes: Sequence[str]) -> SemanticMap:
        instances = self.segment(image_rgb, list(classes), threshold=self.score_threshold)
        kept = audit(instances, meters_per_pixel=meters_per_pixel, classes=classes,
                     config=AuditConfig(min_score=self.score_threshold))
        return to_semantic_map(kept, shape=image_rgb.shape[:2], meters_per_pixel=meters_per_pixel)

    def find(self, image_rgb: np.ndarray, label: str, *, meters_per_pixel: float) -> list[SemanticObject]:
        instances = self.segment(image_rgb, [label], threshold=self.find_threshold)
        kept = audit(instances, meters_per_pixel=meters_per_pixel,
                     config=AuditConfig(min_score=self.find_threshold, min_area_scale=0.5))
        return to_semantic_map(kept, shape=image_rgb.shape[:2], meters_per_pixel=meters_per_pixel).objects
