"""Loading a scenario directory (DESIGN.md): scenario.json, image.png, optional semantic.json and truth.json."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from pydantic import ValidationError

from app.domain.scenario import Scenario
from app.domain.semantic import SemanticMap
from app.errors import InputError, format_validation_error

IMAGE_NAMES = ("image.png", "image.jpg", "image.jpeg")


@dataclass
class LoadedScenario:
    directory: Path
    scenario: Scenario
    image_size: tuple[int, int]  # (width, height) pixels
    image_path: Path | None
    semantic_map: SemanticMap | None
    truth: dict[str, Any] | None

    @property
    def grid_shape(self) -> tuple[int, int]:
        """(rows, cols) of the image-resolution grid."""
        return self.image_size[1], self.image_size[0]

    @property
    def map_size_m(self) -> tuple[float, float]:
        mpp = self.scenario.meters_per_pixel
        return self.image_size[0] * mpp, self.image_size[1] * mpp

    def load_image(self) -> np.ndarray:
        """The observation as an RGB uint8 array."""
        if self.image_path is None:
            raise InputError("scenario has no image.png", where=str(self.directory))
        return read_image(self.image_path)


def read_image(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise InputError("not a readable PNG or JPEG image", where=str(path))
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}", where=str(path)) from None


def load_scenario(directory: str | Path) -> LoadedScenario:
    """Read and validate a scenario directory; raises :class:`InputError` naming what and where."""
    directory = Path(directory)
    spec_path = directory / "scenario.json"
    if not spec_path.is_file():
        raise InputError("no scenario.json in the directory", where=str(directory))
    try:
        scenario = Scenario.model_validate(_read_json(spec_path))
    except ValidationError as exc:
        raise InputError(format_validation_error(exc), where=str(spec_path)) from None

    semantic_map = None
    semantic_path = directory / "semantic.json"
    if semantic_path.is_file():
        try:
            semantic_map = SemanticMap.model_validate(_read_json(semantic_path))
        except ValidationError as exc:
            raise InputError(format_validation_error(exc), where=str(semantic_path)) from None
    truth_path = directory / "truth.json"
    truth = _read_json(truth_path) if truth_path.is_file() else None

    image_path = next((directory / n for n in IMAGE_NAMES if (directory / n).is_file()), None)
    if image_path is not None:
        header = cv2.imread(str(image_path), cv2.IMREAD_UNCHANGED)
        if header is None:
            raise InputError("not a readable PNG or JPEG image", where=str(image_path))
        image_size = (int(header.shape[1]), int(header.shape[0]))
    elif semantic_map is not None and semantic_map.image_size is not None:
        image_size = tuple(semantic_map.image_size)  # type: ignore[assignment]
    else:
        raise InputError("needs image.png, or semantic.json with image_size", where=str(directory))
    return LoadedScenario(directory, scenario, image_size, image_path, semantic_map, truth)
