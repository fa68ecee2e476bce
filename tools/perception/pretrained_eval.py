"""Development figures of the pretrained cue (:mod:`app.perception.pretrained`) against the default.

    python -m tools.perception.pretrained_eval collect CACHE     # the default's maps + cell features, once
    python -m tools.perception.pretrained_eval score CACHE [--bars OCC:UNC ...] [--head PATH]
    python -m tools.perception.pretrained_eval synthetic CACHE --reroute OUT   # photo-route images, synthetic route
    python -m tools.perception.pretrained_eval score CACHE --trust --familiarity --reroute OUT   # as the default

Development data only: style-shift dev seeds (``DEV_SHIFT_SEEDS`` 7000-7015), the broad dev seeds
(``DEV_BROAD_SEEDS`` 7100-7115), the real split's dev part (Dubai tile 4 parts 7-9, the NEON dev columns).
Per set it prints the benchmark's figures for the default (each scene with its UAV homes, as the bench runs
it) and for the default with the cue fused in at each pair of bars: macro F1, occupancy IoU, false-free,
road pixels flyable and pads (synthetic sets); building occupied and road + land flyable (Dubai); crown
centres occupied, inside a tree object and tile occupied against crown cover (NEON). It also prints the
head alone, per cell: the share of obstacle cells it calls P >= bar and of free cells it calls below.
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _scene_dirs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.glob("*/truth.json"))


def collect(cache: Path) -> None:
    from app.perception import realdata
    from app.perception.classical import ClassicalSegmenter
    from app.perception.pretrained import PretrainedFeatures
    from app.perception.scene import perceive_scene
    from tools.perception.style_shift import DEV_BROAD_SEEDS, DEV_SHIFT_SEEDS, write_dev

    cache.mkdir(parents=True, exist_ok=True)
    seg, ext = ClassicalSegmenter(), PretrainedFeatures()
    for kind, seeds, broad in (("shift", DEV_SHIFT_SEEDS, False), ("broad", DEV_BROAD_SEEDS, True)):
        root = cache / "scenes" / kind
        if not _scene_dirs(root):
            write_dev(root, seeds, broad=broad)
        for scene in _scene_dirs(root):
            out = cache / f"{kind}_{scene.name}.pkl"
            if out.is_file():
                continue
            meta = json.loads((scene / "scenario.json").read_text())
            truth = json.loads((scene / "truth.json").read_text())
            image = realdata.read_rgb(scene / "image.png")
            mpp = float(truth["meters_per_pixel"])
            homes = [u.get("home") for u in meta.get("fleet", {}).get("uavs", []) if u.get("home")]
            t0 = time.process_time()
            pred = perceive_scene(seg, image, meters_per_pixel=mpp, scene_profile=meta.get("scene_profile"), homes=homes)
            t1 = time.process_time()
            feats, cell_m = ext.cells(image, mpp)
            t2 = time.process_time()
            out.write_bytes(pickle.dumps({"kind": kind, "scene": str(scene), "pred": pred, "feats": feats.astype(np.float16),
                                          "cell_m": cell_m, "mpp": mpp, "route": seg.route(image),
                                          "cpu_default": t1 - t0, "cpu_cue": t2 - t1}))
            print(kind, scene.name, seg.route(image), f"default {t1 - t0:.1f}s cue features {t2 - t1:.1f}s", flush=True)
    for kind, tiles, profile in (("dubai", realdata.dubai_tiles("dev"), "outdoor satellite image"),
                                 ("neon", realdata.neon_tiles("dev"), "outdoor aerial forest")):
        for tile in tiles:
            out = cache / f"{kind}_{tile.name.replace('/', '_')}.pkl"
            if out.is_file():
                continue
            t0 = time.process_time()
            pred = perceive_scene(seg, tile.image, meters_per_pixel=tile.meters_per_pixel, scene_profile=profile)
            t1 = time.process_time()
            feats, cell_m = ext.cells(tile.image, tile.meters_per_pixel)
            t2 = time.process_time()
            out.write_bytes(pickle.dumps({"kind": kind, "tile": tile, "pred": pred, "feats": feats.astype(np.float16),
                                          "cell_m": cell_m, "mpp": tile.meters_per_pixel, "route": seg.route(tile.image),
                                          "cpu_default": t1 - t0, "cpu_cue": t2 - t1}))
            print(kind, tile.name, seg.route(tile.image), f"default {t1 - t0:.1f}s cue features {t2 - t1:.1f}s", flush=True)


def refresh_features(cache: Path) -> None:
    """Recompute the cached cell features (after a change of the feature extraction), keeping the default's maps."""
    from app.perception import realdata
    from app.perception.pretrained import PretrainedFeatures

    ext = PretrainedFeatures()
    for path in sorted(cache.glob("*.pkl")):
        it = pickle.loads(path.read_bytes())
        image = it["tile"].image if "tile" in it else realdata.read_rgb(Path(it["scene"]) / "image.png")
        t0 = time.process_time()
        feats, it["cell_m"] = ext.cells(image, it["mpp"])
        it["cpu_cue"] = time.process_time() - t0
        it["feats"] = feats.astype(np.float16)
        path.write_bytes(pickle.dumps(it))


