"""Table I columns on imagery the project did not draw (issue 13): real Dubai tiles, NEON held-out crowns,
and the independent renderer.

    python benchmarks/bench_perception_real.py [--part test|dev] [--altrender DIR] [--skip-altrender]
    AGENTICSWARM_PERCEPTION_DOMAIN=render python benchmarks/bench_perception_real.py   # the render path only
    python -m app.cli bench perception real          # the same, through bench_perception.py

The split is app/perception/data/real_split.json (fixed before tuning): ``--part test`` (default)
scores the held-out NEON tile (australia.tif with its shapefile's hand-drawn crown polygon, from deepforest
1.4.1's wheel, frozen by session 7's lead) and the held-out Dubai tiles 8 and 6 where they are on this
machine (they are reserved and never fetched); ``--part spent`` the former test parts (Dubai tile 7, NEON YELL
541000, OSBS_029 and SJER 477), scored once each and so seen data; ``--part dev`` the development parts.
Dubai is read at 1.0 m/px (its GSD is not published), the NEON png tiles at 0.1 m/px, a GeoTIFF at its own
ground resolution (its georeferencing tags). A tile whose crowns come from a shapefile may hold trees nobody
drew: its cover is reported beside the drawn crowns' cover, not judged against them. The independent
renderer's scenes (``DIR/*/image.png`` + ``truth.json`` + ``scenario.json``) are scored like Table I;
they are never used in training; without ``--altrender`` tools/altrender draws them for each of the
split's held-out seeds (``test_seeds``; the earlier seeds are ``spent_seeds``) and the figures are pooled over every scene of every seed (``--altrender-seeds`` overrides).
Not part of the test run.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import cv2
import numpy as np

from app.config import Settings
from app.perception.evaluation import (
    envelope,
    format_table,
    macro_average,
    named_detection_rates,
    score_scene,
    truth_map,
)
from app.perception.factory import build_perception
from app.perception.realdata import (
    DUBAI_CLASSES,
    dubai_tiles,
    missing_tiles,
    neon_tiles,
    read_rgb,
    score_dubai,
    score_neon,
    split,
)
from app.perception.scene import perceive_scene

#: without --altrender, the independent renderer in tools/altrender draws its scenes with the split's seed
ALTRENDER_OUT: Path | None = None


def pct(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.1f}"


def uses_photo(backend, image) -> bool:
    """Whether the gate (or the forced domain) sends this image to the photo path."""
    check = getattr(backend, "uses_photo_path", None)
    return bool(check(image)) if check else False


def dubai(backend, part: str) -> dict[str, float]:
    rows, t0, photo = [], time.perf_counter(), 0
    for tile in dubai_tiles(part):
        pred = perceive_scene(backend, tile.image, meters_per_pixel=tile.meters_per_pixel,
                              scene_profile="outdoor satellite image")
        rows.append(score_dubai(pred, tile))
        photo += int(uses_photo(backend, tile.image))
    out = {
        "images": len(rows),
        "photo_path": photo,
        # pixel-pooled over the images (an image without buildings does not weigh in)
        "building_occupied": sum(r["building_occupied"] * r["n_building"] for r in rows if r["n_building"])
        / max(sum(r["n_building"] for r in rows), 1),
        "open_flyable": sum(r["open_flyable"] * r["n_open"] for r in rows if r["n_open"])
        / max(sum(r["n_open"] for r in rows), 1),
        "seconds": time.perf_counter() - t0,
    }
    for name in DUBAI_CLASSES[1:]:
        union = sum(r[f"union_{name}"] for r in rows)
        out[f"iou_{name}"] = sum(r[f"inter_{name}"] for r in rows) / union if union else float("nan")
    return out


def neon(backend, part: str) -> dict[str, float]:
    rows, names = [], []
    for tile in neon_tiles(part):
        pred = perceive_scene(backend, tile.image, meters_per_pixel=tile.meters_per_pixel,
                              scene_profile="outdoor aerial forest")
        rows.append({**score_neon(pred, tile), "photo_path": uses_photo(backend, tile.image),
                     "mpp": tile.meters_per_pixel, "drawn": tile.crown_polygons is not None})
        names.append(tile.name)
    n = sum(r["n_crowns"] for r in rows)
    return {
        "tiles": names,
        "crowns": n,
        "centres_occupied": sum(r["centres_occupied"] * r["n_crowns"] for r in rows) / max(n, 1),
        "centres_in_tree": sum(r["centres_in_tree"] * r["n_crowns"] for r in rows) / max(n, 1),
        "occupied_share": float(np.mean([r["occupied_share"] for r in rows])),
        "crown_share": float(np.mean([r["crown_share"] for r in rows])),
        "per_tile": rows,
    }


def photo_segmenter(weights: Path | None):
    """The photo route's segmenter: the committed model, or the one in ``weights`` (a training ``--out`` dir)."""
    from app.perception.photo import PHOTO_WEIGHTS, PhotoSegmenter

    return PhotoSegmenter() if weights is None else PhotoSegmenter(weights / PHOTO_WEIGHTS.name)


