import argparse
import os
import sys
import time

from .generate import SCENES, generate


def main(argv=None):
    ap = argparse.ArgumentParser(prog="altrender", description="Render top-down evaluation scenarios.")
    ap.add_argument("--out", required=True, help="output directory (one sub-directory per scene)")
    ap.add_argument("--scene", default="all", help="|".join(SCENES) + "|all")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mpp", type=float, default=None, help="override metres per pixel (0.05..0.5)")
    a = ap.parse_args(argv)
    names = SCENES if a.scene == "all" else [a.scene]
    for n in names:
        if n not in SCENES:
            print("unknown scene %r; choose from %s" % (n, ", ".join(SCENES)), file=sys.stderr)
            return 2
    for n in names:
        t = time.time()
        d = os.path.join(a.out, n)
        scen, objs = generate(n, d, a.seed, a.mpp)
        print("%-15s %4d objects  mpp=%.3f  %.1fs -> %s" % (n, len(objs), scen["meters_per_pixel"], time.time() - t, d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
