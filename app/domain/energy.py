"""Energy and time models (paper §III-E) behind one small interface a calibrated model can replace.

:class:`FlightEnergyModel` (the default) is the flight model of :mod:`app.domain.flight`: take-off,
jerk- and acceleration-limited legs that stop at every task, hover while serving and waiting, landing;
energy per metre flown, per second hovered (take-off, landing, waits) and per metre climbed, plus each
task's service energy. :class:`LinearEnergyModel` is the paper's normalised model (travel time =
length / cruise speed, no take-off or landing, free hover). Both answer through a
:class:`~app.domain.flight.FlightProfile`, so every consumer computes one timeline the same way.
"""

from __future__ import annotations

from typing import Protocol

from app.domain import flight
from app.domain.fleet import UAV
from app.domain.flight import FlightProfile
from app.domain.tasks import Task


class EnergyModel(Protocol):
    def profile(self, uav: UAV) -> FlightProfile:
        """The vehicle's kinematic and energy constants."""
        ...

    def travel_energy(self, uav: UAV, distance_m):
        """Battery fraction spent flying ``distance_m`` [m] (numpy arrays broadcast)."""
        ...

    def task_energy(self, uav: UAV, task: Task) -> float:
        """Battery fraction spent serving ``task`` (E_j)."""
        ...

    def travel_time(self, uav: UAV, distance_m):
        """Seconds [s] to fly ``distance_m`` [m] straight from a stop to a stop (numpy arrays broadcast)."""
        ...


class LinearEnergyModel:
    """The normalised simulation model of the paper."""

    def profile(self, uav: UAV) -> FlightProfile:
        return FlightProfile.ideal(cruise_mps=uav.speed_mps, energy_per_m=uav.energy_per_m, altitude_m=uav.altitude_m)

    def travel_energy(self, uav: UAV, distance_m):
        return uav.energy_per_m * distance_m

    def task_energy(self, uav: UAV, task: Task) -> float:
        return task.service_energy

    def travel_time(self, uav: UAV, distance_m):
        return distance_m / uav.speed_mps

    def is_linear(self) -> bool:
        """The allocator may share matrices between UAVs with equal speed and energy rate."""
        return True


class FlightEnergyModel(LinearEnergyModel):
    """The flight model with each UAV's settings over the multirotor defaults (:data:`flight.MULTIROTOR`)."""

    def profile(self, uav: UAV) -> FlightProfile:
        def get(name: str) -> float:
            value = getattr(uav, name)
            return flight.MULTIROTOR[name] if value is None else value

        # Unset hover and climb costs are 0: the fleets' energy rates are the paper's normalised ones (a few
        # hundred seconds of endurance), on which hover at cruise power would make take-off and landing
        # alone cost a third of a battery or more. A real vehicle type sets them (README "Flight model").
        hover = uav.hover_energy_per_s or 0.0
        climb = uav.climb_energy_per_m or 0.0
        return FlightProfile(
            cruise_mps=uav.speed_mps, altitude_m=uav.altitude_m, accel_mps2=get("accel_mps2"), jerk_mps3=get("jerk_mps3"),
            climb_mps=get("climb_mps"), descent_mps=get("descent_mps"), land_mps=get("land_mps"),
            land_slow_alt_m=get("land_slow_alt_m"), vertical_accel_mps2=get("vertical_accel_mps2"),
            acceptance_m=get("acceptance_m"), takeoff_extra_s=get("takeoff_extra_s"),
            landing_extra_s=get("landing_extra_s"), energy_per_m=uav.energy_per_m, hover_energy_per_s=hover,
            climb_energy_per_m=climb,
        )

    def travel_time(self, uav: UAV, distance_m):
        p = self.profile(uav)
        return flight.rest_to_rest_time(distance_m, p.cruise_mps, p.accel_mps2, p.jerk_mps3)

    def is_linear(self) -> bool:
        return False


def default_energy_model() -> EnergyModel:
    """The model planner, validator, supervisor and emulator use unless told otherwise."""
    return FlightEnergyModel()


def route_overhead(model: EnergyModel, uav: UAV, *, airborne: bool, lands: bool = True) -> tuple[float, float]:
    """(time [s], energy) of a route's take-off (unless ``airborne``) and landing (if it ``lands``)."""
    p = model.profile(uav)
    time = (0.0 if airborne else flight.takeoff_time(p)) + (flight.landing_time(p) if lands else 0.0)
    energy = (0.0 if airborne else flight.takeoff_energy(p)) + (flight.landing_energy(p) if lands else 0.0)
    return time, energy


def starts_airborne(uav: UAV, mission_time_s: float) -> bool:
    """A route planned after the mission started, from away from home, begins in the air; at mission
    start, or from home, the vehicle is on the ground and takes off first."""
    if uav.airborne is not None:  # the fleet's state says so (a UAV restored where it came down is on the ground)
        return uav.airborne
    home = uav.home_point
    return mission_time_s > 0 and (abs(uav.position[0] - home[0]) > 1e-3 or abs(uav.position[1] - home[1]) > 1e-3)


def return_feasible(
    model: EnergyModel, uav: UAV, task: Task, *, to_task_m: float, to_home_m: float, reserve: float
) -> tuple[bool, float]:
    """Paper eq. (6): E(P_ij) + E_j + E(P_jH) + reserve <= b_i. Returns (feasible, battery left at home)."""
    left = uav.battery - (
        model.travel_energy(uav, to_task_m) + model.task_energy(uav, task) + model.travel_energy(uav, to_home_m)
    )
    return left >= reserve - 1e-12, left
