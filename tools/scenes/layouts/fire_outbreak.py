"""Fire outbreak (paper Table II): 8 UAVs collect water before suppressing three fires, inspect two
damaged structures, deliver medical supplies to every person, avoid smoke and return home;
SmallDrone_5 fails, SmallDrone_3's battery falls to 21 % and an SOS delivery is inserted.

150 x 110 m at 12.5 cm/px. Medical kits are picked up at the aid tent (one pickup per person,
paired with its delivery); water comes from the pond. Smoke plumes drift east of each fire.
"""

from __future__ import annotations

import numpy as np

from tools.scenes.layout import Item, Layout, blob, box, rect
from tools.scenes.layouts.common import SceneDef, home_pads, uav

FIRES = [(95.0, 28.0, 2.5), (118.0, 72.0, 3.0), (62.0, 60.0, 2.2)]
PEOPLE = [(40, 30), (55, 12), (75, 40), (100, 50), (128, 18), (140, 55), (88, 100), (60, 92), (110, 95),
          (35, 70), (140, 90), (75, 72), (120, 40)]


def scene() -> SceneDef:
    rng = np.random.default_rng(55)
    layout = Layout("fire_outbreak", (150.0, 110.0), 0.125, ground="grass")
    layout.patches += [("soil", blob(90.0, 60.0, 20.0, 61, 0.3)), ("soil", blob(130.0, 30.0, 10.0, 62))]
    layout.add(Item("road_1", "road", box(0.0, 44.0, 150.0, 50.0)))
    layout.add(Item("pond", "water", blob(20.0, 92.0, 9.0, 63, 0.2)))
    layout.add(Item("aid_tent", "landing_pad", rect(14.0, 28.0, 5.0, 5.0)))
    layout.add(Item("medkit_depot", "box", rect(14.0, 28.0, 1.0, 0.8, 5.0), 0.5, color=(0.85, 0.85, 0.82)))
    for k, (x, y, w, h, a) in enumerate([(30, 15, 12, 8, 3), (48, 30, 10, 8, -4), (138, 100, 11, 8, 0),
                                         (30, 60, 9, 7, 2)], start=1):
        layout.add(Item(f"building_{k}", "building", rect(x, y, w, h, a), 7.0, "gable" if k % 2 else "flat"))
    layout.add(Item("damaged_structure_1", "damaged_structure", rect(80.0, 85.0, 12.0, 9.0, 8.0), 5.0))
    layout.add(Item("damaged_structure_2", "damaged_structure", rect(130.0, 35.0, 10.0, 8.0, -5.0), 4.0))
    for k, (x, y, r) in enumerate(FIRES, start=1):
        layout.add(Item(f"fire_{k}", "fire", blob(x, y, r, 70 + k, 0.3)))
        layout.add(Item(f"smoke_{k}", "smoke", blob(x + 9.0, y - 2.0, 4.5, 80 + k, 0.3, stretch=1.8, angle_deg=-10),
                        attributes={"opacity": 0.9}))
    for k, (x, y) in enumerate([(10, 10), (70, 20), (110, 10), (145, 5), (5, 50), (145, 45), (50, 105), (100, 80),
                                (8, 75), (65, 80), (145, 75)], start=1):
        layout.add(Item(f"tree_{k}", "tree", blob(x, y, float(rng.uniform(2.0, 3.5)), 900 + k), 7.0))
    for k, (x, y) in enumerate(PEOPLE, start=1):
        lying = k % 3 == 0
        shape = rect(x, y, 1.7, 0.5, float(rng.uniform(0, 180))) if lying else rect(x, y, 0.55, 0.4, 0.0)
        layout.add(Item(f"person_{k}", "person", shape, 0.0, "lying" if lying else ""))
    layout.add(Item("vehicle_1", "vehicle", rect(70.0, 46.5, 4.6, 1.9, 0.0), 1.6))
    layout.add(Item("vehicle_2", "vehicle", rect(122.0, 47.5, 7.5, 2.5, 180.0), 3.0, "truck", color=(0.8, 0.1, 0.1)))
    names = ["BigDrone_1", "BigDrone_2", "BigDrone_3"] + [f"SmallDrone_{i}" for i in range(1, 6)]
    homes = {n: (8.0 + 5.0 * (k % 4), 58.0 + 5.0 * (k // 4)) for k, n in enumerate(names)}
    home_pads(layout, homes, 2.5, with_uav=1.2)
    caps = {"BigDrone_1": ["camera", "water_tank"], "BigDrone_2": ["camera", "water_tank"],
            "BigDrone_3": ["camera", "payload"]}
    fleet = {"reserve": 0.2, "uavs": [
        uav(n, caps.get(n, ["camera", "payload"]), homes[n], battery=1.0 if n.startswith("Big") else 0.9,
            speed=6.0 if n.startswith("Big") else 8.0, energy_per_m=0.0012 if n.startswith("Big") else 0.0014,
            altitude=20.0, payload_kg=5.0 if n.startswith("Big") else 1.5)
        for n in names]}
    tasks = [
        {"id": "collect_water", "kind": "collect_water", "object_ids": ["pond"], "priority": 8},
        {"id": "suppress_fires", "kind": "suppress", "target_class": "fire", "pair_with": "collect_water",
         "standoff_m": 4.0, "priority": 9},
        {"id": "inspect_damage", "kind": "inspect", "target_class": "damaged_structure", "standoff_m": 3.0,
         "priority": 6},
        {"id": "pickup_medkits", "kind": "pickup", "object_ids": ["medkit_depot"], "payload_kg": 1.0, "priority": 7},
        {"id": "deliver_medkits", "kind": "deliver", "target_class": "person", "pair_with": "pickup_medkits",
         "payload_kg": 1.0, "priority": 7},
    ]
    sos = [{"id": "pickup_sos_kit", "kind": "pickup", "object_ids": ["medkit_depot"], "payload_kg": 1.0,
            "priority": 10},
           {"id": "deliver_sos", "kind": "deliver", "position": [146.0, 106.0], "pair_with": "pickup_sos_kit",
            "payload_kg": 1.0, "priority": 10}]
    return SceneDef(
        layout=layout, seed=5, fleet=fleet, tasks=tasks, avoid=["smoke"],
        events=[{"t": 15.0, "type": "uav_failure", "uav": "SmallDrone_5"},
                {"t": 25.0, "type": "battery_update", "uav": "SmallDrone_3", "battery": 0.21},
                {"t": 40.0, "type": "task_insert",
                 "instruction": "SOS at the east gate: bring a medical kit to position (146, 106).", "tasks": sos}],
        instruction=("Collect water from the pond before suppressing each fire, inspect the damaged structures, "
                     "deliver medical supplies to every person, avoid the smoke and return home."),
        scene_profile="outdoor fire outbreak, search and rescue, nadir aerial",
        georef={"lat": 38.2466, "lon": 21.7346, "alt_m": 10.0, "heading_deg": 0.0},
        paper={"uavs": 8, "tasks_completed": "36/36", "runtime_events": 3, "affected_tasks_recovered": "9/9",
               "inserted_tasks_completed": "1/1", "mission_time_s": 206.2, "operational_uavs_home": "7/7"},
    )
