"""Tiny canonical instances as plain functions (documented fixtures, PyVRP style)."""

from __future__ import annotations

import numpy as np

from app.config import Settings
from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, OccupancyGrid
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap, SemanticObject
from app.domain.tasks import Task, TaskTarget
from app.planner.session import Grids
from app.services.pipeline import build_grids

MPP = 0.2
SHAPE = (200, 300)  # rows, cols: a 60 m x 40 m yard


def box(oid: str, label: str, x0: float, y0: float, x1: float, y1: float, **kw) -> SemanticObject:
    """An axis-aligned object given in metres."""
    px = [v / MPP for v in (x0, y0, x1, y1)]
    return SemanticObject(
        id=oid, label=label, bbox=tuple(px),
        polygon=[(px[0], px[1]), (px[2], px[1]), (px[2], px[3]), (px[0], px[3])],
        centroid=((x0 + x1) / 2, (y0 + y1) / 2), **kw,
    )


def yard_map() -> SemanticMap:
    """Two buildings, a walled pen with a person inside (unreachable), three people outside, a pond."""
    objects = [
        box("building_1", "building", 20, 5, 28, 25),
        box("building_2", "building", 38, 15, 46, 35),
        # pen: four walls around (50..58, 2..10)
        box("wall_n", "wall", 49, 1, 59, 2),
        box("wall_s", "wall", 49, 10, 59, 11),
        box("wall_w", "wall", 49, 1, 50, 11),
        box("wall_e", "wall", 58, 1, 59, 11),
        box("person_1", "person", 10, 30, 11, 31),
        box("person_2", "person", 32, 8, 33, 9),
        box("person_3", "person", 52, 30, 53, 31),
        box("person_4", "person", 53.5, 5.5, 54.5, 6.5),  # inside the pen
        box("pond_1", "water", 5, 5, 15, 15),
    ]
    return SemanticMap(image_size=(SHAPE[1], SHAPE[0]), meters_per_pixel=MPP, objects=objects)


def yard_fleet(battery: float = 1.0) -> Fleet:
    return Fleet(reserve=0.2, uavs=[
        UAV(id="Cam_1", capabilities=["camera", "indicator"], position=(2.0, 38.0), battery=battery,
            speed_mps=4.0, energy_per_m=0.003),
        UAV(id="Cam_2", capabilities=["camera", "indicator"], position=(4.0, 38.0), battery=battery,
            speed_mps=4.0, energy_per_m=0.003),
        UAV(id="Heavy_1", capabilities=["payload", "camera"], position=(6.0, 38.0), battery=battery,
            speed_mps=3.0, energy_per_m=0.004, payload_kg=2.0),
    ])


def yard_spec() -> MissionSpec:
    return MissionSpec(tasks=[
        TaskSpec(id="visit_people", kind="visit", target_class="person"),
        TaskSpec(id="photo_buildings", kind="photograph", target_class="building", required=False, priority=2),
        TaskSpec(id="pickup", kind="pickup", position=(8.0, 20.0), payload_kg=1.0),
        TaskSpec(id="deliver", kind="deliver", position=(35.0, 38.0), payload_kg=1.0, pair_with="pickup",
                 after=["visit_people"]),
    ])


def settings(**overrides) -> Settings:
    base = dict(solver_time_limit_s=1.0, solver_deterministic=True, planning_cell_m=0.4)
    base.update(overrides)
    return Settings(**base)


def corridor_grid(rows: int = 5, cols: int = 5) -> OccupancyGrid:
    """The 5x5 grid of the A* tests: a wall down column 2 with a gap in the bottom row.

        . . # . .
        . . # . .
        . . # . .
        . . # . .
        . . . . .
    """
    cells = np.zeros((rows, cols), dtype=np.uint8)
    cells[: rows - 1, cols // 2] = OCCUPIED
    return OccupancyGrid(cells, 1.0)


def point_task(tid: str, x: float, y: float, **kw) -> Task:
    return Task(id=tid, kind=kw.pop("kind", "visit"), target=TaskTarget(position=(x, y)), **kw)


def open_grids(width_m: float = 40.0, height_m: float = 40.0, mpp: float = 0.5, s: Settings | None = None) -> Grids:
    raw = OccupancyGrid(np.zeros((int(height_m / mpp), int(width_m / mpp)), dtype=np.uint8), mpp)
    return build_grids(raw, s or settings())
