"""What a scenario module returns, and small builders shared by the layouts."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from tools.scenes.layout import Item, Layout, circle, rect


@dataclass
class SceneDef:
    """A scenario before it is written: the layout to render, its seed, and scenario.json's mission.

    ``unreachable`` lists object ids that no UAV can reach (enclosed); the build checks it
    against a flood fill. ``paper`` holds the figures the paper's Table III reports.
    """

    layout: Layout
    seed: int
    instruction: str
    fleet: dict[str, Any]
    tasks: list[dict[str, Any]]
    events: list[dict[str, Any]] = field(default_factory=list)
    avoid: list[str] = field(default_factory=list)
    unreachable: list[str] = field(default_factory=list)
    scene_profile: str = ""
    georef: dict[str, float] | None = None
    paper: dict[str, Any] = field(default_factory=dict)
    notes: str = ""


def uav(uav_id: str, caps: list[str], home: tuple[float, float], *, battery: float = 1.0, speed: float = 3.0,
        energy_per_m: float = 0.002, altitude: float = 10.0, payload_kg: float = 0.0) -> dict[str, Any]:
    return {"id": uav_id, "capabilities": caps, "position": list(home), "home": list(home), "battery": battery,
            "speed_mps": speed, "energy_per_m": energy_per_m, "altitude_m": altitude, "payload_kg": payload_kg}


def home_pads(layout: Layout, homes: dict[str, tuple[float, float]], size: float, with_uav: float = 0.0) -> None:
    """A landing pad under each home; optionally the parked multirotor on it (``with_uav`` = its span [m])."""
    for k, (name, (x, y)) in enumerate(homes.items(), start=1):
        layout.add(Item(f"pad_{k}", "landing_pad", rect(x, y, size, size)))
        if with_uav:
            layout.add(Item(f"uav_{name}", "uav", circle(x, y, with_uav / 2, n=12), 0.3))
