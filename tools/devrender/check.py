"""Self-check: python -m tools.devrender.check [--size PX] [--seeds N]

Renders every place at a drone and a satellite resolution and checks what a consumer relies on: the scenario
loads with the project's loader, every truth polygon and box lies inside the image, each label is an ontology
class with its planning semantics, the truth (drawn in order) covers every pixel, every UAV starts at the centre
of a painted landing pad whose clearance disk touches no obstacle polygon, the fleet's energy crosses the scene
about four times, and the same seed gives the same bytes.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from app.domain.fleet import normalise_capability
from app.domain.ontology import CLASS_PLANNING, normalise_label
from app.domain.scenario import Scenario
from app.errors import InputError
from app.services.scenarios import load_scenario
from tools.devrender.places import PLACES, clearance, pad_size
from tools.devrender.render import write_scene
from tools.devrender.scene import CAPABILITIES, generate

OBSTACLE = ("occupied", "no_fly", "uncertain")


def _fill(shape, poly_px) -> np.ndarray:
    m = np.zeros(shape, np.uint8)
    pts = np.round((np.asarray(poly_px, dtype=np.float64) - 0.5) * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(m, [pts], 1, shift=4)
    return m.astype(bool)


def check_scene(directory: Path) -> list[str]:
    """Problems with one written scene directory (empty when it is sound)."""
    problems: list[str] = []
    loaded = load_scenario(directory)
    scenario: Scenario = loaded.scenario
    w, h = loaded.image_size
    mpp = scenario.meters_per_pixel
    truth = loaded.truth or {}
    objects = truth.get("objects", [])
    if not objects:
        return ["no truth objects"]
    covered = np.zeros((h, w), bool)
    obstacle = np.zeros((h, w), bool)
    top = np.full((h, w), -1, np.int32)  # index of the topmost object at each pixel
    masks = {}
    pads = []
    for k, ob in enumerate(objects):
        label, poly = ob["label"], np.asarray(ob["polygon"], dtype=np.float64)
        if normalise_label(label) != label or label not in CLASS_PLANNING:
            problems.append(f"{ob['id']}: {label!r} is not an ontology class")
            continue
        if ob["planning"] != CLASS_PLANNING[label].value:
            problems.append(f"{ob['id']}: planning {ob['planning']} but the ontology says {CLASS_PLANNING[label].value}")
        if poly.ndim != 2 or len(poly) < 3:
            problems.append(f"{ob['id']}: polygon has fewer than 3 vertices")
            continue
        if poly[:, 0].min() < 0 or poly[:, 1].min() < 0 or poly[:, 0].max() > w or poly[:, 1].max() > h:
            problems.append(f"{ob['id']}: polygon leaves the {w}x{h} image")
        x0, y0, x1, y1 = ob["bbox"]
        if not (0 <= x0 <= x1 <= w and 0 <= y0 <= y1 <= h):
            problems.append(f"{ob['id']}: bbox {ob['bbox']} outside the image")
        m = _fill((h, w), poly)
        covered |= m
        top[m] = k
        if ob["planning"] in OBSTACLE:
            obstacle |= m
            masks[k] = m
        if label == "landing_pad":
            pads.append(poly.mean(axis=0) * mpp)
    free_top = np.array([o["planning"] not in OBSTACLE for o in objects] + [True])
    for k, m in masks.items():  # an obstacle hidden by a later free object would read as two things
        area = int(m.sum())
        if area >= 4 and (free_top[top[m]]).mean() > 0.5:
            problems.append(f"{objects[k]['id']}: more than half of it lies under later free objects")
    if not covered.all():
        problems.append(f"{int((~covered).sum())} pixels have no truth object")
    uavs = scenario.fleet.uavs
    if not 2 <= len(uavs) <= 5:
        problems.append(f"{len(uavs)} UAVs (want 2-5)")
    extent = max(w, h) * mpp
    rows, cols = np.mgrid[0:h, 0:w]
    for u in uavs:
        home = np.asarray(u.home if u.home is not None else u.position)
        if not pads or min(float(np.linalg.norm(home - p)) for p in pads) > max(0.5, mpp):
            problems.append(f"{u.id}: home {home.tolist()} is not at a landing pad's centre")
        radius = pad_size(mpp, min(w, h) * mpp) * 0.5 + clearance(mpp, min(w, h) * mpp) * 0.8
        disk = ((cols + 0.5) * mpp - home[0]) ** 2 + ((rows + 0.5) * mpp - home[1]) ** 2 <= radius ** 2
        if (disk & obstacle).any():
            problems.append(f"{u.id}: an obstacle lies within {radius:.1f} m of its pad")
        crossings = u.battery / (u.energy_per_m * extent)
        if not 3.5 <= crossings <= 4.5 or u.battery != 1.0:
            problems.append(f"{u.id}: a full battery crosses the scene {crossings:.2f} times")
        for cap in u.capabilities:
            if normalise_capability(cap) not in {normalise_capability(c) for c in CAPABILITIES}:
                problems.append(f"{u.id}: capability {cap!r}")
    if scenario.fleet.reserve != 0.2:
        problems.append(f"fleet reserve {scenario.fleet.reserve}")
    if not scenario.instruction:
        problems.append("no instruction")
    return problems


def agreement(cv, truth: dict) -> tuple[float, float]:
    """How well the layered truth matches what was drawn: (share of pixels with something standing, >= 0.25 m,
    that the truth calls an obstacle; share of pixels the truth calls a standing obstacle that have something
    standing; 1.0 when they disagree on under half a percent of the image). Left out: smoke and fire (no height), free things with a height (hedges, piers) and forest
    stands (one polygon for crowns and the gaps between them)."""
    h, w = cv.height, cv.width
    kind = np.zeros((h, w), np.uint8)  # 0 free, 1 obstacle, 2 left out
    for ob in truth["objects"]:
        m = _fill((h, w), ob["polygon"])
        if ob["label"] in ("smoke", "fire") or ob.get("stand"):
            kind[m] = 2
        elif ob["planning"] in OBSTACLE:
            kind[m] = 1
        else:
            kind[m] = 2 if ob.get("height_m", 0) >= 0.25 else 0
    standing = (cv.h >= 0.25) & (kind != 2)
    obstacle = kind == 1
    both = int((standing & obstacle).sum())
    slack = 0.005 * h * w  # a disagreement smaller than half a percent of the image is outline rounding
    recall = 1.0 if standing.sum() - both <= slack else both / standing.sum()
    precision = 1.0 if obstacle.sum() - both <= slack else both / obstacle.sum()
    return float(recall), float(precision)


def digest(directory: Path) -> str:
    sha = hashlib.sha256()
    for name in ("image.png", "scenario.json", "truth.json"):
        sha.update((directory / name).read_bytes())
    return sha.hexdigest()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.devrender.check", description=__doc__)
    ap.add_argument("--size", type=int, default=320)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args(argv)
    failures = 0
    cpu = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, place in enumerate(PLACES):
            for mpp in (0.08, 0.6):
                t0 = time.process_time()
                drawn: list = []
                img, scenario, truth = generate(place, a.seed + k, mpp, a.size, keep=drawn)
                cpu.append(time.process_time() - t0)
                recall, precision = agreement(drawn[0], truth)
                d = write_scene(Path(tmp) / "a", f"{place}_{mpp}", img, scenario, truth)
                try:
                    problems = check_scene(d)
                except InputError as exc:  # a scene that does not load is a finding, not the end of the check
                    problems = [f"{type(exc).__name__}: {exc}"]
                again = write_scene(Path(tmp) / "b", f"{place}_{mpp}", *generate(place, a.seed + k, mpp, a.size))
                if digest(d) != digest(again):
                    problems.append("same seed, different bytes")
                if min(recall, precision) < 0.9:
                    problems.append(f"truth and drawing disagree: {recall:.3f} of standing pixels are obstacles "
                                    f"in the truth, {precision:.3f} of obstacle pixels stand")
                status = "ok" if not problems else "FAIL"
                print(f"{place:11s} {mpp:5.2f} m/px {len(truth['objects']):5d} objects  standing/obstacle agreement "
                      f"{recall:.3f} {precision:.3f}  {status}")
                for p in problems[:8]:
                    print(f"    {p}")
                failures += bool(problems)
    scale = (1000 / a.size) ** 2
    print(f"{len(cpu)} scenes, {failures} with problems; mean {np.mean(cpu):.2f} s CPU at {a.size} px "
          f"(about {np.mean(cpu) * scale:.1f} s at 1000 px, area-scaled)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
