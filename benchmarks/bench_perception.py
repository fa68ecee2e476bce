"""Perception benchmark: speed and peak memory at 1000x1000, and Table I on held-out renders.

    python benchmarks/bench_perception.py speed [--runs 5]     # median wall time, peak RSS
    python benchmarks/bench_perception.py heldout [--seeds 9000 9001 9002]
    python benchmarks/bench_perception.py layouts [--seeds 9100 ... 9105]   # held-out random layouts
    python benchmarks/bench_perception.py real [--part test|dev]   # real Dubai / NEON, independent renderer
    python benchmarks/bench_perception.py speed --size 6000   # a 6000x6000 photograph (reduced, bounded memory)

Held-out renders draw every built-in layout under random styles (palette, sun, exposure,
texture scale, noise, blur, ground resolution 0.7-1.5x) from seeds the classifier never saw
in training (tools.perception.training.HELDOUT_SEEDS); they are scored exactly like the
committed scenes. Held-out layouts are random arrangements (tools.scenes.random_layout) under
random styles from tools.perception.training.HELDOUT_LAYOUT_SEEDS (training draws its random
layouts from other seeds); even seeds are outdoor, odd indoor, and the inventory is open
(no scene profile). Not part of the test run.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.config import Settings
from app.perception.evaluation import format_table, score_scene, truth_map
from app.perception.factory import build_perception
from app.perception.scene import perceive_scene
from tools.perception.training import (
    HELDOUT_LAYOUT_SEEDS,
    HELDOUT_SEEDS,
    random_variant,
    render_variant,
    scene_layouts,
)


def speed(runs: int, size: int = 1000, photo: bool = False) -> None:
    """Median time and peak RSS of one perception at ``size`` x ``size``: the committed small city (render
    path) or, with ``photo``, a real Dubai tile (photo path) when ../shared/data/real is there."""
    backend = build_perception(Settings())
    source = ROOT / "scenarios" / "small_city" / "image.png"
    mpp = 0.25 * 1120 / size
    if photo:
        from app.perception.realdata import real_root

        source = real_root() / "dubai" / "tile4" / "images" / "image_part_001.jpg"
        mpp = 1.0 * 1099 / size
    image = cv2.cvtColor(cv2.imread(str(source)), cv2.COLOR_BGR2RGB)
    if size > max(image.shape[:2]):
        # a big photograph with native detail: the image mirrored into a mosaic, not upsampled
        reps = (-(-size // image.shape[0]), -(-size // image.shape[1]), 1)
        image = np.ascontiguousarray(np.tile(image, reps)[:size, :size])
        mpp = 1.0 if photo else 0.25
    else:
        image = cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)
    times = []
    for _ in range(runs):
        # a new image each run: the photo path keeps the last image's probabilities for the targeted finds
        image[0, 0, 0] = (int(image[0, 0, 0]) + 1) % 256
        start = time.perf_counter()
        smap = perceive_scene(backend, image, meters_per_pixel=mpp, scene_profile="small city")
        times.append(time.perf_counter() - start)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{size}x{size} ({'photo' if photo else 'render'}), {runs} runs: median {statistics.median(times):.2f} s (min {min(times):.2f}, "
          f"max {max(times):.2f}), {len(smap.objects)} objects, peak RSS {peak_mb:.0f} MB")


def heldout(seeds: list[int]) -> None:
    backend = build_perception(Settings())
    scores = []
    for defn in scene_layouts():
        for seed in seeds:
            image, truth = render_variant(defn, seed)
            mpp = truth["meters_per_pixel"]
            targets = [t["target_class"] for t in defn.tasks or [] if isinstance(t, dict) and t.get("target_class")]
            pred = perceive_scene(backend, image, meters_per_pixel=mpp, scene_profile=defn.scene_profile,
                                  instruction=defn.instruction, targets=targets)
            shape = image.shape[:2]
            ref = truth_map(truth, image_size=(shape[1], shape[0]), meters_per_pixel=mpp)
            scores.append(score_scene(pred, ref, shape=shape, meters_per_pixel=mpp,
                                      name=f"{defn.layout.name[:10]}@{seed}"))
    print(f"Table I: held-out renders ({len(scores)} = {len(scores) // max(len(seeds), 1)} layouts x "
          f"{len(seeds)} styles), macro-averaged")
    print(format_table(scores, title="macro"))


def layouts(seeds: list[int]) -> None:
    backend = build_perception(Settings())
    scores = []
    for seed in seeds:
        image, truth = random_variant(seed)
        mpp = truth["meters_per_pixel"]
        pred = perceive_scene(backend, image, meters_per_pixel=mpp)
        shape = image.shape[:2]
        ref = truth_map(truth, image_size=(shape[1], shape[0]), meters_per_pixel=mpp)
        kind = "indoor" if seed % 2 else "outdoor"
        scores.append(score_scene(pred, ref, shape=shape, meters_per_pixel=mpp, name=f"{kind}@{seed}"))
    print(f"Table I: held-out random layouts ({len(scores)} scenes, random styles), macro-averaged")
    print(format_table(scores, title="macro"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("speed")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--size", type=int, default=1000)
    p.add_argument("--photo", action="store_true", help="a real photograph (photo path) instead of a render")
    sub.add_parser("real", add_help=False, help="bench_perception_real.py: real imagery, independent renderer")
    p = sub.add_parser("heldout")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS))
    p = sub.add_parser("layouts")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_LAYOUT_SEEDS))
    args, rest = parser.parse_known_args()
    if rest and args.what != "real":
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    if args.what == "speed":
        speed(args.runs, args.size, args.photo)
    elif args.what == "real":
        from bench_perception_real import main as real_main

        return real_main(rest)
    elif args.what == "layouts":
        layouts(args.seeds)
    else:
        heldout(args.seeds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
