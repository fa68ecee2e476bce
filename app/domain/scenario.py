"""A scenario directory's ``scenario.json`` (DESIGN.md), as a validated model."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from app.domain.events import Event
from app.domain.fleet import Fleet
from app.domain.mission import TaskSpec


class GeoReference(BaseModel):
    """Geodetic pose of the image origin; heading 0 = north-up (+x east, +y south)."""

    model_config = ConfigDict(extra="forbid")

    lat: float = Field(ge=-90, le=90)
    lon: float = Field(ge=-180, le=180)
    alt_m: float = 0.0
    heading_deg: float = Field(0.0, ge=-360, le=360)


class Scenario(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1, max_length=128)
    meters_per_pixel: float = Field(gt=0, le=100)
    georef: GeoReference | None = None
    instruction: str | None = None
    scene_profile: str | None = Field(None, description="Free-text hint of the scene type for perception.")
    fleet: Fleet
    tasks: list[TaskSpec] | None = Field(None, description="Structured mission; skips the language step.")
    avoid: list[str] = Field(default_factory=list)
    return_home: bool = True
    events: list[Event] = Field(default_factory=list)
