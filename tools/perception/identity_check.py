"""Are the default's maps unchanged? Fingerprints of the semantic map and its occupancy grid (Phi) on a fixed
set of development images, on every route, to compare two versions of the code (session 8, issue 13's speed
work: a speed-up must leave every map bit for bit as it was, or be measured as a change).

    python -m tools.perception.identity_check record OUT.json [--quick | --many] [--grids DIR]   # on this checkout
    python -m tools.perception.identity_check compare BEFORE.json AFTER.json [--grids DIR_BEFORE DIR_AFTER]
        [--only-adds]

``compare`` exits 1 on any difference; with the grids saved by ``record --grids`` it also counts, per
differing image and in total, the cells that went from occupied (or no-fly) to passable (free or uncertain),
from passable to occupied, and from uncertain to free. With ``--only-adds`` (and the grids) a change that only
adds obstacles passes (exit 0): no cell went from obstacle to passable or from uncertain to free anywhere
(session 9: a cheaper step may only add obstacles to the exact map, never remove one).

The images (development data only; nothing held out):

* three built-in scenes (small_city, agriculture, warehouse) at their own size, each forced through every
  route of the default (render, synthetic, photo: the gate's choice replaced, the rest of the pipeline,
  the pretrained cue included, as the default runs it);
* style-shifted dev renders (``tools.perception.style_shift``: shift 7000-7002, broad 7103 and 7106, resized
  to 1000 px as the speed benchmark does), on the gate's own route;
* real dev tiles (the split's Dubai dev part, tile 4 parts 7 and 8, from ../shared/data/real), on the gate's
  own route, when present;
* with ``--many`` (session 9) also the other built-in scenes on every route and every style-shift dev render
  (``DEV_SHIFT_SEEDS`` 7000-7015 and ``DEV_BROAD_SEEDS`` 7100-7115) at 1000 px: 52 perceptions.

Each entry records the route, sha256 of ``SemanticMap.model_dump_json()`` and of Phi's cells, the object count
and the occupied share, and the CPU seconds of the call (information only; never compared).

Compare records of the same image set in the same order (both full, both ``--quick`` or both ``--many``). Since
the lead's fix of session 8 (GrabCut seeded before every call, :mod:`app.perception.boundaries`) a map no longer
depends on the perceptions before it in the process; the same order is kept all the same.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import resource
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BUILTIN = ("small_city", "agriculture", "warehouse")
ROUTES = ("render", "synthetic", "photo")
SHIFT_SEEDS = (7000, 7001, 7002)
BROAD_SEEDS = (7103, 7106)
DUBAI_DEV = ("tile4/image_part_007.jpg", "tile4/image_part_008.jpg")


def _cpu() -> float:
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def images(quick: bool = False, many: bool = False):
    """(name, RGB image, m/px, forced route or None) of the check set; ``quick``: one of each kind; ``many``: the
    set, then every other built-in scene and style-shift dev render (the same order as before for the first 16)."""
    from app.perception.realdata import read_rgb

    yield from _images(quick)
    if not many or quick:
        return
    from tools.perception.style_shift import DEV_BROAD_SEEDS, DEV_SHIFT_SEEDS, broad_variant, shifted_variant

    for name in sorted(p.name for p in (ROOT / "scenarios").iterdir() if (p / "image.png").is_file()):
        if name not in BUILTIN:
            scene = ROOT / "scenarios" / name
            mpp = float(json.loads((scene / "scenario.json").read_text())["meters_per_pixel"])
            image = read_rgb(scene / "image.png")
            for route in ROUTES:
                yield f"{name}@{route}", image, mpp, route
    drawn = [(f"shift_{s}", shifted_variant, s) for s in DEV_SHIFT_SEEDS if s not in SHIFT_SEEDS]
    drawn += [(f"broad_{s}", broad_variant, s) for s in DEV_BROAD_SEEDS if s not in BROAD_SEEDS]
    for name, draw, seed in drawn:
        yield (name, *_drawn(draw, seed), None)


def _drawn(draw, seed: int) -> tuple[np.ndarray, float]:
    """A style-shift dev render resized to 1000 px (as the speed benchmark does) and its m/px."""
    image, truth = draw(seed)
    f = 1000 / max(image.shape[:2])
    mpp = float(truth["meters_per_pixel"]) / f
    return cv2.resize(image, (1000, 1000), interpolation=cv2.INTER_AREA if f < 1 else cv2.INTER_LINEAR), mpp


def _images(quick: bool):
    from app.perception.realdata import read_rgb, real_root

    for name in BUILTIN[:1] if quick else BUILTIN:
        scene = ROOT / "scenarios" / name
        mpp = float(json.loads((scene / "scenario.json").read_text())["meters_per_pixel"])
        image = read_rgb(scene / "image.png")
        for route in ROUTES:
            yield f"{name}@{route}", image, mpp, route
    from tools.perception.style_shift import broad_variant, shifted_variant

    drawn = [(f"shift_{s}", shifted_variant, s) for s in SHIFT_SEEDS[:1] if quick] if quick else \
        [(f"shift_{s}", shifted_variant, s) for s in SHIFT_SEEDS]
    drawn += [(f"broad_{s}", broad_variant, s) for s in (BROAD_SEEDS[:1] if quick else BROAD_SEEDS)]
    for name, draw, seed in drawn:
        yield (name, *_drawn(draw, seed), None)
    for rel in DUBAI_DEV[:1] if quick else DUBAI_DEV:
        path = real_root() / "dubai" / rel.split("/")[0] / "images" / rel.split("/")[1]
        if path.is_file():
            yield f"dubai_{rel.replace('/', '_')}", read_rgb(path), 1.0, None


def fingerprint(backend, image: np.ndarray, mpp: float, route: str | None, grid_path: Path | None = None) -> dict:
    from app.perception.occupancy import semantic_to_grid
    from app.perception.scene import perceive_scene

    gate_route = backend.route
    if route is not None:
        backend.route = lambda _image, _meters_per_pixel=None: route
    try:
        taken = backend.route(image, mpp)
        cpu = _cpu()
        smap = perceive_scene(backend, image, meters_per_pixel=mpp, scene_profile="outdoor aerial image")
        cpu = _cpu() - cpu
    finally:
        backend.route = gate_route
    cells = semantic_to_grid(smap, shape=image.shape[:2], meters_per_pixel=mpp).cells
    if grid_path is not None:
        np.savez_compressed(grid_path, cells=cells)
    return {
        "route": taken,
        "map_sha256": hashlib.sha256(smap.model_dump_json().encode()).hexdigest(),
        "grid_sha256": hashlib.sha256(np.ascontiguousarray(cells).tobytes()).hexdigest(),
        "objects": len(smap.objects),
        "occupied_share": round(float((cells >= 2).mean()), 6),
        "cpu_s": round(cpu, 2),
    }


def record(out: Path, quick: bool = False, grids: Path | None = None, many: bool = False,
           names: list[str] | None = None) -> dict:
    from app.config import Settings
    from app.perception.factory import build_perception

    backend = build_perception(Settings())
    result = {}
    if grids is not None:
        grids.mkdir(parents=True, exist_ok=True)
    for name, image, mpp, route in images(quick, many):
        if names is not None and name not in names:
            continue
        result[name] = fingerprint(backend, image, mpp, route, None if grids is None else grids / f"{name}.npz")
        r = result[name]
        print(f"{name:32s} {r['route']:9s} objects {r['objects']:4d} occupied {r['occupied_share']:.4f} "
              f"map {r['map_sha256'][:12]} grid {r['grid_sha256'][:12]} cpu {r['cpu_s']:.2f} s", flush=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    return result


def flip_counts(before: Path, after: Path) -> dict:
    """Cells that changed between two saved grids: ``lost`` occupied (or no-fly) to passable (free or
    uncertain), ``gained`` passable to occupied or no-fly, ``freed`` uncertain to free, ``changed`` any, ``cells``."""
    from app.domain.grid import OCCUPIED, UNCERTAIN

    a, b = (np.load(p)["cells"] for p in (before, after))
    return {"lost": int(((a >= OCCUPIED) & (b < OCCUPIED)).sum()), "gained": int(((a < OCCUPIED) & (b >= OCCUPIED)).sum()),
            "freed": int(((a == UNCERTAIN) & (b < UNCERTAIN)).sum()), "changed": int((a != b).sum()), "cells": a.size}


def _flip_text(n: dict) -> str:
    text = f"{n['lost']} cells obstacle -> passable, {n['gained']} passable -> obstacle, {n['changed']} changed of {n['cells']}"
    return text + (f", {n['freed']} uncertain -> free" if n.get("freed") else "")


def flips(before: Path, after: Path) -> str:
    """Cells that changed between two saved grids: occupied (or no-fly) to passable, and back."""
    return _flip_text(flip_counts(before, after))


def compare(before: dict, after: dict, grids: tuple[Path, Path] | None = None, totals: dict | None = None) -> list[str]:
    """The differences (an empty list: the same maps and grids everywhere both were recorded); with ``totals``
    (a dict) the cell counts of :func:`flip_counts` summed over the images, and ``images`` changed."""
    problems = []
    for name in sorted(set(before) | set(after)):
        if name not in before or name not in after:
            problems.append(f"{name}: only in {'after' if name in after else 'before'}")
            continue
        a, b = before[name], after[name]
        for key in ("route", "map_sha256", "grid_sha256"):
            if a[key] != b[key]:
                problems.append(f"{name}: {key} differs ({a[key][:16]} -> {b[key][:16]}; objects {a['objects']} -> "
                                f"{b['objects']}, occupied {a['occupied_share']} -> {b['occupied_share']})")
        if grids is not None and a["grid_sha256"] != b["grid_sha256"]:
            paths = [g / f"{name}.npz" for g in grids]
            if all(p.is_file() for p in paths):
                n = flip_counts(*paths)
                problems.append(f"{name}: {_flip_text(n)}")
                if totals is not None:
                    for key in ("lost", "gained", "freed", "changed", "cells"):
                        totals[key] = totals.get(key, 0) + n[key]
                    totals["images"] = totals.get("images", 0) + 1
            elif totals is not None:
                totals["unknown"] = totals.get("unknown", 0) + 1
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("record")
    p.add_argument("out", type=Path)
    p.add_argument("--quick", action="store_true", help="one image of each kind")
    p.add_argument("--many", action="store_true", help="also every other built-in scene and style-shift dev render")
    p.add_argument("--grids", type=Path, help="save each grid here (for compare --grids)")
    p.add_argument("--names", nargs="+", help="only these images of the set (a re-check of the ones that changed)")
    p = sub.add_parser("compare")
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--grids", type=Path, nargs=2, help="the two records' grid folders")
    p.add_argument("--only-adds", action="store_true",
                   help="pass when every change only adds obstacles (needs --grids)")
    args = parser.parse_args(argv)
    if args.what == "record":
        record(args.out, args.quick, args.grids, args.many, args.names)
        return 0
    before, after = (json.loads(p.read_text()) for p in (args.before, args.after))
    if set(after) < set(before):  # a re-check of some images: the others are compared where both have them
        before = {k: v for k, v in before.items() if k in after}
    totals: dict = {}
    problems = compare(before, after, tuple(args.grids) if args.grids else None, totals)
    print("\n".join(problems) if problems else f"identical: {len(before)} maps and grids")
    if totals:
        print(f"in all ({totals.get('images', 0)} images with a changed grid of {len(before)}): {_flip_text(totals)}")
    cpu_b = sum(v["cpu_s"] for v in before.values())
    cpu_a = sum(v["cpu_s"] for v in after.values())
    print(f"CPU of the perceptions (information, load-dependent): {cpu_b:.1f} s -> {cpu_a:.1f} s")
    if args.only_adds:
        only_adds = (set(before) == set(after) and all(before[k]["route"] == after[k]["route"] for k in before)
                     and not totals.get("unknown") and not totals.get("lost") and not totals.get("freed"))
        print("only adds obstacles: " + ("yes" if only_adds else "NO"))
        return 0 if only_adds else 1
    return 1 if problems else 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
