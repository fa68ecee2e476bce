"""The issue-14 scene: parked vehicles to photograph among buildings, camera UAVs along the top edge.

1000x1000 px at 0.5 m/px (500 m square), 60 rectangular buildings, ``n_task`` vehicles
(4.6 m x 1.9 m at any heading) each with at least 4 m of open ground around it,
``n_uav`` camera UAVs with homes spread along the top edge, 0.0004 energy per metre and a
0.15 reserve (2,125 m of range each). Vehicles are obstacles: they are served from an
approach point within extent + standoff.
"""

from __future__ import annotations

import cv2
import numpy as np

from app.domain.fleet import UAV, Fleet
from app.domain.grid import OCCUPIED, OccupancyGrid
from app.domain.tasks import Task, TaskTarget

PIXELS = 1000
MPP = 0.5
CLEARANCE_M = 4.0
VEHICLE_M = (4.6, 1.9)


def city_scene(n_uav: int, n_task: int, seed: int = 0) -> tuple[OccupancyGrid, Fleet, list[Task]]:
    """(raw grid, fleet, tasks) of a seeded instance; deterministic in ``seed``."""
    rng = np.random.default_rng(seed)
    cells = np.zeros((PIXELS, PIXELS), np.uint8)
    for _ in range(60):
        h, w = rng.integers(30, 110, size=2)
        r = int(rng.integers(40, PIXELS - h))  # the top 20 m stay open for the homes
        c = int(rng.integers(0, PIXELS - w))
        cells[r : r + h, c : c + w] = OCCUPIED
    # a vehicle's footprint grown by the clearance may touch no building and no other vehicle
    taken = cells.copy()
    gap = int(round(CLEARANCE_M / MPP))
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap + 1, 2 * gap + 1))
    half = int(np.ceil(0.5 * np.hypot(*VEHICLE_M) / MPP)) + gap + 1
    tasks: list[Task] = []
    attempts = 0
    while len(tasks) < n_task and attempts < 200 * n_task:
        attempts += 1
        x, y = rng.uniform(half, PIXELS - half), rng.uniform(half + 20, PIXELS - half)
        angle = float(rng.uniform(0, 180))
        r0, c0 = int(y) - half, int(x) - half
        patch = np.zeros((2 * half + 1, 2 * half + 1), np.uint8)
        box = cv2.boxPoints(((x - c0, y - r0), (VEHICLE_M[0] / MPP, VEHICLE_M[1] / MPP), angle))
        cv2.fillPoly(patch, [np.round(box).astype(np.int32)], 1)
        area = (slice(r0, r0 + patch.shape[0]), slice(c0, c0 + patch.shape[1]))
        if ((taken[area] > 0) & (cv2.dilate(patch, disk) > 0)).any():
            continue
        cells[area][patch > 0] = OCCUPIED
        taken[area][patch > 0] = OCCUPIED
        k = len(tasks)
        tasks.append(Task(
            id=f"photograph_vehicle.vehicle_{k}", kind="photograph",
            target=TaskTarget(object_id=f"vehicle_{k}", position=(round(x * MPP, 3), round(y * MPP, 3)),
                              extent_m=round(0.5 * float(np.hypot(*VEHICLE_M)), 3)),
            capabilities=["camera"], service_time_s=2.0,
        ))
    width = PIXELS * MPP
    uavs = [UAV(id=f"Cam_{i + 1}", capabilities=["camera"], position=((i + 0.5) * width / n_uav, 3.0),
                battery=1.0, speed_mps=10.0, energy_per_m=0.0004) for i in range(n_uav)]
    return OccupancyGrid(cells, MPP), Fleet(reserve=0.15, uavs=uavs), tasks
