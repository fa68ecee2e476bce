"""Does an image the gate sends to the render route really come from the project's renderer? Signals, measured.

    python -m tools.perception.pretrained_trust collect CACHE      # Table I's images: maps without the cue + cue features
    python -m tools.perception.pretrained_trust collect --fresh FRESH  # fresh seeds of the project's renderer
    python -m tools.perception.pretrained_trust signals CACHE DEV  # per-image signals, Table I (CACHE) against dev (DEV)

The render gate's P(render) does not separate the project's own renders (Table I: built-in six, held-out
styles, held-out layouts) from the development images of other looks it also sends to the render route
(style shift ``DEV_SHIFT_SEEDS``, broad ``DEV_BROAD_SEEDS``). This tool measures candidate signals per
render-route image, from the route's own map (without the cue) and the pretrained head's P(obstacle):

- ``missed``: the share of the route's passable cells where the head says P(obstacle) >= 0.5 (on our renders
  the two should agree; on another look the route leaves obstacles free that the head sees);
- ``agree``: the share of cells where the route's occupied / passable and the head's P >= 0.5 / < 0.5 agree;
- ``corr``: the correlation of the route's occupied share per cell with the head's P(obstacle).

``collect`` caches Table I's images in the dev tool's format (``tools/perception/pretrained_eval.py``) with
the kinds ``builtin``, ``heldout`` and ``layouts``; the cue is turned off in the cached maps.
"""

from __future__ import annotations

import argparse
import json
import pickle
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[2]


#: fresh seeds of the project's renderer, used nowhere else (training, Table I, dev): a check, run once after
#: the trust bar was fixed, of how often the project's own renders are taken for another look
FRESH_SEEDS = range(9700, 9702)
FRESH_LAYOUT_SEEDS = range(9800, 9808)
OURS = ("builtin", "heldout", "layouts", "fresh")


def _render_images(style_kind: str, style_seeds, layout_kind: str, layout_seeds):
    """(kind, name, image, truth, perceive_scene kwargs) of the six layouts under ``style_seeds`` and of the random
    layouts ``layout_seeds``, the way Table I draws them."""
    from tools.perception.training import random_variant, render_variant, scene_layouts

    for defn in scene_layouts():
        for seed in style_seeds:
            image, truth = render_variant(defn, seed)
            targets = [t["target_class"] for t in defn.tasks or [] if isinstance(t, dict) and t.get("target_class")]
            yield style_kind, f"{defn.layout.name}@{seed}", image, truth, dict(
                scene_profile=defn.scene_profile, instruction=defn.instruction, targets=targets)
    for seed in layout_seeds:
        image, truth = random_variant(seed)
        yield layout_kind, f"{'indoor' if seed % 2 else 'outdoor'}@{seed}", image, truth, {}


def _fresh_images():
    """(kind, name, image, truth, perceive_scene kwargs) of :data:`FRESH_SEEDS` and :data:`FRESH_LAYOUT_SEEDS`."""
    yield from _render_images("fresh", FRESH_SEEDS, "fresh", FRESH_LAYOUT_SEEDS)


def _table1_images():
    """(kind, name, image, truth, perceive_scene kwargs) of Table I's three sets."""
    from app.perception import realdata
    from tools.perception.training import HELDOUT_LAYOUT_SEEDS, HELDOUT_SEEDS

    for scene in sorted((ROOT / "scenarios").glob("*/truth.json")):
        d = scene.parent
        meta = json.loads((d / "scenario.json").read_text())
        truth = json.loads(scene.read_text())
        truth.setdefault("meters_per_pixel", meta["meters_per_pixel"])
        targets = [t["target_class"] for t in meta.get("tasks") or [] if isinstance(t, dict) and t.get("target_class")]
        yield "builtin", d.name, realdata.read_rgb(d / "image.png"), truth, dict(
            scene_profile=meta.get("scene_profile"), instruction=meta.get("instruction"), targets=targets)
    yield from _render_images("heldout", HELDOUT_SEEDS, "layouts", HELDOUT_LAYOUT_SEEDS)


def collect(cache: Path, fresh: bool = False) -> None:
    from app.config import Settings
    from app.perception.factory import build_perception
    from app.perception.pretrained import PretrainedFeatures
    from app.perception.scene import perceive_scene

    cache.mkdir(parents=True, exist_ok=True)
    seg = build_perception(Settings())
    seg.cue = None  # the route's own map; the cue is fused offline
    ext = PretrainedFeatures()
    for kind, name, image, truth, kwargs in (_fresh_images() if fresh else _table1_images()):
        out = cache / f"{kind}_{name.replace('/', '_')}.pkl"
        if out.is_file():
            continue
        mpp = float(truth["meters_per_pixel"])
        t0 = time.process_time()
        pred = perceive_scene(seg, image, meters_per_pixel=mpp, **kwargs)
        t1 = time.process_time()
        feats, cell_m = ext.cells(image, mpp)
        t2 = time.process_time()
        route = seg.route(image)
        out.write_bytes(pickle.dumps({"kind": kind, "name": name, "truth": truth, "shape": image.shape[:2], "pred": pred,
                                      "feats": feats.astype(np.float16), "cell_m": cell_m, "mpp": mpp, "route": route,
                                      "p_render": seg.gate.render_probability(image),
                                      "cpu_default": t1 - t0, "cpu_cue": t2 - t1}))
        print(kind, name, route, f"default {t1 - t0:.1f}s cue features {t2 - t1:.1f}s", flush=True)


