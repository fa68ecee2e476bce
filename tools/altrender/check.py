"""Self-check: render every scene at two seeds, validate the files against DESIGN.md."""
import json
import os
import sys
import tempfile

import cv2
import numpy as np

from tools.altrender import SCENES, generate
from tools.altrender.ontology import OBSTACLE, PLANNING


def obstacle_raster(objs, W, H):
    m = np.zeros((H, W), np.uint8)
    for o in objs:
        if o["planning"] in OBSTACLE:
            cv2.fillPoly(m, [np.round(np.array(o["polygon"])).astype(np.int32)], 1)
    return m


def check_dir(d):
    errs = []
    img = cv2.imread(os.path.join(d, "image.png"), cv2.IMREAD_COLOR)
    if img is None:
        return ["image.png unreadable"], 0.0
    H, W = img.shape[:2]
    if not (500 <= W <= 1200 and 500 <= H <= 1200):
        errs.append("image size %dx%d out of 500..1200" % (W, H))
    scen = json.load(open(os.path.join(d, "scenario.json")))
    truth = json.load(open(os.path.join(d, "truth.json")))
    for k in ("name", "meters_per_pixel", "georef", "scene_profile", "instruction", "fleet", "events"):
        if k not in scen:
            errs.append("scenario.json lacks %s" % k)
    mpp = scen["meters_per_pixel"]
    if not 0.05 <= mpp <= 0.5:
        errs.append("mpp %s out of range" % mpp)
    g = scen["georef"]
    if set(g) != {"lat", "lon", "alt_m", "heading_deg"} or g["heading_deg"] != 0:
        errs.append("bad georef %s" % g)
    fl = scen["fleet"]
    if not 3 <= len(fl["uavs"]) <= 5 or fl.get("reserve") != 0.2:
        errs.append("fleet size/reserve")
    objs = truth["objects"]
    ids = set()
    for o in objs:
        for k in ("id", "label", "bbox", "polygon", "planning", "centroid"):
            if k not in o:
                errs.append("%s lacks %s" % (o.get("id"), k))
        if o["id"] in ids:
            errs.append("duplicate id " + o["id"])
        ids.add(o["id"])
        if o["label"] not in PLANNING:
            errs.append("label %s not in ontology" % o["label"])
        elif PLANNING[o["label"]] != o["planning"]:
            errs.append("%s planning %s" % (o["id"], o["planning"]))
        p = np.array(o["polygon"], float)
        if p.ndim != 2 or len(p) < 3:
            errs.append("%s polygon degenerate" % o["id"])
            continue
        if p[:, 0].min() < 0 or p[:, 1].min() < 0 or p[:, 0].max() > W - 1 or p[:, 1].max() > H - 1:
            errs.append("%s polygon outside image" % o["id"])
        x0, y0, x1, y1 = o["bbox"]
        if abs(x0 - p[:, 0].min()) > 0.11 or abs(y1 - p[:, 1].max()) > 0.11 or x1 < x0 or y1 < y0:
            errs.append("%s bbox does not enclose polygon" % o["id"])
        cx, cy = o["centroid"]
        if not (0 <= cx <= W * mpp and 0 <= cy <= H * mpp):
            errs.append("%s centroid outside scene" % o["id"])
    obst = obstacle_raster(objs, W, H)
    pads = [o for o in objs if o["label"] == "landing_pad"]
    if not 2 <= len(pads) <= 4:
        errs.append("%d landing pads" % len(pads))
    centres = []
    for o in pads:
        m = np.zeros_like(obst)
        cv2.fillPoly(m, [np.round(np.array(o["polygon"])).astype(np.int32)], 1)
        if np.any(obst[m > 0]):
            errs.append("landing pad %s overlaps an obstacle" % o["id"])
        side = (o["bbox"][2] - o["bbox"][0]) * mpp
        if not 2.8 <= side <= 4.3:
            errs.append("pad %s side %.2f m" % (o["id"], side))
        centres.append(o["centroid"])
    for u in fl["uavs"]:
        if u["position"] != u["home"]:
            errs.append("%s position != home" % u["id"])
        if min(np.hypot(u["home"][0] - c[0], u["home"][1] - c[1]) for c in centres) > 0.05 * max(1, mpp * 10):
            errs.append("%s home not at a pad centre" % u["id"])
        crossings = (1 - fl["reserve"]) / u["energy_per_m"] / np.hypot(W * mpp, H * mpp)
        if not 3 <= crossings <= 5:
            errs.append("%s crosses the scene %.1f times" % (u["id"], crossings))
        if not (3 <= u["speed_mps"] <= 8 and 10 <= u["altitude_m"] <= 40):
            errs.append("%s speed/altitude" % u["id"])
    return errs, float(obst.mean())


def main():
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in (1, 2):
            for name in SCENES:
                d = os.path.join(tmp, "%s_%d" % (name, seed))
                _, objs = generate(name, d, seed)
                errs, frac = check_dir(d)
                labels = sorted({o["label"] for o in objs})
                print("seed %d %-15s objects %4d  obstacle fraction %.3f  %s" %
                      (seed, name, len(objs), frac, "OK" if not errs else "FAIL"))
                if errs:
                    bad += 1
                    for e in errs[:10]:
                        print("    -", e)
        # an --mpp override must also work
        d = os.path.join(tmp, "mpp")
        generate("harbour", d, 3, mpp=0.5)
        errs, frac = check_dir(d)
        print("mpp=0.5 harbour obstacle fraction %.3f %s" % (frac, "OK" if not errs else "FAIL %s" % errs[:3]))
        bad += bool(errs)
    print("ALL OK" if not bad else "%d FAILURES" % bad)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
