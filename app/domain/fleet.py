"""The UAV team: per-vehicle state x_i = (p_i, b_i, C_i, s_i) of paper eq. (2), plus the physical
parameters the energy and time models need."""

from __future__ import annotations

import difflib
import re
from enum import StrEnum
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

Point2 = tuple[float, float]

#: the capability names tasks ask for (DESIGN.md; benchmarks/language/CONVENTIONS.md)
CAPABILITIES = frozenset({"camera", "thermal_camera", "scanner", "indicator", "payload", "water_tank", "cleaning_kit"})
#: what fleets call them -> the one name tasks ask for; the only capability vocabulary table
CAPABILITY_ALIASES: dict[str, str] = {
    **{w: "payload" for w in (
        "medical_kit", "medkit", "first_aid_kit", "winch", "gripper", "cargo_hook", "hook", "cargo_bay", "cargo",
        "payload_bay", "claw", "grabber", "delivery", "delivery_box", "release", "payload_release", "drop_mechanism",
        "heavy_lift", "lift", "carrier", "parcel_box")},
    **{w: "thermal_camera" for w in (
        "thermal", "ir", "ir_camera", "infrared", "infrared_camera", "flir", "thermal_imager", "thermal_sensor",
        "thermal_imaging", "heat_camera")},
    **{w: "water_tank" for w in (
        "sprayer", "bucket", "water", "tank", "water_bucket", "spray", "fire_suppression", "firefighting",
        "extinguisher", "hose", "water_cannon")},
    **{w: "scanner" for w in ("lidar", "laser_scanner", "multispectral", "multispectral_camera", "ndvi", "scanning",
                               "3d_scanner", "survey")},
    **{w: "camera" for w in ("rgb", "rgb_camera", "eo", "eo_camera", "zoom", "zoom_camera", "zoom_lens", "video",
                              "optical", "visual", "photo", "imaging", "gimbal_camera", "cam")},
    **{w: "indicator" for w in ("led", "light", "beacon", "marker", "spotlight", "strobe", "signal_light", "laser_pointer")},
    **{w: "cleaning_kit" for w in ("cleaner", "cleaning", "brush", "washer", "washing", "cleaning_brush", "wiper")},
}


def normalise_capability(name: str) -> str:
    """The task-side name of a capability as a fleet writes it ('Medical kit' -> 'payload'); unknown names
    come back cleaned (lower case, snake_case), unchanged otherwise."""
    key = re.sub(r"[\s\-]+", "_", name.strip().lower())
    return CAPABILITY_ALIASES.get(key, key)


def capability_warning(name: str) -> str | None:
    """None for a known capability; else a sentence naming it, with a 'did you mean' when one is close."""
    key = normalise_capability(name)
    if key in CAPABILITIES:
        return None
    close = difflib.get_close_matches(key, sorted(CAPABILITIES | set(CAPABILITY_ALIASES)), n=1, cutoff=0.6)
    hint = f" (did you mean {normalise_capability(close[0])!r}?)" if close else ""
    return f"unknown capability {name!r}: no task asks for it{hint}"


class UAVState(StrEnum):
    operational = "operational"
    failed = "failed"


