"""python -m tools.devrender --out OUT [--scene NAME|all|random] [--seed N] [--mpp M] [--count K] [--size PX]"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from pathlib import Path

from tools.devrender.places import PLACES
from tools.devrender.render import write_scene
from tools.devrender.scene import generate


def jobs(scene: str, seed: int, count: int | None) -> list[tuple[str, int]]:
    """(place, seed) pairs: one place, every place, or ``count`` random places on consecutive seeds."""
    names = list(PLACES)
    if scene == "all":
        return [(n, seed) for n in names]
    if scene == "random" or count:
        k = count or 1
        out = []
        for s in range(seed, seed + k):
            pick = names[zlib.crc32(f"pick{s}".encode()) % len(names)] if scene == "random" else scene
            out.append((pick, s))
        return out
    return [(scene, seed)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.devrender", description=__doc__)
    ap.add_argument("--out", required=True, help="output folder; writes OUT/<name>/{image.png,scenario.json,truth.json}")
    ap.add_argument("--scene", default="random", help=f"one of {', '.join(PLACES)}, 'all' or 'random'")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--mpp", type=float, default=None, help="metres per pixel (default: drawn from 0.05-2 per scene)")
    ap.add_argument("--count", type=int, default=None, help="write K scenes on seeds seed..seed+K-1")
    ap.add_argument("--size", type=int, default=1000, help="image width and height in pixels")
    a = ap.parse_args(argv)
    if a.scene not in PLACES and a.scene not in ("all", "random"):
        ap.error(f"--scene must be one of {', '.join(PLACES)}, all, random")
    if a.mpp is not None and not 0.01 <= a.mpp <= 10:
        ap.error("--mpp must be within 0.01-10")
    if not 32 <= a.size <= 8000:
        ap.error("--size must be within 32-8000")
    if a.count is not None and a.count < 1:
        ap.error("--count must be at least 1")
    out = Path(a.out)
    for place, seed in jobs(a.scene, a.seed, a.count):
        t0 = time.process_time()
        img, scenario, truth = generate(place, seed, a.mpp, a.size)
        name = f"{place}_{seed}"
        write_scene(out, name, img, scenario, truth)
        print(f"{name}: {scenario['meters_per_pixel']} m/px, {len(truth['objects'])} objects, "
              f"{len(scenario['fleet']['uavs'])} UAVs, {time.process_time() - t0:.2f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
