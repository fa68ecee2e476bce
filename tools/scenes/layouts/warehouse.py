"""Warehouse (paper Table II): 3 UAVs inspect every rack; one rack sits in a locked storage cage.

40 x 30 m hall at 5 cm/px. Twelve racks stand in two blocks with 2.9 m aisles, one more along
the east wall; the fourteenth stands inside a fenced cage with no opening. At t = 8 s a box
pickup at the loading dock and its delivery to the office drop pad are inserted; only the
heavy UAV carries payload.
"""

from __future__ import annotations

from tools.scenes.layout import Item, Layout, box, rect, wall_segment
from tools.scenes.layouts.common import SceneDef, home_pads, uav

W, H = 40.0, 30.0
WALL = 0.3


def _walls(layout: Layout) -> None:
    segments = [((0.15, 0.15), (W - 0.15, 0.15)), ((W - 0.15, 0.15), (W - 0.15, H - 0.15)),
                ((W - 0.15, H - 0.15), (0.15, H - 0.15)), ((0.15, H - 0.15), (0.15, 0.15)),
                # office (north-west corner) with a 2.5 m door on its south side
                ((8.0, 0.15), (8.0, 7.0)), ((0.15, 7.0), (3.0, 7.0)), ((5.5, 7.0), (8.0, 7.0))]
    for k, (a, b) in enumerate(segments, start=1):
        layout.add(Item(f"wall_{k}", "wall", wall_segment(a, b, WALL), 6.0))
    # storage cage: a closed fence around the last rack
    cage = [((30.5, 17.0), (39.85, 17.0)), ((30.5, 17.0), (30.5, 29.85))]
    for k, (a, b) in enumerate(cage, start=1):
        layout.add(Item(f"cage_fence_{k}", "fence", wall_segment(a, b, 0.15), 2.5, color=(0.55, 0.57, 0.6)))


def scene() -> SceneDef:
    layout = Layout("warehouse", (W, H), 0.05, ground="floor", indoor=True)
    layout.patches.append(("concrete", box(0.3, 7.3, 8.0, 29.7)))
    layout.add(Item("loading_dock", "loading_dock", box(1.0, 23.0, 7.0, 29.0)))
    for k, y in enumerate((1.5, 29.0), start=1):
        layout.add(Item(f"aisle_mark_{k}", "floor_marking", box(10.0, y - 0.05, 30.0, y + 0.05), in_truth=False))
    _walls(layout)
    n = 0
    for x in (14.0, 25.0):
        for y in (4.0, 8.0, 12.0, 16.0, 20.0, 24.0):
            n += 1
            layout.add(Item(f"rack_{n}", "rack", rect(x, y, 9.0, 1.1), 4.5))
    layout.add(Item("rack_13", "rack", rect(36.5, 8.0, 1.1, 9.0), 4.5))
    layout.add(Item("rack_14", "rack", rect(35.5, 23.75, 1.1, 6.0), 4.5))
    layout.add(Item("box_1", "box", rect(4.0, 26.0, 0.6, 0.5, 15.0), 0.5))
    for k, (x, y) in enumerate(((2.5, 28.0), (6.0, 24.5)), start=2):
        layout.add(Item(f"pallet_{k}", "box", rect(x, y, 1.2, 1.0, 0.0), 1.2, color=(0.7, 0.62, 0.45)))
    layout.add(Item("office_drop", "landing_pad", rect(2.5, 2.5, 1.6, 1.6)))
    layout.add(Item("desk_1", "table", rect(6.0, 3.5, 1.6, 0.8, 90.0), 0.8))
    homes = {"BigDrone_1": (2.0, 11.0), "SmallDrone_1": (2.0, 14.0), "SmallDrone_2": (2.0, 17.0)}
    home_pads(layout, homes, 1.2, with_uav=0.8)
    fleet = {
        "reserve": 0.2,
        "uavs": [
            uav("BigDrone_1", ["camera", "payload"], homes["BigDrone_1"], battery=1.0, speed=2.0,
                energy_per_m=0.0055, altitude=3.0, payload_kg=2.0),
            uav("SmallDrone_1", ["camera"], homes["SmallDrone_1"], battery=0.9, speed=2.5,
                energy_per_m=0.0055, altitude=3.0),
            uav("SmallDrone_2", ["camera"], homes["SmallDrone_2"], battery=0.8, speed=2.5,
                energy_per_m=0.0055, altitude=3.0),
        ],
    }
    tasks = [{"id": "inspect_racks", "kind": "inspect", "target_class": "rack", "standoff_m": 1.5}]
    events = [{
        "t": 8.0, "type": "task_insert",
        "instruction": "Pick up the box at the loading dock and deliver it to the office.",
        "tasks": [
            {"id": "pickup_box", "kind": "pickup", "object_ids": ["box_1"], "payload_kg": 1.0, "priority": 5},
            {"id": "deliver_box", "kind": "deliver", "object_ids": ["office_drop"], "pair_with": "pickup_box",
             "payload_kg": 1.0, "priority": 5},
        ],
    }]
    return SceneDef(
        layout=layout, seed=3, fleet=fleet, tasks=tasks, events=events, unreachable=["rack_14"],
        instruction="Inspect every reachable storage rack with inspection UAVs and return home.",
        scene_profile="indoor warehouse, top-down ceiling camera",
        georef={"lat": 47.3977, "lon": 8.5456, "alt_m": 488.0, "heading_deg": 0.0},
        paper={"uavs": 3, "tasks_completed": "15/16", "runtime_events": 1, "inserted_tasks_completed": "1/1",
               "mission_time_s": 60.0, "operational_uavs_home": "3/3"},
    )
