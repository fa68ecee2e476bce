"""Random layouts for held-out perception tests: the same object vocabulary as the committed
scenes in new arrangements, sizes, orientations and counts, drawn from a seed."""

from __future__ import annotations

import numpy as np

from tools.scenes.layout import Item, Layout, Polygon, blob, box, circle, hull, rect

OUTDOOR = ("building", "tree", "vehicle", "person", "solar_panel", "debris", "damaged_structure", "fire", "smoke",
           "water", "crop_field", "vegetation", "road", "landing_pad", "box")
INDOOR = ("wall", "rack", "box", "pillar", "table", "debris", "person", "uav", "landing_pad")


def _pile(item_id: str, parts: list[Polygon]) -> Item:
    """A debris pile: the fragments drawn, its footprint their hull (as in the committed scenes), so the
    reference never claims bare floor between scattered fragments that nothing in the image shows."""
    return Item(item_id, "debris", hull([p for part in parts for p in part]), 0.6, parts=parts)


def _item(rng: np.random.Generator, label: str, k: int, x: float, y: float, scale: float) -> Item:
    a = float(rng.uniform(0, 180))
    s = int(rng.integers(1_000_000))
    shapes = {
        "building": lambda: Item(f"{label}_{k}", label, rect(x, y, *rng.uniform(7, 16, 2) * scale, a), 7.0,
                                 "gable" if rng.random() < 0.5 else "flat"),
        "damaged_structure": lambda: Item(f"{label}_{k}", label, rect(x, y, *rng.uniform(7, 13, 2) * scale, a), 5.0),
        "tree": lambda: Item(f"{label}_{k}", label, blob(x, y, float(rng.uniform(1.8, 4.0)) * scale, s), 7.0),
        "vehicle": lambda: Item(f"{label}_{k}", label, rect(x, y, 4.6 * scale, 1.9 * scale, a), 1.6),
        "person": lambda: Item(f"{label}_{k}", label, rect(x, y, 1.7 * scale, 0.5 * scale, a), 0.0, "lying"),
        "solar_panel": lambda: Item(f"{label}_{k}", label, rect(x, y, 12 * scale, 2.4 * scale, a), 1.3),
        "debris": lambda: _pile(f"{label}_{k}", [blob(x + dx, y + dy, 0.5 * scale, s + j) for j, (dx, dy) in
                                                 enumerate(rng.uniform(-0.7, 0.7, (5, 2)) * scale)]),
        "fire": lambda: Item(f"{label}_{k}", label, blob(x, y, float(rng.uniform(1.5, 3.5)) * scale, s, 0.3)),
        "smoke": lambda: Item(f"{label}_{k}", label, blob(x, y, 5 * scale, s, 0.3, stretch=1.8, angle_deg=a)),
        "water": lambda: Item(f"{label}_{k}", label, blob(x, y, float(rng.uniform(5, 10)) * scale, s, 0.2)),
        "crop_field": lambda: Item(f"{label}_{k}", label, rect(x, y, *rng.uniform(15, 30, 2) * scale, a)),
        "vegetation": lambda: Item(f"{label}_{k}", label, blob(x, y, 8 * scale, s, 0.3)),
        "road": lambda: Item(f"{label}_{k}", label, rect(x, y, 200, 7 * scale, a)),
        "landing_pad": lambda: Item(f"{label}_{k}", label, rect(x, y, 2.5 * scale, 2.5 * scale, 0)),
        "box": lambda: Item(f"{label}_{k}", label, rect(x, y, 0.6 * scale, 0.5 * scale, a), 0.4),
        "wall": lambda: Item(f"{label}_{k}", label, rect(x, y, float(rng.uniform(3, 8)) * scale, 0.25, a), 3.0),
        "rack": lambda: Item(f"{label}_{k}", label, rect(x, y, float(rng.uniform(5, 9)) * scale, 1.1, a), 4.0),
        "pillar": lambda: Item(f"{label}_{k}", label, rect(x, y, 0.4 * scale, 0.4 * scale, 0), 3.0),
        "table": lambda: Item(f"{label}_{k}", label, rect(x, y, 1.6 * scale, 0.8 * scale, a), 0.8),
        "uav": lambda: Item(f"{label}_{k}", label, circle(x, y, 0.35 * scale, 12), 0.3),
    }
    return shapes[label]()


def random_layout(rng: np.random.Generator, *, indoor: bool = False, size_m: tuple[float, float] | None = None,
                  meters_per_pixel: float | None = None, objects: int = 30) -> Layout:
    """A random scene of ``objects`` items; outdoor at 10-25 cm/px, indoor at 2-5 cm/px by default."""
    if size_m is None:
        size_m = (float(rng.uniform(60, 120)), float(rng.uniform(45, 90))) if not indoor else (
            float(rng.uniform(12, 30)), float(rng.uniform(9, 20)))
    mpp = meters_per_pixel or float(rng.uniform(0.1, 0.25) if not indoor else rng.uniform(0.02, 0.05))
    layout = Layout("random", size_m, mpp, ground=("floor" if indoor else str(rng.choice(["grass", "soil", "grass"]))),
                    indoor=indoor)
    w, h = size_m
    if not indoor:
        for _ in range(int(rng.integers(1, 4))):
            x, y = rng.uniform(0, w), rng.uniform(0, h)
            layout.patches.append((str(rng.choice(["soil", "sand", "concrete"])), blob(x, y, 6.0, int(rng.integers(1e6)))))
    else:
        layout.patches.append(("concrete", box(0, 0, w * float(rng.uniform(0.1, 0.3)), h)))
    vocab = INDOOR if indoor else OUTDOOR
    scale = 1.0
    for k in range(objects):
        label = str(rng.choice(vocab))
        x, y = float(rng.uniform(0.05, 0.95) * w), float(rng.uniform(0.05, 0.95) * h)
        layout.add(_item(rng, label, k + 1, x, y, scale))
    return layout
