"""SAM3 through ``transformers`` (paper §III-B): image features once, one pass per noun phrase.

Needs the ``[models]`` extra (torch, transformers >= 5 with ``Sam3Model``) and a local model
directory (``save_pretrained`` layout with its tokenizer); nothing is downloaded. The image
processor is bypassed because it imports torchvision: the image is resized to the model's
square input, scaled to [-1, 1]; the prompt is tokenised to 32 tokens; scores are
``sigmoid(pred_logits) * sigmoid(presence_logits)``, boxes normalised xyxy, masks logits.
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

TEXT_LENGTH = 32


class Sam3Backend:
    """Promptable concept segmentation with SAM3; loads the model on first use."""

    name = "sam3"

    def __init__(
        self,
        *,
        model_dir: str | Path,
        device: str = "auto",
        score_threshold: float = 0.4,
        mask_threshold: float = 0.5,
        find_threshold: float = 0.25,
    ) -> None:
        self.model_dir = Path(model_dir)
        self.device = device
        self.score_threshold = score_threshold
        self.mask_threshold = mask_threshold
        self.find_threshold = find_threshold
        self._model = None
        self._tokenizer = None

    def _load(self) -> None:
        if self._model is not None:
            return
        try:
            import torch  # noqa: F401
            from transformers import AutoTokenizer, Sam3Model
        except ImportError as exc:
            raise PerceptionError(
                f"the sam3 backend needs the [models] extra (torch, transformers with Sam3Model): {exc}"
            ) from None
        path = offline_model_dir(self.model_dir)
        self.device = pick_device(self.device)
        self._model = Sam3Model.from_pretrained(path, local_files_only=True).to(self.device).eval()
        self._tokenizer = AutoTokenizer.from_pretrained(path, local_files_only=True)

    @property
    def input_size(self) -> int:
        self._load()
        return int(self._model.config.vision_config.backbone_config.image_size)

    def pixel_values(self, image_rgb: np.ndarray):
        """(1, 3, S, S) float tensor: bilinear resize to the model's input, (x/255 - 0.5) / 0.5."""
        import torch

        size = self.input_size
        resized = cv2.resize(image_rgb, (size, size), interpolation=cv2.INTER_LINEAR).astype(np.float32)
        scaled = (resized / 255.0 - 0.5) / 0.5
        return torch.from_numpy(scaled.transpose(2, 0, 1)[None].copy()).to(self.device)

    def segment(self, image_rgb: np.ndarray, labels: Sequence[str], *, threshold: float) -> list[Instance]:
        """Raw instances of every label: one vision pass, one decoder pass per noun phrase."""
        import torch

        self._load()
        rows, cols = image_rgb.shape[:2]
        instances: list[Instance] = []
        with torch.inference_mode():
            vision = self._model.get_vision_features(pixel_values=self.pixel_values(image_rgb))
            for label in labels:
                tokens = self._tokenizer(
                    [phrase_of(label)], padding="max_length", max_length=TEXT_LENGTH, truncation=True,
                    return_tensors="pt",
                ).to(self.device)
                out = self._model(vision_embeds=vision, input_ids=tokens["input_ids"],
                                  attention_mask=tokens["attention_mask"])
                scores = out.pred_logits.sigmoid()
                if out.presence_logits is not None:
                    scores = scores * out.presence_logits.sigmoid()
                instances += to_instances(
                    scores[0].float().cpu().numpy(),
                    out.pred_boxes[0].float().cpu().numpy(),
                    out.pred_masks[0].float().cpu().numpy(),
                    label=label, image_shape=(rows, cols), score_threshold=threshold,
                    mask_threshold=self.mask_threshold, source=self.name,
                )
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