def synthetic_readings(cache: Path, out: Path, routes: tuple[str, ...] = ("photo",)) -> None:
    """For ``score --reroute OUT``: every image of ``cache`` on one of ``routes`` read by the synthetic route instead
    (its model set, without the cue; with the scene's UAV homes, as ``collect``), one file of the same name."""
    from app.perception import realdata
    from app.perception.classical import ClassicalSegmenter
    from app.perception.scene import perceive_scene

    synthetic = ClassicalSegmenter(pretrained_cue=False).synthetic

    class _Synthetic:
        name = "synthetic"

        def perceive(self, image, *, meters_per_pixel, classes):
            return synthetic.perceive_render(image, meters_per_pixel=meters_per_pixel, classes=classes)

        def find(self, image, label, *, meters_per_pixel):
            return synthetic.find(image, label, meters_per_pixel=meters_per_pixel)

    out.mkdir(parents=True, exist_ok=True)
    for path in sorted(cache.glob("*.pkl")):
        it = pickle.loads(path.read_bytes())
        if it["route"] not in routes or (out / path.name).is_file():
            continue
        if "scene" in it:
            meta = json.loads((Path(it["scene"]) / "scenario.json").read_text())
            image = realdata.read_rgb(Path(it["scene"]) / "image.png")
            homes = [u.get("home") for u in meta.get("fleet", {}).get("uavs", []) if u.get("home")]
            profile = meta.get("scene_profile")
        else:
            image, homes = it["tile"].image, []
            profile = "outdoor satellite image" if it["kind"] == "dubai" else "outdoor aerial forest"
        it["pred"] = perceive_scene(_Synthetic(), image, meters_per_pixel=it["mpp"], scene_profile=profile, homes=homes)
        it["route"] = "synthetic"
        (out / path.name).write_bytes(pickle.dumps(it))
        print("synthetic reading", path.name, flush=True)


def head_maps(head, item: dict, shape: tuple[int, int], road_veto: bool = False):
    """``road_veto``: P(obstacle) is 0 on a cell where P(road) is at least P(obstacle) (a diagnosis variant)."""
    from app.perception.pretrained import upsample_cells

    feats = item["feats"].astype(np.float32)
    rows, cols, n = feats.shape
    probs = head.probabilities(feats.reshape(-1, n)).reshape(rows, cols, -1)
    obstacle = np.array([c in ("tree", "building", "vehicle", "other_obstacle") for c in head.classes])
    p_cells = probs[..., obstacle].sum(axis=2)
    if road_veto:
        p_cells = np.where(probs[..., head.classes.index("road")] >= p_cells, 0.0, p_cells)
    p_obs = upsample_cells(p_cells, item["cell_m"], item["mpp"], shape)
    p_tree = upsample_cells(probs[..., head.classes.index("tree")], item["cell_m"], item["mpp"], shape)
    return p_obs, p_tree


TABLE1_KINDS = ("builtin", "heldout", "layouts")  # Table I's sets (tools/perception/pretrained_trust.py collect)


