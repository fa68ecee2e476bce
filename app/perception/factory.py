"""Choosing the perception backend from settings; model backends are imported only when chosen."""

from __future__ import annotations

from app.config import Settings
from app.errors import PerceptionError
from app.perception.protocol import PerceptionBackend


def build_perception(settings: Settings, *, backend: str | None = None) -> PerceptionBackend:
    """The backend ``settings.perception_backend`` (or ``backend``) names; models load on first use."""
    name = backend or settings.perception_backend
    if name == "classical":
        from app.perception.classical import ClassicalSegmenter

        return ClassicalSegmenter(
            score_threshold=settings.perception_score_threshold,
            find_threshold=settings.perception_find_threshold,
            max_side_px=settings.perception_max_side_px,
            domain=settings.perception_domain,
            max_full_side_px=settings.perception_max_full_side_px,
        )
    if name in ("sam3", "gdino_sam2"):
        if settings.perception_model_dir is None:
            raise PerceptionError(
                f"perception backend {name!r} needs AGENTICSWARM_PERCEPTION_MODEL_DIR: a local directory with the "
                "model weights (they are never downloaded at run time)"
            )
        kwargs = dict(
            model_dir=settings.perception_model_dir,
            device=settings.perception_device,
            score_threshold=settings.perception_score_threshold,
            mask_threshold=settings.perception_mask_threshold,
            find_threshold=settings.perception_find_threshold,
        )
        if name == "sam3":
            from app.perception.sam3 import Sam3Backend

            return Sam3Backend(**kwargs)
        from app.perception.gdino_sam2 import GroundingDinoSam2Backend

        return GroundingDinoSam2Backend(**kwargs)
    raise PerceptionError(f"unknown perception backend {name!r}: use classical, sam3 or gdino_sam2")
