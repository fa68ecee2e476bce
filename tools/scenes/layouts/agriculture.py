"""Agriculture (paper Table II): 5 UAVs clean the solar-panel rows, scan the crop field and the
vegetation strip as area coverage (10 m patches), fly an ordered payload transfer and return home;
BigDrone_3's battery drops to 20.5 % and SmallDrone_2 fails during the mission.

200 x 140 m farm at 20 cm/px. The crop field (90 x 60 m) grounds to 54 patches, the vegetation
(70 x 40 m) to 28, the solar farm to 11 rows; with the pickup and the delivery that is 95 leaves.
"""

from __future__ import annotations

import numpy as np

from tools.scenes.layout import Item, Layout, blob, box, rect
from tools.scenes.layouts.common import SceneDef, home_pads, uav


def scene() -> SceneDef:
    rng = np.random.default_rng(11)
    layout = Layout("agriculture", (200.0, 140.0), 0.2, ground="grass")
    layout.patches += [("soil", box(0.0, 76.0, 200.0, 82.0)), ("soil", box(104.0, 0.0, 110.0, 140.0)),
                       ("soil", blob(170.0, 125.0, 9.0, 3)), ("sand", box(112.0, 90.0, 140.0, 104.0))]
    layout.add(Item("crop_field_1", "crop_field", box(10.0, 10.0, 100.0, 70.0)))
    layout.add(Item("vegetation_1", "vegetation", box(10.0, 90.0, 80.0, 130.0)))
    for k in range(11):
        layout.add(Item(f"solar_panel_{k + 1}", "solar_panel", rect(158.0, 12.0 + 6.0 * k, 26.0, 2.6, 0.0), 1.4))
    layout.add(Item("pond", "water", blob(92.0, 115.0, 8.0, 12, 0.25)))
    layout.add(Item("barn", "building", rect(160.0, 108.0, 22.0, 12.0, 0.0), 7.0, "gable", color=(0.55, 0.18, 0.14)))
    layout.add(Item("farmhouse", "building", rect(188.0, 118.0, 12.0, 9.0, 90.0), 6.0, "gable"))
    layout.add(Item("shed_1", "shed", rect(140.0, 125.0, 8.0, 5.0, 0.0), 3.0))
    layout.add(Item("tractor", "vehicle", rect(128.0, 118.0, 4.5, 2.4, 20.0), 2.5, "truck", color=(0.2, 0.5, 0.2)))
    for k, (x, y) in enumerate([(5, 5), (5, 75), (102, 30), (102, 60), (185, 95), (120, 135), (195, 5), (55, 135),
                                (88, 85), (145, 95)], start=1):
        layout.add(Item(f"tree_{k}", "tree", blob(x, y, float(rng.uniform(2.5, 4.0)), 500 + k), 8.0))
    layout.add(Item("feed_crate", "box", rect(148.0, 100.0, 1.2, 1.0, 10.0), 0.8))
    layout.add(Item("field_station", "landing_pad", rect(97.0, 84.0, 3.0, 3.0)))
    names = ["BigDrone_1", "BigDrone_2", "BigDrone_3", "SmallDrone_1", "SmallDrone_2"]
    homes = {n: (116.0 + 5.5 * k, 97.0) for k, n in enumerate(names)}
    home_pads(layout, homes, 3.0, with_uav=1.4)
    caps = {"BigDrone_1": ["camera", "payload", "scanner"], "BigDrone_2": ["camera", "cleaning_kit", "scanner"],
            "BigDrone_3": ["cleaning_kit", "scanner"], "SmallDrone_1": ["camera", "cleaning_kit", "scanner"],
            "SmallDrone_2": ["camera", "scanner"]}
    fleet = {"reserve": 0.2, "uavs": [
        uav(n, caps[n], homes[n], battery=1.0 if n.startswith("Big") else 0.9,
            speed=6.0 if n.startswith("Big") else 8.0, energy_per_m=0.0009 if n.startswith("Big") else 0.0011,
            altitude=15.0, payload_kg=3.0 if n == "BigDrone_1" else 0.0)
        for n in names]}
    tasks = [
        {"id": "clean_panels", "kind": "clean", "target_class": "solar_panel", "qualifiers": ["reachable"],
         "standoff_m": 2.0, "priority": 5},
        {"id": "scan_crops", "kind": "scan", "target_class": "crop_field", "patch_size_m": 10.0, "priority": 4},
        {"id": "scan_vegetation", "kind": "scan", "target_class": "vegetation", "patch_size_m": 10.0, "priority": 3},
        {"id": "pickup_crate", "kind": "pickup", "object_ids": ["feed_crate"], "payload_kg": 2.0, "priority": 6},
        {"id": "deliver_crate", "kind": "deliver", "object_ids": ["field_station"], "pair_with": "pickup_crate",
         "after": ["pickup_crate"], "payload_kg": 2.0, "priority": 6},
    ]
    return SceneDef(
        layout=layout, seed=1, fleet=fleet, tasks=tasks,
        events=[{"t": 30.0, "type": "battery_update", "uav": "BigDrone_3", "battery": 0.205},
                {"t": 45.0, "type": "uav_failure", "uav": "SmallDrone_2"}],
        instruction=("Clean every reachable solar-panel row, scan the crop field and the vegetation, pick up the "
                     "feed crate at the barn and then deliver it to the field station, and return home."),
        scene_profile="outdoor farm with solar array, nadir aerial",
        georef={"lat": 52.0907, "lon": 5.1214, "alt_m": 2.0, "heading_deg": 0.0},
        paper={"uavs": 5, "tasks_completed": "95/95", "runtime_events": 2, "affected_tasks_recovered": "11/11",
               "mission_time_s": 245.6, "operational_uavs_home": "4/4"},
    )
