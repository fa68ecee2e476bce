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
    pads = []
    for ob in objects:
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
        if ob["planning"] in OBSTACLE:
            obstacle |= m
        if label == "landing_pad":
            pads.append(poly.mean(axis=0) * mpp)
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
                img, scenario, truth = generate(place, a.seed + k, mpp, a.size)
                cpu.append(time.process_time() - t0)
                d = write_scene(Path(tmp) / "a", f"{place}_{mpp}", img, scenario, truth)
                try:
                    problems = check_scene(d)
                except InputError as exc:  # a scene that does not load is a finding, not the end of the check
                    problems = [f"{type(exc).__name__}: {exc}"]
                again = write_scene(Path(tmp) / "b", f"{place}_{mpp}", *generate(place, a.seed + k, mpp, a.size))
                if digest(d) != digest(again):
                    problems.append("same seed, different bytes")
                status = "ok" if not problems else "FAIL"
                print(f"{place:11s} {mpp:5.2f} m/px {len(truth['objects']):5d} objects  {status}")
                for p in problems[:8]:
                    print(f"    {p}")
                failures += bool(problems)
    scale = (1000 / a.size) ** 2
    print(f"{len(cpu)} scenes, {failures} with problems; mean {np.mean(cpu):.2f} s CPU at {a.size} px "
          f"(about {np.mean(cpu) * scale:.1f} s at 1000 px, area-scaled)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