def signals_of(item: dict, head, shape: tuple[int, int]) -> dict:
    """Per-image agreement between the route's map (without the cue) and the head's P(obstacle), per cell."""
    from app.domain.grid import OCCUPIED
    from app.perception.occupancy import semantic_to_grid
    from app.perception.pretrained import render_route_key, route_cue_agreement

    feats = item["feats"].astype(np.float32)
    rows, cols, n = feats.shape
    probs = head.probabilities(feats.reshape(-1, n)).reshape(rows, cols, -1)
    obstacle = np.array([c in ("tree", "building", "vehicle", "other_obstacle") for c in head.classes])
    p = probs[..., obstacle].sum(axis=2)
    cells = semantic_to_grid(item["pred"], shape=shape, meters_per_pixel=item["mpp"]).cells
    # the route's occupied share per cue cell (cell (i, j) covers cell_m metres from the origin)
    occ = (cells >= OCCUPIED).astype(np.float32)
    f = item["cell_m"] / item["mpp"]
    full = (int(round(cols * f)), int(round(rows * f)))
    pad = np.zeros((full[1], full[0]), np.float32)
    h, w = min(full[1], occ.shape[0]), min(full[0], occ.shape[1])
    pad[:h, :w] = occ[:h, :w]
    occ_c = cv2.resize(pad, (cols, rows), interpolation=cv2.INTER_AREA)
    passable = occ_c < 0.5
    head_obs = p >= 0.5
    corr = route_cue_agreement(item["pred"], p, item["cell_m"], item["mpp"], shape)  # what the default keys on
    return {
        "key": render_route_key(item["pred"], p, item["cell_m"], item["mpp"], shape),
        "missed": float((head_obs & passable).sum() / max(passable.sum(), 1)),
        "agree": float(((head_obs & ~passable) | (~head_obs & passable)).mean()),
        "corr": corr,
        "route_occ": float(occ_c.mean()),
        "head_occ": float(head_obs.mean()),
        "p_high_passable": float(((p >= 0.8) & passable).sum() / max(passable.sum(), 1)),
    }


def _shape(item: dict) -> tuple[int, int]:
    if "shape" in item:
        return tuple(item["shape"])
    if "tile" in item:
        return item["tile"].image.shape[:2]
    truth = json.loads((Path(item["scene"]) / "truth.json").read_text())
    return truth["image_size"][1], truth["image_size"][0]


def signals(caches: list[Path], head_path: Path) -> list[dict]:
    from app.perception.mlp import PixelMLP

    head = PixelMLP.load(head_path)
    out = []
    for cache in caches:
        for path in sorted(cache.glob("*.pkl")):
            it = pickle.loads(path.read_bytes())
            if it["route"] != "render":
                continue
            s = signals_of(it, head, _shape(it))
            s.update(kind=it["kind"], name=it.get("name", path.stem), p_render=it.get("p_render", float("nan")))
            out.append(s)
    keys = ("missed", "p_high_passable", "agree", "corr", "route_occ", "head_occ")
    print(f"{'kind':<8} {'name':<34} {'key':<13}" + " ".join(f"{k:>15}" for k in keys))
    for s in sorted(out, key=lambda s: (s["kind"], s["corr"])):
        print(f"{s['kind']:<8} {s['name'][:34]:<34} {s['key']:<13}" + " ".join(f"{s[k]:15.3f}" for k in keys))
    for group, kinds in (("ours", OURS), ("other looks", None)):
        sub = [s for s in out if (s["kind"] in OURS) == (kinds is not None)]
        print(f"{group}: {len(sub)} render-route images, {sum(s['key'] == 'render_other' for s in sub)} keyed render_other")
    for k in keys:
        ours = [s[k] for s in out if s["kind"] in OURS]
        other = [s[k] for s in out if s["kind"] not in OURS]
        if ours and other:
            print(f"{k:<16} ours {min(ours):.3f}-{max(ours):.3f}   dev other looks {min(other):.3f}-{max(other):.3f}")
    return out


def main(argv: list[str] | None = None) -> int:
    from app.perception.pretrained import HEAD_WEIGHTS

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=("collect", "signals"))
    ap.add_argument("caches", type=Path, nargs="+")
    ap.add_argument("--head", type=Path, default=HEAD_WEIGHTS)
    ap.add_argument("--fresh", action="store_true", help="collect: the fresh seeds, not Table I")
    args = ap.parse_args(argv)
    if args.command == "collect":
        collect(args.caches[0], fresh=args.fresh)
    else:
        signals(args.caches, args.head)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