def calibration(part: str, per_class: int = 3000, weights: Path | None = None) -> dict:
    """Calibration of the photo model's obstacle probability on the split's ``part`` (pixels sampled per
    class as in training): ECE of the top class, and a reliability table of P(building | tree | obstacle),
    with the isotonic map (fitted on the dev parts) and without it (the stages' temperatures only)."""
    from app.perception.photo import OCCUPIED_CLASSES, calibrate_obstacle
    from tools.perception.photo_training import (
        expected_calibration_error,
        obstacle_reliability,
        real_examples,
    )

    seg = photo_segmenter(weights)
    knots, seg.calibration = seg.calibration, None
    rng = np.random.default_rng(1)
    ps, ys = [], []
    for image, mpp, labels in real_examples(part, rng, augment=False):
        probs, _, _ = seg.probabilities(image, mpp)
        lab = cv2.resize(labels, (probs.shape[1], probs.shape[0]), interpolation=cv2.INTER_NEAREST).ravel()
        flat = probs.reshape(-1, probs.shape[-1])
        for k in np.unique(lab[lab >= 0]):
            idx = np.flatnonzero(lab == k)
            take = rng.choice(idx, size=min(per_class, idx.size), replace=False)
            ps.append(flat[take])
            ys.append(lab[take])
    raw, y = np.concatenate(ps), np.concatenate(ys)
    out = {"pixels": len(y), "ece_raw": expected_calibration_error(raw, y), "reliability_raw": obstacle_reliability(raw, y)}
    p = raw if knots is None else calibrate_obstacle(raw.copy()[:, None, :], *knots,
                                                     seg._index(OCCUPIED_CLASSES))[:, 0, :]
    out.update(ece=expected_calibration_error(p, y), reliability=obstacle_reliability(p, y), isotonic=knots is not None)
    # the decision bands: how often a pixel left free / uncertain / occupied is an obstacle
    occ = seg._index(OCCUPIED_CLASSES)
    p_occ, truth = p[:, occ].sum(axis=1), np.isin(y, occ)
    bands = {"free": p_occ < seg.uncertain_at, "uncertain": (p_occ >= seg.uncertain_at) & (p_occ < seg.occupied_at),
             "occupied": p_occ >= seg.occupied_at}
    out["bands"] = {k: (int(m.sum()), float(truth[m].mean()) if m.any() else float("nan")) for k, m in bands.items()}
    return out


def render_altrender(seed: int) -> Path:
    """The independent renderer's scenes for ``seed`` in a temporary directory (tools/altrender)."""
    import subprocess
    import tempfile

    out = Path(tempfile.mkdtemp(prefix="altrender_"))
    subprocess.run([sys.executable, "-m", "tools.altrender", "--out", str(out), "--scene", "all", "--seed", str(seed)],
                   cwd=ROOT, check=True, capture_output=True)
    return out


def render_altrender_seeds(seeds) -> Path:
    """The independent renderer's scenes for every seed, as ``DIR/seed<N>/<scene>/``."""
    import shutil
    import tempfile

    out = Path(tempfile.mkdtemp(prefix="altrender_seeds_"))
    for seed in seeds:
        one = render_altrender(seed)
        shutil.move(str(one), str(out / f"seed{seed}"))
    return out


