"""The perception stage's Protocol: one backend turns a top-down RGB image into a semantic map.

The embedded default (:mod:`app.perception.classical`) and the model backends
(:mod:`app.perception.sam3`, :mod:`app.perception.gdino_sam2`) implement it alike; the
service picks one with :func:`app.perception.factory.build_perception`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from app.domain.semantic import SemanticMap, SemanticObject


@runtime_checkable
class PerceptionBackend(Protocol):
    """Generic scene pass plus targeted grounding of one named entity (paper §III-B)."""

    #: short name recorded as each object's ``source``
    name: str

    def perceive(self, image_rgb: np.ndarray, *, meters_per_pixel: float, classes: Sequence[str]) -> SemanticMap:
        """Semantic map of ``image_rgb`` (uint8, rows x cols x 3) restricted to ``classes`` (ontology names,
        the open inventory), audited: fragments merged, spurious instances dropped."""
        ...

    def find(self, image_rgb: np.ndarray, label: str, *, meters_per_pixel: float) -> list[SemanticObject]:
        """Targeted grounding: every instance of ``label`` the backend can find, with a more permissive
        threshold than the generic pass. The caller decides what to keep; ids are unique per call."""
        ...