class UAV(BaseModel):
    """One vehicle. Positions are map-frame metres [m]; battery a fraction in [0, 1]."""

    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.\-]+$")
    capabilities: list[str] = Field(default_factory=list)
    position: Point2
    home: Point2 | None = None
    battery: float = Field(1.0, description="State of charge, fraction of a full battery.")
    speed_mps: float = Field(3.0, gt=0, le=100, description="Cruise speed [m/s].")
    energy_per_m: float = Field(0.002, gt=0, le=1, description="Battery fraction spent per metre flown.")
    altitude_m: float = Field(10.0, ge=0, le=500, description="Cruise altitude above the map [m].")
    payload_kg: float = Field(0.0, ge=0, description="Largest payload it can carry [kg].")
    reserve: float | None = Field(None, description="Protected return reserve; overrides the fleet's reserve.")
    airborne: bool | None = Field(
        None, description="In the air now (a replan knows it from the fleet's state); None: on the ground at mission "
        "start or at home, in the air when away from home after the start.")
    state: UAVState = UAVState.operational
    # Flight model (app/domain/flight.py): unset fields take the multirotor defaults of flight.MULTIROTOR.
    firmware: Literal["px4", "ardupilot"] = Field("px4", description="Autopilot flavour its missions are written for.")
    vehicle_type: Literal["quadrotor", "hexarotor", "octorotor", "coaxial"] = "quadrotor"
    climb_mps: float | None = Field(None, gt=0, le=20, description="Take-off climb rate [m/s].")
    descent_mps: float | None = Field(None, gt=0, le=20, description="Descent rate above land_slow_alt_m [m/s].")
    land_mps: float | None = Field(None, gt=0, le=10, description="Final landing descent rate [m/s].")
    land_slow_alt_m: float | None = Field(None, ge=0, le=100, description="Height of the slow final descent [m].")
    accel_mps2: float | None = Field(None, gt=0, le=50, description="Horizontal acceleration limit [m/s^2].")
    jerk_mps3: float | None = Field(None, gt=0, le=100, description="Horizontal jerk limit [m/s^3].")
    vertical_accel_mps2: float | None = Field(None, gt=0, le=50, description="Vertical acceleration limit [m/s^2].")
    acceptance_m: float | None = Field(None, gt=0, le=50, description="Acceptance radius of pass-through waypoints [m].")
    takeoff_extra_s: float | None = Field(None, ge=0, le=60, description="Arming to lift-off [s].")
    landing_extra_s: float | None = Field(None, ge=0, le=60, description="Touch-down to disarm [s].")
    hover_energy_per_s: float | None = Field(
        None, ge=0, le=1, description="Battery fraction per second hovering, climbing or descending; "
        "unset = 0 (the paper's normalised energy: metres flown and service only).")
    climb_energy_per_m: float | None = Field(
        None, ge=0, le=1, description="Battery fraction per metre climbed, on top of hover; unset = 0.")

    @field_validator("battery")
    @classmethod
    def _battery_in_range(cls, value: float) -> float:
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"battery must be a fraction in [0, 1], got {value}")
        return value

    @field_validator("reserve")
    @classmethod
    def _reserve_in_range(cls, value: float | None) -> float | None:
        if value is not None and not 0.0 <= value < 1.0:
            raise ValueError(f"reserve must be a fraction in [0, 1), got {value}")
        return value

    @field_validator("capabilities")
    @classmethod
    def _normalise_capabilities(cls, value: list[str]) -> list[str]:
        return sorted({normalise_capability(c) for c in value if c.strip()})

    def capability_warnings(self) -> list[str]:
        """One sentence per capability no task asks for ('camra'): kept, so nothing is silent."""
        return [f"UAV {self.id!r}: {w}" for c in self.capabilities if (w := capability_warning(c))]

    @model_validator(mode="after")
    def _home_defaults_to_start(self) -> UAV:
        if self.home is None:
            self.home = self.position
        return self

    @property
    def operational(self) -> bool:
        return self.state == UAVState.operational

    @property
    def home_point(self) -> Point2:
        assert self.home is not None
        return self.home


class Fleet(BaseModel):
    """The team and its shared protected reserve E^res (paper eq. 6)."""

    model_config = ConfigDict(extra="forbid")

    reserve: float = Field(0.2, description="Protected return reserve, battery fraction.")
    uavs: list[UAV] = Field(min_length=1)

    @field_validator("reserve")
    @classmethod
    def _reserve_in_range(cls, value: float) -> float:
        if not 0.0 <= value < 1.0:
            raise ValueError(f"reserve must be a fraction in [0, 1), got {value}")
        return value

    @model_validator(mode="after")
    def _unique_ids(self) -> Fleet:
        seen: set[str] = set()
        for uav in self.uavs:
            if uav.id in seen:
                raise ValueError(f"UAV id {uav.id!r} appears twice")
            seen.add(uav.id)
        return self

    def capability_warnings(self) -> list[str]:
        """Capabilities no task asks for ('camra'), each named with a 'did you mean': for the plan's warnings."""
        return [w for uav in self.uavs for w in uav.capability_warnings()]

    def reserve_of(self, uav: UAV) -> float:
        """Reserve that UAV must still hold when it lands at home."""
        return self.reserve if uav.reserve is None else uav.reserve

    def get(self, uav_id: str) -> UAV:
        for uav in self.uavs:
            if uav.id == uav_id:
                return uav
        raise KeyError(uav_id)

    @property
    def ids(self) -> list[str]:
        return [u.id for u in self.uavs]
