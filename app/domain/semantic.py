"""The semantic map M_sem = {(label, mask, reference)} of paper eq. (3).

Masks travel as a polygon in pixel coordinates or as a run-length encoding;
``centroid`` is the object's reference in map metres.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from app.domain.fleet import Point2


class MaskRLE(BaseModel):
    """Column-major-free, row-major run lengths: ``counts`` alternate background/foreground
    runs over the flattened ``size = [height, width]`` mask, starting with background."""

    model_config = ConfigDict(extra="forbid")

    size: tuple[int, int]
    counts: list[int]


class SemanticObject(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1, max_length=128)
    label: str = Field(min_length=1, max_length=64)
    bbox: tuple[float, float, float, float] = Field(description="[x0, y0, x1, y1] pixels.")
    polygon: list[tuple[float, float]] | None = Field(None, description="[[col, row], ...] pixels.")
    mask_rle: MaskRLE | None = None
    centroid: Point2 | None = Field(None, description="Reference point [m] in the map frame.")
    score: float = Field(1.0, ge=0, le=1)
    source: str = "supplied"
    planning: str | None = Field(
        None, description="Override of the ontology's planning semantics: free | uncertain | occupied | no_fly."
    )
    attributes: dict[str, str | float | bool] = Field(default_factory=dict)

    @field_validator("bbox")
    @classmethod
    def _ordered_bbox(cls, value: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        x0, y0, x1, y1 = value
        if x1 < x0 or y1 < y0:
            raise ValueError(f"bbox must be [x0, y0, x1, y1] with x0 <= x1 and y0 <= y1, got {list(value)}")
        return value

    @field_validator("polygon")
    @classmethod
    def _polygon_has_area(cls, value: list[tuple[float, float]] | None) -> list[tuple[float, float]] | None:
        if value is not None and len(value) < 3:
            raise ValueError("polygon needs at least 3 vertices")
        return value

    @field_validator("planning")
    @classmethod
    def _known_planning(cls, value: str | None) -> str | None:
        if value is not None and value not in {"free", "uncertain", "occupied", "no_fly"}:
            raise ValueError(f"planning must be free, uncertain, occupied or no_fly, got {value!r}")
        return value


class SemanticMap(BaseModel):
    model_config = ConfigDict(extra="forbid")

    image_size: tuple[int, int] | None = Field(None, description="[width, height] pixels of the observation.")
    meters_per_pixel: float | None = Field(None, gt=0)
    objects: list[SemanticObject] = Field(default_factory=list)

    @model_validator(mode="after")
    def _unique_ids(self) -> SemanticMap:
        seen: set[str] = set()
        for obj in self.objects:
            if obj.id in seen:
                raise ValueError(f"semantic object id {obj.id!r} appears twice")
            seen.add(obj.id)
        return self

    def get(self, object_id: str) -> SemanticObject | None:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        return None