def cell_obstacle(head, item: dict) -> np.ndarray:
    """The head's P(obstacle) on the item's cell grid."""
    feats = item["feats"].astype(np.float32)
    rows, cols, n = feats.shape
    probs = head.probabilities(feats.reshape(-1, n)).reshape(rows, cols, -1)
    obstacle = np.array([c in ("tree", "building", "vehicle", "other_obstacle") for c in head.classes])
    return probs[..., obstacle].sum(axis=2)


def _logit(p: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(p, np.float64), 1e-4, 1 - 1e-4)
    return np.log(p / (1 - p))


def platt_fit(p: np.ndarray, y: np.ndarray, steps: int = 50) -> tuple[float, float]:
    """(a, b) of sigmoid(a * logit(p) + b) fitted to ``y`` by Newton's method on the log loss."""
    x, t = _logit(p), np.asarray(y, np.float64)
    w = np.zeros(2)
    design = np.stack([x, np.ones_like(x)], axis=1)
    for _ in range(steps):
        q = 1 / (1 + np.exp(-(design @ w)))
        grad = design.T @ (q - t)
        hess = design.T @ (design * (q * (1 - q))[:, None]) + 1e-6 * np.eye(2)
        w -= np.linalg.solve(hess, grad)
    return float(w[0]), float(w[1])


def platt_apply(p: np.ndarray, a: float, b: float) -> np.ndarray:
    return 1 / (1 + np.exp(-(a * _logit(p) + b)))


