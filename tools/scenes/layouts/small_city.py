"""Small city (paper Table II): 8 UAVs photograph 15 vehicles' number plates, the roofs of 21
structures and two bridges; SmallDrone_4 and SmallDrone_5 fail at t = 10 s and 20 s.

280 x 220 m at 25 cm/px: a street grid, a river crossed by two bridges, blocks of houses, parks
and parked or moving cars. Two of the structures stand inside walled compounds with no gate,
so no collision-free route reaches them.
"""

from __future__ import annotations

import numpy as np

from tools.scenes.layout import Item, Layout, blob, box, rect, wall_segment
from tools.scenes.layouts.common import SceneDef, home_pads, uav

W, H = 280.0, 220.0
RIVER_X = (150.0, 166.0)
STREETS_Y = (40.0, 110.0, 180.0)
STREETS_X = (30.0, 100.0, 210.0, 255.0)


def _compound(layout: Layout, k: int, cx: float, cy: float, half: float) -> None:
    corners = [(cx - half, cy - half), (cx + half, cy - half), (cx + half, cy + half), (cx - half, cy + half)]
    for j in range(4):
        layout.add(Item(f"compound_{k}_wall_{j + 1}", "wall", wall_segment(corners[j], corners[(j + 1) % 4], 0.6),
                        3.5, color=(0.72, 0.70, 0.66)))


def scene() -> SceneDef:
    rng = np.random.default_rng(44)
    layout = Layout("small_city", (W, H), 0.25, ground="grass")
    layout.add(Item("river", "water", box(RIVER_X[0], 0.0, RIVER_X[1], H)))
    for k, y in enumerate(STREETS_Y, start=1):
        for j, (x0, x1) in enumerate(((0.0, RIVER_X[0]), (RIVER_X[1], W)), start=1):
            layout.add(Item(f"road_h{k}{'ab'[j - 1]}", "road", box(x0, y - 4.0, x1, y + 4.0)))
    for k, x in enumerate(STREETS_X, start=1):
        layout.add(Item(f"road_v{k}", "road", box(x - 4.0, 0.0, x + 4.0, H)))
    layout.add(Item("bridge_1", "bridge", box(RIVER_X[0] - 1, STREETS_Y[0] - 5, RIVER_X[1] + 1, STREETS_Y[0] + 5), 3))
    layout.add(Item("bridge_2", "bridge", box(RIVER_X[0] - 1, STREETS_Y[2] - 5, RIVER_X[1] + 1, STREETS_Y[2] + 5), 3))
    layout.add(Item("parking_1", "parking_lot", box(110.0, 118.0, 140.0, 140.0)))
    layout.add(Item("park", "vegetation", blob(60.0, 145.0, 14.0, 5, 0.2)))
    layout.patches += [("soil", blob(230.0, 75.0, 8.0, 9)), ("concrete", box(172.0, 118.0, 202.0, 132.0))]
    sites = [(50, 15), (75, 15), (125, 15), (185, 15), (235, 18), (50, 70), (70, 90), (125, 70), (185, 70),
             (232, 92), (10, 150), (125, 160), (185, 150), (235, 150), (270, 145), (50, 205), (130, 200),
             (185, 205), (270, 60)]
    for k, (x, y) in enumerate(sites, start=1):
        w, h = float(rng.uniform(9, 13)), float(rng.uniform(7, 10))
        layout.add(Item(f"building_{k}", "building", rect(x, y, w, h, float(rng.uniform(-8, 8))),
                        float(rng.uniform(5, 12)), "gable" if k % 3 else "flat"))
    for k, (cx, cy) in enumerate(((185.0, 92.0), (232.0, 128.0)), start=20):
        layout.add(Item(f"building_{k}", "building", rect(cx, cy, 10.0, 8.0, 0.0), 8.0, "flat"))
        _compound(layout, k - 19, cx, cy, 14.0 if k == 20 else 13.0)
    trees = [(20, 60), (85, 60), (140, 90), (175, 15), (200, 160), (262, 30), (90, 200), (20, 95),
             (140, 150), (200, 60), (40, 120), (262, 170)]
    for k, (x, y) in enumerate(trees, start=1):
        layout.add(Item(f"tree_{k}", "tree", blob(x, y, float(rng.uniform(2.5, 4.0)), 300 + k), 8.0))
    spots = [(20, 40, 0), (60, 38, 180), (120, 42, 0), (190, 40, 180), (240, 38, 0), (30, 80, 90),
             (100, 140, 270), (112, 125, 90), (124, 125, 90), (136, 133, 90), (60, 112, 0), (195, 108, 180),
             (255, 120, 90), (70, 182, 0), (230, 178, 180)]
    for k, (x, y, a) in enumerate(spots, start=1):
        look = "truck" if k % 5 == 0 else ""
        size = (7.5, 2.5) if look else (4.6, 1.9)
        layout.add(Item(f"vehicle_{k}", "vehicle", rect(x, y, *size, a + float(rng.uniform(-4, 4))), 1.6, look))
    names = ["BigDrone_1", "BigDrone_2", "BigDrone_3"] + [f"SmallDrone_{i}" for i in range(1, 6)]
    homes = {n: (88.0 + 4.0 * (k % 4), 122.0 + 4.0 * (k // 4)) for k, n in enumerate(names)}
    layout.patches.append(("concrete", box(84.0, 118.0, 106.0, 132.0)))
    home_pads(layout, homes, 2.5, with_uav=1.2)
    fleet = {"reserve": 0.2, "uavs": [
        uav(n, ["camera"], homes[n], battery=1.0 if n.startswith("Big") else 0.95,
            speed=8.0 if n.startswith("Big") else 10.0,
            energy_per_m=0.0008 if n.startswith("Big") else 0.0011, altitude=30.0)
        for n in names]}
    tasks = [
        {"id": "plates", "kind": "photograph", "target_class": "vehicle", "standoff_m": 3.0, "priority": 5},
        {"id": "roofs", "kind": "photograph", "target_class": "building", "standoff_m": 4.0, "priority": 4},
        {"id": "bridges", "kind": "inspect", "target_class": "bridge", "priority": 6},
    ]
    return SceneDef(
        layout=layout, seed=4, fleet=fleet, tasks=tasks, unreachable=["building_20", "building_21"],
        events=[{"t": 10.0, "type": "uav_failure", "uav": "SmallDrone_4"},
                {"t": 20.0, "type": "uav_failure", "uav": "SmallDrone_5"}],
        instruction=("Acquire number-plate imagery of every vehicle, roof imagery of every structure and inspect "
                     "both bridges, then return home."),
        scene_profile="outdoor small city, nadir aerial",
        georef={"lat": 40.4168, "lon": -3.7038, "alt_m": 650.0, "heading_deg": 0.0},
        paper={"uavs": 8, "tasks_completed": "36/38", "runtime_events": 2, "affected_tasks_recovered": "16/16",
               "mission_time_s": 157.0, "operational_uavs_home": "6/6"},
    )