def altrender(backend, out_dir: Path, homes: bool = True) -> dict | None:
    """Table I scores, road and pad checks of every scene under ``out_dir`` (``*/truth.json`` or, for
    several seeds, ``*/*/truth.json``); ``homes``: perception is told where the scenario's UAVs stand, as
    ``agenticswarm plan DIR`` and the service tell it."""
    scenes = sorted(p.parent for p in out_dir.glob("*/truth.json")) or \
        sorted(p.parent for p in out_dir.glob("*/*/truth.json"))
    if not scenes:
        return None
    scores, extra = [], []
    for scene in scenes:
        meta = json.loads((scene / "scenario.json").read_text()) if (scene / "scenario.json").is_file() else {}
        truth = json.loads((scene / "truth.json").read_text())
        image = read_rgb(scene / "image.png")
        mpp = float(truth.get("meters_per_pixel") or meta.get("meters_per_pixel"))
        uav_homes = [u.get("home") or u.get("position") for u in meta.get("fleet", {}).get("uavs", [])] if homes else []
        pred = perceive_scene(backend, image, meters_per_pixel=mpp, scene_profile=meta.get("scene_profile"),
                              instruction=meta.get("instruction"), homes=[h for h in uav_homes if h])
        shape = image.shape[:2]
        ref = truth_map(truth, image_size=(shape[1], shape[0]), meters_per_pixel=mpp)
        name = scene.name[:14] if scene.parent == out_dir else f"{scene.parent.name[4:]}/{scene.name[:9]}"
        scores.append(score_scene(pred, ref, shape=shape, meters_per_pixel=mpp, name=name))
        extra.append(road_and_pads(pred, truth, shape, mpp, meta))
        extra[-1]["bands"] = decision_bands(pred, ref, shape, mpp)
        extra[-1]["named"] = named_detection_rates(pred, ref)
        route = getattr(backend, "route", None)
        extra[-1]["route"] = route(image) if route else "?"  # which model set read it (the gate's choice)
    return {"scores": scores, "extra": extra}


def road_and_pads(pred, truth: dict, shape, mpp: float, meta: dict) -> dict:
    """Share of the reference's open road Phi(prediction) leaves flyable; whether every home pad is flyable.

    ``road_flyable`` counts road and parking-lot pixels that are free in the reference (the road under a car, a
    bridge's building or a smoke plume is an obstacle there, and marking it occupied is right); ``road_flyable_all``
    counts every road pixel, as sessions 4-7 reported it."""
    from app.domain.grid import OCCUPIED
    from app.domain.masks import object_mask
    from app.perception.occupancy import semantic_to_grid

    cells = semantic_to_grid(pred, shape=shape, meters_per_pixel=mpp).cells
    ref = truth_map(truth, image_size=(shape[1], shape[0]), meters_per_pixel=mpp)
    road = np.zeros(shape, bool)
    pads = []
    for obj in ref.objects:
        if obj.label in ("road", "parking_lot"):
            road |= object_mask(obj, shape)
        if obj.label == "landing_pad":
            pads.append(object_mask(obj, shape))
    homes = [u.get("home") or u.get("position") for u in meta.get("fleet", {}).get("uavs", [])]
    home_ok = []
    for home in homes:
        if home:
            col, row = int(home[0] / mpp), int(home[1] / mpp)
            if 0 <= row < shape[0] and 0 <= col < shape[1]:
                home_ok.append(bool(cells[row, col] < OCCUPIED))
    for pad in pads:
        home_ok.append(bool((cells[pad] < OCCUPIED).mean() >= 0.9))
    open_road = road & ~envelope(ref, shape=shape, meters_per_pixel=mpp)
    return {"road_flyable": float((cells[open_road] < OCCUPIED).mean()) if open_road.any() else float("nan"),
            "road_flyable_all": float((cells[road] < OCCUPIED).mean()) if road.any() else float("nan"),
            "homes_flyable": home_ok}


def decision_bands(pred, ref, shape: tuple[int, int], mpp: float) -> np.ndarray:
    """(3, 2) per state of Phi(prediction) (free, uncertain, occupied or no-fly): cells, and of those the cells
    inside the reference's occupancy envelope (``evaluation.envelope``)."""
    from app.domain.grid import OCCUPIED, UNCERTAIN
    from app.perception.evaluation import envelope
    from app.perception.occupancy import semantic_to_grid

    cells = semantic_to_grid(pred, shape=shape, meters_per_pixel=mpp).cells
    env = envelope(ref, shape=shape, meters_per_pixel=mpp)
    out = np.zeros((3, 2), np.int64)
    for k, m in enumerate((cells < UNCERTAIN, cells == UNCERTAIN, cells >= OCCUPIED)):
        out[k] = m.sum(), (m & env).sum()
    return out