def score(cache: Path, bars: list[tuple[float, float]], head_path: Path, trees: bool = True,
          routes: tuple[str, ...] = ("render", "synthetic", "photo"), trust: bool = False,
          extra: tuple[Path, ...] = (), road_veto: bool = False, map_road_veto: bool = False,
          familiarity: bool = False, reroute: Path | None = None) -> None:
    """``routes``: the gate's routes the ``bars`` variants fuse the cue into (the others keep the default's
    map); the ``shipped`` variant uses :data:`~app.perception.pretrained.CUE_BARS` on every route it names.
    ``trust``: a render-route image the cue disagrees with is keyed ``render_other``
    (:func:`~app.perception.pretrained.render_route_key`), as the default does; ``extra``: more caches (Table I's,
    from ``tools/perception/pretrained_trust.py collect``)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_perception_real import band_line, decision_bands, road_and_pads

    from app.domain.grid import OCCUPIED
    from app.perception import realdata
    from app.perception.evaluation import macro_average, score_scene, truth_map
    from app.perception.familiarity import Familiarity, photo_unfamiliarity
    from app.perception.mlp import PixelMLP
    from app.perception.occupancy import semantic_to_grid, with_home_pads
    from app.perception.pretrained import (
        CUE_BARS,
        REROUTE_UNFAMILIAR,
        clear_cue_at_homes,
        fuse,
        reliability,
        render_route_key,
        route_bars,
    )
    from tools.perception.pretrained_training import cell_labels, truth_groups

    head = PixelMLP.load(head_path)
    variants = [("default", None), *((f"cue {o:.2f}/{u:.2f}", (o, u)) for o, u in bars), ("shipped", "routes")]
    paths = [p for c in (cache, *extra) for p in sorted(c.glob("*.pkl"))]
    items = [pickle.loads(p.read_bytes()) for p in paths]
    for p, it in zip(paths, items):
        it["file"] = p.name
    fam = Familiarity() if familiarity else None
    # the synthetic route's reading of the same images (a cache of ``collect --synthetic``), for the reroute
    alt = {p.name: p for p in reroute.glob("*.pkl")} if reroute is not None else {}

    pooled_cells: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # per set: (P(obstacle), is obstacle) of pure cells
    for kind in ("shift", "broad", "dubai", "neon", *TABLE1_KINDS):
        group = [it for it in items if it["kind"] == kind]
        if not group:
            continue
        print(f"== {kind}: {len(group)} images; routes "
              + ", ".join(f"{r} {sum(it['route'] == r for it in group)}" for r in ("render", "synthetic", "photo")))
        rows = {name: [] for name, _ in variants}
        bands = {name: [] for name, _ in variants}
        cell_stats = []
        confusion = np.zeros((len(head.classes), len(head.classes)), np.int64)
        for it in group:
            pred = it["pred"]
            if kind in ("shift", "broad"):
                scene = Path(it["scene"])
                truth = json.loads((scene / "truth.json").read_text())
                meta = json.loads((scene / "scenario.json").read_text())
                rows_, cols_ = truth["image_size"][1], truth["image_size"][0]
                shape = (rows_, cols_)
                ref = truth_map(truth, image_size=(cols_, rows_), meters_per_pixel=it["mpp"])
                groups = truth_groups(truth, shape)
                cell_lab = cell_labels(groups, it["feats"].shape[:2])
            elif kind in TABLE1_KINDS:
                shape = tuple(it["shape"])
                ref = truth_map(it["truth"], image_size=(shape[1], shape[0]), meters_per_pixel=it["mpp"])
                cell_lab = None
            else:
                tile = it["tile"]
                shape = tile.image.shape[:2]
                cell_lab = None
            p_obs, p_tree = head_maps(head, it, shape, road_veto=road_veto)
            if map_road_veto:  # the cue adds nothing on the route map's own road objects
                from app.domain.masks import object_mask

                on_road = np.zeros(shape, bool)
                for o in pred.objects:
                    if o.label in ("road", "parking_lot"):
                        on_road |= object_mask(o, shape)
                p_obs = np.where(on_road, 0.0, p_obs).astype(np.float32)
            route = it["route"]
            if trust and route == "render":
                route = render_route_key(pred, cell_obstacle(head, it), it["cell_m"], it["mpp"], shape)
            unfamiliar = photo_unfamiliarity(fam.distances(it["feats"].astype(np.float32))) if fam else 0.0
            shipped_pred, shipped_route = pred, route
            if route == "photo" and unfamiliar >= REROUTE_UNFAMILIAR and fam is not None:
                if it["file"] not in alt:
                    raise SystemExit(f"{it['file']}: unfamiliar to the photo route, but not in --reroute's cache")
                shipped_pred, shipped_route = pickle.loads(alt[it["file"]].read_bytes())["pred"], "synthetic"
            if cell_lab is not None:
                pc = head.probabilities(it["feats"].astype(np.float32).reshape(-1, it["feats"].shape[2]))
                obs_idx = [head.classes.index(c) for c in ("tree", "building", "vehicle", "other_obstacle")]
                pc = pc[:, obs_idx].sum(axis=1)
                lab = cell_lab.ravel()
                is_obs = np.isin(lab, obs_idx)
                valid = lab != 255
                cell_stats.append((pc[valid & is_obs], pc[valid & ~is_obs]))
                pred_group = head.probabilities(it["feats"].astype(np.float32).reshape(-1, it["feats"].shape[2])).argmax(axis=1)
                confusion += np.bincount(lab[valid] * len(head.classes) + pred_group[valid],
                                         minlength=len(head.classes) ** 2).reshape(len(head.classes), -1)
            for name, bar in variants:
                pred, route_v = it["pred"], route
                if bar == "routes":  # the shipped configuration: CUE_BARS per route, moved by the unfamiliarity
                    pred, route_v = shipped_pred, shipped_route
                    bar = route_bars(route_v, unfamiliar if route_v == "photo" else 0.0) if route_v in CUE_BARS else None
                elif route not in routes:
                    bar = None
                if bar is None:
                    fused = pred
                elif bar[1] is None:  # occupied cells only (the render route)
                    fused = fuse(pred, p_obs, None, it["mpp"], occupied_only=True, occupied_at=bar[0])
                else:
                    fused = fuse(pred, p_obs, p_tree if trees else None, it["mpp"], occupied_at=bar[0],
                                 uncertain_at=bar[1])
                if kind in ("shift", "broad"):
                    # perceive_scene applies the home pads after the backend, so after the cue too
                    homes = [u.get("home") for u in meta.get("fleet", {}).get("uavs", []) if u.get("home")]
                    fused = clear_cue_at_homes(fused, homes, shape=shape, meters_per_pixel=it["mpp"])
                    fused = with_home_pads(fused, homes, shape=shape, meters_per_pixel=it["mpp"])
                    sc = score_scene(fused, ref, shape=shape, meters_per_pixel=it["mpp"], name=scene.name)
                    rows[name].append((sc, road_and_pads(fused, truth, shape, it["mpp"], meta), route_v))
                    bands[name].append(decision_bands(fused, ref, shape, it["mpp"]))
                elif kind in TABLE1_KINDS:
                    sc = score_scene(fused, ref, shape=shape, meters_per_pixel=it["mpp"], name=it["name"])
                    rows[name].append((sc, {"road_flyable": math.nan, "homes_flyable": []}, route_v))
                    bands[name].append(decision_bands(fused, ref, shape, it["mpp"]))
                elif kind == "dubai":
                    rows[name].append(realdata.score_dubai(fused, tile))
                else:
                    r = realdata.score_neon(fused, tile)
                    cells = semantic_to_grid(fused, shape=shape, meters_per_pixel=it["mpp"]).cells
                    r["passable_share"] = float((cells < OCCUPIED).mean())
                    rows[name].append(r)
        for name, _bar in variants:
            if name == "shipped":
                print(f"  shipped = the routes' bars {CUE_BARS}, the other routes as the default")
            r = rows[name]
            if kind in ("shift", "broad", *TABLE1_KINDS):
                for route in ("all", "render", "render_other", "synthetic", "photo"):
                    sub = [x for x in r if route in ("all", x[2])]
                    if not sub:
                        continue
                    m = macro_average([s for s, _, _ in sub])
                    roads = [e["road_flyable"] for _, e, _ in sub if not math.isnan(e["road_flyable"])]
                    pads = [h for _, e, _ in sub for h in e["homes_flyable"]]
                    print(f"  {name:<16} {route:<12} {len(sub):2d} F1 {100 * m['f1']:5.1f}  IoU {100 * m['occupancy_iou']:5.1f}  "
                          f"false-free {100 * m['false_free']:5.1f}  roads {100 * np.mean(roads) if roads else math.nan:5.1f}"
                          f"  pads {sum(pads)}/{len(pads)}")
                b = np.sum(bands[name], axis=0)
                print(f"  {name:<16} bands: " + band_line(b))
            elif kind == "dubai":
                nb = sum(x["n_building"] for x in r)
                no = sum(x["n_open"] for x in r)
                b = sum(x["building_occupied"] * x["n_building"] for x in r if x["n_building"]) / max(nb, 1)
                o = sum(x["open_flyable"] * x["n_open"] for x in r if x["n_open"]) / max(no, 1)
                print(f"  {name:<16} building occupied {100 * b:5.1f}  road + land flyable {100 * o:5.1f}")
            else:
                n = sum(x["n_crowns"] for x in r)
                c = sum(x["centres_occupied"] * x["n_crowns"] for x in r) / n
                t = sum(x["centres_in_tree"] * x["n_crowns"] for x in r) / n
                occ = np.mean([x["occupied_share"] for x in r])
                crown = np.mean([x["crown_share"] for x in r])
                print(f"  {name:<16} crown centres occupied {100 * c:5.1f}  in tree {100 * t:5.1f}  "
                      f"occupied {100 * occ:5.1f} vs crowns {100 * crown:5.1f} ({100 * (occ - crown):+.1f})")
        if cell_stats:
            po = np.concatenate([a for a, _ in cell_stats])
            pf = np.concatenate([b for _, b in cell_stats])
            pooled_cells[kind] = (np.concatenate([po, pf]), np.r_[np.ones(len(po), bool), np.zeros(len(pf), bool)])
            rel, ece = reliability(*pooled_cells[kind])
            print(f"  head alone, calibration of P(obstacle) per pure cell: ECE {100 * ece:.1f} %; bin: cells, "
                  "predicted, observed: " + ", ".join(f"{b} {n} {pr:.2f} {ob:.2f}" for b, n, pr, ob in rel))
            for bar in sorted({b for pair in [*bars, *CUE_BARS.values()] for b in pair if b is not None}):
                print(f"  head alone, cells: obstacle cells at P >= {bar:.2f}: {100 * (po >= bar).mean():5.1f} %  "
                      f"free cells below: {100 * (pf < bar).mean():5.1f} %  ({len(po)} / {len(pf)} cells)")
        if confusion.sum():
            recall = np.diag(confusion) / np.maximum(confusion.sum(axis=1), 1)
            precision = np.diag(confusion) / np.maximum(confusion.sum(axis=0), 1)
            print("  head alone, class groups per cell (recall / precision / cells): " + ", ".join(
                f"{c} {100 * r:.0f}/{100 * p:.0f}/{n}" for c, r, p, n in
                zip(head.classes, recall, precision, confusion.sum(axis=1)) if n))
        if kind == "broad" and {"shift", "broad"} <= set(pooled_cells):
            # how far a two-parameter recalibration (Platt, on the logit) fitted on one dev set carries to the other
            for fit_on, check_on in (("shift", "broad"), ("broad", "shift")):
                a, b = platt_fit(*pooled_cells[fit_on])
                _rel, ece = reliability(platt_apply(pooled_cells[check_on][0], a, b), pooled_cells[check_on][1])
                print(f"  head alone, P(obstacle) recalibrated on {fit_on} (logit x {a:.2f} {b:+.2f}), ECE on "
                      f"{check_on}: {100 * ece:.1f} %")
        cpu_d = np.mean([it["cpu_default"] for it in group])
        cpu_c = np.mean([it["cpu_cue"] for it in group])
        print(f"  CPU per image: default {cpu_d:.2f} s, cue features {cpu_c:.2f} s")


def main(argv: list[str] | None = None) -> int:
    from app.perception.pretrained import CUE_OCCUPIED_AT, CUE_UNCERTAIN_AT, HEAD_WEIGHTS

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=("collect", "features", "synthetic", "score"))
    ap.add_argument("cache", type=Path)
    ap.add_argument("--bars", nargs="*", default=[f"{CUE_OCCUPIED_AT}:{CUE_UNCERTAIN_AT}"],
                    help="OCCUPIED:UNCERTAIN pairs of P(obstacle) bars")
    ap.add_argument("--head", type=Path, default=HEAD_WEIGHTS)
    ap.add_argument("--routes", default="render,synthetic,photo", help="routes the cue is fused into")
    ap.add_argument("--no-trees", action="store_true", help="the cue adds no tree objects, only obstacle cells")
    ap.add_argument("--trust", action="store_true", help="key render-route images by the route / cue agreement")
    ap.add_argument("--road-veto", action="store_true",
                    help="the cue adds nothing on a cell where the head's P(road) is at least its P(obstacle)")
    ap.add_argument("--map-road-veto", action="store_true",
                    help="the cue adds nothing on the route map's road and parking-lot objects")
    ap.add_argument("--extra", type=Path, nargs="*", default=[], help="more caches scored alongside")
    ap.add_argument("--familiarity", action="store_true",
                    help="shipped: the photo route's bars moved by the image's unfamiliarity, as the default does")
    ap.add_argument("--reroute", type=Path, default=None,
                    help="with --familiarity: the cache of `synthetic` (the synthetic route's readings), for the "
                         "photo-route images the default reroutes; `synthetic CACHE --reroute OUT` writes it")
    args = ap.parse_args(argv)
    if args.command == "collect":
        collect(args.cache)
    elif args.command == "features":
        refresh_features(args.cache)
    elif args.command == "synthetic":
        if args.reroute is None:
            ap.error("synthetic needs --reroute OUT")
        synthetic_readings(args.cache, args.reroute)
    else:
        bars = [tuple(float(v) for v in b.split(":")) for b in args.bars]
        score(args.cache, bars, args.head, trees=not args.no_trees, routes=tuple(args.routes.split(",")),
              trust=args.trust, extra=tuple(args.extra), road_veto=args.road_veto,
              map_road_veto=args.map_road_veto, familiarity=args.familiarity, reroute=args.reroute)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
