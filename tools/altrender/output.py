"""scenario.json / truth.json / image.png writers, in the DESIGN.md formats."""
import json
import math
import os

import cv2
import numpy as np

from .core import clip_poly, poly_area, poly_centroid
from .ontology import planning_of


def truth_objects(S, min_area_px=2.0):
    objs, counts = [], {}
    for it in S.items:
        if not it.truth or not it.label:
            continue
        poly = clip_poly(it.poly, 0, 0, S.W - 1, S.H - 1)
        if len(poly) < 3:
            continue
        # keep small whole objects (a person at 0.5 m/px is ~1 px); drop edge slivers
        full_area = poly_area(it.poly)
        if poly_area(poly) < min(min_area_px, 0.6 * full_area) or poly_area(poly) < 0.05:
            continue
        counts[it.label] = counts.get(it.label, 0) + 1
        oid = "%s_%03d" % (it.label, counts[it.label])
        it.id = oid
        cx, cy = poly_centroid(poly)
        poly = np.round(poly, 1)
        objs.append({
            "id": oid,
            "label": it.label,
            "bbox": [round(float(poly[:, 0].min()), 1), round(float(poly[:, 1].min()), 1),
                     round(float(poly[:, 0].max()), 1), round(float(poly[:, 1].max()), 1)],
            "polygon": [[float(a), float(b)] for a, b in poly],
            "planning": planning_of(it.label),
            "centroid": [round((cx + 0.5) * S.mpp, 3), round((cy + 0.5) * S.mpp, 3)],
        })
    return objs


def fleet(S, homes, rng):
    diag = math.hypot(S.wm, S.hm)
    n = int(rng.integers(3, 6))
    reserve = 0.2
    uavs = []
    big = max(1, n // 2)
    for k in range(n):
        home = homes[k % len(homes)]
        heavy = k < big
        spd = round(float(rng.uniform(3.0, 5.0) if heavy else rng.uniform(5.0, 8.0)), 2)
        # usable battery (1 - reserve) covers ~4 scene diagonals
        epm = (1.0 - reserve) / (4.0 * diag) * float(rng.uniform(0.9, 1.1))
        uavs.append({
            "id": ("BigDrone_%d" if heavy else "SmallDrone_%d") % (k + 1),
            "capabilities": ["camera", "payload"] if heavy else ["camera"],
            "position": [round(home[0], 3), round(home[1], 3)],
            "home": [round(home[0], 3), round(home[1], 3)],
            "battery": 1.0,
            "speed_mps": spd,
            "energy_per_m": float("%.6g" % epm),
            "altitude_m": round(float(rng.uniform(10, 40)), 1),
            "payload_kg": round(float(rng.uniform(1.0, 5.0)), 1) if heavy else 0.0,
            "state": "operational",
        })
    return {"reserve": reserve, "uavs": uavs}


def write(S, image_u8, homes, out_dir, rng, georef):
    os.makedirs(out_dir, exist_ok=True)
    cv2.imwrite(os.path.join(out_dir, "image.png"), cv2.cvtColor(image_u8, cv2.COLOR_RGB2BGR))
    objs = truth_objects(S)
    scen = {
        "name": S.name,
        "meters_per_pixel": S.mpp,
        "georef": georef,
        "scene_profile": S.profile,
        "instruction": S.instruction,
        "fleet": fleet(S, homes, rng),
        "events": [],
    }
    with open(os.path.join(out_dir, "scenario.json"), "w") as f:
        json.dump(scen, f, indent=2)
    with open(os.path.join(out_dir, "truth.json"), "w") as f:
        json.dump({"objects": objs}, f)
    return scen, objs
