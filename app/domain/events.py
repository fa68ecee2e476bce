"""Runtime events (DESIGN.md): scheduled in scenario.json with ``t`` or posted live."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, model_validator

from app.domain.mission import TaskSpec


class _EventBase(BaseModel):
    model_config = ConfigDict(extra="forbid")

    t: float | None = Field(None, ge=0, description="Mission time [s]; posted events take effect now.")
    client_id: str | None = Field(None, max_length=128, description="Idempotency key: applied at most once.")


class UAVFailure(_EventBase):
    type: Literal["uav_failure"] = "uav_failure"
    uav: str


class BatteryUpdate(_EventBase):
    type: Literal["battery_update"] = "battery_update"
    uav: str
    battery: float = Field(ge=0, le=1)


class UAVRestore(_EventBase):
    type: Literal["uav_restore"] = "uav_restore"
    uav: str
    battery: float | None = Field(None, ge=0, le=1)


class TaskInsert(_EventBase):
    type: Literal["task_insert"] = "task_insert"
    instruction: str | None = Field(None, max_length=4000)
    tasks: list[TaskSpec] | None = None

    @model_validator(mode="after")
    def _needs_content(self) -> TaskInsert:
        if not self.instruction and not self.tasks:
            raise ValueError("task_insert needs an 'instruction' or structured 'tasks'")
        return self


class TaskCancel(_EventBase):
    type: Literal["task_cancel"] = "task_cancel"
    task: str


class ReturnHome(_EventBase):
    type: Literal["return_home"] = "return_home"
    uav: str


Event = Annotated[
    UAVFailure | BatteryUpdate | UAVRestore | TaskInsert | TaskCancel | ReturnHome,
    Field(discriminator="type"),
]
EVENT_ADAPTER: TypeAdapter[Event] = TypeAdapter(Event)
