"""``agenticswarm eval-perception DIR...``: run perception on scenario directories and print Table I.

Reads each directory's scenario.json, image and truth.json itself (never semantic.json: the
point is to see the scene), so it needs nothing above the perception layer.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import cv2
from pydantic import ValidationError

from app.config import Settings, get_settings
from app.domain.scenario import Scenario
from app.errors import AgenticSwarmError, InputError
from app.perception.evaluation import SceneScores, format_table, score_scene, scores_json, truth_map
from app.perception.factory import build_perception
from app.perception.protocol import PerceptionBackend
from app.perception.scene import perceive_scene

IMAGE_NAMES = ("image.png", "image.jpg", "image.jpeg")


def evaluate_directory(directory: Path, backend: PerceptionBackend) -> tuple[SceneScores, float]:
    """Scores of one scenario directory and the perception wall time [s]."""
    spec_path, truth_path = directory / "scenario.json", directory / "truth.json"
    image_path = next((directory / n for n in IMAGE_NAMES if (directory / n).is_file()), None)
    if not spec_path.is_file() or not truth_path.is_file() or image_path is None:
        raise InputError("needs scenario.json, image.png and truth.json", where=str(directory))
    try:
        scenario = Scenario.model_validate_json(spec_path.read_text())
    except ValidationError as exc:
        raise InputError(f"invalid scenario.json: {exc.errors()[0]['msg']}", where=str(spec_path)) from None
    bgr = cv2.imread(str(image_path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError("not a readable PNG or JPEG image", where=str(image_path))
    image = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    mpp = scenario.meters_per_pixel
    targets = [t.target_class for t in scenario.tasks or [] if t.target_class]
    start = time.perf_counter()
    prediction = perceive_scene(
        backend, image, meters_per_pixel=mpp, scene_profile=scenario.scene_profile,
        instruction=scenario.instruction, targets=targets,
    )
    elapsed = time.perf_counter() - start
    shape = image.shape[:2]
    truth = truth_map(json.loads(truth_path.read_text()), image_size=(shape[1], shape[0]), meters_per_pixel=mpp)
    return score_scene(prediction, truth, shape=shape, meters_per_pixel=mpp, name=scenario.name), elapsed


def main_eval(dirs: Sequence[str], *, settings: Settings, backend: str | None = None, as_json: bool = False) -> int:
    """Print Table I (or JSON) for the directories; 0 on success."""
    perception = build_perception(settings, backend=backend)
    scores, times = [], []
    for d in dirs:
        s, t = evaluate_directory(Path(d), perception)
        scores.append(s)
        times.append(t)
    if as_json:
        print(scores_json(scores))
    else:
        print(f"Table I: semantic perception ({perception.name}), {len(scores)} scenes, macro-averaged")
        print(format_table(scores))
        print("perception time [s]: " + ", ".join(f"{s.name} {t:.2f}" for s, t in zip(scores, times)))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tools.perception.report DIR... [--backend B] [--json]`` (``agenticswarm eval-perception``)."""
    parser = argparse.ArgumentParser(prog="agenticswarm eval-perception", description=main_eval.__doc__)
    parser.add_argument("dirs", nargs="+", help="scenario directories (scenario.json, image.png, truth.json)")
    parser.add_argument("--backend", choices=["classical", "sam3", "gdino_sam2"], help="overrides the setting")
    parser.add_argument("--json", action="store_true", help="per-scene scores and the macro average as JSON")
    args = parser.parse_args(argv)
    try:
        return main_eval(args.dirs, settings=get_settings(), backend=args.backend, as_json=args.json)
    except AgenticSwarmError as exc:
        print(f"agenticswarm eval-perception: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
