"""One scene from (place, seed, ground resolution): the image, scenario.json and truth.json contents."""

from __future__ import annotations

import math
import zlib

import numpy as np

from tools.devrender.canvas import Canvas
from tools.devrender.places import APRON, PLACES, draw_pads
from tools.devrender.render import Look, camera, compose, truth_objects

MPP_RANGE = (0.05, 2.0)
CAPABILITIES = ("camera", "thermal_camera", "payload", "water")
GEO = {"suburb": (51.5, -0.3), "city": (48.85, 2.35), "industrial": (53.5, 10.0), "farmland": (52.2, 5.5),
       "forest": (61.0, 25.0), "coast": (43.5, 16.4), "desert": (24.4, 54.6), "winter": (46.8, 10.3),
       "disaster": (37.6, 36.9), "mixer": (45.0, 7.7)}
#: class -> (singular, plural) as an operator would say them
NOUNS = {"person": ("person", "people"), "debris": ("debris pile", "debris"), "water": ("pond", "water areas"),
         "damaged_structure": ("damaged building", "damaged buildings"), "crop_field": ("crop field", "crop fields"),
         "boat": ("boat", "boats"), "tree": ("tree", "trees"), "fire": ("fire", "fires"),
         "animal": ("animal", "animals"), "vehicle": ("vehicle", "vehicles"), "building": ("building", "buildings"),
         "container": ("container", "containers"), "tank": ("tank", "tanks"), "solar_panel": ("solar panel",
                                                                                             "solar panels")}
ASK_ABOUT = ("person", "damaged_structure", "fire", "vehicle", "boat", "animal", "container", "tank", "debris",
             "crop_field", "building", "solar_panel", "water", "tree")


def _seed(place: str, seed: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), zlib.crc32(place.encode())])


def _instruction(rng: np.random.Generator, info: dict, caps: set[str], present: set[str]) -> str:
    """A mission sentence about two classes the scene really shows (the place's own first, if present)."""
    wanted = [c for c in info["targets"] if c in present] + [c for c in ASK_ABOUT if c in present]
    wanted = list(dict.fromkeys(wanted))[:2] or ["building"]
    if len(wanted) == 1:
        wanted.append("water" if "water" in present and wanted[0] != "water" else wanted[0])
    (one, many), (_, many2) = NOUNS[wanted[0]], NOUNS[wanted[1]]
    where = info["profile"]
    prep = "on" if where.startswith("coast") else "in"
    sensor = "thermal cameras" if "thermal_camera" in caps and "person" in wanted else "cameras"
    forms = [
        f"Search the {where} for {many} with {sensor} and return home.",
        f"Inspect every {one} {prep} the {where}, then survey the {many2}, and come back to the pads.",
        f"Find all {many} and {many2} {prep} this {where} using {sensor}; return home when done.",
    ]
    if wanted[0] == wanted[1]:
        forms = forms[:2]
        forms[1] = f"Inspect every {one} {prep} the {where} and come back to the pads."
    sentence = forms[int(rng.integers(0, len(forms)))]
    if info.get("avoid"):
        sentence = sentence[:-1] + f", keeping clear of the {' and '.join(info['avoid'])}."
    return sentence


def generate(place: str, seed: int, mpp: float | None = None, size: int = 1000,
             height: int | None = None, keep: list | None = None) -> tuple[np.ndarray, dict, dict]:
    """Render place ``place`` with ``seed``: (RGB uint8 image, scenario dict, truth dict). Deterministic.
    ``keep``, when given, receives the drawn canvas (for checks that compare truth with what was drawn)."""
    if place not in PLACES:
        raise ValueError(f"unknown place {place!r}; one of {', '.join(PLACES)}")
    rng = _seed(place, seed)
    if mpp is None:
        mpp = float(math.exp(rng.uniform(math.log(MPP_RANGE[0]), math.log(MPP_RANGE[1]))))
    mpp = round(float(mpp), 4)
    look = Look.draw(rng, mpp, "winter" if place == "winter" else None)
    cv = Canvas(int(size), int(height or size), mpp, rng, n_pads=int(rng.integers(2, 6)))
    info = PLACES[place](cv, rng, look)
    cv.flush_trees()
    pads = draw_pads(cv, *APRON[place])
    img = camera(compose(cv, look, rng), look, mpp, rng)
    truth = {"objects": truth_objects(cv)}
    if keep is not None:
        keep.append(cv)

    ext = max(cv.ext)
    tallest = float(cv.h.max())
    uavs, caps_all = [], set()
    for i, (x, y) in enumerate(pads):
        caps = [c for c, p in zip(CAPABILITIES, (0.85, 0.5, 0.4, 0.2)) if rng.random() < p] or ["camera"]
        caps_all |= set(caps)
        uavs.append({
            "id": f"UAV_{i + 1}", "capabilities": caps, "position": [round(x, 3), round(y, 3)],
            "home": [round(x, 3), round(y, 3)], "battery": 1.0, "speed_mps": round(float(rng.uniform(5, 12)), 1),
            "energy_per_m": round(1.0 / (4.0 * ext), 8), "altitude_m": round(min(120.0, max(10.0, tallest + 8)), 1),
            "payload_kg": 2.0 if "payload" in caps else 0.0,
        })
    lat, lon = GEO[place]
    scenario = {
        "name": f"dev_{place}_{seed}",
        "meters_per_pixel": mpp,
        "georef": {"lat": round(lat + float(rng.uniform(-0.5, 0.5)), 6),
                   "lon": round(lon + float(rng.uniform(-0.5, 0.5)), 6), "alt_m": 0.0, "heading_deg": 0.0},
        "instruction": _instruction(rng, info, caps_all, {o["label"] for o in truth["objects"]}),
        "scene_profile": f"{info['profile']}, {look.season}, {look.platform} view (devrender)",
        "fleet": {"reserve": 0.2, "uavs": uavs},
        "avoid": list(info.get("avoid", [])),
    }
    return img, scenario, truth
