"""Indoor flight arena (paper §V-C): ordered battery pickup and delivery, scanner debris
inspection, standoff photography of a table, pillars avoided, return home; the photography
UAV fails after take-off and its task must move to the remaining camera UAV.

16 x 10 m arena at 2 cm/px with four pillars, a table, three debris pieces and two red boxes.
"""

from __future__ import annotations

from tools.scenes.layout import Item, Layout, blob, box, rect
from tools.scenes.layouts.common import SceneDef, home_pads, uav

W, H = 16.0, 10.0


def scene() -> SceneDef:
    layout = Layout("indoor_arena", (W, H), 0.02, ground="floor", indoor=True)
    layout.patches += [("concrete", box(0.0, 0.0, 2.0, H)), ("soil", blob(8.0, 5.0, 0.9, 21, 0.3))]
    for k, (x, y) in enumerate(((5.0, 3.0), (11.0, 3.0), (5.0, 7.0), (11.0, 7.0)), start=1):
        layout.add(Item(f"pillar_{k}", "pillar", rect(x, y, 0.4, 0.4), 4.0))
    layout.add(Item("table_1", "table", rect(14.0, 5.0, 0.8, 1.6), 0.8))
    for k, (x, y, s) in enumerate(((8.0, 1.6, 0.45), (3.0, 8.5, 0.4), (8.5, 8.4, 0.45)), start=1):
        layout.add(Item(f"debris_{k}", "debris", blob(x, y, s, 40 + k, 0.35), 0.3,
                        parts=[blob(x, y, s * 0.8, 40 + k, 0.35), blob(x + s * 0.4, y - s * 0.3, s * 0.4, 50 + k)]))
    layout.add(Item("battery_box", "box", rect(3.5, 1.5, 0.35, 0.25, 12.0), 0.2, color=(0.80, 0.12, 0.10),
                    attributes={"contents": "battery"}))
    layout.add(Item("box_2", "box", rect(13.0, 8.8, 0.35, 0.3, -8.0), 0.2, color=(0.78, 0.14, 0.12)))
    layout.add(Item("drop_zone", "landing_pad", rect(14.5, 1.5, 0.9, 0.9)))
    homes = {"DeliveryDrone_1": (1.0, 3.5), "ScanDrone_1": (1.0, 5.0), "PhotoDrone_1": (1.0, 6.5)}
    home_pads(layout, homes, 0.8, with_uav=0.45)
    fleet = {"reserve": 0.2, "uavs": [
        uav("DeliveryDrone_1", ["camera", "payload"], homes["DeliveryDrone_1"], battery=1.0, speed=0.8,
            energy_per_m=0.02, altitude=1.5, payload_kg=0.5),
        uav("ScanDrone_1", ["scanner"], homes["ScanDrone_1"], battery=1.0, speed=0.8, energy_per_m=0.02,
            altitude=1.5),
        uav("PhotoDrone_1", ["camera"], homes["PhotoDrone_1"], battery=0.9, speed=0.8, energy_per_m=0.022,
            altitude=1.5),
    ]}
    tasks = [
        {"id": "pickup_battery", "kind": "pickup", "object_ids": ["battery_box"], "payload_kg": 0.3, "priority": 6},
        {"id": "deliver_battery", "kind": "deliver", "object_ids": ["drop_zone"], "pair_with": "pickup_battery",
         "payload_kg": 0.3, "priority": 6},
        {"id": "inspect_debris", "kind": "inspect", "target_class": "debris", "capabilities": ["scanner"],
         "standoff_m": 1.0},
        {"id": "photograph_table", "kind": "photograph", "object_ids": ["table_1"], "standoff_m": 1.0},
    ]
    return SceneDef(
        layout=layout, seed=6, fleet=fleet, tasks=tasks, avoid=["pillar"],
        events=[{"t": 3.0, "type": "uav_failure", "uav": "PhotoDrone_1"}],
        instruction=("Pick up the battery and then deliver it to the drop zone, inspect the debris with a scanner "
                     "UAV, photograph the table contents from a standoff distance, avoid the pillars and return home."),
        scene_profile="indoor flight arena, top-down RGB",
        paper={"uavs": 3, "operational_uavs_home": "2/2", "runtime_events": 1},
    )
