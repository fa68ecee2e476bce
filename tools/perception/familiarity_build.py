"""Build the familiarity references (:mod:`app.perception.familiarity`) from the head's training cache.

    python -m tools.perception.pretrained_training build CACHE   # once: the head's training cache
    python -m tools.perception.familiarity_build CACHE           # writes app/perception/data/cue_familiarity.npz
    python -m tools.perception.familiarity_build --report CACHE DEV_CACHE ...   # distances of cached images

Only the head's training images enter (each ``CACHE/*.npz`` file's cell features ``x``), grouped by family
(:func:`app.perception.familiarity.family_of`). ``--report`` prints each cached image's distances and its
photo-route unfamiliarity (development and Table I caches of ``tools/perception/pretrained_eval.py`` and
``pretrained_trust.py``); it writes nothing.
"""

from __future__ import annotations

import argparse
import pickle
from pathlib import Path

import numpy as np

from app.perception.familiarity import FAMILIARITY_DATA, Familiarity, build, descriptor, family_of, photo_unfamiliarity


def references(cache: Path) -> dict[str, list[np.ndarray]]:
    out: dict[str, list[np.ndarray]] = {}
    for path in sorted(cache.glob("*.npz")):
        fam = family_of(path.stem)
        if fam is None:
            continue
        with np.load(path) as data:
            out.setdefault(fam, []).append(descriptor(data["x"].astype(np.float32)))
    return out


def report(caches: list[Path], path: Path = FAMILIARITY_DATA) -> None:
    fam = Familiarity(path)
    for cache in caches:
        for item_path in sorted(cache.glob("*.pkl")):
            it = pickle.loads(item_path.read_bytes())
            d = fam.distances(it["feats"].astype(np.float32))
            print(f"{it['kind']:8s} {item_path.stem:40s} {it['route']:9s} "
                  + " ".join(f"{f} {v:5.2f}" for f, v in sorted(d.items()))
                  + f"  photo-unfamiliarity {photo_unfamiliarity(d):4.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cache", type=Path, nargs="+")
    ap.add_argument("--report", action="store_true", help="print the distances of cached images instead")
    ap.add_argument("--out", type=Path, default=FAMILIARITY_DATA)
    args = ap.parse_args(argv)
    if args.report:
        report(args.cache, args.out)
        return 0
    refs = references(args.cache[0])
    arrays = build(refs)
    np.savez_compressed(args.out, **arrays)
    print(f"{args.out}: " + ", ".join(f"{f} {len(v)} images, unit {float(arrays[f'unit_{f}']):.2f}"
                                      for f, v in sorted(refs.items())))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