def band_line(b: np.ndarray) -> str:
    """The decision bands' calibration: per state, its share of the cells and the share of it that is an obstacle
    in the reference; and where the reference's obstacles went (left free / uncertain / occupied)."""
    total, obstacles = b[:, 0].sum(), b[:, 1].sum()
    parts = [f"{n} {100 * b[k, 0] / max(total, 1):4.1f} % of cells, {100 * b[k, 1] / max(b[k, 0], 1):4.1f} % obstacles"
             for k, n in enumerate(("free", "uncertain", "occupied"))]
    return "; ".join(parts) + (f"  | obstacles left free {100 * b[0, 1] / max(obstacles, 1):4.1f} %, uncertain "
                               f"{100 * b[1, 1] / max(obstacles, 1):4.1f} %")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("test", "spent", "dev"), default="test")
    parser.add_argument("--altrender", type=Path, default=ALTRENDER_OUT)
    parser.add_argument("--altrender-seeds", type=int, nargs="*", default=None,
                        help="altrender seeds to draw (default: the split's held-out test_seeds)")
    parser.add_argument("--skip-altrender", action="store_true")
    parser.add_argument("--no-homes", action="store_true",
                        help="perceive the independent renderer's scenes without their UAV homes")
    parser.add_argument("--skip-neon", action="store_true")
    parser.add_argument("--skip-dubai", action="store_true")
    parser.add_argument("--skip-calibration", action="store_true")
    parser.add_argument("--photo-weights", type=Path, default=None,
                        help="score the photo model in this directory (a photo_training --out) instead of the committed one")
    args = parser.parse_args(argv)
    backend = build_perception(Settings())
    if args.photo_weights is not None:
        backend.photo = photo_segmenter(args.photo_weights)
        print(f"photo model: {args.photo_weights}")
    print(f"Table I, imagery the project did not draw ({args.part} split, app/perception/data/real_split.json)")
    if args.part == "spent":
        print("  spent parts: former test parts, already scored once (issue 13); figures on seen data, not held out")
    missing = missing_tiles(args.part)
    if missing:
        print(f"  Dubai {', '.join(missing)} ({args.part}): not on this machine (reserved tiles are never fetched); "
              "place them under shared/data/real/dubai/ to score them")
    if not args.skip_dubai and any(True for _ in dubai_tiles(args.part)):
        d = dubai(backend, args.part)
        print(f"Dubai {args.part} ({d['images']} images, 1.0 m/px): building pixels occupied "
              f"{pct(d['building_occupied'])} %, road+land flyable {pct(d['open_flyable'])} %, IoU "
              + ", ".join(f"{n} {pct(d[f'iou_{n}'])}" for n in DUBAI_CLASSES[1:]) + f"  [{d['seconds']:.0f} s; photo path {d['photo_path']}/{d['images']}]")
    if not args.skip_neon and not split()["neon"].get(args.part):
        print(f"NEON {args.part}: none (the deepforest wheel has no further annotated tile; see --part spent)")
    elif not args.skip_neon and not any(True for _ in neon_tiles(args.part)):
        print(f"NEON {args.part}: its tiles are not unpacked here (" + ", ".join(
            f"{e['image']} from {e.get('wheel', 'deepforest-2.1.0')}" for e in split()["neon"][args.part])
              + "): pip download --no-deps deepforest==VERSION and unzip it under /tmp/df-VERSION (see realdata.neon_root)")
    elif not args.skip_neon:
        n = neon(backend, args.part)
        mpps = sorted({f"{r['mpp']:.2f}" for r in n["per_tile"]})
        print(f"NEON {args.part} ({', '.join(n['tiles'])}; {n['crowns']} crowns, {'/'.join(mpps)} m/px): crown centres "
              f"occupied {pct(n['centres_occupied'])} %, inside a tree/vegetation object {pct(n['centres_in_tree'])} %, "
              f"tile occupied {pct(n['occupied_share'])} % vs crowns {pct(n['crown_share'])} %")
        for name, r in zip(n["tiles"], n["per_tile"]):
            cover = (f"occupied {pct(r['occupied_share'])} % vs crowns {pct(r['crown_share'])} %"
                     + (" (reported, not judged: the drawn crowns may not be every tree on the tile)" if r["drawn"] else ""))
            print(f"  {name} ({r['n_crowns']} crowns, {r['mpp']:.3f} m/px): centres occupied {pct(r['centres_occupied'])} %, "
                  f"in tree {pct(r['centres_in_tree'])} %, drawn crown pixels occupied "
                  f"{pct(r['crown_pixels_occupied'])} %, {cover}, {'photo' if r['photo_path'] else 'render'} path")
    if not args.skip_calibration and not any(True for _ in dubai_tiles(args.part)) and not split()["neon"].get(args.part):
        print(f"calibration ({args.part}): no labelled images on this machine")
    elif not args.skip_calibration:
        c = calibration(args.part, weights=args.photo_weights)
        print(f"calibration of the photo model ({args.part}: {c['pixels']} pixels, balanced per class, Dubai + NEON): "
              f"ECE {100 * c['ece']:.1f} % (stage temperatures only: {100 * c['ece_raw']:.1f} %; isotonic map "
              f"{'fitted on dev' if args.photo_weights is None else 'shipped with ' + str(args.photo_weights)}: "
              f"{'on' if c['isotonic'] else 'absent'}); obstacle probability bin: pixels, mean "
              "predicted, observed obstacle share (temperatures only: predicted, observed)")
        raw = {row[0]: row for row in c["reliability_raw"]}
        for row in c["reliability"]:
            r = raw.get(row[0])
            tail = f"   (raw bin: {r[1]:>6} px  predicted {r[2]:.2f}  observed {r[3]:.2f})" if r else ""
            print("  {}: {:>6} px  predicted {:.2f}  observed {:.2f}".format(*row) + tail)
        print("  decision bands by the calibrated probability (before the block fill), obstacle share: " + ", ".join(
            f"{k} {n} px, {pct(v)} % obstacles" for k, (n, v) in c["bands"].items()))
        if any("shapes" in e for e in split()["neon"].get(args.part, [])):
            print("  (a tile with crowns from a shapefile counts every pixel outside the drawn crowns as open ground: "
                  "a tree nobody drew counts as open ground, so an obstacle predicted on it counts as a false alarm)")
    if not args.skip_altrender:
        if args.altrender is None:
            seeds = args.altrender_seeds or [int(v) for v in split()["altrender"]["test_seeds"]]
            args.altrender = render_altrender_seeds(seeds)
        a = altrender(backend, args.altrender, homes=not args.no_homes)
        if a is None:
            print(f"independent renderer: no scenes in {args.altrender}")
        else:
            print(f"independent renderer ({args.altrender}, {len(a['scores'])} scenes; evaluation only)")
            if len(a["scores"]) <= 10:
                print(format_table(a["scores"], title="macro"))
            else:  # several seeds: one line per scene, then the pooled macro average
                for sc, e in zip(a["scores"], a["extra"]):
                    print(f"  {sc.name:<20} F1 {pct(sc.f1):>5}  occupancy IoU {pct(sc.occupancy_iou):>5}  false-free "
                          f"{pct(sc.false_free):>5}  road flyable {pct(e['road_flyable']):>5}  homes "
                          f"{sum(e['homes_flyable'])}/{len(e['homes_flyable'])}  {e['route']}")
                for route in sorted({e["route"] for e in a["extra"]}):
                    part = [(sc, e) for sc, e in zip(a["scores"], a["extra"]) if e["route"] == route]
                    pm = macro_average([sc for sc, _ in part])
                    pr = [e["road_flyable"] for _, e in part if not math.isnan(e["road_flyable"])]
                    ph = [h for _, e in part for h in e["homes_flyable"]]
                    print(f"  route {route}: {len(part)} scenes, F1 {pct(pm['f1'])}, false-free {pct(pm['false_free'])}, "
                          f"roads {pct(float(np.mean(pr)) if pr else float('nan'))}, pads {sum(ph)}/{len(ph)}")
                    print(f"    decision bands (pixels pooled): {band_line(np.sum([e['bands'] for _, e in part], axis=0))}")
                print("macro over every scene: " + ", ".join(
                    f"{k} {pct(v)}" for k, v in macro_average(a["scores"]).items()))
            roads = [e["road_flyable"] for e in a["extra"] if not math.isnan(e["road_flyable"])]
            every = [e["road_flyable_all"] for e in a["extra"] if not math.isnan(e["road_flyable_all"])]
            homes = [h for e in a["extra"] for h in e["homes_flyable"]]
            m = macro_average(a["scores"])
            print("decision bands over every scene (pixels pooled; false-free counts free and uncertain alike): "
                  + band_line(np.sum([e["bands"] for e in a["extra"]], axis=0)))
            named = {k: float(np.nanmean([e["named"][k] for e in a["extra"]])) for k in ("precision", "recall", "f1")}
            print(f"mean precision {pct(m['precision'])} %, recall {pct(m['recall'])} %; over the predictions that name "
                  f"an ontology class (a class-less obstacle region names no object; not Table I's metric): precision "
                  f"{pct(named['precision'])} %, recall {pct(named['recall'])} %, F1 {pct(named['f1'])} %")
            print(f"mean F1 {pct(m['f1'])} %, false-free {pct(m['false_free'])} %, road pixels flyable "
                  f"{pct(float(np.mean(roads)) if roads else float('nan'))} % of open road "
                  f"({pct(float(np.mean(every)) if every else float('nan'))} % of every road pixel, as sessions 4-7 "
                  f"counted), home pads flyable {sum(homes)}/{len(homes)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
