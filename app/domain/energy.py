"""Energy and time models (paper §III-E) behind one small interface a calibrated model can replace.

The default is the paper's normalised model: travel energy = ``energy_per_m · length``,
task energy = the task's service energy, both as battery fractions; travel time =
length / cruise speed.
"""

from __future__ import annotations

from typing import Protocol

from app.domain.fleet import UAV
from app.domain.tasks import Task


class EnergyModel(Protocol):
    def travel_energy(self, uav: UAV, distance_m: float) -> float:
        """Battery fraction spent flying ``distance_m`` [m]."""
        ...

    def task_energy(self, uav: UAV, task: Task) -> float:
        """Battery fraction spent serving ``task`` (E_j)."""
        ...

    def travel_time(self, uav: UAV, distance_m: float) -> float:
        """Seconds [s] to fly ``distance_m`` [m]."""
        ...


class LinearEnergyModel:
    """The normalised simulation model of the paper."""

    def travel_energy(self, uav: UAV, distance_m: float) -> float:
        return uav.energy_per_m * distance_m

    def task_energy(self, uav: UAV, task: Task) -> float:
        return task.service_energy

    def travel_time(self, uav: UAV, distance_m: float) -> float:
        return distance_m / uav.speed_mps

    def is_linear(self) -> bool:
        """The allocator may share matrices between UAVs with equal speed and energy rate."""
        return True


def return_feasible(
    model: EnergyModel, uav: UAV, task: Task, *, to_task_m: float, to_home_m: float, reserve: float
) -> tuple[bool, float]:
    """Paper eq. (6): E(P_ij) + E_j + E(P_jH) + reserve <= b_i. Returns (feasible, battery left at home)."""
    left = uav.battery - (
        model.travel_energy(uav, to_task_m) + model.task_energy(uav, task) + model.travel_energy(uav, to_home_m)
    )
    return left >= reserve - 1e-12, left
