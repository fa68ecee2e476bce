"""Earthquake-damaged office (paper Table II): 2 camera-and-indicator UAVs visit six people.

24 x 16 m floor at 4 cm/px: a 4 m corridor with three rooms on each side, 3 m doorways. Rubble
blocks the doorways of the north-east and south-west rooms, so the two people inside have no
collision-free route; the other four are reachable around desks and scattered debris.
"""

from __future__ import annotations

from tools.scenes.layout import Item, Layout, blob, box, hull, rect, wall_segment
from tools.scenes.layouts.common import SceneDef, home_pads, uav

W, H = 24.0, 16.0
T = 0.25  # wall thickness [m]
DOORS = {"N1": 4.0, "N2": 12.0, "N3": 20.0, "S1": 4.0, "S2": 12.0, "S3": 20.0}  # door centres [m]


def _walls(layout: Layout) -> None:
    segs = [((0.12, 0.12), (W - 0.12, 0.12)), ((W - 0.12, 0.12), (W - 0.12, H - 0.12)),
            ((W - 0.12, H - 0.12), (0.12, H - 0.12)), ((0.12, H - 0.12), (0.12, 0.12)),
            ((8.0, 0.12), (8.0, 6.0)), ((16.0, 0.12), (16.0, 6.0)),
            ((8.0, 10.0), (8.0, H - 0.12)), ((16.0, 10.0), (16.0, H - 0.12))]
    for y, side in ((6.0, "N"), (10.0, "S")):
        edges = [0.12] + [v for k in (1, 2, 3) for v in (DOORS[f"{side}{k}"] - 1.5, DOORS[f"{side}{k}"] + 1.5)]
        edges.append(W - 0.12)
        segs += [((edges[i], y), (edges[i + 1], y)) for i in range(0, len(edges), 2)]
    for k, (a, b) in enumerate(segs, start=1):
        layout.add(Item(f"wall_{k}", "wall", wall_segment(a, b, T), 3.0))


def _rubble(layout: Layout, item_id: str, cx: float, cy: float, w: float, h: float, seed: int, n: int) -> None:
    """A pile of fragments filling a w x h box; its footprint is their hull."""
    import numpy as np

    rng = np.random.default_rng(seed)
    parts = [blob(cx + float(rng.uniform(-w / 2, w / 2)) * 0.85, cy + float(rng.uniform(-h / 2, h / 2)) * 0.85,
                  float(rng.uniform(0.25, 0.55)), seed * 100 + k, 0.35, 9) for k in range(n)]
    parts += [rect(cx, cy, w * 0.9, h * 0.6, float(rng.uniform(-10, 10)))]
    layout.add(Item(item_id, "debris", hull([p for part in parts for p in part] + box(cx - w / 2, cy - h / 2,
                                                                                        cx + w / 2, cy + h / 2)),
                    0.8, parts=parts))


def scene() -> SceneDef:
    layout = Layout("earthquake_office", (W, H), 0.04, ground="floor", indoor=True)
    layout.patches += [("concrete", box(0.2, 6.1, W - 0.2, 9.9)), ("soil", blob(14.0, 12.0, 1.8, 7, 0.4))]
    _walls(layout)
    _rubble(layout, "debris_1", DOORS["N3"], 5.7, 3.8, 1.4, 11, 14)  # closes the north-east room
    _rubble(layout, "debris_2", DOORS["S1"], 10.3, 3.8, 1.4, 12, 14)  # closes the south-west room
    _rubble(layout, "debris_3", 13.0, 2.0, 1.6, 1.0, 13, 6)
    _rubble(layout, "debris_4", 22.0, 14.5, 1.4, 1.0, 14, 6)
    _rubble(layout, "debris_5", 6.5, 12.5, 0.8, 0.6, 15, 4)
    for k, (x, y, a) in enumerate(((2.5, 1.8, 0), (6.0, 1.8, 0), (10.5, 4.5, 90), (18.5, 2.0, 10), (22.0, 2.5, 90),
                                   (2.5, 14.8, 0), (11.0, 14.8, 0), (14.8, 12.5, 90), (19.0, 14.8, -15)), start=1):
        layout.add(Item(f"desk_{k}", "table", rect(x, y, 1.6, 0.8, a), 0.75))
    people = [("person_1", 4.0, 3.8, "standing", 0), ("person_2", 12.0, 12.8, "lying", 35),
              ("person_3", 14.5, 8.0, "lying", 80), ("person_4", 20.5, 12.8, "standing", 0),
              ("person_5", 20.0, 3.0, "lying", -20), ("person_6", 4.5, 13.5, "lying", 60)]
    for pid, x, y, look, a in people:
        shape = rect(x, y, 1.7, 0.5, a) if look == "lying" else rect(x, y, 0.55, 0.4, a)
        layout.add(Item(pid, "person", shape, 0.0, look))
    homes = {"SmallDrone_1": (1.5, 8.0), "SmallDrone_2": (3.2, 8.0)}
    home_pads(layout, homes, 1.0, with_uav=0.6)
    fleet = {"reserve": 0.2, "uavs": [
        uav(name, ["camera", "indicator"], home, battery=b, speed=1.5, energy_per_m=0.012, altitude=1.8)
        for (name, home), b in zip(homes.items(), (0.9, 0.8))]}
    return SceneDef(
        layout=layout, seed=2, fleet=fleet,
        tasks=[{"id": "visit_people", "kind": "visit", "target_class": "person", "priority": 8}],
        unreachable=["person_5", "person_6"],
        instruction="Visit every person in the office with the camera-and-indicator UAVs, then return home.",
        scene_profile="indoor earthquake-damaged office, top-down",
        georef={"lat": 35.6895, "lon": 139.6917, "alt_m": 40.0, "heading_deg": 0.0},
        paper={"uavs": 2, "tasks_completed": "4/6", "runtime_events": 0, "mission_time_s": 21.0,
               "operational_uavs_home": "2/2"},
    )
