"""Perception benchmark: speed and peak memory at 1000x1000, and Table I on held-out renders.

    python benchmarks/bench_perception.py speed [--runs 5] [--routes synthetic render photo]   # per route
    python benchmarks/bench_perception.py heldout [--seeds 9000 9001 9002]
    python benchmarks/bench_perception.py layouts [--seeds 9100 ... 9105]   # held-out random layouts
    python benchmarks/bench_perception.py real [--part test|dev]   # real Dubai / NEON, independent renderer
    python benchmarks/bench_perception.py speed --size 6000   # 6000x6000 mosaics (reduced, bounded memory)
    python benchmarks/bench_perception.py speed --base DIR [--rounds 2]   # paired with another checkout

``speed`` times one perception per route (synthetic, render, photo; ``--photo``: the photo route only), each
route in a process of its own: median wall and CPU seconds (user + sys of the process: on a loaded machine
the CPU time is the figure to compare) and the process's peak RSS. ``--base DIR`` pairs this checkout with
another one (e.g. a ``git archive`` of main) in the same run: route by route, the two alternate (base first in
odd rounds, this checkout first in even ones), and a summary gives each one's median over all its runs.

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
import json
import os
import resource
import statistics
import subprocess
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

#: the image each route is timed on (:func:`speed_image`): the committed small city (render route), a busy
#: broad-look development render (synthetic route: the style-shift renderer seen through "another renderer",
#: seed 7103 of ``tools.perception.style_shift.DEV_BROAD_SEEDS``, the busiest of the dev set) and a real Dubai
#: tile (photo route, from ../shared/data/real)
SPEED_ROUTES = ("synthetic", "render", "photo")


def speed_image(route: str, size: int) -> tuple[np.ndarray, float]:
    """(RGB image of ``size`` x ``size``, m/px) that the default sends to ``route``. Smaller sources are mirrored
    into a mosaic (a big image with native detail, not an upsample) when ``size`` is larger than they are."""
    if route == "photo":
        from app.perception.realdata import real_root

        source = real_root() / "dubai" / "tile4" / "images" / "image_part_001.jpg"
        if not source.is_file():
            raise FileNotFoundError(f"{source} (the real data of ../shared/data/real)")
        image, mpp = cv2.cvtColor(cv2.imread(str(source)), cv2.COLOR_BGR2RGB), 1.0
    elif route == "synthetic":
        from tools.perception.style_shift import broad_variant

        image, truth = broad_variant(7103)
        mpp = float(truth["meters_per_pixel"])
    else:
        image = cv2.cvtColor(cv2.imread(str(ROOT / "scenarios" / "small_city" / "image.png")), cv2.COLOR_BGR2RGB)
        mpp = 0.25
    if size > max(image.shape[:2]):
        reps = (-(-size // image.shape[0]), -(-size // image.shape[1]), 1)
        return np.ascontiguousarray(np.tile(image, reps)[:size, :size]), mpp
    # resized to a square (as before session 8: a non-square source is stretched); m/px of its long side
    mpp *= max(image.shape[:2]) / size
    return cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA), mpp


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def speed_route(route: str, runs: int, size: int) -> dict:
    """One route timed in this process: median wall and CPU (user + sys of the process, every thread) seconds
    per perception, and the process's peak RSS. A warm-up on a 256-px crop first (the network's first forward
    allocates; a service has done it before its first request)."""
    backend = build_perception(Settings())
    image, mpp = speed_image(route, size)
    taken = backend.route(image) if hasattr(backend, "route") else "?"
    perceive_scene(backend, np.ascontiguousarray(image[:256, :256]), meters_per_pixel=mpp, scene_profile="small city")
    walls, cpus = [], []
    smap = None
    for _ in range(runs):
        # a new image each run: the gate and the photo path keep the last image's results for the targeted finds
        image[0, 0, 0] = (int(image[0, 0, 0]) + 1) % 256
        wall, cpu = time.perf_counter(), _cpu_seconds()
        smap = perceive_scene(backend, image, meters_per_pixel=mpp, scene_profile="small city")
        cpus.append(_cpu_seconds() - cpu)
        walls.append(time.perf_counter() - wall)
    return {"route": route, "taken": taken, "size": size, "mpp": mpp, "runs": runs,
            "wall": statistics.median(walls), "wall_min": min(walls), "wall_max": max(walls),
            "cpu": statistics.median(cpus), "cpu_min": min(cpus), "cpu_max": max(cpus),
            "objects": len(smap.objects), "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "load": os.getloadavg()[0], "cpus": cpus}


def speed(runs: int, size: int = 1000, routes=SPEED_ROUTES, root: Path = ROOT, label: str = "") -> list[dict]:
    """Each route in a process of its own (so that each peak RSS is that route's), one line per route; ``root``:
    the checkout whose bench and code run (``label`` heads its lines)."""
    results = []
    for route in routes:
        cmd = [sys.executable, str(root / "benchmarks" / "bench_perception.py"), "speed-one", route, "--runs", str(runs),
               "--size", str(size)]
        done = subprocess.run(cmd, check=False, capture_output=True, text=True, cwd=str(root))
        lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
        if done.returncode != 0 or not lines:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            print(f"{label}{size}x{size} {route}: not measured ({tail})")
            continue
        r = json.loads(lines[-1])
        results.append(r)
        note = "" if r["taken"] == route else f" (the gate sent it to {r['taken']})"
        print(f"{label}{size}x{size} {route:9s}{note}: {runs} runs, median wall {r['wall']:.2f} s (min {r['wall_min']:.2f}, "
              f"max {r['wall_max']:.2f}), median CPU {r['cpu']:.2f} s user+sys (min {r['cpu_min']:.2f}, "
              f"max {r['cpu_max']:.2f}), peak RSS {r['peak_mb']:.0f} MB, {r['objects']} objects, "
              f"{r['mpp']:.3f} m/px, load {r['load']:.1f}", flush=True)
    return results


def paired(base: Path, runs: int, size: int, routes, rounds: int) -> dict:
    """This checkout and ``base`` timed in the same run, alternating route by route; per route and checkout the
    median CPU over all runs (a base whose bench reports only medians counts each median once) and peak RSS."""
    pooled: dict = {}
    for k in range(rounds):
        for route in routes:
            order = [("base", base), ("this", ROOT)] if k % 2 == 0 else [("this", ROOT), ("base", base)]
            for name, root in order:
                for r in speed(runs, size, [route], root=root, label=f"[{name} round {k + 1}] "):
                    entry = pooled.setdefault((route, name), {"cpus": [], "peak_mb": 0.0, "loads": []})
                    entry["cpus"] += r.get("cpus", [r["cpu"]])
                    entry["peak_mb"] = max(entry["peak_mb"], r["peak_mb"])
                    entry["loads"].append(r["load"])
    print(f"paired {size}x{size}: base {base} against this checkout {ROOT}")
    for route in routes:
        cells = []
        for name in ("base", "this"):
            e = pooled.get((route, name))
            cells.append("not measured" if e is None else
                         f"median CPU {statistics.median(e['cpus']):.2f} s over {len(e['cpus'])} runs "
                         f"(min {min(e['cpus']):.2f}), peak RSS {e['peak_mb']:.0f} MB, load "
                         f"{min(e['loads']):.1f}-{max(e['loads']):.1f}")
        print(f"  {route:9s} base: {cells[0]}; this: {cells[1]}")
    return pooled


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
    p.add_argument("--photo", action="store_true", help="the photo route only (a real photograph)")
    p.add_argument("--routes", nargs="+", choices=SPEED_ROUTES, default=list(SPEED_ROUTES))
    p.add_argument("--base", type=Path, help="another checkout to time in the same run, alternating with this one")
    p.add_argument("--rounds", type=int, default=2, help="with --base: rounds of base/this per route")
    p = sub.add_parser("speed-one", help="one route in this process (what speed runs per route)")
    p.add_argument("route", choices=SPEED_ROUTES)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--size", type=int, default=1000)
    sub.add_parser("real", add_help=False, help="bench_perception_real.py: real imagery, independent renderer")
    p = sub.add_parser("heldout")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS))
    p = sub.add_parser("layouts")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_LAYOUT_SEEDS))
    args, rest = parser.parse_known_args()
    if rest and args.what != "real":
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    if args.what == "speed":
        routes = ["photo"] if args.photo else args.routes
        if args.base is not None:
            if not (args.base / "benchmarks" / "bench_perception.py").is_file():
                parser.error(f"--base {args.base}: no benchmarks/bench_perception.py there")
            paired(args.base.resolve(), args.runs, args.size, routes, args.rounds)
        else:
            speed(args.runs, args.size, routes)
    elif args.what == "speed-one":
        print(json.dumps(speed_route(args.route, args.runs, args.size)))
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
